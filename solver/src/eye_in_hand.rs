//! Eye-in-hand calibration: the camera on the flange (`flange_from_cam`), the board fixed in the
//! cell (`base_from_target`), every station obeying
//!
//! `base_from_flange_i * flange_from_cam * cam_from_target_i = base_from_target`.
//!
//! Multiplied by `flange_from_base_i` on the left this is the crate's eye-to-hand equation
//! `A_i X = Y B_i` with the robot poses inverted: `A_i = flange_from_base_i`, `X =
//! base_from_target`, `Y = flange_from_cam`, `B_i = cam_from_target_i`. The pose methods and
//! `ml-refine` therefore solve eye-in-hand data in this *eye-to-hand form* (the stereo
//! projection `cam_from_target = Y^-1 A_i X` is the eye-in-hand one too). OpenCV's
//! `calibrateHandEye` is eye-in-hand natively, and the crate's eye-to-hand baselines are it called
//! with inverted robot poses; in the eye-to-hand form of eye-in-hand data the two inversions
//! cancel, so each baseline is OpenCV's eye-in-hand call answer for answer
//! (`fixtures/opencv-eye-in-hand`).
//!
//! The seed methods have an eye-in-hand form of their own (derived in `docs/methods.md`, "The
//! seed method eye-in-hand"): in the eye-to-hand form the seed protocol's rotations about the
//! flange origin are no rotations about a fixed point.

use nalgebra::{Matrix3, Matrix6};

pub use crate::solution::{EyeInHandErrors, EyeInHandTransforms};

use crate::seed::{xie_peng_eye_in_hand, xie_peng_ls_eye_in_hand};
use crate::solve::{refine, seed_solution};
use crate::{
    CalibrationData, Diagnostics, HandEyeError, HandEyeTransforms, Mat12, Method, Pose, PosePair,
    Result, RobotPoseNoise, SolutionSigma, SolveOptions, View, calibrate, calibrate_from_poses,
};

/// 1-sigma figures of the eye-in-hand unknowns: a bound, or what a method knows of its own
/// answer (RMS over the three axes of each rotation and position).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EyeInHandSigma {
    /// Rotation of `flange_from_cam`, degrees.
    pub flange_cam_rot_deg: f64,
    /// Position of the camera on the flange, millimetres.
    pub flange_cam_trans_mm: f64,
    /// Rotation of `base_from_target`, degrees.
    pub base_target_rot_deg: f64,
    /// Position of the board in the base, millimetres.
    pub base_target_trans_mm: f64,
}

impl EyeInHandSigma {
    /// The eye-in-hand figures of the eye-to-hand form's (its `base_from_cam` is
    /// `flange_from_cam`, its `flange_from_target` is `base_from_target`).
    pub fn from_eye_to_hand_form(sigma: &SolutionSigma) -> Self {
        Self {
            flange_cam_rot_deg: sigma.base_cam_rot_deg,
            flange_cam_trans_mm: sigma.base_cam_trans_mm,
            base_target_rot_deg: sigma.flange_target_rot_deg,
            base_target_trans_mm: sigma.flange_target_trans_mm,
        }
    }
}

/// The Cramer-Rao bound of an eye-in-hand set-up: [`crate::cramer_rao_bound`] of an
/// eye-in-hand [`crate::BoundProblem`] (its eye-to-hand form's bound, the robot noise carried to
/// the inverted poses by the adjoint), named for `flange_from_cam` and `base_from_target`.
///
/// # Example
/// ```
/// use handeye_solver::eye_in_hand::{EyeInHandBound, EyeInHandTransforms};
/// use handeye_solver::{
///     Board, BoundProblem, Cameras, Pose, RobotPoseNoise, SetUp, StereoRig, cramer_rao_bound,
/// };
/// use nalgebra::{Translation3, UnitQuaternion};
///
/// let truth = EyeInHandTransforms {
///     flange_from_cam: Pose::from_parts(
///         Translation3::new(0.0, 0.04, 0.08),
///         UnitQuaternion::identity(),
///     ),
///     base_from_target: Pose::from_parts(
///         Translation3::new(0.6, 0.0, 0.0),
///         UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3),
///     ),
/// };
/// // The flange 0.7 m above the board, the rig looking down, turned about varied axes.
/// let flanges: Vec<Pose> = (0..8)
///     .map(|i| {
///         let turn = UnitQuaternion::from_euler_angles(0.1 * (i % 3) as f64, 0.08 * (i % 2) as f64, 0.2 * i as f64);
///         let cam_from_target = Pose::from_parts(
///             Translation3::new(-0.07, -0.1, 0.7),
///             turn * UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
///         );
///         truth.base_from_target * cam_from_target.inverse() * truth.flange_from_cam.inverse()
///     })
///     .collect();
/// let (rig, board) = (StereoRig::reference(), Board::reference());
/// let problem = BoundProblem {
///     setup: SetUp::EyeInHand,
///     cameras: Cameras::Stereo,
///     rig: rig.into(),
///     board: &board,
///     true_base_from_flange: &flanges,
///     truth: truth.eye_to_hand_form(),
///     pixel_sigma_px: 0.1,
///     robot: RobotPoseNoise::Exact,
/// };
/// let bound = EyeInHandBound::from(cramer_rao_bound(&problem)?);
/// assert!(bound.sigma.flange_cam_rot_deg > 0.0 && bound.sigma.flange_cam_rot_deg < 0.05);
/// # Ok::<(), handeye_solver::HandEyeError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct EyeInHandBound {
    /// Inverse Fisher information of the 12 parameters of the eye-to-hand form (a left
    /// perturbation of `cam_from_flange`, a right perturbation of `base_from_target`).
    pub covariance: Mat12,
    /// The bound as 1-sigma RMS errors.
    pub sigma: EyeInHandSigma,
}

