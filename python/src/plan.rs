//! `handeye.plan`: the stations that minimise the Cramer-Rao bound of the camera's unknown, as
//! `handeye plan` chooses them, with the accuracy they will give.

use std::path::PathBuf;
use std::process::ExitCode;

use handeye_cli::plan::{Request, plan as run_plan};
use handeye_scenarios::runner::PlanTarget;
use handeye_scenarios::scenario::PlanObjective;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{failed, named};
use crate::outputs::{json_file, written_files};
use crate::scenario::load;

/// The objective named `name`.
fn objective(name: &str) -> PyResult<PlanObjective> {
    let all = [
        PlanObjective::Translation,
        PlanObjective::Rotation,
        PlanObjective::Both,
    ];
    named("objective", &all, PlanObjective::name, name)
}

/// Plans the spread stations of `scenario` (a path or a dict; `None`, the reference set-up)
/// into `out`: `stations` of them (or, with `target_mm` / `target_deg`, the fewest that reach
/// that 1-sigma bound), from `candidates`, for `objective`, `order`ed for good prefixes.
/// Returns a dict: `reached` (whether the plan meets the target; `handeye plan`'s exit code 0),
/// `plan` (`plan.json`'s object, `None` where no plan reaches the target) and `files`.
#[pyfunction]
#[pyo3(signature = (scenario = None, *, stations = None, candidates = None, objective = None, order = false, target_mm = None, target_deg = None, out = PathBuf::from("out/plan")))]
#[allow(clippy::too_many_arguments)]
pub fn plan<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    stations: Option<usize>,
    candidates: Option<usize>,
    objective: Option<&str>,
    order: bool,
    target_mm: Option<f64>,
    target_deg: Option<f64>,
    out: PathBuf,
) -> PyResult<Bound<'py, PyDict>> {
    let request = Request {
        scenario: scenario.map(|s| load(s, None)).transpose()?,
        stations,
        candidates,
        objective: objective.map(self::objective).transpose()?,
        order,
        target: PlanTarget {
            translation_mm: target_mm,
            rotation_deg: target_deg,
        },
        out: &out,
        figure_width: None,
    };
    let code = py.detach(|| run_plan(&request)).map_err(failed)?;
    let result = PyDict::new(py);
    let json = out.join("plan.json");
    result.set_item("reached", code == ExitCode::SUCCESS && json.is_file())?;
    match json.is_file() {
        true => result.set_item("plan", json_file(py, &json)?)?,
        false => result.set_item("plan", py.None())?,
    }
    result.set_item("files", written_files(py, &out)?)?;
    Ok(result)
}
