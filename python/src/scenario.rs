//! Scenarios from Python: a path to a scenario file, or a dict of its keys (a TOML file's
//! tables as nested dicts), checked as the command line checks a file.

use std::path::{Path, PathBuf};

use handeye_scenarios::scenario::{KeyValue, Scenario};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::from_python;
use crate::errors::bad_input;

/// What a dict scenario is called in errors (its keys are named, its lines are those of the
/// TOML the dict is written as).
const DICT_NAME: &str = "<dict>";

/// The scenario `object` names (a path: `str` or `os.PathLike`) or is (a dict), with `seed` in
/// place of its own where given; its unit warnings are Python warnings.
pub fn load(object: &Bound<'_, PyAny>, seed: Option<u64>) -> PyResult<Scenario> {
    let scenario = if let Ok(dict) = object.cast::<PyDict>() {
        let value = from_python(dict.as_any(), "scenario")?;
        let text = toml::to_string(&value)
            .map_err(|e| bad_input(format!("scenario: the dict has no TOML form: {e}")))?;
        Scenario::parse(&text, Path::new(DICT_NAME)).map_err(bad_input)?
    } else {
        let path: PathBuf = object.extract().map_err(|_| {
            bad_input("scenario: expected a path to a scenario file or a dict of its keys")
        })?;
        Scenario::load(&path).map_err(bad_input)?
    };
    let scenario = match seed {
        Some(seed) => scenario
            .with_overrides(&[(
                "seed",
                "seed",
                KeyValue::Integer(i64::try_from(seed).unwrap_or(i64::MAX)),
            )])
            .map_err(bad_input)?,
        None => scenario,
    };
    for warning in scenario.unit_warnings() {
        warn(object.py(), &warning)?;
    }
    Ok(scenario)
}

/// Issues `message` as a Python `UserWarning`.
pub fn warn(py: Python<'_>, message: &impl std::fmt::Display) -> PyResult<()> {
    py.import("warnings")?
        .call_method1("warn", (message.to_string(),))
        .map(drop)
}
