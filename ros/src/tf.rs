//! `tf2_msgs/msg/TFMessage`, the message of `/tf` and `/tf_static`: a list of
//! `geometry_msgs/msg/TransformStamped`, each the pose of `child_frame_id` in `frame_id` at a
//! stamp, serialized as CDR.

use handeye_solver::Pose;
use handeye_solver::poses::pose_from_position_quaternion;

use crate::cdr::{self, CdrError};

/// The ROS 2 type name of the message of `/tf` and `/tf_static`.
pub const TF_MESSAGE_TYPE: &str = "tf2_msgs/msg/TFMessage";

/// The message definition of [`TF_MESSAGE_TYPE`], its dependencies appended, as rosbag2 stores
/// it (`ros2msg` encoding).
pub const TF_MESSAGE_DEFINITION: &str = "geometry_msgs/TransformStamped[] transforms
================================================================================
MSG: geometry_msgs/TransformStamped
std_msgs/Header header
string child_frame_id
geometry_msgs/Transform transform
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Transform
geometry_msgs/Vector3 translation
geometry_msgs/Quaternion rotation
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
";

/// A `builtin_interfaces/msg/Time`: seconds and nanoseconds since the clock's epoch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Stamp {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds within the second, below 1e9.
    pub nanosec: u32,
}

impl Stamp {
    /// The stamp as nanoseconds since the epoch.
    pub fn nanoseconds(self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }

    /// The stamp of `nanoseconds` since the epoch; `None` outside what `Time` holds.
    pub fn from_nanoseconds(nanoseconds: i64) -> Option<Self> {
        let sec = i32::try_from(nanoseconds.div_euclid(1_000_000_000)).ok()?;
        let nanosec = u32::try_from(nanoseconds.rem_euclid(1_000_000_000)).ok()?;
        Some(Self { sec, nanosec })
    }
}

/// One `geometry_msgs/msg/TransformStamped`: the pose of `child` in `parent` (`T_parent_child`)
/// at `stamp`, as the message carries it.
#[derive(Debug, Clone, PartialEq)]
pub struct Transform {
    /// `header.stamp`.
    pub stamp: Stamp,
    /// `header.frame_id`: the frame the pose is given in.
    pub parent: String,
    /// `child_frame_id`: the frame whose pose it is.
    pub child: String,
    /// The child's origin in the parent frame, metres.
    pub translation: [f64; 3],
    /// The child's orientation in the parent frame, a unit quaternion in the order x, y, z, w
    /// (ROS's order).
    pub rotation_xyzw: [f64; 4],
}

impl Transform {
    /// `T_parent_child` as a pose; `Err` says why the quaternion is not a unit one.
    pub fn pose(&self) -> Result<Pose, String> {
        let [x, y, z, w] = self.rotation_xyzw;
        // Checked and built as the pose files' poses are.
        pose_from_position_quaternion(self.translation, [w, x, y, z])
            .map_err(|e| format!("{} in {}: {e}", self.child, self.parent))
    }

    /// The message of `pose` (`T_parent_child`) at `stamp`.
    pub fn from_pose(stamp: Stamp, parent: &str, child: &str, pose: &Pose) -> Self {
        let t = pose.translation.vector;
        let q = pose.rotation.quaternion();
        Self {
            stamp,
            parent: parent.to_owned(),
            child: child.to_owned(),
            translation: [t.x, t.y, t.z],
            rotation_xyzw: [q.i, q.j, q.k, q.w],
        }
    }
}

/// The transforms of one serialized `TFMessage`.
pub(crate) fn decode(message: &[u8]) -> Result<Vec<Transform>, CdrError> {
    let mut r = cdr::Reader::new(message)?;
    let count = r.u32("the number of transforms")?;
    // Each transform takes at least 72 bytes: a count past the message's end is damage, not a
    // reason to reserve memory.
    let mut out = Vec::with_capacity((count as usize).min(message.len() / 72));
    for _ in 0..count {
        let sec = r.i32("header.stamp.sec")?;
        let nanosec = r.u32("header.stamp.nanosec")?;
        let parent = r.string("header.frame_id")?;
        let child = r.string("child_frame_id")?;
        let mut translation = [0.0; 3];
        for (v, name) in translation.iter_mut().zip(["x", "y", "z"]) {
            *v = r.f64(&format!("transform.translation.{name}"))?;
        }
        let mut rotation_xyzw = [0.0; 4];
        for (v, name) in rotation_xyzw.iter_mut().zip(["x", "y", "z", "w"]) {
            *v = r.f64(&format!("transform.rotation.{name}"))?;
        }
        out.push(Transform {
            stamp: Stamp { sec, nanosec },
            parent,
            child,
            translation,
            rotation_xyzw,
        });
    }
    Ok(out)
}

/// `transforms` as one serialized `TFMessage` (little-endian CDR).
pub(crate) fn encode(transforms: &[Transform]) -> Vec<u8> {
    let mut w = cdr::Writer::new();
    w.u32(u32::try_from(transforms.len()).unwrap_or(u32::MAX));
    for t in transforms {
        w.i32(t.stamp.sec);
        w.u32(t.stamp.nanosec);
        w.string(&t.parent);
        w.string(&t.child);
        for v in t.translation.iter().chain(&t.rotation_xyzw) {
            w.f64(*v);
        }
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bytes rosbags 0.11.9 serialized for one transform (`base_link` -> `tool0` at 1 s 2
    /// ns, translation 0.1, 0.2, 0.3, the identity rotation).
    const ROSBAGS_BYTES: &str = "000100000100000001000000020000000a000000626173655f6c696e6b0000\
        0006000000746f6f6c300000009a9999999999b93f9a9999999999c93f333333333333d33f0000000000\
        00000000000000000000000000000000000000000000000000f03f";

    fn rosbags_bytes() -> Vec<u8> {
        (0..ROSBAGS_BYTES.len())
            .step_by(2)
            .filter_map(|k| u8::from_str_radix(&ROSBAGS_BYTES[k..k + 2], 16).ok())
            .collect()
    }

    #[test]
    fn reads_and_writes_what_rosbags_writes() {
        let bytes = rosbags_bytes();
        let transforms = decode(&bytes).expect("decodes");
        assert_eq!(
            transforms,
            vec![Transform {
                stamp: Stamp { sec: 1, nanosec: 2 },
                parent: "base_link".into(),
                child: "tool0".into(),
                translation: [0.1, 0.2, 0.3],
                rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
            }]
        );
        assert_eq!(encode(&transforms), bytes);
    }

    #[test]
    fn a_cut_message_names_the_field_and_offset() {
        let bytes = rosbags_bytes();
        let error = decode(&bytes[..50]).expect_err("cut");
        assert_eq!(error.offset, 44);
        assert!(
            error.what.starts_with("transform.translation.x"),
            "{error:?}"
        );
    }

    #[test]
    fn stamps_round_trip_through_nanoseconds() {
        for ns in [0, 1, 999_999_999, 1_700_000_000_123_456_789, -1] {
            let stamp = Stamp::from_nanoseconds(ns).expect("fits");
            assert_eq!(stamp.nanoseconds(), ns);
        }
        assert_eq!(Stamp::from_nanoseconds(i64::MAX), None);
    }
}
