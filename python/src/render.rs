//! `handeye.render`: one station of a scenario rendered with wgpu, as `handeye render` renders
//! it, returned as numpy images with the station's ground truth.

use std::path::Path;

use handeye_cli::render::{Request, scenario_of};
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::station::{BitDepth, Gray16};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{shaped, to_python};
use crate::errors::{bad_input, failed};
use crate::scenario::load;

/// Renders `station` (0-12 the seed protocol, 0 its home; then trial 0's spread stations) of
/// `scenario` (a path or a dict; `None`, the reference set-up) with the noise options in place
/// of its keys. Returns a dict: `left` and `right` (`None` with one camera), `(height, width)`
/// arrays of the sensor's samples (uint8 for 8-bit samples, uint16 otherwise), `bit_depth`,
/// `truth` (`truth.json`'s object: the poses and every board point's true pixels) and
/// `adapter`.
#[pyfunction]
#[pyo3(signature = (scenario = None, *, station = 0, read_noise_dn = None, blur_px = None, full_well_e = None, seed = 1, bit_depth = None))]
#[allow(clippy::too_many_arguments)]
pub fn render<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    station: usize,
    read_noise_dn: Option<f64>,
    blur_px: Option<f64>,
    full_well_e: Option<f64>,
    seed: u64,
    bit_depth: Option<i64>,
) -> PyResult<Bound<'py, PyDict>> {
    let scenario = scenario.map(|s| load(s, None)).transpose()?;
    let request = Request {
        scenario,
        station,
        stations: None,
        out: Path::new(""),
        read_noise_dn,
        blur_px,
        full_well_e,
        seed,
        bit_depth,
    };
    let scenario = scenario_of(&request).map_err(failed)?;
    let experiment = Experiment::new(scenario, None, None).map_err(bad_input)?;
    let rendered = py
        .detach(|| experiment.render_station(station, &experiment.image_noise(), seed))
        .map_err(bad_input)?;
    let eight = rendered.bit_depth == BitDepth::Eight;
    let image = |img: &Gray16| -> PyResult<Bound<'py, PyAny>> {
        let shape = [img.height() as usize, img.width() as usize];
        if eight {
            let samples: Vec<u8> = img.as_raw().iter().map(|v| (*v).min(255) as u8).collect();
            shaped(py, &shape, &samples)
        } else {
            shaped(py, &shape, img.as_raw())
        }
    };
    let out = PyDict::new(py);
    out.set_item("left", image(&rendered.left)?)?;
    match &rendered.right {
        Some(right) => out.set_item("right", image(right)?)?,
        None => out.set_item("right", py.None())?,
    }
    out.set_item("bit_depth", if eight { 8 } else { 16 })?;
    let truth = serde_json::to_value(&rendered.truth).map_err(bad_input)?;
    out.set_item("truth", to_python(py, &truth)?)?;
    out.set_item("adapter", &rendered.adapter)?;
    Ok(out)
}
