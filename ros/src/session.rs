//! A calibration session in a bag: the robot's chain (the tool in the base) and the camera's
//! (the target in the camera) as two pose streams on the bag's clock.

use handeye_solver::time::PoseStream;

use crate::bag::Recorded;
use crate::chain::{ChainError, ChainSamples, TfTree};

/// The four frames of a hand-eye session.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionFrames {
    /// The robot's base frame (`base_link`).
    pub base: String,
    /// The robot's tool or flange frame (`tool0`).
    pub tool: String,
    /// The camera's optical frame.
    pub camera: String,
    /// The calibration target's frame (the detector's).
    pub target: String,
}

/// The session's two streams: `T_base_tool` and `T_camera_target`, times in seconds from
/// `epoch_ns`.
#[derive(Debug, Clone)]
pub struct Session {
    /// The tool in the base at each robot sample.
    pub robot: PoseStream,
    /// The target in the camera at each detection.
    pub camera: PoseStream,
    /// The instant both streams' times count from, nanoseconds since the epoch.
    pub epoch_ns: i64,
    /// Robot samples left out (another edge of the chain had no sample about them).
    pub robot_left_out: usize,
    /// Camera samples left out likewise.
    pub camera_left_out: usize,
}

/// Why a bag holds no session.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SessionError {
    /// A chain could not be made.
    #[error("the {which} chain ({from} -> {to}): {source}")]
    Chain {
        /// `robot` or `camera`.
        which: &'static str,
        /// Its first frame.
        from: String,
        /// Its last frame.
        to: String,
        /// Why.
        source: ChainError,
    },
    /// A chain has too few samples to be a stream.
    #[error("the {which} chain ({from} -> {to}) has {samples} samples; need at least 2")]
    TooFew {
        /// `robot` or `camera`.
        which: &'static str,
        /// Its first frame.
        from: String,
        /// Its last frame.
        to: String,
        /// How many it has.
        samples: usize,
    },
    /// A chain's samples do not make a stream.
    #[error("the {which} chain: {reason}")]
    Stream {
        /// `robot` or `camera`.
        which: &'static str,
        /// Why.
        reason: String,
    },
    /// The tree itself is broken.
    #[error("{0}")]
    Tree(ChainError),
}

/// The session `frames` name in `recorded` (a bag's transforms).
pub fn session(recorded: &[Recorded], frames: &SessionFrames) -> Result<Session, SessionError> {
    let tree = TfTree::new(recorded).map_err(SessionError::Tree)?;
    let chain = |which: &'static str, from: &str, to: &str| {
        let samples = tree
            .samples(from, to)
            .map_err(|source| SessionError::Chain {
                which,
                from: from.to_owned(),
                to: to.to_owned(),
                source,
            })?;
        if samples.poses.len() < 2 {
            return Err(SessionError::TooFew {
                which,
                from: from.to_owned(),
                to: to.to_owned(),
                samples: samples.poses.len(),
            });
        }
        Ok(samples)
    };
    let robot = chain("robot", &frames.base, &frames.tool)?;
    let camera = chain("camera", &frames.camera, &frames.target)?;
    let epoch_ns = robot.stamps_ns[0].min(camera.stamps_ns[0]);
    let stream = |s: ChainSamples| {
        let times = s
            .stamps_ns
            .iter()
            .map(|t| (t - epoch_ns) as f64 * 1e-9)
            .collect();
        // The stamps increase and there are at least two: the stream is valid.
        PoseStream::new(times, s.poses)
    };
    let (robot_left_out, camera_left_out) = (robot.left_out, camera.left_out);
    let stream_error = |which: &'static str| {
        move |e: handeye_solver::time::TimeError| SessionError::Stream {
            which,
            reason: e.to_string(),
        }
    };
    Ok(Session {
        robot: stream(robot).map_err(stream_error("robot"))?,
        camera: stream(camera).map_err(stream_error("camera"))?,
        epoch_ns,
        robot_left_out,
        camera_left_out,
    })
}
