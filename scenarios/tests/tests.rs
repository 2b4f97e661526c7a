//! The scenarios crate's one integration-test binary (libtest-mimic harness): one named test per
//! `scenarios/ci/*.toml`, found from the files (`ci::<stem>`: its thresholds hold), and the
//! checks of the runner.
#![allow(clippy::unwrap_used)] // a panic is how a test fails

use std::path::PathBuf;

use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::{Experiment, RunResult};
use handeye_scenarios::scenario::{Observer, Scenario};

/// A test module's checks for the harness, `CHECKS`: each function named by its module and
/// its own name (`observers::observers_agree_with_one_camera`).
macro_rules! checks {
    ($module:literal: $($check:ident),* $(,)?) => {
        /// This module's checks, for the harness.
        pub const CHECKS: &[crate::suite::Check] =
            &[$((concat!($module, "::", stringify!($check)), $check)),*];
    };
}

mod suite;

/// `relative` in the scenarios crate's folder.
fn path(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// The scenario file `relative` run (with an observer and trial count of its own, where given).
fn run(relative: &str, observer: Option<Observer>, trials: Option<usize>) -> RunResult {
    let scenario = Scenario::load(&path(relative)).unwrap();
    Experiment::new(scenario, observer, trials)
        .unwrap()
        .run(&|| {})
}

/// `studies/reference-analytic.toml` with `key` set to `value` and `trials` trials.
fn reference_analytic(key: &str, value: f64, trials: i64) -> Scenario {
    use handeye_scenarios::scenario::KeyValue;
    Scenario::load(&path("studies/reference-analytic.toml"))
        .unwrap()
        .with_overrides(&[
            ("test", key, KeyValue::Float(value)),
            ("test", "trials", KeyValue::Integer(trials)),
        ])
        .unwrap()
}

/// Fails naming every threshold of `result` that did not hold.
fn assert_thresholds_hold(result: &RunResult) {
    let failed: Vec<_> = result.thresholds.iter().filter(|t| !t.passed).collect();
    assert!(failed.is_empty(), "{}: {failed:#?}", result.name);
}

/// The median of `metric` over `method`'s trials in `result`.
fn median(result: &RunResult, method: &str, metric: Metric) -> f64 {
    let s = result
        .summaries
        .iter()
        .find(|s| s.method == method)
        .unwrap();
    s.metric(metric).unwrap().median
}

fn main() -> std::process::ExitCode {
    let args = libtest_mimic::Arguments::from_args();
    let mut ci: Vec<PathBuf> = std::fs::read_dir(path("ci"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    ci.sort();
    assert!(!ci.is_empty(), "no scenarios/ci/*.toml");
    let mut trials: Vec<libtest_mimic::Trial> = ci
        .into_iter()
        .map(|file| {
            let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
            libtest_mimic::Trial::test(format!("ci::{stem}"), move || {
                let scenario = Scenario::load(&file).map_err(|e| e.to_string())?;
                let result = Experiment::new(scenario, None, None)
                    .map_err(|e| e.to_string())?
                    .run(&|| {});
                assert_thresholds_hold(&result);
                Ok(())
            })
        })
        .collect();
    trials.extend(
        suite::CHECKS
            .iter()
            .flat_map(|checks| checks.iter())
            .map(|&(name, check)| {
                libtest_mimic::Trial::test(name, move || {
                    check();
                    Ok(())
                })
            }),
    );
    libtest_mimic::run(&args, trials).exit_code()
}
