//! The Cramer-Rao bound of the whole calibration problem: the inverse Fisher information of
//! the 12 parameters of `base_from_cam` and `flange_from_target` under stereo pixel noise (and
//! optionally robot pose noise), at the truth, for a given rig, board and station set. It is
//! the information matrix of the maximum-likelihood problem ([`crate::ml_refine`]) evaluated at the
//! truth, so the ML estimate's covariance and this bound are computed alike.

use nalgebra::Matrix6;

use crate::refine::{
    FitStation, Mat12, PoseSigma, Projection, SolutionSigma, accumulate, check_information,
    pose_factors, stereo_stations,
};
use crate::{Board, HandEyeError, HandEyeTransforms, Pose, Result, StereoRig};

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
    check_pixel_sigma(pixel_sigma_px)?;
    let stations = crate::data::exact_observations(
        rig,
        board,
        true_base_from_flange,
        true_base_from_cam,
        true_flange_from_target,
    )?;
    bound_of(
        rig,
        board,
        &stereo_stations(&stations),
        robot,
        &HandEyeTransforms {
            base_from_cam: *true_base_from_cam,
            flange_from_target: *true_flange_from_target,
        },
        pixel_sigma_px,
    )
}

/// The bound of the exact `stations` `camera` sees at `truth`, with `pixel_sigma_px` per
/// coordinate and `robot` pose noise: the inverse of the refinement's information there.
pub(crate) fn bound_of<const K: usize, C: Projection<K>>(
    camera: &C,
    board: &Board,
    stations: &[FitStation<'_, C::Point>],
    robot: RobotPoseNoise<'_>,
    truth: &HandEyeTransforms,
    pixel_sigma_px: f64,
) -> Result<CramerRaoBound> {
    let factors = robot_factors(robot, stations.len())?;
    let normal = accumulate(
        camera,
        board,
        stations,
        &factors,
        &truth.base_from_cam.inverse(),
        &truth.flange_from_target,
        pixel_sigma_px,
    )?;
    let covariance = check_information(&normal.h)?;
    Ok(CramerRaoBound {
        sigma: SolutionSigma::from_covariance(&covariance),
        covariance,
    })
}

/// Fails unless `pixel_sigma_px` is positive and finite.
pub(crate) fn check_pixel_sigma(pixel_sigma_px: f64) -> Result<()> {
    if pixel_sigma_px > 0.0 && pixel_sigma_px.is_finite() {
        Ok(())
    } else {
        Err(HandEyeError::NonFinite {
            what: format!("pixel sigma {pixel_sigma_px} (must be positive)"),
        })
    }
}

/// The pose factors of `count` exact stations under `robot` (one covariance per station
/// checked against the count).
pub(crate) fn robot_factors(
    robot: RobotPoseNoise<'_>,
    count: usize,
) -> Result<Vec<Option<Matrix6<f64>>>> {
    match robot {
        RobotPoseNoise::Exact => Ok(vec![None; count]),
        RobotPoseNoise::PerAxis(sigma) => {
            pose_factors(std::iter::repeat_n(None, count), Some(&sigma))
        }
        RobotPoseNoise::PerStation(covariances) => {
            if covariances.len() != count {
                return Err(HandEyeError::Mismatch {
                    what: format!(
                        "{} pose covariances for {count} flange poses",
                        covariances.len()
                    ),
                });
            }
            pose_factors(covariances.iter().map(|c| Some(*c)), None)
        }
    }
}
