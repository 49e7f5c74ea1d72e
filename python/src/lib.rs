//! The native module `towed_tma._native`: thin bindings over the towed-tma library's public
//! API. The Python package `towed_tma` (pysrc/towed_tma) wraps it: argument checks that name
//! the argument, tables as dicts of NumPy arrays or pandas DataFrames, generators.
//!
//! Tables cross the boundary as the library's own CSV text (the very writer the CLI uses),
//! parsed here into one NumPy array per column: numbers are written as the shortest text
//! that round-trips, so every value is the library's f64 bit for bit, and a column another
//! version of the library adds flows through without a change here.
//!
//! Errors: an input error of the library ([`towed_tma::Error::is_input`]) becomes a Python
//! `ValueError` with the library's message, naming the argument; anything else a
//! `RuntimeError`. Long calls release the GIL.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

mod engagement;
mod scenario;
mod study;

/// A library error as a Python exception. `arg` is the Python argument the value came from;
/// a library error on a command-line flag (`--shard`) is reported on the argument of that
/// name (`shard`).
pub(crate) fn py_err(arg: Option<&str>, e: towed_tma::Error) -> PyErr {
    let msg = match (&e, arg) {
        (
            towed_tma::Error::Invalid {
                source_name,
                field,
                message,
            },
            _,
        ) if source_name == "command line" => {
            format!(
                "argument '{}': {message}",
                arg.unwrap_or(field.trim_start_matches('-'))
            )
        }
        (_, Some(a)) => format!("argument '{a}': {e}"),
        _ => e.to_string(),
    };
    if e.is_input() {
        PyValueError::new_err(msg)
    } else {
        PyRuntimeError::new_err(msg)
    }
}

/// A bad argument value found here (not by the library).
pub(crate) fn bad_arg(arg: &str, message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("argument '{arg}': {message}"))
}

/// Parses CSV text (a header line, then rows; no quoting, as every CSV the library writes)
/// into a dict of columns in header order: a count column ([`is_count`], every cell an
/// integer) as an int64 array, a numeric one (every cell a number or empty) as a float64 array with NaN
/// for the empty cells, anything else as a list of str.
#[pyfunction]
fn csv_columns<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyDict>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let mut cells: Vec<Vec<&str>> = vec![Vec::new(); header.len()];
    for (i, line) in lines.enumerate() {
        let row: Vec<&str> = line.split(',').collect();
        if row.len() != header.len() {
            return Err(PyRuntimeError::new_err(format!(
                "CSV row {} has {} cells for {} columns",
                i + 2,
                row.len(),
                header.len()
            )));
        }
        for (c, v) in cells.iter_mut().zip(row) {
            c.push(v);
        }
    }
    let d = PyDict::new(py);
    for (name, col) in header.iter().zip(cells) {
        if let Some(ints) = col
            .iter()
            .map(|s| s.parse::<i64>().ok())
            .collect::<Option<Vec<i64>>>()
            .filter(|v| !v.is_empty() && is_count(name))
        {
            d.set_item(name, PyArray1::from_vec(py, ints))?;
        } else if let Some(nums) = col
            .iter()
            .map(|s| {
                if s.is_empty() {
                    Some(f64::NAN)
                } else {
                    s.parse::<f64>().ok()
                }
            })
            .collect::<Option<Vec<f64>>>()
        {
            d.set_item(name, PyArray1::from_vec(py, nums))?;
        } else {
            d.set_item(name, PyList::new(py, col)?)?;
        }
    }
    Ok(d)
}

/// Whether a column holds counts or indices (int64 when every cell is an integer): `step`,
/// `run`, `runs*`, `*_fallbacks`. Every other number is float64, whatever its values.
fn is_count(name: &str) -> bool {
    name == "step" || name == "run" || name.starts_with("runs") || name.ends_with("_fallbacks")
}

/// A flat row-major buffer as an `(n, m)` float64 array (moved, not copied).
pub(crate) fn array2<'py>(
    py: Python<'py>,
    flat: Vec<f64>,
    m: usize,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let n = flat.len() / m.max(1);
    PyArray1::from_vec(py, flat).reshape([n, m])
}

/// A flat row-major buffer as an `(n, m, m)` float64 array.
pub(crate) fn array3<'py>(
    py: Python<'py>,
    flat: Vec<f64>,
    m: usize,
) -> PyResult<Bound<'py, numpy::PyArray3<f64>>> {
    let n = flat.len() / (m * m).max(1);
    PyArray1::from_vec(py, flat).reshape([n, m, m])
}

/// The built-in tracker names, in the registry's order.
#[pyfunction]
fn builtin_filters() -> Vec<&'static str> {
    towed_tma::engagement::registry::builtin_names().collect()
}

/// The sensor-position model names, in table order.
#[pyfunction]
fn sensor_models() -> Vec<&'static str> {
    towed_tma::sensor::SensorModel::ALL
        .iter()
        .map(|m| m.name())
        .collect()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(csv_columns, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_filters, m)?)?;
    m.add_function(wrap_pyfunction!(sensor_models, m)?)?;
    scenario::register(m)?;
    study::register(m)?;
    engagement::register(m)?;
    Ok(())
}
