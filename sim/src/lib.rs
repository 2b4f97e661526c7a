//! The simulated side of handeye: what the robot really did and what the cameras saw.
//!
//! * [`arm`]: the six-axis arm (DH kinematics, presets, inverse kinematics, motion protocols).
//! * [`noise`]: every error source, one file each: the robot's joint and reported-pose error,
//!   the image sensor, the analytic observer's pixel noise.
//! * [`rig`]: the stereo rig as built (the told rig plus focal, principal-point, baseline,
//!   rectification and distortion error), which the renderer and the ground truth use.
//! * [`render`]: the dot board and per-point ground truth (always), and the offscreen wgpu
//!   renderer of the stereo pair (feature `render`; without it
//!   [`render::Renderer::new`] is [`render::RenderError::NotBuilt`], and nothing of wgpu is
//!   compiled).
//!
//! It is driven: it decides nothing about experiments (`handeye_scenarios` does) and knows
//! no hand-eye method.
//!
//! # Conventions
//! As in `handeye_solver`: poses `a_from_b` map b-coordinates into a; metres and radians; pixels
//! with (0, 0) at the centre of the top-left pixel. Every random draw takes an injected
//! `&mut impl Rng`, so a caller owns one stream per concern.
#![deny(missing_docs)]

pub mod arm;
pub mod noise;
#[cfg(feature = "physics")]
pub mod physics;
pub mod render;
pub mod rig;
