//! An answer's stated covariance against the truth: the error in [`crate::ml_refine`]'s
//! parameters and its normalised estimation error squared (NEES) per block, which follows a
//! chi-square distribution with 3 degrees of freedom when the covariance is honest (Hotelling's
//! T-squared when the covariance was estimated from bootstrap draws), and the stated regions'
//! quantiles and probabilities under those laws.

use nalgebra::{Cholesky, Matrix3, SVector, Vector3};
use statrs::distribution::{ChiSquared, ContinuousCDF, FisherSnedecor};

use crate::{HandEyeTransforms, Mat12};

/// The 12 parameters of [`crate::ml_refine`] (rotation, radians, and translation, metres, of
/// its left perturbation of `cam_from_base`, then of its right perturbation of
/// `flange_from_target`) that take `truth` exactly to `estimate` under its retraction: the error
/// a [`crate::Refined::covariance`] describes. Both in the eye-to-hand form.
pub fn parameter_error(
    estimate: &HandEyeTransforms,
    truth: &HandEyeTransforms,
) -> SVector<f64, 12> {
    // cam_from_base' = left * cam_from_base, flange_from_target' = flange_from_target * right.
    let left = estimate.base_from_cam.inverse() * truth.base_from_cam;
    let right = truth.flange_from_target.inverse() * estimate.flange_from_target;
    let mut e = SVector::<f64, 12>::zeros();
    e.fixed_rows_mut::<3>(0)
        .copy_from(&left.rotation.scaled_axis());
    e.fixed_rows_mut::<3>(3).copy_from(&left.translation.vector);
    e.fixed_rows_mut::<3>(6)
        .copy_from(&right.rotation.scaled_axis());
    e.fixed_rows_mut::<3>(9)
        .copy_from(&right.translation.vector);
    e
}

/// Probabilities of the two regions whose coverage is reported: 68 % and 95 %.
pub const COVERAGE_LEVELS: [f64; 2] = [0.68, 0.95];

/// The chi-square quantiles with 3 degrees of freedom at [`COVERAGE_LEVELS`]: a block's NEES
/// below the first lies in the stated 68 % region, below the second in the 95 % region.
pub const CHI2_3_QUANTILES: [f64; 2] = [3.5059, 7.8147];

/// Hotelling's T-squared of dimension 3 with a covariance estimated from `draws` zero-mean
/// samples (the law of `e' S^-1 e` where `e` is normal and independent of `S`, the mean of
/// `draws` outer products) as `scale` times an F(3, draws - 2) variable: the F and `scale = 3
/// draws / (draws - 2)`. Chi-square(3)'s as `draws` grows; `None` for fewer than 3 draws.
fn hotelling_3(draws: usize) -> Option<(FisherSnedecor, f64)> {
    let n = draws as f64;
    let f = FisherSnedecor::new(3.0, n - 2.0)
        .ok()
        .filter(|_| draws >= 3)?;
    Some((f, 3.0 * n / (n - 2.0)))
}

/// The 95 % quantile of a block's NEES under a covariance estimated from `draws` zero-mean
/// samples (Hotelling's T-squared, `3 draws / (draws - 2)` times the F(3, draws - 2)
/// quantile), or under an exact one (`None`: chi-square(3)'s, 7.81). 8.03 at 200 draws, 8.75
/// at 50; `None` and fewer than 3 draws give chi-square's.
pub fn region_quantile_95(draws: Option<usize>) -> f64 {
    match draws.and_then(hotelling_3) {
        None => CHI2_3_QUANTILES[1],
        Some((f, scale)) => scale * f.inverse_cdf(COVERAGE_LEVELS[1]),
    }
}

/// The probability of the smallest stated region that holds an error of NEES `nees`: the
/// chi-square(3) distribution function for an exact covariance (`draws` `None`), Hotelling's
/// T-squared's for one estimated from `draws` samples (with chi-square's quantile its 95 %
/// region holds the error 0.931 of the time at 50 draws). Uniform on 0-1 where the covariance
/// is honest; 0 for `nees <= 0` and for fewer than 3 draws.
pub fn region_probability(nees: f64, draws: Option<usize>) -> f64 {
    if !(nees > 0.0) {
        return 0.0;
    }
    match draws {
        None => ChiSquared::new(3.0).map_or(0.0, |d| d.cdf(nees)),
        Some(n) => hotelling_3(n).map_or(0.0, |(f, scale)| f.cdf(nees / scale)),
    }
}

