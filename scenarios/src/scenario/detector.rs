//! Which detector the rendered observer runs (`detector`): handeye's own (`built-in`) or a
//! user's program declared in `[[external_detector]]`, run as a process over the detector
//! protocol (`docs/external.md`, "Detectors under test"), and the checks of both keys.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::rules::{check_program, is_method_name};
use super::{Observer, ScenarioError, ScenarioFile};

/// The name of handeye's own detectors (`detector`'s default).
pub const BUILT_IN_DETECTOR: &str = "built-in";

/// A detector outside handeye: a program that answers each image of the rendered observer with
/// the board points it found, by id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalDetectorSection {
    /// Its name in `detector` and reports: 1-64 lowercase letters, digits or '-', not
    /// `built-in`.
    pub name: String,
    /// The program and its arguments, run in the scenario file's folder; a relative program
    /// path (one with a `/`) resolves against that folder, a bare name against `PATH`.
    pub command: Vec<String>,
    /// The folder the command runs in, relative to the scenario file's folder or absolute;
    /// absent: the scenario file's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dir: Option<PathBuf>,
    /// Seconds one image may take before the process is killed and the station is lost.
    /// Default: 10.
    #[serde(default = "default_timeout_s")]
    pub timeout_s: f64,
}

fn default_timeout_s() -> f64 {
    10.0
}

/// `detector`'s default, handeye's own.
pub(super) fn built_in() -> String {
    BUILT_IN_DETECTOR.into()
}

/// `detector` and the `[[external_detector]]` entries: names, commands, time-outs, and an
/// external detector only where there are images (the rendered observer).
pub(super) fn check_detectors(
    f: &ScenarioFile,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    for (k, d) in f.external_detector.iter().enumerate() {
        let index = k.to_string();
        let at = |field: &str, message: String| {
            fail(&["external_detector", index.as_str(), field], message)
        };
        if !is_method_name(&d.name) || d.name == BUILT_IN_DETECTOR {
            return Err(at(
                "name",
                format!(
                    "expected 1-64 lowercase letters, digits or '-', not {BUILT_IN_DETECTOR:?}, \
                     got {:?}",
                    d.name
                ),
            ));
        }
        if f.external_detector[..k].iter().any(|o| o.name == d.name) {
            return Err(at("name", format!("{:?} is declared twice", d.name)));
        }
        check_program(&d.command, d.timeout_s, "my_detector.py", &at)?;
    }
    if f.detector == BUILT_IN_DETECTOR {
        return Ok(());
    }
    if !f.external_detector.iter().any(|d| d.name == f.detector) {
        let mut names = vec![format!("{BUILT_IN_DETECTOR:?}")];
        names.extend(f.external_detector.iter().map(|d| format!("{:?}", d.name)));
        return Err(fail(
            &["detector"],
            format!(
                "expected {} (an [[external_detector]]'s name), got {:?}",
                names.join(" or "),
                f.detector
            ),
        ));
    }
    if f.observer != Observer::Rendered {
        return Err(fail(
            &["detector"],
            format!(
                "the detector {:?} reads rendered images: it needs observer = \"rendered\"",
                f.detector
            ),
        ));
    }
    Ok(())
}
