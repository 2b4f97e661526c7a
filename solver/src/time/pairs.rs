//! Pose pairs from two streams: each camera frame with the robot's pose at its instant.

use super::PoseStream;
use crate::PosePair;

/// The pose pairs of the camera's frames (`cam_from_target`) with the robot's flange poses
/// (`base_from_flange`) at the same instants: a frame stamped `s` on the camera clock was
/// taken at `s - offset_s` on the robot's ([`super::estimate_offset`]'s convention), where
/// the robot's pose is interpolated ([`PoseStream::at`]). Frames outside the robot's span are
/// left out; the second list holds the camera frame of each pair.
pub fn pairs_at_camera_times(
    robot: &PoseStream,
    camera: &PoseStream,
    offset_s: f64,
) -> (Vec<PosePair>, Vec<usize>) {
    camera
        .times_s()
        .iter()
        .zip(camera.poses())
        .enumerate()
        .filter_map(|(k, (&s, &cam_from_target))| {
            let base_from_flange = robot.at(s - offset_s)?;
            Some((
                PosePair {
                    base_from_flange,
                    cam_from_target,
                },
                k,
            ))
        })
        .unzip()
}
