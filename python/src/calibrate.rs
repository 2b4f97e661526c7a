//! `handeye.calibrate`: the `handeye calibrate` command on poses given as numpy arrays, with
//! the same answer, bit for bit, as the command on a file of the same numbers.

use handeye_cli::calibrate::{DEFAULT_UNCERTAINTY_DRAWS, Output, Request, calibration};
use handeye_cli::source::{MIN_POSE_PAIRS, Source};
use handeye_solver::poses::pose_from_position_quaternion;
use handeye_solver::{Method, PairPolicy, Pose, PosePair, SetUp, pose_from_matrix};
use nalgebra::Matrix4;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{float_array, to_python};
use crate::errors::{bad_input, failed};

/// How far a 4x4 pose's rotation block may be from a rotation (`R^T R - I`, largest entry).
const ROTATION_TOLERANCE: f64 = 1e-6;

/// Each pose of `object`, `(N, 4, 4)` homogeneous matrices or `(N, 7)` rows of position
/// (metres) and unit quaternion (w, x, y, z: the pose files' order); `what` names the argument
/// in errors.
fn poses(object: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Pose>> {
    let (shape, values) = float_array(object)?;
    match shape.as_slice() {
        [n, 4, 4] => (0..*n)
            .map(|i| {
                let m = Matrix4::from_row_slice(&values[i * 16..(i + 1) * 16]);
                pose_from_matrix(&m, ROTATION_TOLERANCE, &format!("{what}[{i}]"))
                    .map_err(|e| bad_input(e.to_string()))
            })
            .collect(),
        [n, 7] => (0..*n)
            .map(|i| {
                let r = &values[i * 7..(i + 1) * 7];
                pose_from_position_quaternion([r[0], r[1], r[2]], [r[3], r[4], r[5], r[6]])
                    .map_err(|e| bad_input(format!("{what}[{i}]: {e}")))
            })
            .collect(),
        _ => Err(bad_input(format!(
            "{what}: expected an (N, 4, 4) array of poses or (N, 7) rows of px, py, pz (metres), \
             qw, qx, qy, qz; got shape {shape:?}"
        ))),
    }
}

/// Calibrates `robot_poses` (`T_base_flange`) against `camera_poses` (`T_cam_target`) with
/// `methods` (names; `None`: every pose method) and returns `calibrate --output json`'s object
/// as a dict (`docs/schemas/calibrate.v1.schema.json`), numbers as numpy arrays.
#[pyfunction]
#[pyo3(signature = (
    robot_poses,
    camera_poses,
    *,
    setup = "eye-to-hand",
    methods = None,
    pairs = "all",
    robust = false,
    uncertainty_draws = DEFAULT_UNCERTAINTY_DRAWS,
    truth = None,
))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate<'py>(
    py: Python<'py>,
    robot_poses: &Bound<'py, PyAny>,
    camera_poses: &Bound<'py, PyAny>,
    setup: &str,
    methods: Option<Vec<String>>,
    pairs: &str,
    robust: bool,
    uncertainty_draws: usize,
    truth: Option<std::path::PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let robot = poses(robot_poses, "robot_poses")?;
    let camera = poses(camera_poses, "camera_poses")?;
    if robot.len() != camera.len() {
        return Err(bad_input(format!(
            "robot_poses has {} poses and camera_poses {}: they pair by index",
            robot.len(),
            camera.len()
        )));
    }
    if robot.len() < MIN_POSE_PAIRS {
        return Err(bad_input(format!(
            "only {} pose pairs; need at least {MIN_POSE_PAIRS}",
            robot.len()
        )));
    }
    let (setup, methods) = setup_and_methods(setup, methods)?;
    let pairs_policy = match pairs {
        "all" => PairPolicy::All,
        "consecutive" => PairPolicy::Consecutive,
        other => {
            return Err(bad_input(format!(
                "pairs: expected \"all\" or \"consecutive\", got {other:?}"
            )));
        }
    };
    let request = Request {
        source: Source::Poses {
            pairs: robot
                .into_iter()
                .zip(camera)
                .map(|(base_from_flange, cam_from_target)| PosePair {
                    base_from_flange,
                    cam_from_target,
                })
                .collect(),
            what: "the arrays".into(),
        },
        setup,
        truth,
        methods,
        pairs: pairs_policy,
        repeat: 1,
        output: Output::Json,
        robust,
        uncertainty_draws,
        time_offset: None,
        keyframes: None,
    };
    answer(py, &request)
}

/// The set-up and methods a call names (`None`: every pose method), parsed.
pub fn setup_and_methods(
    setup: &str,
    methods: Option<Vec<String>>,
) -> PyResult<(SetUp, Vec<Method>)> {
    let setup: SetUp = setup.parse().map_err(bad_input)?;
    let methods = methods
        .unwrap_or_default()
        .iter()
        .map(|m| m.parse::<Method>().map_err(bad_input))
        .collect::<PyResult<Vec<_>>>()?;
    Ok((setup, methods))
}

/// `request` (a JSON one) calibrated with the GIL released, its JSON object as a dict.
pub fn answer<'py>(py: Python<'py>, request: &Request) -> PyResult<Bound<'py, PyDict>> {
    let calibrated = py.detach(|| calibration(request)).map_err(failed)?;
    to_python(py, &calibrated.json.unwrap_or_default())?
        .cast_into::<PyDict>()
        .map_err(PyErr::from)
}
