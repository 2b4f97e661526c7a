//! The Cramer-Rao bound as a run reports it: the RMS error it allows and the median error it
//! implies.
//!
//! An efficient estimator's error is Gaussian with the bound's covariance, so the median of its
//! norm follows from that covariance's shape, not from the RMS alone: 0.67 of the RMS for an
//! error along one direction, 0.89 for an isotropic one. A method's median error is to be
//! compared with the implied median (comparing it with the RMS puts an efficient estimator
//! "below the bound").

use handeye_solver::{Mat12, SolutionSigma};
use nalgebra::{Matrix3, SymmetricEigen};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Samples of the error norm's distribution; with a fixed seed the median is the same in every
/// run, to about 0.5 % of the exact one.
const SAMPLES: usize = 20_000;

/// The median norm of a zero-mean Gaussian 3-vector with covariance `c` (units of `c`'s square
/// root), by sampling with a fixed seed.
fn median_norm(c: &Matrix3<f64>) -> f64 {
    let scales = SymmetricEigen::new(*c)
        .eigenvalues
        .map(|l| l.max(0.0).sqrt());
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed);
    let mut norms: Vec<f64> = (0..SAMPLES)
        .map(|_| {
            scales
                .iter()
                .map(|s| {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    (s * z).powi(2)
                })
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    norms.sort_by(f64::total_cmp);
    norms[SAMPLES / 2]
}

/// The median errors the bound with `covariance` implies, in [`SolutionSigma`]'s units
/// (degrees, millimetres).
pub fn implied_median(covariance: &Mat12) -> SolutionSigma {
    let block = |k: usize| median_norm(&covariance.fixed_view::<3, 3>(k, k).into_owned());
    SolutionSigma {
        base_cam_rot_deg: block(0).to_degrees(),
        base_cam_trans_mm: block(3) * 1e3,
        flange_target_rot_deg: block(6).to_degrees(),
        flange_target_trans_mm: block(9) * 1e3,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two limits the module docs quote: one-dimensional 0.674, isotropic 0.888 of the RMS.
    #[test]
    fn implied_medians_match_the_gaussian_limits() {
        let one_axis = median_norm(&Matrix3::from_diagonal(&nalgebra::Vector3::new(
            1.0, 0.0, 0.0,
        )));
        assert!((one_axis - 0.6745).abs() < 0.01, "{one_axis}");
        let isotropic = median_norm(&(Matrix3::identity() / 3.0));
        assert!((isotropic - 0.8881).abs() < 0.01, "{isotropic}");
    }
}
