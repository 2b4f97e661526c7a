//! A Python callable as a hand-eye method of a run, in process: it gets each trial's protocol
//! request (`docs/external.md`) as a dict with numpy arrays and returns the protocol's answer as
//! a dict; no subprocess, no JSON text. A worker thread holds the interpreter only for the call.

use std::sync::Arc;

use handeye_scenarios::calibrator::{
    Answer, Calibrator, MethodError, SetUp, StationSet, TrialData,
};
use handeye_scenarios::external::{RequestPoint, TrialRequest, check_addressed, response};
use handeye_solver::{CalibrationData, SeedProtocol};
use pyo3::prelude::*;

use crate::convert::from_python;
use crate::errors::{bad_input, named};
use crate::request::request_to_python;

/// Every set-up and camera count: the request says which one a trial is.
const SETUPS: [SetUp; 2] = [SetUp::EyeToHand, SetUp::EyeInHand];
const CAMERAS: [u32; 2] = [2, 1];

/// A Python function registered as a method of one run.
pub struct PythonMethod {
    /// Its name in the run.
    name: String,
    /// The callable: `request -> answer`.
    function: Py<PyAny>,
    /// The set-up of the run it joined ([`Calibrator::for_setup`]), which the request says
    /// and which names the answer's unknowns.
    setup: SetUp,
    /// The stations it asked for.
    stations: StationSet,
    /// `repr` of the callable, for `handeye methods`-style descriptions.
    shown: String,
}

impl PythonMethod {
    /// The method `name`: `function` called with each trial's request, on the `stations` it
    /// asked for; eye-to-hand until it joins a run ([`Calibrator::for_setup`]).
    pub fn new(name: &str, function: &Bound<'_, PyAny>, stations: StationSet) -> PyResult<Self> {
        Ok(Self {
            name: name.to_string(),
            shown: function.repr()?.to_string(),
            function: function.clone().unbind(),
            setup: SetUp::EyeToHand,
            stations,
        })
    }

    /// The request of `trial` for this method on `data`.
    pub fn request_of<'a, P: RequestPoint>(
        &self,
        trial: usize,
        data: &'a CalibrationData<P>,
        seed_roles: Option<&SeedProtocol>,
    ) -> TrialRequest<'a, P> {
        TrialRequest::new(
            (&self.name, trial),
            (data, self.setup),
            self.stations,
            seed_roles,
        )
    }

    /// Calls the function with `request` (trial `trial`) and reads its answer as the protocol
    /// reads a response: an exception or `{"error": ...}` fails the trial with its text, an
    /// answer the protocol would refuse (a missing key, a number that is not finite, a block
    /// that is not a rotation, another trial's number) fails it as a fault.
    pub fn call<P: RequestPoint>(
        &self,
        trial: usize,
        request: &TrialRequest<'_, P>,
    ) -> Result<Answer, MethodError> {
        Python::attach(|py| {
            let argument = request_to_python(py, request)
                .map_err(|e| MethodError::Fault(format!("the request did not convert: {e}")))?;
            let returned = self.function.bind(py).call1((argument,)).map_err(|e| {
                MethodError::Failed(format!("the method raised {}", described(py, &e)))
            })?;
            let value = from_python(&returned, "the answer").map_err(|e| {
                MethodError::Fault(format!("the answer is not the protocol's: {e}"))
            })?;
            check_addressed(&value, trial, &self.name).map_err(MethodError::Fault)?;
            response(&value, self.setup)
                .map_err(MethodError::Fault)?
                .into_result()
                .map_err(MethodError::Failed)
        })
    }
}

/// An exception as `Type: message`.
fn described(py: Python<'_>, error: &PyErr) -> String {
    let kind = error
        .get_type(py)
        .name()
        .map_or_else(|_| "an exception".to_string(), |n| n.to_string());
    format!("{kind}: {}", error.value(py))
}

impl Calibrator for PythonMethod {
    fn stations(&self) -> StationSet {
        self.stations
    }

    fn setups(&self) -> &[SetUp] {
        &SETUPS
    }

    fn cameras(&self) -> &[u32] {
        &CAMERAS
    }

    fn description(&self) -> String {
        format!("the Python function {}", self.shown)
    }

    fn for_setup(&self, setup: SetUp) -> Option<Arc<dyn Calibrator>> {
        let function = Python::attach(|py| self.function.clone_ref(py));
        Some(Arc::new(Self {
            name: self.name.clone(),
            function,
            setup,
            stations: self.stations,
            shown: self.shown.clone(),
        }))
    }

    fn calibrate(
        &self,
        trial: usize,
        data: TrialData<'_>,
        seed_roles: Option<&SeedProtocol>,
    ) -> Result<Answer, MethodError> {
        match data {
            TrialData::Pair(data) => self.call(trial, &self.request_of(trial, data, seed_roles)),
            TrialData::Left(data) => self.call(trial, &self.request_of(trial, data, seed_roles)),
        }
    }
}

/// Python methods as `(name, function, stations)` (the package's `Method`s) as a library's
/// methods; a function that is not callable or an unknown station set is bad input.
pub fn library(
    methods: &[(String, Bound<'_, PyAny>, String)],
) -> PyResult<Vec<(String, Arc<dyn Calibrator>)>> {
    methods
        .iter()
        .map(|(name, function, stations)| {
            if !function.is_callable() {
                return Err(bad_input(format!("methods[{name:?}] is not callable")));
            }
            let stations = named(
                "stations",
                &[StationSet::Spread, StationSet::Seed],
                StationSet::name,
                stations,
            )?;
            let method: Arc<dyn Calibrator> =
                Arc::new(PythonMethod::new(name, function, stations)?);
            Ok((name.clone(), method))
        })
        .collect()
}
