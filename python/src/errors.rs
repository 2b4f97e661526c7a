//! handeye's errors as one Python exception, `handeye.HandeyeError`, carrying the command
//! line's message (the file, line and key where there are some).

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    handeye,
    HandeyeError,
    PyException,
    "Bad input or a broken set-up: what the `handeye` command would report and exit 2 for."
);

/// The error of bad input, with `message` (anything that displays).
pub fn bad_input(message: impl std::fmt::Display) -> PyErr {
    HandeyeError::new_err(message.to_string())
}

/// A command's error with its whole chain of causes, as the command prints it.
pub fn failed(error: anyhow::Error) -> PyErr {
    HandeyeError::new_err(format!("{error:#}"))
}

/// The one of `all` whose `name` is `given`; else the error of the argument `what` listing the
/// names (`observer: expected "rendered" or "analytic", got "drawn"`).
pub fn named<T: Copy>(
    what: &str,
    all: &[T],
    name: fn(T) -> &'static str,
    given: &str,
) -> PyResult<T> {
    if let Some(found) = all.iter().copied().find(|t| name(*t) == given) {
        return Ok(found);
    }
    let names: Vec<String> = all.iter().map(|t| format!("{:?}", name(*t))).collect();
    let listed = match names.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    };
    Err(bad_input(format!(
        "{what}: expected {listed}, got {given:?}"
    )))
}
