//! The native module of the `handeye` Python package (`handeye._handeye`): the commands'
//! library (`handeye_cli`) called from Python, numpy arrays in and out, and Python functions as
//! methods in process. The package's Python layer (`python/handeye/`) is the API people use.

mod bag;
mod bench;
mod calibrate;
mod convert;
mod errors;
mod interrupt;
mod method;
mod outputs;
mod plan;
mod render;
mod request;
mod run;
mod scenario;
mod studies;
mod urdf;

use pyo3::prelude::*;

/// The module: `calibrate`, `read_bag`, `calibrate_bag`, `urdf_chain`, `urdf_forward`, `run`, `sweep`, `suite`, `plan`, `render`, the `HandeyeError`
/// exception, and `call_overhead` for the benchmark of a Python method's call.
#[pymodule]
fn _handeye(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(calibrate::calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(bag::read_bag, m)?)?;
    m.add_function(wrap_pyfunction!(bag::calibrate_bag, m)?)?;
    m.add_function(wrap_pyfunction!(urdf::urdf_chain, m)?)?;
    m.add_function(wrap_pyfunction!(urdf::urdf_forward, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(studies::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(studies::suite, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(render::render, m)?)?;
    m.add_function(wrap_pyfunction!(bench::call_overhead, m)?)?;
    m.add("HandeyeError", m.py().get_type::<errors::HandeyeError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
