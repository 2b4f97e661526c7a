//! Experiments: a set-up, a noise model, the methods to compare and the number of trials, run
//! with one seeded random stream per trial so results are bit-identical on any thread count.
//!
//! * [`scenario`]: scenario files (TOML), parsed and checked with errors that name the file,
//!   line, column and key;
//! * [`runner`]: the set-up, the seeded parallel trials, the metrics, summaries and thresholds;
//! * [`observer`]: what the rig saw, rendered (wgpu + detector) or analytic;
//! * [`study`]: the pixel-noise study of the seed's reference rig; [`station`]: one rendered
//!   station of the reference set-up.
//!
//! # Conventions
//! As in `handeye_solver`. Summaries report errors in degrees and millimetres, as their field
//! names say.
#![deny(missing_docs)]

pub mod bound;
pub mod calibrator;
pub mod external;
pub mod observer;
pub mod runner;
pub mod scenario;
pub mod station;
pub mod stats;
pub mod study;
pub mod sweep;
