//! What every method returns: the two unknowns (of eye-to-hand and of eye-in-hand), how well
//! each step was conditioned, and the errors of an answer against the truth.

use crate::observability::Observability;
use crate::refine::SolutionSigma;
use crate::{Method, Pose};

/// The two unknowns of eye-to-hand calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandEyeTransforms {
    /// Pose of the left camera in the robot base frame (`T_base_cam`).
    pub base_from_cam: Pose,
    /// Pose of the board on the flange (`T_ee_target`).
    pub flange_from_target: Pose,
}

/// How well one linear step of a method was conditioned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCondition {
    /// Which step.
    pub step: &'static str,
    /// Smallest singular value of its system matrix (in that matrix's units).
    pub min_singular_value: f64,
    /// Smallest singular value divided by the largest (0 = rank deficient).
    pub relative_min_singular_value: f64,
    /// Whether the step was rank deficient under the method's tolerance (`rank_tol`): where
    /// the method went on (`allow_min_norm`), its unknowns along the null space are the
    /// minimum-norm guess, not measured.
    pub rank_deficient: bool,
}

/// What a method reports about its own answer, beside the transforms.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Diagnostics {
    /// Conditions of the method's linear steps (the seed methods; empty for the others).
    pub conditions: Vec<StepCondition>,
    /// Observability of the motion set (AX=XB and AX=YB methods, and `ml-refine` started from
    /// one of them).
    pub observability: Option<Observability>,
    /// 1-sigma uncertainty where the method knows it (`ml-refine`).
    pub sigma: Option<SolutionSigma>,
    /// The covariance `sigma` summarises, in [`crate::ml_refine`]'s parameters of the
    /// eye-to-hand form (`ml-refine`: the inverse Fisher information at the optimum, under the
    /// pixel and robot noise it whitens by); [`crate::uncertainty`] compares it with the truth.
    pub covariance: Option<crate::Mat12>,
}

impl Diagnostics {
    /// Whether a linear step was rank deficient (the literal `xie-peng` with one rotation axis,
    /// run with `allow_min_norm`): part of the answer is a minimum-norm guess.
    pub fn rank_deficient(&self) -> bool {
        self.conditions.iter().any(|c| c.rank_deficient)
    }
}

/// A method's answer: the two unknowns and what the method knows about them.
#[derive(Debug, Clone, PartialEq)]
pub struct HandEyeSolution {
    /// The method that produced it.
    pub method: Method,
    /// The estimated `base_from_cam` and `flange_from_target`.
    pub transforms: HandEyeTransforms,
    /// The method's conditions, observability and uncertainty.
    pub diagnostics: Diagnostics,
}

/// Errors of an estimate against the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseErrors {
    /// Rotation error of `base_from_cam`, degrees.
    pub base_cam_rot_deg: f64,
    /// Translation error of `base_from_cam` (camera position in the base), millimetres.
    pub base_cam_trans_mm: f64,
    /// Rotation error of `flange_from_target`, degrees.
    pub flange_target_rot_deg: f64,
    /// Translation error of `flange_from_target`, millimetres.
    pub flange_target_trans_mm: f64,
}

impl HandEyeSolution {
    /// Errors of this estimate against `truth`.
    pub fn errors_against(&self, truth: &HandEyeTransforms) -> PoseErrors {
        self.transforms.errors_against(truth)
    }
}

impl HandEyeTransforms {
    /// Errors of these transforms against `truth`: geodesic rotation angle and translation
    /// distance of each.
    pub fn errors_against(&self, truth: &HandEyeTransforms) -> PoseErrors {
        let rot = |a: &Pose, b: &Pose| a.rotation.angle_to(&b.rotation).to_degrees();
        let trans = |a: &Pose, b: &Pose| (a.translation.vector - b.translation.vector).norm() * 1e3;
        PoseErrors {
            base_cam_rot_deg: rot(&self.base_from_cam, &truth.base_from_cam),
            base_cam_trans_mm: trans(&self.base_from_cam, &truth.base_from_cam),
            flange_target_rot_deg: rot(&self.flange_from_target, &truth.flange_from_target),
            flange_target_trans_mm: trans(&self.flange_from_target, &truth.flange_from_target),
        }
    }
}

/// The two unknowns of eye-in-hand calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EyeInHandTransforms {
    /// Pose of the left camera on the flange (`T_ee_cam`).
    pub flange_from_cam: Pose,
    /// Pose of the board in the robot base frame (`T_base_target`).
    pub base_from_target: Pose,
}

/// Errors of an eye-in-hand estimate against the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EyeInHandErrors {
    /// Rotation error of `flange_from_cam`, degrees.
    pub flange_cam_rot_deg: f64,
    /// Translation error of `flange_from_cam` (camera position on the flange), millimetres.
    pub flange_cam_trans_mm: f64,
    /// Rotation error of `base_from_target`, degrees.
    pub base_target_rot_deg: f64,
    /// Translation error of `base_from_target`, millimetres.
    pub base_target_trans_mm: f64,
}

impl EyeInHandTransforms {
    /// The eye-in-hand unknowns of an answer to the eye-to-hand form (its `base_from_cam` is
    /// `flange_from_cam`, its `flange_from_target` is `base_from_target`).
    pub fn from_eye_to_hand_form(form: &HandEyeTransforms) -> Self {
        Self {
            flange_from_cam: form.base_from_cam,
            base_from_target: form.flange_from_target,
        }
    }

    /// These unknowns as the eye-to-hand form's.
    pub fn eye_to_hand_form(&self) -> HandEyeTransforms {
        HandEyeTransforms {
            base_from_cam: self.flange_from_cam,
            flange_from_target: self.base_from_target,
        }
    }

    /// Errors against `truth`: geodesic rotation angle and translation distance of each.
    pub fn errors_against(&self, truth: &EyeInHandTransforms) -> EyeInHandErrors {
        let e = self
            .eye_to_hand_form()
            .errors_against(&truth.eye_to_hand_form());
        EyeInHandErrors {
            flange_cam_rot_deg: e.base_cam_rot_deg,
            flange_cam_trans_mm: e.base_cam_trans_mm,
            base_target_rot_deg: e.flange_target_rot_deg,
            base_target_trans_mm: e.flange_target_trans_mm,
        }
    }
}
