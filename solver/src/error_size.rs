//! The size of a Gaussian error: the quantiles of `|e|` for a 3-vector `e ~ N(0, C)`, what a
//! bound on a rotation angle or a translation distance states (the 95 % one) and the median
//! error an efficient estimator has (the Cramer-Rao bound's implied median). `|e|^2` is a weighted sum of
//! three chi-square(1) variables with the eigenvalues of `C` for weights (a generalised
//! chi-square), so the quantile lies between `1.96 sqrt(l_max)` (one direction) and
//! `sqrt(7.81 l_max)` (isotropic): the radius of the ball around the 95 % ellipsoid, the bound
//! this replaces, overstates it for every covariance that is not isotropic.

use nalgebra::{Matrix3, SymmetricEigen};
use statrs::distribution::{ChiSquared, ContinuousCDF};
use statrs::function::erf::erf;

use crate::{Mat12, SolutionSigma};

/// Intervals of the composite Simpson rule in each of the two nested integrals.
const SIMPSON_INTERVALS: usize = 64;

/// Standard normal deviations past which the density is left out (it is below 1e-14 there).
const NORMAL_REACH: f64 = 8.0;

/// Composite Simpson rule of `f` over `[-half, half]` after `z = half sin(t)`, which smooths
/// the square-root edge a disk's chord has.
fn chord_integral(half: f64, f: impl Fn(f64) -> f64) -> f64 {
    let n = SIMPSON_INTERVALS;
    let h = std::f64::consts::PI / n as f64;
    let mut sum = 0.0;
    for i in 0..=n {
        let t = -std::f64::consts::FRAC_PI_2 + i as f64 * h;
        let weight = match i {
            0 => 1.0,
            _ if i == n => 1.0,
            _ if i % 2 == 1 => 4.0,
            _ => 2.0,
        };
        sum += weight * f(half * t.sin()) * half * t.cos();
    }
    sum * h / 3.0
}

