//! One station of a trial as the runner keeps it: what the robot was told and did, and what
//! the rig saw. The trial makes it; station rejection, planted outliers and the positioning
//! test read it.

use handeye_sim::noise::robot::RobotStation;
use handeye_solver::ObservedPoint;

use crate::observer::Seen;

/// A station as commanded, what the robot did, and what the rig saw.
pub(super) struct Observed {
    /// The robot's command, its true pose and what it reported.
    pub(super) robot: RobotStation,
    /// What the rig saw, or why it saw nothing (the detector's error).
    pub(super) seen: Result<Seen, String>,
    /// The board points' exact image positions (no noise), in board point order.
    pub(super) exact: Vec<ObservedPoint>,
}
