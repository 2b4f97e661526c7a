//! Test modules of the `handeye` binary, one per command or subject, in the one test binary
//! `cli.rs`.

mod bags;
mod calibrate;
mod console;
mod detect;
mod detectors;
mod doctor;
mod export;
mod external;
mod hostile;
mod init;
mod leaderboard;
mod methods;
mod plan;
mod render;
mod run;
mod schemas;
mod streams;
mod sweep;
