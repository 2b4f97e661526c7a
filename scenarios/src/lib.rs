//! Experiments: a set-up, a noise model, the methods to compare and the number of trials, run
//! with one seeded random stream per trial so results are bit-identical on any thread count.
//!
//! * [`scenario`]: scenario files (TOML), parsed and checked with errors that name the file,
//!   line, column and key;
//! * [`runner`]: the set-up, the seeded parallel trials, the summaries and thresholds;
//! * [`metric`]: what a trial measures per method and what is summarised, each with its one
//!   name, unit and label;
//! * [`observer`]: what the rig saw, rendered (wgpu + detector) or analytic;
//! * [`station`]: one rendered station of a set-up;
//! * [`sweep`]: the one study engine, a grid of scenario keys run cell by cell into a journal;
//! * [`suite`]: the standard suite, tracks of sweeps in tiers, and its leaderboard's scores;
//! * [`calibrator`]: every method of a run behind one trait, registered by name, and
//!   [`external`]: methods outside handeye as processes;
//! * [`sources`]: the error sources, one module each (keys, checks, documentation, draws);
//! * [`keys`]: a numeric key described once (unit, range, meaning) for its check and its
//!   table in `scenarios/README.md`;
//! * [`bound`]: the Cramer-Rao bound's implied median errors.
//!
//! It drives `handeye_sim` (arm, renderer) and calls `handeye_solver`; it writes no files but
//! the sweep journal and external methods' logs (reports are `handeye_reports`' job).
//!
//! # Conventions
//! As in `handeye_solver`. Summaries report errors in degrees and millimetres, as their field
//! names say.
#![deny(missing_docs)]

pub mod bound;
pub mod calibrator;
pub mod external;
pub mod keys;
pub mod metric;
pub mod observer;
pub mod runner;
pub mod scenario;
pub mod sources;
pub mod station;
pub mod stats;
pub mod suite;
pub mod sweep;
