//! Two clocks in `calibrate`: a robot stream and a camera stream paired by instant at the
//! camera clock's offset (estimated or given), the keyframes of a dense stream, and the
//! table's lines that say what was used.

use std::fmt::Write as _;

use anyhow::{Result, bail};
use handeye_solver::PosePair;
use handeye_solver::poses::{self, InputCounts};
use handeye_solver::time::{KeyframeRule, keyframes};

use crate::source::{MIN_POSE_PAIRS, Source};

/// How two timestamped streams are paired by instant: the camera clock's offset from the
/// robot's estimated from the streams, or given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeOffset {
    /// `handeye_solver::time::estimate_offset`'s.
    Estimate,
    /// This many milliseconds, the camera clock minus the robot clock.
    Given(f64),
}

impl std::str::FromStr for TimeOffset {
    type Err = String;

    fn from_str(text: &str) -> std::result::Result<Self, String> {
        if text == "estimate" {
            return Ok(Self::Estimate);
        }
        text.parse::<f64>()
            .ok()
            .filter(|ms| ms.is_finite())
            .map(Self::Given)
            .ok_or_else(|| format!("{text:?}: expected `estimate` or milliseconds (33, -12.5)"))
    }
}

/// The offset the streams were paired with, and how many camera frames that paired.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedInTime {
    /// The camera clock minus the robot clock, milliseconds.
    pub offset_ms: f64,
    /// Its standard error where it was estimated, milliseconds.
    pub sigma_ms: Option<f64>,
    /// The angular speeds' correlation at the estimate.
    pub correlation: Option<f64>,
    /// Camera frames paired with a robot pose.
    pub frames: usize,
    /// Camera frames outside the robot's span at that offset, left out.
    pub left_out: usize,
}

/// The pose pairs of a timestamped `source` (KinHEC's or TUM files, a bag) paired by instant: each
/// camera frame with the robot's pose at its time on the robot's clock (interpolated), at
/// `offset`; at least `need` of them.
pub(crate) fn read_in_time(
    source: &Source,
    offset: TimeOffset,
    need: usize,
) -> Result<(Vec<PosePair>, InputCounts, PairedInTime)> {
    use handeye_solver::time::{OffsetOptions, estimate_offset, pairs_at_camera_times};
    let (robot, camera, mut counts) = match source {
        Source::Kinhec { robot, camera } => poses::read_kinhec_streams(robot, camera)?,
        Source::Tum { robot, camera } => poses::read_tum_streams(robot, camera)?,
        Source::Bag { path, frames } => crate::source::bag_streams(path, frames)?,
        Source::Merged(_) | Source::Images { .. } | Source::Poses { .. } => bail!(
            "--time-offset pairs two streams on their own clocks: give them as --robot and \
             --camera (KinHEC's files), --robot-tum and --camera-tum, or --bag"
        ),
    };
    let (offset_s, sigma_ms, correlation) = match offset {
        TimeOffset::Given(ms) => (ms * 1e-3, None, None),
        TimeOffset::Estimate => {
            let found = estimate_offset(&robot, &camera, &OffsetOptions::default())
                .map_err(|e| anyhow::anyhow!("{}: {e}", source.files()))?;
            (
                found.offset_s,
                Some(found.sigma_s * 1e3),
                Some(found.correlation),
            )
        }
    };
    let (pairs, frames) = pairs_at_camera_times(&robot, &camera, offset_s);
    let paired = PairedInTime {
        offset_ms: offset_s * 1e3,
        sigma_ms,
        correlation,
        frames: frames.len(),
        left_out: camera.poses().len() - frames.len(),
    };
    counts.pairs = pairs.len();
    counts.unpaired_rows = paired.left_out;
    if pairs.len() < need {
        bail!(
            "{}: only {} camera frames inside the robot's stream at a {:.1} ms offset; need at \
             least {need}",
            source.files(),
            pairs.len(),
            paired.offset_ms
        );
    }
    Ok((pairs, counts, paired))
}

/// The keyframes a rule kept of the stations.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Kept {
    /// Keyframes kept.
    pub kept: usize,
    /// Stations they were kept of.
    pub of: usize,
}

/// The pairs of the keyframes `rule` keeps by the robot's poses (a pose file's, not an image
/// folder's, whose stations are few and chosen), with how many it kept.
pub(crate) fn keyframe_pairs(
    pairs: Vec<PosePair>,
    rule: &KeyframeRule,
    images: bool,
) -> Result<(Vec<PosePair>, Option<Kept>)> {
    if images {
        bail!(
            "--pairs keyframes picks from a dense pose stream; an image folder's stations are chosen already"
        );
    }
    let robot: Vec<handeye_solver::Pose> = pairs.iter().map(|p| p.base_from_flange).collect();
    let chosen = keyframes(&robot, rule);
    let of = pairs.len();
    if chosen.len() < MIN_POSE_PAIRS {
        bail!(
            "--pairs keyframes: {} of {of} stations are {:.1} deg or {:.1} mm apart; need at \
             least {MIN_POSE_PAIRS} (lower --keyframe-deg or --keyframe-mm)",
            chosen.len(),
            rule.min_rotation_rad.to_degrees(),
            rule.min_translation_m * 1e3
        );
    }
    let kept = Kept {
        kept: chosen.len(),
        of,
    };
    Ok((chosen.into_iter().map(|k| pairs[k]).collect(), Some(kept)))
}

/// The table's lines on how the streams were paired in time and the keyframes chosen.
pub(crate) fn time_lines(paired: Option<&PairedInTime>, kept: Option<&Kept>) -> String {
    let mut out = String::new();
    if let Some(p) = paired {
        let how = match p.sigma_ms {
            Some(sigma) => format!("estimated, sigma {sigma:.2} ms"),
            None => "given".into(),
        };
        let _ = writeln!(
            out,
            "time offset (camera clock minus robot clock): {:.2} ms ({how}); {} camera frames \
             paired with the robot's pose at their instant, {} outside its stream",
            p.offset_ms, p.frames, p.left_out
        );
    }
    if let Some(k) = kept {
        let _ = writeln!(out, "keyframes: {} of {} stations", k.kept, k.of);
    }
    out
}
