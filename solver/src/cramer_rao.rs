//! The Cramer-Rao bound of the whole calibration problem: the inverse Fisher information of
//! the 12 parameters of `base_from_cam` and `flange_from_target` under stereo pixel noise (and
//! optionally robot pose noise), at the truth, for a given rig, board and station set. It is
//! the information matrix of the maximum-likelihood problem ([`crate::ml_refine`]) evaluated at the
//! truth, so the ML estimate's covariance and this bound are computed alike.

use nalgebra::Matrix6;

use crate::refine::{Mat12, PoseSigma, SolutionSigma, accumulate, check_information, pose_factors};
use crate::{Board, HandEyeError, Pose, Result, StereoRig};

/// The noise of the reported flange poses in [`cramer_rao_bound`], as a right perturbation in
/// the flange frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RobotPoseNoise<'a> {
    /// An exact robot.
    Exact,
    /// The same per-axis noise at every station.
    PerAxis(PoseSigma),
    /// One covariance per station (rotation, radians, then translation, metres), in the order
    /// of the flange poses: encoder noise through the arm's Jacobian, `J S_q J^T`.
    PerStation(&'a [Matrix6<f64>]),
}

/// The Cramer-Rao bound of a calibration set-up.
#[derive(Debug, Clone, PartialEq)]
pub struct CramerRaoBound {
    /// Inverse Fisher information of the 12 parameters.
    pub covariance: Mat12,
    /// The bound as 1-sigma RMS errors.
    pub sigma: SolutionSigma,
}

/// The Cramer-Rao bound on `base_from_cam` and `flange_from_target` for a rig, a board, the true
/// flange poses of a station set and the true transforms, with `pixel_sigma_px` of noise per
/// image coordinate and `robot` pose noise. Only board points in front of the rig and
/// inside both images count. The result bounds the RMS error of any unbiased estimator.
///
/// # Example
/// ```
/// use handeye_solver::reference::ReferenceSetup;
///
/// // The seed protocol on the reference rig with 0.05 px of noise per image coordinate.
/// let bound = ReferenceSetup::seed_protocol().cramer_rao_bound(0.05, None)?;
/// assert!(bound.sigma.base_cam_rot_deg > 0.0 && bound.sigma.base_cam_rot_deg < 0.01);
/// # Ok::<(), handeye_solver::HandEyeError>(())
/// ```
pub fn cramer_rao_bound(
    rig: &StereoRig,
    board: &Board,
    true_base_from_flange: &[Pose],
    true_base_from_cam: &Pose,
    true_flange_from_target: &Pose,
    pixel_sigma_px: f64,
    robot: RobotPoseNoise<'_>,
) -> Result<CramerRaoBound> {
    if !(pixel_sigma_px > 0.0 && pixel_sigma_px.is_finite()) {
        return Err(HandEyeError::NonFinite {
            what: format!("pixel sigma {pixel_sigma_px} (must be positive)"),
        });
    }
    let mut stations = crate::data::exact_observations(
        rig,
        board,
        true_base_from_flange,
        true_base_from_cam,
        true_flange_from_target,
    )?;
    let per_axis = match robot {
        RobotPoseNoise::Exact => None,
        RobotPoseNoise::PerAxis(sigma) => Some(sigma),
        RobotPoseNoise::PerStation(covariances) => {
            if covariances.len() != stations.len() {
                return Err(HandEyeError::Mismatch {
                    what: format!(
                        "{} pose covariances for {} flange poses",
                        covariances.len(),
                        stations.len()
                    ),
                });
            }
            for (station, covariance) in stations.iter_mut().zip(covariances) {
                station.pose_covariance = Some(*covariance);
            }
            None
        }
    };
    let factors = pose_factors(&stations, per_axis.as_ref())?;
    let normal = accumulate(
        rig,
        board,
        &stations,
        &factors,
        &true_base_from_cam.inverse(),
        true_flange_from_target,
        pixel_sigma_px,
    )?;
    let covariance = check_information(&normal.h)?;
    Ok(CramerRaoBound {
        sigma: SolutionSigma::from_covariance(&covariance),
        covariance,
    })
}
