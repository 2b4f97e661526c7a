//! The Cramer-Rao bound of the whole calibration problem: the inverse Fisher information of
//! the 12 parameters of `base_from_cam` and `flange_from_target` under stereo pixel noise (and
//! optionally robot pose noise), at the truth, for a given rig, board and station set. It is
//! the information matrix of the maximum-likelihood problem ([`crate::ml_refine`]) evaluated at the
//! truth, so the ML estimate's covariance and this bound are computed alike.

use nalgebra::Matrix6;

use crate::camera::Projection;
use crate::eye_in_hand::{EyeInHandBound, EyeInHandSigma, in_eye_to_hand_form};
use crate::monocular::MonoPoint;
use crate::refine::{
    FitStation, Mat12, PoseSigma, SolutionSigma, check_information, fit_stations, pose_factors,
    station_normal,
};
use crate::{
    Board, HandEyeError, HandEyeTransforms, ObservedPoint, Pose, Result, Rig, SetUp, Station, View,
};

/// The noise of the reported flange poses in a [`BoundProblem`], as a right perturbation in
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

/// Which cameras of the rig see the board in a bound's problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cameras {
    /// Both cameras of the stereo rig.
    Stereo,
    /// The rig's left camera alone.
    Left,
}

/// The calibration problem a Cramer-Rao bound is computed for: a set-up seen by some cameras
/// of a rig, a board, the true flange poses of a station set, the truth, and the noise. Only
/// board points in front of the cameras, inside their images and on the board's face turned
/// towards them count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundProblem<'a> {
    /// The set-up: which unknowns.
    pub setup: SetUp,
    /// The cameras that see the board.
    pub cameras: Cameras,
    /// The cameras (a pair for [`Cameras::Stereo`]; [`Cameras::Left`] takes its left camera).
    pub rig: Rig,
    /// The board.
    pub board: &'a Board,
    /// The true flange poses of the stations, base frame.
    pub true_base_from_flange: &'a [Pose],
    /// The true unknowns in the eye-to-hand form (eye-in-hand:
    /// [`crate::eye_in_hand::EyeInHandTransforms::eye_to_hand_form`]).
    pub truth: HandEyeTransforms,
    /// The pixel noise, 1 sigma per image coordinate, pixels.
    pub pixel_sigma_px: f64,
    /// The noise of the reported flange poses.
    pub robot: RobotPoseNoise<'a>,
}

impl BoundProblem<'_> {
    /// The Fisher information of each station (the refinement's 12 parameters, eye-in-hand in
    /// the eye-to-hand form's order): a station set's information is the sum of its
    /// stations', which [`cramer_rao_bound`] inverts.
    pub fn station_information(&self) -> Result<Vec<Mat12>> {
        let informations: Informations = match self.cameras {
            Cameras::Stereo => informations::<4, ObservedPoint>,
            Cameras::Left => informations::<2, MonoPoint>,
        };
        let (rig, board, sigma) = (&self.rig, self.board, self.pixel_sigma_px);
        match self.setup {
            SetUp::EyeToHand => informations(
                rig,
                board,
                self.true_base_from_flange,
                &self.truth,
                sigma,
                self.robot,
            ),
            SetUp::EyeInHand => in_eye_to_hand_form(
                self.true_base_from_flange,
                &self.truth,
                self.robot,
                |inverted, form, robot| informations(rig, board, inverted, form, sigma, robot),
            ),
        }
    }
}

/// The Cramer-Rao bound of `problem`: the inverse of its stations' summed Fisher information,
/// on `base_from_cam` and `flange_from_target` (eye-in-hand on `flange_from_cam` and
/// `base_from_target` in that order: [`crate::eye_in_hand::EyeInHandBound`] names them). It
/// bounds the RMS error of any unbiased estimator.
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
pub fn cramer_rao_bound(problem: &BoundProblem<'_>) -> Result<CramerRaoBound> {
    bound_from_information(&problem.station_information()?.iter().sum())
}

/// The per-station information of one camera model's problem (eye-to-hand form): the stations'
/// flange poses, the truth, the pixel sigma and the robot pose noise as in [`BoundProblem`].
type Informations =
    fn(&Rig, &Board, &[Pose], &HandEyeTransforms, f64, RobotPoseNoise<'_>) -> Result<Vec<Mat12>>;

/// The Fisher information of each station of the eye-to-hand problem seen as `P` sees it.
fn informations<const K: usize, P: View<K>>(
    rig: &Rig,
    board: &Board,
    true_base_from_flange: &[Pose],
    truth: &HandEyeTransforms,
    pixel_sigma_px: f64,
    robot: RobotPoseNoise<'_>,
) -> Result<Vec<Mat12>> {
    check_pixel_sigma(pixel_sigma_px)?;
    let stations: Vec<Station<P>> = crate::data::exact_observations(
        rig,
        board,
        true_base_from_flange,
        &truth.base_from_cam,
        &truth.flange_from_target,
    )?;
    informations_of(
        &P::projection(rig)?,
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
fn informations_of<const K: usize, C: Projection<K>>(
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
fn check_pixel_sigma(pixel_sigma_px: f64) -> Result<()> {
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

impl From<CramerRaoBound> for EyeInHandBound {
    /// The eye-in-hand bound of its eye-to-hand form's.
    fn from(bound: CramerRaoBound) -> Self {
        Self {
            sigma: EyeInHandSigma::from_eye_to_hand_form(&bound.sigma),
            covariance: bound.covariance,
        }
    }
}
