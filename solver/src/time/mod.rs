//! Time: poses on two clocks. A robot reports its flange pose at its own rate and a camera
//! its frames at another, each stamped by its own clock; this module puts the two together.
//! [`PoseStream`] holds one clock's poses and interpolates between them (Slerp for the
//! rotation, linear for the translation); [`estimate_offset`] finds the camera clock's offset
//! from the robot's by cross-correlating the two streams' angular speeds (Furrer et al. 2017:
//! the angle a rigid motion turns through over an interval is the same seen from any frame)
//! with a parabolic sub-sample peak and its jackknife standard error;
//! [`pairs_at_camera_times`] pairs each camera frame with the robot's pose at its instant;
//! [`keyframes`] picks the poses of a dense stream that are far enough apart to calibrate
//! from (KinHEC's rule by default).
//!
//! Times are seconds on the clock named; an offset is the camera clock minus the robot clock
//! (KinHEC's convention): a frame stamped `s` on the camera clock was taken at `s - offset` on
//! the robot's.

mod keyframes;
mod offset;
mod pairs;
mod stream;

pub use keyframes::{KeyframeRule, keyframes};
pub use offset::{OffsetEstimate, OffsetOptions, estimate_offset};
pub use pairs::pairs_at_camera_times;
pub use stream::{PoseStream, interpolate};

/// Why a stream could not be made or two streams not be aligned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimeError {
    /// A stream's times and poses do not fit together.
    #[error("a pose stream: {reason}")]
    Stream {
        /// What is wrong, with the sample it is wrong at.
        reason: String,
    },
    /// The streams overlap too little for the offsets searched.
    #[error(
        "the camera stream has {usable} intervals inside the robot stream for every offset \
         within +/-{max_offset_ms:.0} ms; need {need}"
    )]
    TooShort {
        /// Camera intervals usable at every offset searched.
        usable: usize,
        /// Intervals needed.
        need: usize,
        /// The widest offset searched, milliseconds.
        max_offset_ms: f64,
    },
    /// Neither stream turns enough for its angular speed to vary: no offset can be told.
    #[error(
        "the camera stream's angular speed varies by {spread_deg_s:.3} deg/s (RMS); the offset \
         needs motion that speeds up and slows down"
    )]
    NoMotion {
        /// The RMS spread of the camera stream's angular speed, degrees per second.
        spread_deg_s: f64,
    },
    /// The best match lies at the edge of the offsets searched: the offset may be larger.
    #[error(
        "the streams match best at the edge of the search ({offset_ms:.1} ms of +/-{max_offset_ms:.0} \
         ms): widen max_offset_s"
    )]
    AtTheEdge {
        /// The offset of the best match, milliseconds.
        offset_ms: f64,
        /// The widest offset searched, milliseconds.
        max_offset_ms: f64,
    },
}
