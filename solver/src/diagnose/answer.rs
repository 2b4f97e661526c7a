//! What may be wrong with an answer: the transforms a method returned, tested against the
//! stations' own data. The usual mistakes of a client are an inverted transform
//! (`cam_from_base` returned as `base_from_cam`, `target_from_flange` as `flange_from_target`)
//! and the two transforms swapped; each alternative is scored by the median station residual of
//! `base_from_flange_i * flange_from_target = base_from_cam * cam_from_target_i`, and one that
//! fits far better than the answer names the mistake.

use super::median_station_residual;
use crate::{HandEyeTransforms, PosePair};

/// How much better an alternative must fit than the answer to be named, as a ratio of median
/// station residuals.
pub const BETTER_BY: f64 = 10.0;

/// An answer's residual below this (metres) is never questioned: nothing fits far better.
const QUESTIONED_ABOVE_M: f64 = 1e-4;

/// A likely mistake in an answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnswerMistake {
    /// `cam_from_base` returned as `base_from_cam`.
    CameraInverted,
    /// `target_from_flange` returned as `flange_from_target`.
    TargetInverted,
    /// Both transforms returned inverted.
    BothInverted,
    /// The two transforms swapped.
    Swapped,
    /// The two transforms swapped and inverted.
    SwappedInverted,
}

impl AnswerMistake {
    /// Every mistake tested.
    pub const ALL: [AnswerMistake; 5] = [
        AnswerMistake::CameraInverted,
        AnswerMistake::TargetInverted,
        AnswerMistake::BothInverted,
        AnswerMistake::Swapped,
        AnswerMistake::SwappedInverted,
    ];

    /// The answer as it was meant, if this is the mistake.
    pub fn undo(self, answer: &HandEyeTransforms) -> HandEyeTransforms {
        let (y, x) = (answer.base_from_cam, answer.flange_from_target);
        let (base_from_cam, flange_from_target) = match self {
            AnswerMistake::CameraInverted => (y.inverse(), x),
            AnswerMistake::TargetInverted => (y, x.inverse()),
            AnswerMistake::BothInverted => (y.inverse(), x.inverse()),
            AnswerMistake::Swapped => (x, y),
            AnswerMistake::SwappedInverted => (x.inverse(), y.inverse()),
        };
        HandEyeTransforms {
            base_from_cam,
            flange_from_target,
        }
    }
}

impl std::fmt::Display for AnswerMistake {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            AnswerMistake::CameraInverted => {
                "base_from_cam looks inverted (cam_from_base returned in its place)"
            }
            AnswerMistake::TargetInverted => {
                "flange_from_target looks inverted (target_from_flange returned in its place)"
            }
            AnswerMistake::BothInverted => "both transforms look inverted",
            AnswerMistake::Swapped => {
                "the two transforms look swapped (flange_from_target returned as base_from_cam)"
            }
            AnswerMistake::SwappedInverted => "the two transforms look swapped and inverted",
        })
    }
}

/// The verdict on an answer that looks wrong.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuspectAnswer {
    /// The likely mistake.
    pub mistake: AnswerMistake,
    /// Median station residual of the answer as returned, metres (rotation at a 0.5 m lever
    /// plus translation).
    pub residual_m: f64,
    /// Median station residual with the mistake undone, metres.
    pub undone_residual_m: f64,
}

impl std::fmt::Display for SuspectAnswer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: undone, it fits the stations' data {:.0}x better (median station residual \
             {:.3} mm as answered, {:.3} mm undone)",
            self.mistake,
            self.residual_m / self.undone_residual_m.max(f64::MIN_POSITIVE),
            self.residual_m * 1e3,
            self.undone_residual_m * 1e3
        )
    }
}

/// The likely mistake of `answer` on the stations `pairs` (robot poses as reported, board
/// poses as measured): the alternative of [`AnswerMistake::ALL`] that fits best, where it fits
/// at least [`BETTER_BY`] times better than the answer; `None` when the answer fits as well as
/// any of them (or there are no stations).
pub fn suspect_answer(pairs: &[PosePair], answer: &HandEyeTransforms) -> Option<SuspectAnswer> {
    let residual_m = median_station_residual(pairs, answer)?;
    if residual_m <= QUESTIONED_ABOVE_M {
        return None;
    }
    AnswerMistake::ALL
        .iter()
        .filter_map(|&mistake| {
            median_station_residual(pairs, &mistake.undo(answer)).map(|undone_residual_m| {
                SuspectAnswer {
                    mistake,
                    residual_m,
                    undone_residual_m,
                }
            })
        })
        .min_by(|a, b| a.undone_residual_m.total_cmp(&b.undone_residual_m))
        .filter(|s| s.undone_residual_m * BETTER_BY < residual_m)
}
