//! The Cramer-Rao bound as a run reports it: the RMS error it allows and the median error it
//! implies.
//!
//! An efficient estimator's error is Gaussian with the bound's covariance, so the median of its
//! norm follows from that covariance's shape, not from the RMS alone: 0.67 of the RMS for an
//! error along one direction, 0.89 for an isotropic one. A method's median error is to be
//! compared with the implied median (comparing it with the RMS puts an efficient estimator
//! "below the bound").

use handeye_solver::{Mat12, SolutionSigma};

/// The median errors the bound with `covariance` implies, in [`SolutionSigma`]'s units
/// (degrees, millimetres): each block's median error size
/// ([`handeye_solver::error_size::block_quantiles`]).
pub fn implied_median(covariance: &Mat12) -> SolutionSigma {
    handeye_solver::error_size::block_quantiles(covariance, 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The isotropic limit the module docs quote: 0.888 of the RMS, in each block's units.
    #[test]
    fn implied_medians_match_the_gaussian_limits() {
        let median = implied_median(&(Mat12::identity() / 3.0));
        // chi-square(3)'s median is 2.365974; the RMS per block is 1.
        let exact = (2.365_974_f64 / 3.0).sqrt();
        assert!(
            (median.base_cam_rot_deg - exact.to_degrees()).abs() < 1e-3,
            "{median:?}"
        );
        assert!(
            (median.flange_target_trans_mm - exact * 1e3).abs() < 0.01,
            "{median:?}"
        );
    }
}
