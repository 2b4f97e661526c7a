//! The checks of the runner that have a file of their own.

pub mod told_rig;