/// What `compute` gives of an eye-in-hand set-up in the eye-to-hand form (a bound, or its
/// stations' information): the robot poses inverted, `robot`'s pose noise carried to them by
/// the adjoint, the truth in its `form`.
pub(crate) fn in_eye_to_hand_form<T>(
    true_base_from_flange: &[Pose],
    form: &HandEyeTransforms,
    robot: RobotPoseNoise<'_>,
    compute: impl FnOnce(&[Pose], &HandEyeTransforms, RobotPoseNoise<'_>) -> Result<T>,
) -> Result<T> {
    let carried = |covariances: &mut dyn Iterator<Item = Matrix6<f64>>| -> Vec<Matrix6<f64>> {
        true_base_from_flange
            .iter()
            .zip(covariances)
            .map(|(pose, c)| covariance_of_inverse(pose, &c))
            .collect()
    };
    let covariances = match robot {
        RobotPoseNoise::Exact => None,
        RobotPoseNoise::PerAxis(sigma) => Some(carried(&mut std::iter::repeat(sigma.covariance()))),
        RobotPoseNoise::PerStation(covariances) => {
            if covariances.len() != true_base_from_flange.len() {
                return Err(HandEyeError::Mismatch {
                    what: format!(
                        "{} pose covariances for {} flange poses",
                        covariances.len(),
                        true_base_from_flange.len()
                    ),
                });
            }
            Some(carried(&mut covariances.iter().copied()))
        }
    };
    let inverted: Vec<Pose> = true_base_from_flange.iter().map(Pose::inverse).collect();
    compute(
        &inverted,
        form,
        covariances
            .as_deref()
            .map_or(RobotPoseNoise::Exact, RobotPoseNoise::PerStation),
    )
}

/// A method's eye-in-hand answer: the two unknowns and what the method knows about them (its
/// diagnostics are those of the eye-to-hand form; `ml-refine`'s sigma of `base_from_cam` is
/// that of `flange_from_cam`, its sigma of `flange_from_target` that of `base_from_target`).
#[derive(Debug, Clone, PartialEq)]
pub struct EyeInHandSolution {
    /// The method that produced it.
    pub method: Method,
    /// The estimated `flange_from_cam` and `base_from_target`.
    pub transforms: EyeInHandTransforms,
    /// The method's conditions, observability and uncertainty.
    pub diagnostics: Diagnostics,
}

impl EyeInHandSolution {
    /// Errors of this estimate against `truth`.
    pub fn errors_against(&self, truth: &EyeInHandTransforms) -> EyeInHandErrors {
        self.transforms.errors_against(truth)
    }
}

/// The eye-to-hand form of eye-in-hand pose pairs: each robot pose inverted. The form of the
/// form is the data itself.
pub fn eye_to_hand_form(pairs: &[PosePair]) -> Vec<PosePair> {
    pairs
        .iter()
        .map(|p| PosePair {
            base_from_flange: p.base_from_flange.inverse(),
            cam_from_target: p.cam_from_target,
        })
        .collect()
}

/// The eye-to-hand form of eye-in-hand data (of the pair or of one camera): each robot pose
/// inverted, and its covariance (a right perturbation of `base_from_flange`) carried to the
/// inverse's right perturbation by the adjoint; no seed roles. The form of the form is the data
/// itself.
pub fn eye_to_hand_form_of_data<P: Clone>(data: &CalibrationData<P>) -> CalibrationData<P> {
    form_of_data(data, None)
}

/// [`eye_to_hand_form_of_data`], a station without a pose covariance taking `default`'s.
fn form_of_data<P: Clone>(
    data: &CalibrationData<P>,
    default: Option<Matrix6<f64>>,
) -> CalibrationData<P> {
    let mut form = data.clone();
    form.protocol = None;
    for station in &mut form.stations {
        (station.base_from_flange, station.pose_covariance) = inverted_robot_pose(
            &station.base_from_flange,
            station.pose_covariance.or(default),
        );
    }
    form
}

/// A station's robot pose `base_from_flange` and its covariance in the eye-to-hand form: the
/// pose inverted, the covariance carried through the adjoint.
pub(crate) fn inverted_robot_pose(
    base_from_flange: &Pose,
    covariance: Option<Matrix6<f64>>,
) -> (Pose, Option<Matrix6<f64>>) {
    (
        base_from_flange.inverse(),
        covariance.map(|c| covariance_of_inverse(base_from_flange, &c)),
    )
}

/// The options to solve an eye-to-hand form with, and the covariance the original options'
/// per-axis robot pose sigma gives a station without its own (a right perturbation of each
/// `base_from_flange`, carried to the form like a station's own): the options lose the sigma.
pub(crate) fn form_options(options: &SolveOptions) -> (Option<Matrix6<f64>>, SolveOptions) {
    let mut form_options = *options;
    let default = form_options
        .refine
        .robot_pose_sigma
        .take()
        .map(|sigma| sigma.covariance());
    (default, form_options)
}

/// The covariance of a right perturbation of `pose^-1`, given `covariance` of a right
/// perturbation of `pose`: `Ad c Ad^T`.
fn covariance_of_inverse(pose: &Pose, covariance: &Matrix6<f64>) -> Matrix6<f64> {
    let ad = adjoint(pose);
    ad * covariance * ad.transpose()
}

/// The eye-to-hand form of `data` and the options to solve it with: a per-axis robot pose
/// sigma of the options (a right perturbation of each `base_from_flange`) becomes the
/// covariance of every station that has none of its own, so that it reaches the form through
/// the adjoint like theirs.
fn form_with_options<P: Clone>(
    data: &CalibrationData<P>,
    options: &SolveOptions,
) -> (CalibrationData<P>, SolveOptions) {
    let (default, options) = form_options(options);
    (form_of_data(data, default), options)
}

/// The adjoint of `pose` on (rotation, translation) perturbations: `pose * exp(xi) * pose^-1
/// = exp(Ad xi)`, so `(pose * exp(xi))^-1 = pose^-1 * exp(-Ad xi)`.
fn adjoint(pose: &Pose) -> Matrix6<f64> {
    let r = pose.rotation.to_rotation_matrix().into_inner();
    let t = pose.translation.vector;
    let skew = Matrix3::new(0.0, -t.z, t.y, t.z, 0.0, -t.x, -t.y, t.x, 0.0);
    let mut ad = Matrix6::zeros();
    ad.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    ad.fixed_view_mut::<3, 3>(3, 0).copy_from(&(skew * r));
    ad.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
    ad
}

/// [`calibrate_from_poses`] on eye-in-hand pose pairs (robot poses `base_from_flange`, board
/// poses `cam_from_target` of the fixed board seen by the flange camera).
///
/// # Example
/// ```
/// use handeye_solver::eye_in_hand::{EyeInHandTransforms, calibrate_eye_in_hand_from_poses};
/// use handeye_solver::{Method, Pose, PosePair, SolveOptions};
/// use nalgebra::{Translation3, UnitQuaternion, Vector3};
///
/// let truth = EyeInHandTransforms {
///     flange_from_cam: Pose::from_parts(
///         Translation3::new(0.05, 0.0, 0.1),
///         UnitQuaternion::from_euler_angles(0.02, -0.03, 1.5),
///     ),
///     base_from_target: Pose::from_parts(
///         Translation3::new(0.6, 0.1, 0.0),
///         UnitQuaternion::from_euler_angles(0.0, 0.0, 0.4),
///     ),
/// };
/// // The flange above the board, turned about varied axes.
/// let pairs: Vec<PosePair> = (0..8)
///     .map(|i| {
///         let axis = Vector3::new(1.0, (i as f64).sin(), (i as f64 * 0.7).cos());
///         let turn = UnitQuaternion::from_scaled_axis(axis.normalize() * 0.3);
///         let base_from_flange = Pose::from_parts(
///             Translation3::new(0.5 + 0.02 * i as f64, 0.1, 0.5),
///             turn * UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
///         );
///         let cam_from_target = (base_from_flange * truth.flange_from_cam).inverse()
///             * truth.base_from_target;
///         PosePair { base_from_flange, cam_from_target }
///     })
///     .collect();
/// let solution =
///     calibrate_eye_in_hand_from_poses(Method::TsaiLenz, &pairs, &SolveOptions::default())?;
/// let e = solution.errors_against(&truth);
/// assert!(e.flange_cam_rot_deg < 1e-9 && e.base_target_trans_mm < 1e-6, "{e:?}");
/// # Ok::<(), handeye_solver::HandEyeError>(())
/// ```
pub fn calibrate_eye_in_hand_from_poses(
    method: Method,
    pairs: &[PosePair],
    options: &SolveOptions,
) -> Result<EyeInHandSolution> {
    let form = calibrate_from_poses(method, &eye_to_hand_form(pairs), options)?;
    Ok(EyeInHandSolution {
        method,
        transforms: EyeInHandTransforms::from_eye_to_hand_form(&form.transforms),
        diagnostics: form.diagnostics,
    })
}

/// [`calibrate`] on eye-in-hand stereo data (each station's reported `base_from_flange` and the
/// fixed board's points seen by the flange rig): the seed methods in their eye-in-hand form
/// (the data's seed protocol as it is), the others on the data's eye-to-hand form. `ml-refine`
/// starts, unless told otherwise, from the first of `xie-peng-ls`, `tsai-lenz` and `li` that
/// solves the data.
pub fn calibrate_eye_in_hand<const K: usize, P: View<K>>(
    method: Method,
    data: &CalibrationData<P>,
    options: &SolveOptions,
) -> Result<EyeInHandSolution> {
    // The seed methods in their own form, on the data as it is; the others on its eye-to-hand
    // form, built once (ml-refine and its closed-form start share it).
    let own_form = |method| {
        seed_solution(
            method,
            data,
            options,
            [xie_peng_eye_in_hand, xie_peng_ls_eye_in_hand],
            |t: EyeInHandTransforms| t.eye_to_hand_form(),
        )
    };
    let solution = match method {
        Method::XiePeng | Method::XiePengLs => own_form(method)?,
        _ => {
            let (form, form_options) = form_with_options(data, options);
            match method {
                Method::MlRefine => refine(&form, &form_options, |start| match start {
                    Method::XiePeng | Method::XiePengLs => own_form(start),
                    _ => calibrate(start, &form, &form_options),
                })?,
                _ => calibrate(method, &form, &form_options)?,
            }
        }
    };
    Ok(EyeInHandSolution {
        method,
        transforms: EyeInHandTransforms::from_eye_to_hand_form(&solution.transforms),
        diagnostics: solution.diagnostics,
    })
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion, Vector3, Vector6};

    use super::*;

    /// The adjoint carries a right perturbation of a pose to the right perturbation of its
    /// inverse (to first order), and the form of the form is the data.
    #[test]
    fn the_adjoint_carries_a_perturbation_to_the_inverse() {
        let pose = Pose::from_parts(
            Translation3::new(0.4, -0.2, 0.7),
            UnitQuaternion::from_euler_angles(0.3, -0.5, 1.1),
        );
        let xi = Vector6::new(1e-6, -2e-6, 3e-6, 4e-6, 1e-6, -3e-6);
        let perturb = |p: &Pose, xi: &Vector6<f64>| {
            p * Translation3::from(Vector3::new(xi[3], xi[4], xi[5]))
                * UnitQuaternion::from_scaled_axis(Vector3::new(xi[0], xi[1], xi[2]))
        };
        let moved = perturb(&pose, &xi).inverse();
        let gap = |xi_of_inverse: Vector6<f64>| {
            let predicted = perturb(&pose.inverse(), &xi_of_inverse);
            (moved.to_homogeneous() - predicted.to_homogeneous()).amax()
        };
        // Second order (|xi|^2 ~ 1e-11) with the adjoint, first order (~1e-6) without it.
        let (with, without) = (gap(-(adjoint(&pose) * xi)), gap(-xi));
        assert!(with < 1e-10 && without > 1e-7, "{with:e} {without:e}");
        let back = adjoint(&pose.inverse()) * adjoint(&pose);
        assert!((back - Matrix6::identity()).amax() < 1e-12);
    }
}
