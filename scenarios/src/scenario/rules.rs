//! The checks' building blocks, shared by every part of the scenario check (`check`,
//! `check_cell`, `detector`): a range check at a key, a key problem located in its section,
//! the names and programs that external methods and detectors share.

use crate::keys::KeyProblem;

use super::ScenarioError;

/// A range check: `Ok` when `ok`, else the key and what was expected.
pub(super) fn expect(
    ok: bool,
    path: &[&str],
    expected: &str,
    got: impl std::fmt::Display,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    if ok {
        Ok(())
    } else {
        Err(fail(path, format!("expected {expected}, got {got}")))
    }
}

/// Whether the three numbers are finite.
pub(super) fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Whether `name` can name a method: 1-64 lowercase letters, digits or '-'.
pub(crate) fn is_method_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
}

/// An external program's `command` (a program and its arguments; `example` names a script in
/// the message) and `timeout_s` (seconds in (0, 3600]), each located by `at` at its key.
pub(super) fn check_program(
    command: &[String],
    timeout_s: f64,
    example: &str,
    at: &dyn Fn(&str, String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    if command.is_empty() || command[0].is_empty() {
        return Err(at(
            "command",
            format!("expected the program and its arguments, e.g. [\"python3\", \"{example}\"]"),
        ));
    }
    if !(timeout_s > 0.0 && timeout_s <= 3600.0) {
        return Err(at(
            "timeout_s",
            format!("expected seconds in (0, 3600], got {timeout_s}"),
        ));
    }
    Ok(())
}

/// A key problem of the section at `section`, located at its key.
pub(super) fn at(
    section: &[&str],
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> impl Fn(KeyProblem) -> ScenarioError {
    move |p| {
        let mut path = section.to_vec();
        path.push(p.key);
        fail(&path, p.message)
    }
}
