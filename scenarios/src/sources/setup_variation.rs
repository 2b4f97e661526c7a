//! Set-up variation: each trial's rig pose and board pose differ from the file's, while the
//! robot program stays that of the file's set-up. Eye-to-hand they are `[rig]`'s
//! `placement_sigma_*` (the rig standing at `T_base_cam`) and `[board]`'s `mount_sigma_*` (the
//! board on the flange at `T_ee_target`); eye-in-hand `[rig]`'s `mount_sigma_*` (the rig on the
//! flange at `T_ee_cam`) and `[board]`'s `placement_sigma_*` (the board standing at
//! `T_base_target`). Its keys, checks and documentation, and each trial's truth, drawn from a
//! stream of its own (stream 4).
//!
//! The keys sit in the sections of what they vary; [`SetupVariationKeys`] gathers them.

use handeye_solver::{HandEyeTransforms, Pose, PoseSigma, SetUp};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::keys::{KeyDoc, KeyProblem, Unit, check_keys};

/// The set-up variation's keys, from `[rig]` and `[board]`, in the set-up's own keys (the
/// rig's placement and the board's mount eye-to-hand, the rig's mount and the board's placement
/// eye-in-hand).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SetupVariationKeys {
    /// The rig's pose, translation per axis, 1 sigma, mm.
    pub rig_sigma_mm: f64,
    /// The rig's pose, rotation per camera axis, 1 sigma, degrees.
    pub rig_sigma_deg: f64,
    /// The board's pose, translation per axis, 1 sigma, mm.
    pub board_sigma_mm: f64,
    /// The board's pose, rotation per target axis, 1 sigma, degrees.
    pub board_sigma_deg: f64,
}

/// The keys of `[rig]` that vary the rig's pose per trial: eye-to-hand's two, then
/// eye-in-hand's ([`rig_keys`] picks a set-up's).
pub const RIG_KEYS: &[KeyDoc<SetupVariationKeys>] = &[
    sigma(
        "placement_sigma_mm",
        Unit::Mm,
        100.0,
        "eye-to-hand: per-trial variation of the rig's placement `T_base_cam`, translation per \
         axis, 1 sigma (stream 4): each trial has its own truth (and `[workcell]`'s camera and \
         stand stand where it puts the camera), the robot program stays that of the file's \
         set-up",
        |s| s.rig_sigma_mm,
    ),
    sigma(
        "placement_sigma_deg",
        Unit::Deg,
        10.0,
        "eye-to-hand: the same, rotation per camera axis",
        |s| s.rig_sigma_deg,
    ),
    sigma(
        "mount_sigma_mm",
        Unit::Mm,
        100.0,
        "eye-in-hand: per-trial variation of the rig's mount `T_ee_cam`, translation per axis, \
         1 sigma (stream 4); `[workcell]` checks the trial's rig body and `[robot.dynamics]` \
         puts the payload at it",
        |s| s.rig_sigma_mm,
    ),
    sigma(
        "mount_sigma_deg",
        Unit::Deg,
        10.0,
        "eye-in-hand: the same, rotation per camera axis",
        |s| s.rig_sigma_deg,
    ),
];

/// The keys of `[board]` that vary the board's pose per trial: eye-to-hand's two, then
/// eye-in-hand's ([`board_keys`] picks a set-up's).
pub const BOARD_KEYS: &[KeyDoc<SetupVariationKeys>] = &[
    sigma(
        "mount_sigma_mm",
        Unit::Mm,
        100.0,
        "eye-to-hand: per-trial variation of the mount `T_ee_target`, translation per axis, 1 \
         sigma (stream 4); `[workcell]` checks the trial's board and `[robot.dynamics]` puts \
         the payload at it",
        |s| s.board_sigma_mm,
    ),
    sigma(
        "mount_sigma_deg",
        Unit::Deg,
        10.0,
        "eye-to-hand: the same, rotation per target axis",
        |s| s.board_sigma_deg,
    ),
    sigma(
        "placement_sigma_mm",
        Unit::Mm,
        100.0,
        "eye-in-hand: per-trial variation of the board's placement `T_base_target`, \
         translation per axis, 1 sigma (stream 4); `[workcell]`'s board and stand stand where \
         it puts the board",
        |s| s.board_sigma_mm,
    ),
    sigma(
        "placement_sigma_deg",
        Unit::Deg,
        10.0,
        "eye-in-hand: the same, rotation per target axis",
        |s| s.board_sigma_deg,
    ),
];

/// The `[rig]` keys of `setup`.
pub fn rig_keys(setup: SetUp) -> &'static [KeyDoc<SetupVariationKeys>] {
    of_setup(RIG_KEYS, setup)
}

/// The `[board]` keys of `setup`.
pub fn board_keys(setup: SetUp) -> &'static [KeyDoc<SetupVariationKeys>] {
    of_setup(BOARD_KEYS, setup)
}

/// The two keys of `setup` in a section's four (eye-to-hand's first).
fn of_setup(
    keys: &'static [KeyDoc<SetupVariationKeys>],
    setup: SetUp,
) -> &'static [KeyDoc<SetupVariationKeys>] {
    match setup {
        SetUp::EyeToHand => &keys[..2],
        SetUp::EyeInHand => &keys[2..],
    }
}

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

/// Checks the keys of `setup`: the section (`rig` or `board`) and the problem of the first out
/// of range.
pub fn check(keys: &SetupVariationKeys, setup: SetUp) -> Result<(), (&'static str, KeyProblem)> {
    check_keys(rig_keys(setup), keys).map_err(|p| ("rig", p))?;
    check_keys(board_keys(setup), keys).map_err(|p| ("board", p))
}

/// Per-trial variation of the rig's and the board's poses, in radians and metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetupVariation {
    /// Of the rig's pose (the eye-to-hand form's `base_from_cam`), a right perturbation
    /// (camera frame).
    rig: PoseSigma,
    /// Of the board's pose (the form's `flange_from_target`), a right perturbation (target
    /// frame).
    board: PoseSigma,
}

impl SetupVariation {
    /// The variation of `keys`.
    pub fn of(keys: &SetupVariationKeys) -> Self {
        Self {
            rig: PoseSigma {
                rotation_rad: keys.rig_sigma_deg.to_radians(),
                translation_m: keys.rig_sigma_mm * 1e-3,
            },
            board: PoseSigma {
                rotation_rad: keys.board_sigma_deg.to_radians(),
                translation_m: keys.board_sigma_mm * 1e-3,
            },
        }
    }

    /// A trial's true transforms: `truth` (in the eye-to-hand form: eye-in-hand the rig's
    /// mount, then the board's placement) perturbed on the right by the rig's and the board's
    /// sigmas (rotation vector, then translation, for the camera and then the target), drawn
    /// from `rng` (the trial's set-up stream); `truth` itself, nothing drawn, where both are
    /// zero.
    pub fn trial_truth(
        &self,
        truth: &HandEyeTransforms,
        rng: impl FnOnce() -> ChaCha8Rng,
    ) -> HandEyeTransforms {
        let zero = |s: PoseSigma| s.rotation_rad == 0.0 && s.translation_m == 0.0;
        if zero(self.rig) && zero(self.board) {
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
            base_from_cam: perturb(&truth.base_from_cam, self.rig),
            flange_from_target: perturb(&truth.flange_from_target, self.board),
        }
    }
}