/// The NEES `e_b^T C_bb^-1 e_b` of each 3-vector block `b` of `error` (rotation and translation
/// of `base_from_cam`, then of `flange_from_target`) under `covariance`'s 3x3 diagonal blocks;
/// `None` for a block that is not positive definite.
pub fn block_nees(error: &SVector<f64, 12>, covariance: &Mat12) -> [Option<f64>; 4] {
    std::array::from_fn(|b| {
        let c: Matrix3<f64> = covariance.fixed_view::<3, 3>(3 * b, 3 * b).into_owned();
        let e: Vector3<f64> = error.fixed_rows::<3>(3 * b).into_owned();
        let finite = c.iter().chain(e.iter()).all(|x| x.is_finite());
        let cholesky = Cholesky::new(0.5 * (c + c.transpose())).filter(|_| finite)?;
        let nees = e.dot(&cholesky.solve(&e));
        (nees.is_finite() && nees >= 0.0).then_some(nees)
    })
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion};

    use super::*;
    use crate::Pose;

    /// Hotelling's T-squared with a covariance from 50 draws gives chi-square's 95 % quantile
    /// the probability 0.931 (a Monte Carlo of 20000 such draws gave 0.9309) and tends to
    /// chi-square's as the draws grow; the 95 % region of a bootstrap covariance
    /// ([`region_quantile_95`], the scenarios' coverage) holds 0.95 by this law at any number
    /// of draws.
    #[test]
    fn hotelling_from_few_draws_and_many() {
        let [_, q95] = CHI2_3_QUANTILES;
        let p50 = region_probability(q95, Some(50));
        assert!((p50 - 0.931).abs() < 0.002, "{p50}");
        let p100 = region_probability(q95, Some(100));
        assert!(p50 < p100 && p100 < 0.95, "{p100}");
        let many = region_probability(q95, Some(1_000_000));
        assert!((many - 0.95).abs() < 1e-4, "{many}");
        assert_eq!(region_probability(q95, Some(2)), 0.0);
        for draws in [20, 50, 200] {
            let q = region_quantile_95(Some(draws));
            let p = region_probability(q, Some(draws));
            assert!((p - 0.95).abs() < 1e-6, "{draws}: {q} holds {p}");
        }
        assert_eq!(region_quantile_95(None), q95);
    }

    /// The chi-square(3) distribution function gives the regions' quantiles their probability.
    #[test]
    fn chi_square_3_cdf_at_its_quantiles() {
        let [q68, q95] = CHI2_3_QUANTILES;
        assert!((region_probability(q68, None) - 0.68).abs() < 1e-4);
        assert!((region_probability(q95, None) - 0.95).abs() < 1e-4);
        assert_eq!(region_probability(0.0, None), 0.0);
        assert!((region_probability(1e3, None) - 1.0).abs() < 1e-12);
    }

    /// The error inverts the retraction: a known perturbation comes back exactly, and a
    /// perturbation of one sigma along a block's axis has NEES 1.
    #[test]
    fn the_error_inverts_the_retraction() {
        let truth = HandEyeTransforms {
            base_from_cam: Pose::from_parts(
                Translation3::new(0.9, -0.2, 0.6),
                UnitQuaternion::from_euler_angles(0.3, -1.2, 2.0),
            ),
            flange_from_target: Pose::from_parts(
                Translation3::new(0.01, 0.02, 0.1),
                UnitQuaternion::from_euler_angles(-0.1, 0.2, 0.4),
            ),
        };
        let d = SVector::<f64, 12>::from_column_slice(&[
            1e-3, -2e-3, 3e-4, 1e-3, 2e-3, -3e-3, 2e-4, 1e-4, -5e-4, -1e-3, 4e-4, 2e-3,
        ]);
        let left = Pose::from_parts(
            Translation3::new(d[3], d[4], d[5]),
            UnitQuaternion::from_scaled_axis(Vector3::new(d[0], d[1], d[2])),
        );
        let right = Pose::from_parts(
            Translation3::new(d[9], d[10], d[11]),
            UnitQuaternion::from_scaled_axis(Vector3::new(d[6], d[7], d[8])),
        );
        let estimate = HandEyeTransforms {
            base_from_cam: (left * truth.base_from_cam.inverse()).inverse(),
            flange_from_target: truth.flange_from_target * right,
        };
        let e = parameter_error(&estimate, &truth);
        assert!((e - d).norm() < 1e-12, "{}", (e - d).norm());
        let mut c = Mat12::identity() * 1e-6;
        c[(0, 0)] = d[0] * d[0];
        c[(1, 1)] = 1.0;
        c[(2, 2)] = 1.0;
        let nees = block_nees(
            &SVector::from_fn(|k, _| if k == 0 { d[0] } else { 0.0 }),
            &c,
        );
        assert!((nees[0].unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(nees[1], Some(0.0));
        c[(3, 3)] = 0.0;
        assert_eq!(block_nees(&e, &c)[1], None);
    }
}
