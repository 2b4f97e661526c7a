//! `handeye.read_bag` and `handeye.calibrate_bag`: a ROS 2 bag's transforms as numpy arrays,
//! and `handeye calibrate --bag` on it.

use handeye_cli::calibrate::{DEFAULT_UNCERTAINTY_DRAWS, Output, Request};
use handeye_cli::source::Source;
use handeye_cli::streams::TimeOffset;
use handeye_solver::PairPolicy;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::calibrate::{answer, setup_and_methods};
use crate::convert::shaped;
use crate::errors::bad_input;

/// Every transform on `/tf` and `/tf_static` of the bag at `path` (its folder, or its `.db3` or
/// `.mcap` file), in bag-time order, as they were recorded: `stamp_ns` and `bag_time_ns`
/// (int64), `parent` and `child` (lists of frame names), `translation` (N, 3; metres),
/// `rotation_xyzw` (N, 4; ROS's order) and `static` (bool).
#[pyfunction]
pub fn read_bag<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let recorded = py
        .detach(|| handeye_ros::read_transforms(&path))
        .map_err(bad_input)?;
    let n = recorded.len();
    let out = PyDict::new(py);
    let stamps: Vec<i64> = recorded
        .iter()
        .map(|r| r.transform.stamp.nanoseconds())
        .collect();
    let bag_times: Vec<i64> = recorded.iter().map(|r| r.bag_time_ns).collect();
    let translation: Vec<f64> = recorded
        .iter()
        .flat_map(|r| r.transform.translation)
        .collect();
    let rotation: Vec<f64> = recorded
        .iter()
        .flat_map(|r| r.transform.rotation_xyzw)
        .collect();
    let is_static: Vec<bool> = recorded.iter().map(|r| r.is_static).collect();
    out.set_item("stamp_ns", shaped(py, &[n], &stamps)?)?;
    out.set_item("bag_time_ns", shaped(py, &[n], &bag_times)?)?;
    let names = |f: fn(&handeye_ros::Recorded) -> &str| -> Vec<String> {
        recorded.iter().map(|r| f(r).to_owned()).collect()
    };
    out.set_item("parent", names(|r| &r.transform.parent))?;
    out.set_item("child", names(|r| &r.transform.child))?;
    out.set_item("translation", shaped(py, &[n, 3], &translation)?)?;
    out.set_item("rotation_xyzw", shaped(py, &[n, 4], &rotation)?)?;
    out.set_item("static", shaped(py, &[n], &is_static)?)?;
    Ok(out)
}

/// `handeye calibrate --bag PATH --output json` with the session's frames: the tool in the base
/// (`base_frame` to `tool_frame`) and the target in the camera (`camera_frame` to
/// `target_frame`), each camera stamp paired with the robot's pose at that instant, or at
/// `time_offset_ms` (a number, or `"estimate"`).
#[pyfunction]
#[pyo3(signature = (
    path,
    *,
    camera_frame,
    target_frame,
    base_frame = "base_link".to_owned(),
    tool_frame = "tool0".to_owned(),
    setup = "eye-to-hand",
    methods = None,
    time_offset_ms = None,
    uncertainty_draws = DEFAULT_UNCERTAINTY_DRAWS,
))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate_bag<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    camera_frame: String,
    target_frame: String,
    base_frame: String,
    tool_frame: String,
    setup: &str,
    methods: Option<Vec<String>>,
    time_offset_ms: Option<&Bound<'py, PyAny>>,
    uncertainty_draws: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let (setup, methods) = setup_and_methods(setup, methods)?;
    let time_offset = match time_offset_ms {
        None => None,
        Some(v) => Some(
            v.str()?
                .to_string()
                .parse::<TimeOffset>()
                .map_err(|e| bad_input(format!("time_offset_ms: {e}")))?,
        ),
    };
    let request = Request {
        source: Source::Bag {
            path,
            frames: handeye_ros::SessionFrames {
                base: base_frame,
                tool: tool_frame,
                camera: camera_frame,
                target: target_frame,
            },
        },
        setup,
        truth: None,
        methods,
        pairs: PairPolicy::All,
        repeat: 1,
        output: Output::Json,
        robust: false,
        uncertainty_draws,
        time_offset,
        keyframes: None,
    };
    answer(py, &request)
}
