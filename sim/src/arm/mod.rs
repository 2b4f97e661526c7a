//! The six-axis arm: Denavit-Hartenberg kinematics in f64, presets of published arms, inverse
//! kinematics, motion protocols, and joint-error models; and arms of any joint count read from
//! URDF (`urdf`).
//!
//! Frames: `base` is the robot base frame (the frame the controller reports flange poses in),
//! `flange` the tool flange after the tool offset. Joint angles are radians.

pub mod error;
pub mod ik;
pub mod kinematics;
pub mod presets;
pub mod protocol;
pub mod urdf;

pub use error::ArmError;
pub use kinematics::{Arm, DhConvention, DhLink, Joints};
