//! ROS 2 at handeye's edges. [`bag`] reads and writes rosbag2 recordings (sqlite3 and MCAP
//! storage) of `/tf` and `/tf_static`; [`chain`] chains their frames at an instant as tf2
//! does; [`session`] takes a hand-eye session out of a bag (the tool in the base, the target
//! in the camera, on the bag's clock); [`answer`] writes a calibrated transform as a ROS user
//! pastes it: a `static_transform_publisher` launch, a URDF joint, an easy_handeye file.
//!
//! Frames follow tf: a transform from `parent` to `child` is `T_parent_child`, the pose of the
//! child in the parent; metres; quaternions in ROS's order x, y, z, w.

pub mod answer;
pub mod bag;
mod cdr;
pub mod chain;
pub mod session;
pub mod tf;

pub use bag::{BagError, Recorded, Storage, read_transforms, write_transforms};
pub use chain::{ChainError, TfTree};
pub use session::{Session, SessionError, SessionFrames, session};
pub use tf::{Stamp, Transform};
