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
use crate::solve::{finished, refine};
use crate::{
    CalibrationData, Diagnostics, HandEyeSolution, Method, Pose, PosePair, Result, SolveOptions,
    calibrate, calibrate_from_poses,
};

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

/// The eye-to-hand form of eye-in-hand stereo data: each robot pose inverted, and its
/// covariance (a right perturbation of `base_from_flange`) carried to the inverse's right
/// perturbation by the adjoint; no seed roles. The form of the form is the data itself.
pub fn eye_to_hand_form_of_data(data: &CalibrationData) -> CalibrationData {
    let mut form = data.clone();
    form.protocol = None;
    for station in &mut form.stations {
        let pose = station.base_from_flange;
        station.pose_covariance = station.pose_covariance.map(|c| {
            let ad = adjoint(&pose);
            ad * c * ad.transpose()
        });
        station.base_from_flange = pose.inverse();
    }
    form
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
pub fn calibrate_eye_in_hand(
    method: Method,
    data: &CalibrationData,
    options: &SolveOptions,
) -> Result<EyeInHandSolution> {
    let solution = match method {
        Method::XiePeng | Method::XiePengLs => {
            let stations = data.point_stations()?;
            let protocol = data.seed_protocol()?;
            let solve = if method == Method::XiePeng {
                xie_peng_eye_in_hand
            } else {
                xie_peng_ls_eye_in_hand
            };
            let (transforms, conditions) = solve(&stations, &protocol, &data.board, &options.seed)?;
            finished(
                method,
                transforms.eye_to_hand_form(),
                Diagnostics {
                    conditions,
                    ..Diagnostics::default()
                },
            )?
        }
        Method::MlRefine => refine(&eye_to_hand_form_of_data(data), options, |start| {
            calibrate_eye_in_hand(start, data, options).map(|s| HandEyeSolution {
                method: start,
                transforms: s.transforms.eye_to_hand_form(),
                diagnostics: s.diagnostics,
            })
        })?,
        _ => calibrate(method, &eye_to_hand_form_of_data(data), options)?,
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
