//! The seed method: Xie & Peng (2018), "A hand-eye calibration method based on robot with
//! stationary viewpoint", China Measurement & Test 44(6), in both set-ups.
//!
//! * [`xie_peng`] is the literal method: eq. (9) rotation from three pure flange translations,
//!   eq. (11) translation from one rotation about the flange origin. Eq. (11) is rank 2 for every
//!   single rotation (its null vector is the rotation axis), so by default it returns
//!   [`crate::HandEyeError::RankDeficient`]; [`SeedOptions::allow_min_norm`] returns the
//!   minimum-norm solution instead, so benchmarks can show what the literal method does.
//! * [`xie_peng_ls`] is the corrected method: the rotation by Kabsch over K >= 2 translations and
//!   all board points, then the translation and the board points jointly by linear least squares
//!   over every station (observable once two rotations have non-parallel axes).
//! * [`xie_peng_eye_in_hand`] and [`xie_peng_ls_eye_in_hand`] are the same two with the camera on
//!   the flange and the board in the cell (derived in `docs/methods.md`, "The seed method
//!   eye-in-hand"): a pure flange translation moves the fixed board in the camera frame by the
//!   translation turned into the camera frame and reversed, which gives the camera's rotation;
//!   rotations then give its position on the flange.
//!
//! The steps both set-ups share are in [`steps`].

mod eye_in_hand;
mod eye_to_hand;
mod steps;

pub use eye_in_hand::{xie_peng_eye_in_hand, xie_peng_ls_eye_in_hand};
pub use eye_to_hand::{xie_peng, xie_peng_ls};

use crate::data::{Board, PointStation, SeedProtocol};
use crate::{HandEyeTransforms, Result, StepCondition};

/// Settings of the seed methods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedOptions {
    /// Literal method only: solve a rank-deficient eq. (11) with the pseudo-inverse
    /// (minimum-norm solution) instead of failing. Default: `false`.
    pub allow_min_norm: bool,
    /// A translation station may differ from home in orientation by at most this, radians.
    /// Default: 1e-6.
    pub translation_angle_tol_rad: f64,
    /// Literal method only: a rotation station's flange origin may move by at most this,
    /// metres. Default: 1e-6.
    pub rotation_position_tol_m: f64,
    /// Relative singular value below which a linear step counts as rank deficient.
    /// Default: 1e-9.
    pub rank_tol: f64,
}

impl Default for SeedOptions {
    fn default() -> Self {
        Self {
            allow_min_norm: false,
            translation_angle_tol_rad: 1e-6,
            rotation_position_tol_m: 1e-6,
            rank_tol: 1e-9,
        }
    }
}

/// What a seed method returns: the two unknowns of its set-up (eye-to-hand's
/// [`HandEyeTransforms`] unless told otherwise) and the conditions of its linear steps.
pub type SeedSolution<T = HandEyeTransforms> = (T, Vec<StepCondition>);

/// A seed method of one set-up: the stations, their seed roles, the board and the settings in,
/// the set-up's unknowns `T` out.
pub(crate) type SeedMethod<T> =
    fn(&[PointStation], &SeedProtocol, &Board, &SeedOptions) -> Result<SeedSolution<T>>;
