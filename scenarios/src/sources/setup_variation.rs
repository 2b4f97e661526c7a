//! Set-up variation (`[rig]`'s `placement_sigma_*`, `[board]`'s `mount_sigma_*`): each trial's
//! rig placement `T_base_cam` and board mount `T_flange_target` differ from the file's, while
//! the robot program stays that of the file's set-up. Its keys, checks and documentation, and
//! each trial's truth, drawn from a stream of its own (stream 4).
//!
//! The keys sit in the sections of what they vary; [`SetupVariationKeys`] gathers them.

use handeye_solver::{HandEyeTransforms, Pose, PoseSigma};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::keys::{KeyDoc, KeyProblem, Unit, check_keys};

/// The set-up variation's keys, from `[rig]` and `[board]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SetupVariationKeys {
    /// `[rig]` `placement_sigma_mm`: the rig's placement, translation per axis, 1 sigma, mm.
    pub placement_sigma_mm: f64,
    /// `[rig]` `placement_sigma_deg`: rotation per camera axis, 1 sigma, degrees.
    pub placement_sigma_deg: f64,
    /// `[board]` `mount_sigma_mm`: the board's mount, translation per axis, 1 sigma, mm.
    pub mount_sigma_mm: f64,
    /// `[board]` `mount_sigma_deg`: rotation per target axis, 1 sigma, degrees.
    pub mount_sigma_deg: f64,
}

/// The keys of `[rig]` that vary the rig's placement per trial.
pub const RIG_KEYS: &[KeyDoc<SetupVariationKeys>] = &[
    sigma(
        "placement_sigma_mm",
        Unit::Mm,
        100.0,
        "per-trial variation of the rig's placement `T_base_cam`, translation per axis, 1 \
         sigma (stream 4): each trial has its own truth (and `[workcell]`'s camera and stand \
         stand where it puts the camera), the robot program stays that of the file's set-up",
        |s| s.placement_sigma_mm,
    ),
    sigma(
        "placement_sigma_deg",
        Unit::Deg,
        10.0,
        "the same, rotation per camera axis",
        |s| s.placement_sigma_deg,
    ),
];

/// The keys of `[board]` that vary the board's mount per trial.
pub const BOARD_KEYS: &[KeyDoc<SetupVariationKeys>] = &[
    sigma(
        "mount_sigma_mm",
        Unit::Mm,
        100.0,
        "per-trial variation of the mount `T_ee_target`, translation per axis, 1 sigma (stream \
         4); `[workcell]` checks the trial's board and `[robot.dynamics]` puts the payload at it",
        |s| s.mount_sigma_mm,
    ),
    sigma(
        "mount_sigma_deg",
        Unit::Deg,
        10.0,
        "the same, rotation per target axis",
        |s| s.mount_sigma_deg,
    ),
];

/// A per-trial sigma: 0 to `max`.
const fn sigma(
    name: &'static str,
    unit: Unit,
    max: f64,
    meaning: &'static str,
    value: fn(&SetupVariationKeys) -> f64,
) -> KeyDoc<SetupVariationKeys> {
    KeyDoc::closed(name, unit, "a per-trial sigma", (0.0, max), meaning, value)
}

/// Checks the keys: the section (`rig` or `board`) and the problem of the first out of range.
pub fn check(keys: &SetupVariationKeys) -> Result<(), (&'static str, KeyProblem)> {
    check_keys(RIG_KEYS, keys).map_err(|p| ("rig", p))?;
    check_keys(BOARD_KEYS, keys).map_err(|p| ("board", p))
}

/// Per-trial variation of the rig placement and of the board mount, in radians and metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetupVariation {
    /// Of `base_from_cam`, a right perturbation (camera frame).
    placement: PoseSigma,
    /// Of `flange_from_target`, a right perturbation (target frame).
    mount: PoseSigma,
}

impl SetupVariation {
    /// The variation of `keys`.
    pub fn of(keys: &SetupVariationKeys) -> Self {
        Self {
            placement: PoseSigma {
                rotation_rad: keys.placement_sigma_deg.to_radians(),
                translation_m: keys.placement_sigma_mm * 1e-3,
            },
            mount: PoseSigma {
                rotation_rad: keys.mount_sigma_deg.to_radians(),
                translation_m: keys.mount_sigma_mm * 1e-3,
            },
        }
    }

    /// A trial's true transforms: `truth` perturbed on the right by the placement and mount
    /// sigmas (rotation vector, then translation, for the camera and then the target), drawn
    /// from `rng` (the trial's set-up stream); `truth` itself, nothing drawn, where both are
    /// zero.
    pub fn trial_truth(
        &self,
        truth: &HandEyeTransforms,
        rng: impl FnOnce() -> ChaCha8Rng,
    ) -> HandEyeTransforms {
        let zero = |s: PoseSigma| s.rotation_rad == 0.0 && s.translation_m == 0.0;
        if zero(self.placement) && zero(self.mount) {
            return *truth;
        }
        let mut rng = rng();
        let mut perturb = |pose: &Pose, sigma: PoseSigma| {
            let mut draw = |s: f64| -> Vector3<f64> {
                Vector3::from_fn(|_, _| {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    s * z
                })
            };
            let (w, v) = (draw(sigma.rotation_rad), draw(sigma.translation_m));
            pose * Translation3::from(v) * UnitQuaternion::from_scaled_axis(w)
        };
        HandEyeTransforms {
            base_from_cam: perturb(&truth.base_from_cam, self.placement),
            flange_from_target: perturb(&truth.flange_from_target, self.mount),
        }
    }
}
