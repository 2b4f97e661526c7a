//! `handeye.sweep` and `handeye.suite`: a study over a grid of scenario keys, and the standard
//! suite's leaderboard, as `handeye sweep` and `handeye suite` run them, with Python functions
//! as methods in process in every cell and track.

use std::path::PathBuf;

use handeye_cli::suite::{ShippedSuite, SuiteRun, suite as run_suite};
use handeye_cli::sweep::{parse_shard, sweep as run_sweep};
use handeye_scenarios::suite::Tier;
use handeye_scenarios::sweep::read_journal;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::to_python;
use crate::errors::{bad_input, failed, named};
use crate::interrupt::Interrupt;
use crate::method::library;
use crate::outputs::{json_file, written_files};

/// Runs the sweep file `file` into `out/<name>/` (a shard `"I/N"` of it into
/// `shard-I-of-N/`; `resume` finishes an interrupted one) with the Python methods `methods`
/// in every cell. Returns a dict: `dir`, `cells` (every cell's record, `cells.jsonl`'s
/// objects), `summary` (`summary.json`'s object, `None` for a shard) and `files` (by name).
#[pyfunction]
#[pyo3(signature = (file, *, out = PathBuf::from("out"), methods = Vec::new(), shard = None, resume = false))]
pub fn sweep<'py>(
    py: Python<'py>,
    file: PathBuf,
    out: PathBuf,
    methods: Vec<(String, Bound<'py, PyAny>, String)>,
    shard: Option<String>,
    resume: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let library = library(&methods)?;
    let shard = shard
        .as_deref()
        .map(parse_shard)
        .transpose()
        .map_err(failed)?;
    // Ctrl-C stops the sweep after the cell under way (`resume=True` finishes it later).
    let interrupt = Interrupt::default();
    let dir = interrupt
        .run(py, || {
            run_sweep(
                &file,
                &out,
                (shard, resume),
                (&library, &|| interrupt.check()),
                None,
            )
        })?
        .map_err(failed)?;
    let records = read_journal(&dir.join("cells.jsonl"), false).map_err(bad_input)?;
    let records = serde_json::to_value(&records).map_err(bad_input)?;
    let result = PyDict::new(py);
    result.set_item("dir", &dir)?;
    result.set_item("cells", to_python(py, &records)?)?;
    let summary = dir.join("summary.json");
    match summary.is_file() {
        true => result.set_item("summary", json_file(py, &summary)?)?,
        false => result.set_item("summary", py.None())?,
    }
    result.set_item("files", written_files(py, &dir)?)?;
    Ok(result)
}

/// The tier named `name`.
fn tier(name: &str) -> PyResult<Tier> {
    named(
        "tier",
        &[Tier::Smoke, Tier::Standard, Tier::Full],
        Tier::name,
        name,
    )
}

/// Runs the standard suite's `tier` (the shipped definitions, or those in `suite_dir`) into
/// `out` with the external methods of the scenario files `files`, the Python methods `methods`
/// (in every track) and, where `only` names some, only those of the built-in and joining
/// ones. Returns a dict: `leaderboard` (`leaderboard.json`'s object) and `files` (by name).
#[pyfunction]
#[pyo3(signature = (*, tier = "standard", files = Vec::new(), only = Vec::new(), methods = Vec::new(), out = PathBuf::from("out/suite"), suite_dir = None))]
pub fn suite<'py>(
    py: Python<'py>,
    tier: &str,
    files: Vec<PathBuf>,
    only: Vec<String>,
    methods: Vec<(String, Bound<'py, PyAny>, String)>,
    out: PathBuf,
    suite_dir: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let library = library(&methods)?;
    let tier = self::tier(tier)?;
    let shipped = match suite_dir {
        Some(_) => None,
        None => Some(ShippedSuite::write().map_err(failed)?),
    };
    let suite_dir = suite_dir
        .or_else(|| shipped.as_ref().map(|s| s.dir().to_path_buf()))
        .unwrap_or_default();
    let interrupt = Interrupt::default();
    interrupt
        .run(py, || {
            run_suite(&SuiteRun {
                suite: &suite_dir,
                tier,
                files: &files,
                methods: &only,
                out: &out,
                width: None,
                shard: None,
                library: &library,
                stop: &|| interrupt.check(),
            })
        })?
        .map_err(failed)?;
    drop(shipped);
    let result = PyDict::new(py);
    result.set_item("leaderboard", json_file(py, &out.join("leaderboard.json"))?)?;
    result.set_item("files", written_files(py, &out)?)?;
    Ok(result)
}
