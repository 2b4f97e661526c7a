//! `handeye.urdf_chain` and `handeye.urdf_forward`: a URDF arm's chain and its forward
//! kinematics, as the simulator computes them, on numpy arrays.

use handeye_sim::arm::urdf::{JointKind, UrdfChain};
use nalgebra::DVector;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{float_array, shaped};
use crate::errors::bad_input;

fn chain(path: &std::path::Path, base_link: &str, tip_link: &str) -> PyResult<UrdfChain> {
    UrdfChain::from_file(path, base_link, tip_link).map_err(bad_input)
}

/// The chain of the URDF at `path` from `base_link` to `tip_link`: its moving joints' `names`,
/// `kinds` (`revolute`, `continuous`, `prismatic`) and `limits` ((n, 2): radians or metres).
#[pyfunction]
pub fn urdf_chain<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    base_link: &str,
    tip_link: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let c = chain(&path, base_link, tip_link)?;
    let out = PyDict::new(py);
    let names: Vec<&str> = c.joints.iter().map(|j| j.name.as_str()).collect();
    let kinds: Vec<&str> = c
        .joints
        .iter()
        .map(|j| match j.kind {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        })
        .collect();
    let limits: Vec<f64> = c
        .joints
        .iter()
        .flat_map(|j| [j.limits.0, j.limits.1])
        .collect();
    out.set_item("names", names)?;
    out.set_item("kinds", kinds)?;
    out.set_item("limits", shaped(py, &[c.dof(), 2], &limits)?)?;
    Ok(out)
}

/// `T_base_tip` of the URDF chain at each row of `joints` ((N, n): radians, metres, in the
/// chain's order), as an (N, 4, 4) array.
#[pyfunction]
pub fn urdf_forward<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    base_link: &str,
    tip_link: &str,
    joints: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let c = chain(&path, base_link, tip_link)?;
    let (shape, values) = float_array(joints)?;
    let n = c.dof();
    let rows = match shape.as_slice() {
        [rows, cols] if *cols == n => *rows,
        _ => {
            return Err(bad_input(format!(
                "joints: expected an (N, {n}) array (the chain's {n} joints), got shape {shape:?}"
            )));
        }
    };
    let mut out: Vec<f64> = Vec::with_capacity(rows * 16);
    for row in values.chunks(n) {
        let pose = c.forward(&DVector::from_column_slice(row));
        let m = pose.to_homogeneous();
        out.extend(m.transpose().iter());
    }
    shaped(py, &[rows, 4, 4], &out)
}
