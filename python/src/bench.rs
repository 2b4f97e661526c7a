//! `handeye._handeye.call_overhead`: what handing a trial's request to a Python method and
//! reading its answer costs, in process and through the protocol, measured in one run on the
//! same requests (`python/benches/call_overhead.py` prints it).

use std::path::Path;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use handeye_scenarios::calibrator::{
    Answer, Calibrator, MethodError, SetUp, StationSet, TrialData,
};
use handeye_scenarios::external::ExternalMethod;
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::scenario::{ExternalSection, Observer, Scenario};
use handeye_solver::{CalibrationData, SeedProtocol};
use pyo3::prelude::*;

use crate::errors::bad_input;
use crate::method::PythonMethod;
use crate::request::request_to_python;

/// A method that keeps each trial's data (the pair's points) and answers none.
struct Recorder {
    data: Mutex<Vec<(usize, CalibrationData)>>,
}

const RECORDED: &str = "recorded";

impl Calibrator for Recorder {
    fn calibrate(
        &self,
        trial: usize,
        data: TrialData<'_>,
        _seed_roles: Option<&SeedProtocol>,
    ) -> Result<Answer, MethodError> {
        let data = data.pair()?;
        self.data
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push((trial, data.clone()));
        Err(MethodError::Failed(RECORDED.into()))
    }
}

/// Seconds of `f`, and its result.
fn timed<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let started = Instant::now();
    let out = f();
    (started.elapsed().as_secs_f64(), out)
}

/// Per request, seconds: building it (the board poses, the shared part), handing it to a Python
/// function in process and reading its answer, of that the request's conversion to Python
/// objects alone, and writing it as JSON to a protocol client and reading its answer's line.
type Timings = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

/// The data of `trials` trials of the reference set-up (analytic observer), then `rounds`
/// times over their requests: each built, then each handed to `function` in process (and,
/// apart, made Python objects alone), then each sent to `command` (a protocol client), each
/// call timed to the answer read and checked. Returns the three
/// lists of seconds ([`Timings`]) and the stations of one request.
#[pyfunction]
pub fn call_overhead(
    py: Python<'_>,
    function: &Bound<'_, PyAny>,
    command: Vec<String>,
    trials_and_rounds: (usize, usize),
) -> PyResult<(Timings, usize)> {
    let (trials, rounds) = trials_and_rounds;
    let recorder = Arc::new(Recorder {
        data: Mutex::default(),
    });
    let mut experiment = Experiment::new(
        Scenario::reference(),
        Some(Observer::Analytic),
        Some(trials),
    )
    .map_err(bad_input)?;
    experiment
        .add_method(RECORDED, recorder.clone())
        .map_err(bad_input)?;
    py.detach(|| experiment.run(&|| {}));
    let mut recorded =
        std::mem::take(&mut *recorder.data.lock().unwrap_or_else(PoisonError::into_inner));
    recorded.sort_by_key(|(trial, _)| *trial);
    let in_process = PythonMethod::new(RECORDED, function, StationSet::Spread)?;
    let spec: ExternalSection = serde_json::from_value(serde_json::json!({
        "name": RECORDED,
        "command": command,
    }))
    .map_err(bad_input)?;
    let protocol = ExternalMethod::new(&spec, Path::new(""), SetUp::EyeToHand);
    let stations = recorded.first().map_or(0, |(_, d)| d.stations.len());
    // Each path in its own loop over the same requests, as a benchmark harness runs each
    // benchmark: alternating them would charge each with the other's cache misses.
    let requests: Vec<_> = recorded
        .iter()
        .map(|(trial, data)| (*trial, in_process.request_of(*trial, data, None)))
        .collect();
    let mut timings: Timings = Default::default();
    py.detach(|| {
        // Rounds of every loop in turn, so that a spell of other load on the machine falls on
        // all of them rather than on one.
        for _ in 0..rounds {
            for (trial, data) in &recorded {
                timings
                    .0
                    .push(timed(|| in_process.request_of(*trial, data, None)).0);
            }
            for (trial, request) in &requests {
                let (t, answer) = timed(|| in_process.call(*trial, request));
                answer.map_err(|e| bad_input(format!("in process: {e}")))?;
                timings.1.push(t);
            }
            for (_, request) in &requests {
                let converted =
                    Python::attach(|py| timed(|| request_to_python(py, request).map(drop)));
                converted.1?;
                timings.2.push(converted.0);
            }
            for (_, request) in &requests {
                let (t, answer) = timed(|| protocol.solve(&request.to_json()));
                answer.map_err(|e| bad_input(format!("through the protocol: {e}")))?;
                timings.3.push(t);
            }
        }
        Ok::<(), PyErr>(())
    })?;
    drop(protocol);
    Ok((timings, stations))
}
