//! A calibrated transform as a ROS user pastes it: the `static_transform_publisher` command
//! that publishes it, a fixed URDF joint, or easy_handeye's calibration file. Each takes the
//! pose of `child` in `parent` (`T_parent_child`, metres) and prints every number in full
//! (Rust's shortest text that reads back to the same `f64`).

use handeye_solver::Pose;

/// The `ros2 run tf2_ros static_transform_publisher` command (Humble's named arguments) that
/// publishes `T_parent_child` on `/tf_static`.
pub fn static_transform_command(pose: &Pose, parent: &str, child: &str) -> String {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    format!(
        "ros2 run tf2_ros static_transform_publisher --x {} --y {} --z {} --qx {} --qy {} --qz {} \
         --qw {} --frame-id {parent} --child-frame-id {child}\n",
        t.x, t.y, t.z, q.i, q.j, q.k, q.w
    )
}

/// A fixed URDF joint `<parent>_to_<child>` placing `child` at `T_parent_child`: `xyz` in
/// metres, `rpy` URDF's fixed-axis roll, pitch, yaw in radians (R = Rz(yaw) Ry(pitch) Rx(roll)).
pub fn urdf_joint(pose: &Pose, parent: &str, child: &str) -> String {
    let t = pose.translation.vector;
    let (roll, pitch, yaw) = pose.rotation.euler_angles();
    format!(
        "<joint name=\"{parent}_to_{child}\" type=\"fixed\">\n  <parent link=\"{parent}\"/>\n  \
         <child link=\"{child}\"/>\n  <origin xyz=\"{} {} {}\" rpy=\"{roll} {pitch} {yaw}\"/>\n\
         </joint>\n",
        t.x, t.y, t.z
    )
}

/// The frames an easy_handeye calibration names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EasyHandeyeFrames<'a> {
    /// `robot_base_frame`.
    pub robot_base: &'a str,
    /// `robot_effector_frame`.
    pub robot_effector: &'a str,
    /// `tracking_base_frame`: the camera's.
    pub tracking_base: &'a str,
    /// `tracking_marker_frame`: the target's.
    pub tracking_marker: &'a str,
}

/// easy_handeye2's calibration YAML (`HandeyeCalibration.to_yaml`): its parameters and the
/// camera's pose, `T_base_camera` (eye on base) or `T_effector_camera` (eye on hand), as
/// `transformation` x, y, z, qx, qy, qz, qw.
pub fn easy_handeye(pose: &Pose, frames: &EasyHandeyeFrames, eye_on_hand: bool) -> String {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    let namespace = if eye_on_hand {
        "handeye_eye_on_hand"
    } else {
        "handeye_eye_on_base"
    };
    format!(
        "parameters:\n  eye_on_hand: {eye_on_hand}\n  freehand_robot_movement: false\n  \
         move_group: manipulator\n  move_group_namespace: /\n  namespace: {namespace}/\n  \
         robot_base_frame: {}\n  robot_effector_frame: {}\n  tracking_base_frame: {}\n  \
         tracking_marker_frame: {}\ntransformation:\n  qw: {}\n  qx: {}\n  qy: {}\n  qz: {}\n  \
         x: {}\n  y: {}\n  z: {}\n",
        frames.robot_base,
        frames.robot_effector,
        frames.tracking_base,
        frames.tracking_marker,
        q.w,
        q.i,
        q.j,
        q.k,
        t.x,
        t.y,
        t.z
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    fn pose() -> Pose {
        Pose::from_parts(
            Translation3::new(0.5, -0.25, 1.125),
            UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3),
        )
    }

    #[test]
    fn the_urdf_joint_reads_back_to_the_pose() {
        let text = urdf_joint(&pose(), "base_link", "camera");
        let origin = text
            .lines()
            .find(|l| l.contains("<origin"))
            .expect("an origin");
        let numbers: Vec<f64> = origin
            .split('"')
            .skip(1)
            .step_by(2)
            .flat_map(|v| v.split(' ').map(|x| x.parse::<f64>().expect("a number")))
            .collect();
        let back = Pose::from_parts(
            Translation3::new(numbers[0], numbers[1], numbers[2]),
            UnitQuaternion::from_euler_angles(numbers[3], numbers[4], numbers[5]),
        );
        let gap = (back.inverse() * pose()).rotation.angle();
        assert!(gap < 1e-15, "{gap}");
        assert_eq!(
            back.translation.vector,
            Vector3::new(0.5, -0.25, 1.125),
            "{text}"
        );
    }

    #[test]
    fn the_command_and_file_carry_the_quaternion_in_full() {
        let q = pose().rotation.quaternion().coords;
        let command = static_transform_command(&pose(), "base_link", "camera");
        assert!(command.contains(&format!("--qw {}", q.w)), "{command}");
        assert!(command.ends_with("--frame-id base_link --child-frame-id camera\n"));
        let frames = EasyHandeyeFrames {
            robot_base: "base_link",
            robot_effector: "tool0",
            tracking_base: "camera",
            tracking_marker: "board",
        };
        let file = easy_handeye(&pose(), &frames, false);
        assert!(file.contains(&format!("  qx: {}\n", q.x)), "{file}");
        assert!(file.contains("  eye_on_hand: false\n"));
    }
}
