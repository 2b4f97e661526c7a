//! `handeye.run`: one scenario's trials, as `handeye run` runs them, with Python functions as
//! methods in process; every trial's metrics come back as numpy arrays.

use std::path::PathBuf;

use handeye_cli::run::{prepare, run_experiment};
use handeye_cli::workers::Workers;
use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::{Experiment, RunResult, TrialResult};
use handeye_scenarios::scenario::Observer;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::to_python;
use crate::errors::{bad_input, failed, named};
use crate::interrupt::Interrupt;
use crate::method::library;
use crate::outputs::written_files;
use crate::scenario::{load, warn};

/// The observer named `name` (`"rendered"` or `"analytic"`).
pub fn observer(name: &str) -> PyResult<Observer> {
    named(
        "observer",
        &[Observer::Rendered, Observer::Analytic],
        Observer::name,
        name,
    )
}

/// What each method did in each trial, gathered as the trials finish.
#[derive(Default)]
struct PerTrial {
    /// Method names, in the run's order.
    methods: Vec<String>,
    /// `[method][metric]`: one value per trial, NaN where it failed or the metric has none.
    metrics: Vec<Vec<Vec<f64>>>,
    /// `[method]`: solve time per trial, milliseconds.
    runtime_ms: Vec<Vec<f64>>,
    /// `[method]`: the error of each trial, `None` where it solved.
    errors: Vec<Vec<Option<String>>>,
    /// Stations lost per trial.
    stations_lost: Vec<f64>,
}

impl PerTrial {
    fn add(&mut self, trial: &TrialResult) {
        if self.methods.is_empty() {
            self.methods = trial.methods.iter().map(|m| m.method.clone()).collect();
            let n = self.methods.len();
            self.metrics = vec![vec![Vec::new(); Metric::ALL.len()]; n];
            self.runtime_ms = vec![Vec::new(); n];
            self.errors = vec![Vec::new(); n];
        }
        for (k, m) in trial.methods.iter().enumerate() {
            for (j, column) in self.metrics[k].iter_mut().enumerate() {
                column.push(m.metrics.and_then(|v| v[j]).unwrap_or(f64::NAN));
            }
            self.runtime_ms[k].push(m.runtime_ms);
            self.errors[k].push(m.error.clone());
        }
        self.stations_lost.push(trial.stations_lost as f64);
    }

    /// The trials as a dict: `metrics[method][metric]`, `runtime_ms[method]`,
    /// `errors[method]` and `stations_lost`.
    fn to_dict<'py>(&self, py: Python<'py>, result: &RunResult) -> PyResult<Bound<'py, PyDict>> {
        let metrics = PyDict::new(py);
        let runtime = PyDict::new(py);
        let errors = PyDict::new(py);
        for (k, method) in self.methods.iter().enumerate() {
            let per_metric = PyDict::new(py);
            for (j, metric) in Metric::ALL.iter().enumerate() {
                let values = PyArray1::from_vec(py, self.metrics[k][j].clone());
                per_metric.set_item(metric.name(result.setup), values)?;
            }
            metrics.set_item(method, per_metric)?;
            runtime.set_item(method, PyArray1::from_vec(py, self.runtime_ms[k].clone()))?;
            errors.set_item(method, self.errors[k].clone())?;
        }
        let out = PyDict::new(py);
        out.set_item("methods", self.methods.clone())?;
        out.set_item("metrics", metrics)?;
        out.set_item("runtime_ms", runtime)?;
        out.set_item("errors", errors)?;
        out.set_item(
            "stations_lost",
            PyArray1::from_vec(py, self.stations_lost.clone()),
        )?;
        Ok(out)
    }
}

/// Runs the trials of `scenario` (a path or a dict of its keys) with the Python methods
/// `methods` (`(name, function, stations)`) beside the scenario's own; with `out`, writes the
/// report into `out/<name>/` as `handeye run --out` does. Returns a dict: `name`, `setup`,
/// `observer`, `seed`, `cameras`, `trials` (count), `passed`, `per_trial` (the arrays),
/// `summary` (`summary.json`'s object) and `report` (file paths by name, `None` without `out`).
#[pyfunction]
#[pyo3(signature = (scenario, *, trials=None, observer=None, methods=Vec::new(), seed=None, threads=None, out=None))]
#[allow(clippy::too_many_arguments)]
pub fn run<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    trials: Option<usize>,
    observer: Option<&str>,
    methods: Vec<(String, Bound<'py, PyAny>, String)>,
    seed: Option<u64>,
    threads: Option<usize>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let library = library(&methods)?;
    let scenario = load(scenario, seed)?;
    let observer = observer.map(self::observer).transpose()?;
    let mut experiment = Experiment::new(scenario, observer, trials).map_err(bad_input)?;
    for warning in experiment.view_warnings() {
        warn(py, &warning)?;
    }
    for (name, method) in library {
        experiment.add_method(&name, method).map_err(bad_input)?;
    }
    let dir = out.map(|o| o.join(&experiment.scenario().file.name));
    prepare(&mut experiment, dir.as_deref()).map_err(failed)?;
    let workers = Workers::start(threads).map_err(failed)?;
    let mut per_trial = PerTrial::default();
    // Ctrl-C stops the run after the trials under way and raises KeyboardInterrupt.
    let interrupt = Interrupt::default();
    let result = interrupt
        .run(py, || {
            run_experiment(
                &experiment,
                (workers.pool(), &|| {}),
                dir.as_deref().map(|d| (d, None)),
                &mut |trial| {
                    interrupt.check()?;
                    per_trial.add(trial);
                    Ok(())
                },
            )
        })?
        .map_err(failed)?;
    drop(workers);
    let summary: serde_json::Value =
        serde_json::from_str(&handeye_reports::run::summary_json(&result).map_err(bad_input)?)
            .map_err(bad_input)?;
    let out = PyDict::new(py);
    out.set_item("name", &result.name)?;
    out.set_item("setup", result.setup.name())?;
    out.set_item("observer", result.observer.name())?;
    out.set_item("seed", result.seed)?;
    out.set_item("cameras", result.cameras)?;
    out.set_item("trials", result.trials)?;
    out.set_item("passed", result.passed())?;
    out.set_item("per_trial", per_trial.to_dict(py, &result)?)?;
    out.set_item("summary", to_python(py, &summary)?)?;
    match &dir {
        Some(dir) => out.set_item("report", written_files(py, dir)?)?,
        None => out.set_item("report", py.None())?,
    }
    Ok(out)
}
