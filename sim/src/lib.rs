//! The simulated side of handeye: what the robot really did and what the cameras saw.
//!
//! For now this holds the analytic observer ([`analytic`]): exact projection of the board plus
//! Gaussian pixel noise, with no GPU. The six-axis arm and the wgpu-rendered rig come next.
//!
//! # Conventions
//! As in `handeye_solver`: poses `a_from_b` map b-coordinates into a; metres and radians; pixels
//! with (0, 0) at the centre of the top-left pixel. Every random draw takes an injected
//! `&mut impl Rng`, so a caller owns one stream per concern.
#![deny(missing_docs)]

pub mod analytic;
