//! JSON values to Python objects and back, the numbers as numpy arrays: what the protocol's
//! messages and handeye's JSON outputs become in Python.
//!
//! To Python: `null`, booleans, numbers, strings and objects become `None`, `bool`, `int` or
//! `float`, `str` and `dict`; an array of numbers (nested to any depth, rectangular) becomes a
//! numpy array of that shape (`int64` where every number is an integer, `float64` otherwise);
//! a list of points (an object's `"points"`: objects with the same keys) becomes one table, a
//! dict of columns stacked along a first axis (`points["left_px"]` is `(M, 2)`); any other
//! array becomes a `list`. Back from Python, every numpy array and numpy number is read as the
//! numbers it holds (`tolist()`), tuples as lists.

use numpy::ndarray::{ArrayView, IxDyn};
use numpy::{PyArray, PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};

/// The shape of a nested array as its first elements give it (`[]` for a number).
fn shape_of(value: &Value) -> Vec<usize> {
    let mut shape = Vec::new();
    let mut level = value;
    while let Value::Array(items) = level {
        shape.push(items.len());
        match items.first() {
            Some(first) => level = first,
            None => break,
        }
    }
    shape
}

/// The numbers of a rectangular numeric array and its shape; `None` where `value` is not one
/// (an empty array is not one).
fn numeric(value: &Value) -> Option<(Vec<usize>, Vec<&Number>)> {
    let shape = shape_of(value);
    if shape.is_empty() || shape.contains(&0) {
        return None;
    }
    let mut numbers = Vec::with_capacity(shape.iter().product());
    collect(value, &shape, &mut numbers).then_some((shape, numbers))
}

/// Pushes the numbers of `value` (an array of shape `shape`, or a number where `shape` is
/// empty) onto `out`; `false` where its shape or a leaf differs.
fn collect<'a>(value: &'a Value, shape: &[usize], out: &mut Vec<&'a Number>) -> bool {
    match (value, shape.split_first()) {
        (Value::Number(n), None) => {
            out.push(n);
            true
        }
        (Value::Array(items), Some((&len, rest))) if items.len() == len => {
            items.iter().all(|item| collect(item, rest, out))
        }
        _ => false,
    }
}

/// The numpy array of `numbers` in `shape` (`int64` where every number is an integer,
/// `float64` otherwise).
fn array<'py>(
    py: Python<'py>,
    shape: &[usize],
    numbers: &[&Number],
) -> PyResult<Bound<'py, PyAny>> {
    if numbers.iter().all(|n| n.is_i64()) {
        let v: Vec<i64> = numbers.iter().filter_map(|n| n.as_i64()).collect();
        shaped(py, shape, &v)
    } else {
        let v: Vec<f64> = numbers
            .iter()
            .map(|n| n.as_f64().unwrap_or(f64::NAN))
            .collect();
        shaped(py, shape, &v)
    }
}

/// A numpy array of `values` (row-major) in `shape`, made at its shape in one copy.
pub fn shaped<'py, T: numpy::Element>(
    py: Python<'py>,
    shape: &[usize],
    values: &[T],
) -> PyResult<Bound<'py, PyAny>> {
    let view = ArrayView::from_shape(IxDyn(shape), values)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(PyArray::from_array(py, &view).into_any())
}

/// `value` as a Python object (see the module's rules).
pub fn to_python<'py>(py: Python<'py>, value: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any(),
            _ => PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(items) => match numeric(value) {
            Some((shape, numbers)) => array(py, &shape, &numbers)?,
            None => {
                let list = PyList::empty(py);
                for item in items {
                    list.append(to_python(py, item)?)?;
                }
                list.into_any()
            }
        },
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (key, item) in map {
                dict.set_item(key, to_python(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

/// A Python object as JSON: `None`, `bool`, `int`, `float`, `str`, a mapping with `str` keys,
/// a list or tuple, and anything with `tolist()` (numpy arrays and numbers); `where_` names
/// the place for a `TypeError`.
pub fn from_python(object: &Bound<'_, PyAny>, where_: &str) -> PyResult<Value> {
    if object.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = object.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if object.is_instance_of::<PyInt>() {
        if let Ok(i) = object.extract::<i64>() {
            return Ok(Value::from(i));
        }
        return Ok(Value::from(object.extract::<u64>()?));
    }
    if let Ok(f) = object.cast::<PyFloat>() {
        // NaN and infinities have no JSON form; the protocol's checks name them as numbers
        // that are not finite.
        let x = f.value();
        return Ok(Number::from_f64(x).map_or_else(|| Value::String(format!("{x}")), Value::Number));
    }
    if let Ok(s) = object.cast::<PyString>() {
        return Ok(Value::String(s.extract::<String>()?));
    }
    if let Ok(dict) = object.cast::<PyDict>() {
        let mut map = Map::new();
        for (key, item) in dict.iter() {
            let key: String = key.extract().map_err(|_| {
                PyTypeError::new_err(format!("{where_}: a key is not a string: {key}"))
            })?;
            let inner = format!("{where_}[{key:?}]");
            map.insert(key, from_python(&item, &inner)?);
        }
        return Ok(Value::Object(map));
    }
    if object.is_instance_of::<PyList>() || object.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in object.try_iter()?.enumerate() {
            items.push(from_python(&item?, &format!("{where_}[{i}]"))?);
        }
        return Ok(Value::Array(items));
    }
    if let Ok(array) = object.cast::<PyArrayDyn<f64>>() {
        let values = array
            .to_vec()
            .map_err(|e| PyTypeError::new_err(e.to_string()))?;
        return Ok(nested(array.shape(), &values));
    }
    if object.hasattr("tolist")? {
        return from_python(&object.call_method0("tolist")?, where_);
    }
    Err(PyTypeError::new_err(format!(
        "{where_}: a {} has no JSON form (give numbers, strings, lists, dicts or numpy arrays)",
        object.get_type().name()?
    )))
}

/// `values` (row-major) of `shape` as nested JSON arrays.
fn nested(shape: &[usize], values: &[f64]) -> Value {
    match shape.split_first() {
        None => values.first().map_or(Value::Null, |&x| Value::from(x)),
        Some((&n, rest)) => {
            let step = rest.iter().product::<usize>();
            Value::Array(
                (0..n)
                    .map(|i| nested(rest, &values[i * step..(i + 1) * step]))
                    .collect(),
            )
        }
    }
}

/// A numpy array's numbers as `f64` and its shape (any array-like: lists too).
pub fn float_array(object: &Bound<'_, PyAny>) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let py = object.py();
    let numpy = py.import("numpy")?;
    let array = numpy.call_method1("asarray", (object, "float64"))?;
    let shape: Vec<usize> = array.getattr("shape")?.extract()?;
    let flat = array
        .call_method0("ravel")?
        .cast_into::<PyArray1<f64>>()
        .map_err(PyErr::from)?;
    let values = flat.readonly().as_slice()?.to_vec();
    Ok((shape, values))
}
