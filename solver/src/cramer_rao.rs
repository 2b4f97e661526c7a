//! The Cramer-Rao bound of the whole calibration problem: the inverse Fisher information of
//! the 12 parameters of `base_from_cam` and `flange_from_target` under stereo pixel noise (and
//! optionally robot pose noise), at the truth, for a given rig, board and station set. It is
//! the information matrix of the maximum-likelihood problem ([`crate::ml_refine`]) evaluated at the
//! truth, so the ML estimate's covariance and this bound are computed alike.

use nalgebra::Matrix6;

use crate::camera::Projection;
use crate::refine::{
    FitStation, Mat12, PoseSigma, SolutionSigma, check_information, fit_stations, pose_factors,
    station_normal,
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
    let truth = HandEyeTransforms {
        base_from_cam: *true_base_from_cam,
        flange_from_target: *true_flange_from_target,
    };
    bound_with(
        stereo_informations,
        (rig, board),
        true_base_from_flange,
        &truth,
        pixel_sigma_px,
        robot,
    )
}

/// The per-station information of one camera model's problem (eye-to-hand form): the stations'
/// flange poses, the truth, the pixel sigma and the robot pose noise as in
/// [`cramer_rao_bound`].
pub(crate) type Informations = fn(
    &StereoRig,
    &Board,
    &[Pose],
    &HandEyeTransforms,
    f64,
    RobotPoseNoise<'_>,
) -> Result<Vec<Mat12>>;

/// The bound of a problem whose stations' information `informations` gives: their sum
/// inverted.
pub(crate) fn bound_with(
    informations: Informations,
    (rig, board): (&StereoRig, &Board),
    true_base_from_flange: &[Pose],
    truth: &HandEyeTransforms,
    pixel_sigma_px: f64,
    robot: RobotPoseNoise<'_>,
) -> Result<CramerRaoBound> {
    let information = informations(
        rig,
        board,
        true_base_from_flange,
        truth,
        pixel_sigma_px,
        robot,
    )?;
    bound_from_information(&information.iter().sum())
}

/// The Fisher information of each station of [`cramer_rao_bound`]'s problem.
pub(crate) fn stereo_informations(
    rig: &StereoRig,
    board: &Board,
    true_base_from_flange: &[Pose],
    truth: &HandEyeTransforms,
    pixel_sigma_px: f64,
    robot: RobotPoseNoise<'_>,
) -> Result<Vec<Mat12>> {
    check_pixel_sigma(pixel_sigma_px)?;
    let stations = crate::data::exact_observations(
        rig,
        board,
        true_base_from_flange,
        &truth.base_from_cam,
        &truth.flange_from_target,
    )?;
    informations_of(
        rig,
        board,
        &fit_stations(&stations),
        robot,
        truth,
        pixel_sigma_px,
    )
}

/// The Fisher information of each of the exact `stations` `camera` sees at `truth` (the
/// refinement's 12 parameters), with `pixel_sigma_px` per coordinate and `robot` pose noise:
/// a station set's information is the sum of its stations'.
pub(crate) fn informations_of<const K: usize, C: Projection<K>>(
    camera: &C,
    board: &Board,
    stations: &[FitStation<'_, C::Point>],
    robot: RobotPoseNoise<'_>,
    truth: &HandEyeTransforms,
    pixel_sigma_px: f64,
) -> Result<Vec<Mat12>> {
    let factors = robot_factors(robot, stations.len())?;
    let cam_from_base = truth.base_from_cam.inverse();
    stations
        .iter()
        .zip(&factors)
        .enumerate()
        .map(|(i, (s, factor))| {
            station_normal(
                camera,
                board,
                (i, s),
                factor,
                &cam_from_base,
                &truth.flange_from_target,
                pixel_sigma_px,
            )
            .map(|n| n.h)
        })
        .collect()
}

/// The bound a Fisher information `information` of the 12 parameters gives (its inverse);
/// fails where it is singular.
pub fn bound_from_information(information: &Mat12) -> Result<CramerRaoBound> {
    let covariance = check_information(information)?;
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
