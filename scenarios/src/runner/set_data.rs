//! A calibration set's stations as the methods get them: both cameras' points, or the left
//! camera's alone.

use handeye_solver::eye_in_hand::eye_to_hand_form;
use handeye_solver::monocular::MonoCalibrationData;
use handeye_solver::quality;
use handeye_solver::{CalibrationData, HandEyeTransforms, PosePair, SetUp};

use super::outliers;

/// A calibration set's stations as the rig's cameras saw them.
#[derive(Clone)]
pub(super) enum SetData {
    /// Both cameras' points.
    Pair(CalibrationData),
    /// The left camera's alone (`[rig] cameras = 1`).
    Left(MonoCalibrationData),
}

impl SetData {
    /// Each station's reported robot pose with its board pose (stereo: fitted to the
    /// triangulated points; one camera: by PnP), in `setup`'s eye-to-hand form: what station
    /// rejection fits.
    pub(super) fn eye_to_hand_pairs(&self, setup: SetUp) -> handeye_solver::Result<Vec<PosePair>> {
        let pairs = match self {
            Self::Pair(data) => data.pose_pairs(),
            Self::Left(mono) => mono.pose_pairs(),
        };
        pairs.map(|pairs| match setup {
            SetUp::EyeToHand => pairs,
            SetUp::EyeInHand => eye_to_hand_form(&pairs),
        })
    }

    /// The RMS reprojection error of the board points under `answer` (in the eye-to-hand
    /// form), pixels per coordinate of every image the set has.
    pub(super) fn reprojection_rms_px(
        &self,
        setup: SetUp,
        answer: &HandEyeTransforms,
    ) -> handeye_solver::Result<f64> {
        match self {
            Self::Pair(data) => quality::reprojection_rms_px(setup, data, answer),
            Self::Left(mono) => quality::reprojection_rms_px(setup, mono, answer),
        }
    }

    /// The stations left after the `rejected` ones (ascending indices), to be solved.
    pub(super) fn without(&self, rejected: &[usize]) -> Self {
        match self {
            Self::Pair(data) => Self::Pair(outliers::without(data, rejected)),
            Self::Left(mono) => Self::Left(outliers::without_monocular(mono, rejected)),
        }
    }
}
