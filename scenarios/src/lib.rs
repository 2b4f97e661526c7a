//! Experiments: a set-up, a noise model, the methods to compare and the number of trials, run
//! with one seeded random stream per trial so results are bit-identical on any thread count.
//!
//! For now: the pixel-noise study of the seed's reference rig ([`study::PixelNoiseStudy`]) with
//! the analytic observer, and one rendered station of the reference set-up
//! ([`station::render_reference_station`]); scenario files come next.
//!
//! # Conventions
//! As in `handeye_solver`. Summaries report errors in degrees and millimetres, as their field
//! names say.
#![deny(missing_docs)]

pub mod station;
pub mod stats;
pub mod study;
