//! One station of a trial as the runner keeps it: what the robot was told and did, and what
//! the rig saw. The trial makes it; station rejection, planted outliers and the positioning
//! test read it.

use handeye_sim::noise::robot::RobotStation;

use crate::observer::{Seen, SeenPoints};
use crate::sources::outliers::Planted;

/// A station as commanded, what the robot did, and what the rig saw.
pub(super) struct Observed {
    /// The robot's command, its true pose and what it reported.
    pub(super) robot: RobotStation,
    /// What the rig saw, or why it saw nothing (the detector's error).
    pub(super) seen: Result<Seen, String>,
    /// The board points' exact image positions (no noise), in board point order, in the
    /// images the rig has.
    pub(super) exact: SeenPoints,
}

/// Plants `plan` (one entry per station of `observed`): a robot error moves the reported flange
/// pose by it (flange frame), a board error turns the labels of the `board_points` board points
/// end for end where the board was seen. Returns, per station, whether it was planted.
pub(super) fn plant(
    observed: &mut [Observed],
    plan: &[Option<Planted>],
    board_points: usize,
) -> Vec<bool> {
    for (station, planted) in observed.iter_mut().zip(plan) {
        match planted {
            Some(Planted::Robot(error)) => station.robot.reported_base_from_flange *= error,
            Some(Planted::Board) => {
                if let Ok(seen) = &mut station.seen {
                    seen.points.reverse_labels(board_points);
                }
            }
            None => {}
        }
    }
    plan.iter().map(Option::is_some).collect()
}
