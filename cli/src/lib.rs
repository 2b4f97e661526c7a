//! The `handeye` commands as a library: what each command does, from its settings to its files,
//! tables and exit status. Two front doors use it: the `handeye` binary (`main.rs`, which owns
//! the arguments) and the Python package (`python/`). Experiments come from
//! `handeye_scenarios`, files from `handeye_reports`, calibration from `handeye_solver`; no
//! other library depends on it.

pub mod calibrate;
pub mod console;
pub mod detect;
pub mod doctor;
pub mod images;
pub mod init;
pub mod methods;
pub mod offline;
pub mod output;
pub mod plan;
pub mod process;
pub mod render;
pub mod run;
pub mod source;
pub mod streams;
pub mod suite;
pub mod sweep;
pub mod workers;
