//! A trial's request as a Python method gets it: protocol version 1's keys and layout
//! (`docs/external.md`), built straight from the typed request with its numbers as numpy
//! arrays, and each station's `points` one table of columns: `id` `(M,)` int64, `left_px` and
//! (two cameras) `right_px` `(M, 2)`, and where the detector stated them `left_cov_px` and
//! `right_cov_px` `(M, 2, 2)` (NaN for a point without one).

use handeye_scenarios::external::{RequestPoint, RequestStation, TrialRequest};
use handeye_solver::Pose;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{shaped, to_python};

/// A pose as its 4x4 homogeneous matrix.
fn pose<'py>(py: Python<'py>, pose: &Pose) -> PyResult<Bound<'py, PyAny>> {
    let m = pose.to_homogeneous();
    let rows: Vec<f64> = (0..4)
        .flat_map(|r| (0..4).map(move |c| m[(r, c)]))
        .collect();
    shaped(py, &[4, 4], &rows)
}

/// The points of a station as a dict of columns.
fn points<'py, P: RequestPoint>(py: Python<'py>, points: &[P]) -> PyResult<Bound<'py, PyDict>> {
    let m = points.len();
    let table = PyDict::new(py);
    let ids: Vec<i64> = points.iter().map(|p| p.id() as i64).collect();
    table.set_item(intern!(py, "id"), shaped(py, &[m], &ids)?)?;
    let left: Vec<f64> = points.iter().flat_map(|p| p.left_px()).collect();
    table.set_item(intern!(py, "left_px"), shaped(py, &[m, 2], &left)?)?;
    if P::CAMERAS == 2 {
        let right: Vec<f64> = points
            .iter()
            .flat_map(|p| p.right_px().unwrap_or([f64::NAN; 2]))
            .collect();
        table.set_item(intern!(py, "right_px"), shaped(py, &[m, 2], &right)?)?;
    }
    let covariances: Vec<_> = points.iter().map(RequestPoint::covariances_px).collect();
    if covariances.iter().any(Option::is_some) {
        let rows = |c: Option<nalgebra::Matrix2<f64>>| {
            c.map_or([f64::NAN; 4], |c| {
                [c[(0, 0)], c[(0, 1)], c[(1, 0)], c[(1, 1)]]
            })
        };
        let left: Vec<f64> = covariances
            .iter()
            .flat_map(|c| rows(c.map(|c| c.0)))
            .collect();
        table.set_item(intern!(py, "left_cov_px"), shaped(py, &[m, 2, 2], &left)?)?;
        if P::CAMERAS == 2 {
            let right: Vec<f64> = covariances
                .iter()
                .flat_map(|c| rows(c.and_then(|c| c.1)))
                .collect();
            table.set_item(intern!(py, "right_cov_px"), shaped(py, &[m, 2, 2], &right)?)?;
        }
    }
    Ok(table)
}

/// One station as a dict.
fn station<'py, P: RequestPoint>(
    py: Python<'py>,
    s: &RequestStation<'_, P>,
) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("base_from_flange", pose(py, s.base_from_flange)?)?;
    match &s.cam_from_target {
        Some(p) => dict.set_item("cam_from_target", pose(py, p)?)?,
        None => dict.set_item("cam_from_target", py.None())?,
    }
    dict.set_item("points", points(py, s.points)?)?;
    if let Some(c) = s.pose_covariance {
        let rows: Vec<f64> = (0..6)
            .flat_map(|r| (0..6).map(move |k| c[(r, k)]))
            .collect();
        dict.set_item("pose_covariance", shaped(py, &[6, 6], &rows)?)?;
    }
    Ok(dict)
}

/// `request` as a dict, its keys in the protocol's order.
pub fn request_to_python<'py, P: RequestPoint>(
    py: Python<'py>,
    request: &TrialRequest<'_, P>,
) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (key, value) in &request.head {
        dict.set_item(key, to_python(py, value)?)?;
    }
    let stations = PyList::empty(py);
    for s in &request.stations {
        stations.append(station(py, s)?)?;
    }
    dict.set_item("stations", stations)?;
    for (key, value) in &request.tail {
        dict.set_item(key, to_python(py, value)?)?;
    }
    Ok(dict)
}
