//! Errors of the arm module.

use handeye_solver::Pose;

/// Why a pose cannot be reached or a protocol cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArmError {
    /// The flange position is farther from the base than the arm reaches.
    #[error(
        "pose {pose} is out of reach: the flange would be {distance_m:.4} m from the base origin, the arm reaches at most {reach_m:.4} m"
    )]
    OutOfReach {
        /// The requested flange pose, as `x y z (m) | rx ry rz (rotation vector, rad)`.
        pose: String,
        /// Distance of the requested flange position from the base origin, metres.
        distance_m: f64,
        /// Upper bound of the arm's reach from the base origin, metres.
        reach_m: f64,
    },
    /// Every inverse-kinematics solution found violates a joint limit.
    #[error(
        "pose {pose} needs joint {joint} at {angle_deg:.2} deg, outside its limits [{min_deg:.1}, {max_deg:.1}] deg"
    )]
    JointLimit {
        /// The requested flange pose.
        pose: String,
        /// 1-based joint number.
        joint: usize,
        /// The angle the solution needs, degrees.
        angle_deg: f64,
        /// Lower limit, degrees.
        min_deg: f64,
        /// Upper limit, degrees.
        max_deg: f64,
    },
    /// The solver converged to a singular configuration or did not converge.
    #[error("pose {pose} is not reachable: {reason}")]
    Singular {
        /// The requested flange pose.
        pose: String,
        /// What happened.
        reason: String,
    },
    /// A model parameter is invalid.
    #[error("invalid arm model: {reason}")]
    InvalidModel {
        /// What is wrong.
        reason: String,
    },
}

/// A pose in words for error messages: position in metres and rotation vector in radians.
pub(crate) fn describe(pose: &Pose) -> String {
    let t = pose.translation.vector;
    let r = pose.rotation.scaled_axis();
    format!(
        "[{:.4} {:.4} {:.4} m | {:.4} {:.4} {:.4} rad]",
        t.x, t.y, t.z, r.x, r.y, r.z
    )
}
