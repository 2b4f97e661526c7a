//! Physics with rapier3d: dynamic settling of the arm under gravity with PD joint motors, and
//! collision checks of every station.

mod bridge;
pub mod collision;
pub mod settling;