/// The standard normal density.
fn normal_density(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// `P(l1 z1^2 + l2 z2^2 + l3 z3^2 <= x)` for standard normal `z`, weights `l1 >= l2 >= l3 >=
/// 0` with `l1 > 0`: `z1` in closed form (an error function), `z2` and `z3` by quadrature over
/// the chords where the sum can stay below `x`.
fn weighted_chi_square_cdf([l1, l2, l3]: [f64; 3], x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    // How far a coordinate of weight `l` can go with `room` of the sum left.
    let reach = |room: f64, l: f64| match l > 0.0 {
        true => (room / l).sqrt().min(NORMAL_REACH),
        false => NORMAL_REACH,
    };
    chord_integral(reach(x, l3), |z3| {
        let room3 = x - l3 * z3 * z3;
        if room3 <= 0.0 {
            return 0.0;
        }
        let inner = chord_integral(reach(room3, l2), |z2| {
            let room2 = room3 - l2 * z2 * z2;
            match room2 > 0.0 {
                true => erf((room2 / (2.0 * l1)).sqrt()) * normal_density(z2),
                false => 0.0,
            }
        });
        inner * normal_density(z3)
    })
}

/// The `probability` quantile (in (0, 1)) of `|e|` for `e ~ N(0, covariance)` (a 3 x 3
/// block: radians or metres), found by bisection to 1e-9 of itself. 0 for a zero (or not
/// finite) covariance or a probability outside (0, 1).
pub fn error_size_quantile(covariance: &Matrix3<f64>, probability: f64) -> f64 {
    let usable = covariance.iter().all(|x| x.is_finite()) && probability > 0.0 && probability < 1.0;
    if !usable {
        return 0.0;
    }
    let mut l = SymmetricEigen::new(0.5 * (covariance + covariance.transpose()))
        .eigenvalues
        .map(|v| v.max(0.0));
    l.as_mut_slice().sort_by(|a, b| b.total_cmp(a));
    let top = l[0];
    if top <= 0.0 {
        return 0.0;
    }
    let weights = [1.0, l[1] / top, l[2] / top];
    // In units of the largest eigenvalue the quantile of |e|^2 lies between chi-square(1)'s
    // and chi-square(3)'s.
    let chi2 = |dof: f64| ChiSquared::new(dof).map_or(f64::NAN, |d| d.inverse_cdf(probability));
    let (mut low, mut high) = (0.99 * chi2(1.0), 1.01 * chi2(3.0));
    while high - low > 1e-9 * high {
        let mid = 0.5 * (low + high);
        match weighted_chi_square_cdf(weights, mid) < probability {
            true => low = mid,
            false => high = mid,
        }
    }
    (0.5 * (low + high) * top).sqrt()
}

/// The `probability` quantile of each block's error size under `covariance` (in
/// [`crate::ml_refine`]'s 12 parameters): the rotation angles in degrees, the translation
/// distances in millimetres. At 0.95 it is the bound stated for an exact covariance (such as
/// ml-refine's own).
pub fn block_quantiles(covariance: &Mat12, probability: f64) -> SolutionSigma {
    let block = |k: usize| {
        error_size_quantile(
            &covariance.fixed_view::<3, 3>(k, k).into_owned(),
            probability,
        )
    };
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

    /// The two ends have closed forms: one direction is a normal's 1.95996 sigma, an isotropic
    /// error chi-square(3)'s sqrt(7.8147); two equal directions chi-square(2)'s sqrt(-2 ln
    /// 0.05) = 2.44775. Rotated covariances give their eigenvalues' answer.
    #[test]
    fn the_ends_and_the_middle_have_their_closed_forms() {
        let one = error_size_quantile(&Matrix3::from_diagonal(&[4.0, 0.0, 0.0].into()), 0.95);
        assert!((one - 2.0 * 1.959_964).abs() < 1e-5, "{one}");
        let iso = error_size_quantile(&Matrix3::identity(), 0.95);
        assert!((iso - 7.814_728_f64.sqrt()).abs() < 1e-5, "{iso}");
        let two = error_size_quantile(&Matrix3::from_diagonal(&[1.0, 1.0, 0.0].into()), 0.95);
        assert!((two - (-2.0 * 0.05_f64.ln()).sqrt()).abs() < 1e-5, "{two}");
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
        let d = Matrix3::from_diagonal(&[1e-6, 4e-7, 1e-8].into());
        let rotated = error_size_quantile(&(r * d * r.transpose()), 0.95);
        let diagonal = error_size_quantile(&d, 0.95);
        assert!(
            (rotated / diagonal - 1.0).abs() < 1e-6,
            "{rotated} vs {diagonal}"
        );
        assert!(
            diagonal > 1.96e-3 && diagonal < 7.82f64.sqrt() * 1e-3,
            "{diagonal}"
        );
        assert_eq!(error_size_quantile(&Matrix3::zeros(), 0.95), 0.0);
        // Medians: a normal's 0.6745 sigma along one direction, chi-square(3)'s sqrt(2.366)
        // isotropic.
        let median_one = error_size_quantile(&Matrix3::from_diagonal(&[1.0, 0.0, 0.0].into()), 0.5);
        assert!((median_one - 0.674_49).abs() < 1e-4, "{median_one}");
        let median_iso = error_size_quantile(&Matrix3::identity(), 0.5);
        assert!(
            (median_iso - 2.365_974_f64.sqrt()).abs() < 1e-4,
            "{median_iso}"
        );
        assert_eq!(
            error_size_quantile(&Matrix3::from_element(f64::NAN), 0.95),
            0.0
        );
    }

    /// A Monte Carlo of the error's size agrees: 200000 draws of an anisotropic error, 95 %
    /// of them inside the quantile (binomial sd 0.0005).
    #[test]
    fn a_monte_carlo_holds_95_percent_inside() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let sigma = [1.0, 0.5, 0.1];
        let covariance = Matrix3::from_diagonal(&sigma.map(|s| s * s).into());
        let q = error_size_quantile(&covariance, 0.95);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let draws = 200_000;
        let inside = (0..draws)
            .filter(|_| {
                let size2: f64 = sigma
                    .iter()
                    .map(|s| {
                        let z: f64 = StandardNormal.sample(&mut rng);
                        (s * z).powi(2)
                    })
                    .sum();
                size2.sqrt() <= q
            })
            .count();
        let fraction = inside as f64 / draws as f64;
        assert!((fraction - 0.95).abs() < 0.002, "{fraction}");
    }
}
