//! Conversions between Python objects and the libraries' values: JSON
//! results to dicts, TOML values both ways, tables and arrays.

use ispkit_sim::Table;
use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString};

use crate::errors::DataError;

/// A serializable result as Python objects, through its JSON text (the
/// text the command line prints), read by Python's `json` module: floats
/// round-trip exactly, so the content is the command line's.
pub fn to_python<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(crate::errors::json)?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A TOML value as a Python object (tables as dicts, arrays as lists, a
/// date as its text).
pub fn toml_to_python<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        toml::Value::Array(a) => {
            let list = PyList::empty(py);
            for item in a {
                list.append(toml_to_python(py, item)?)?;
            }
            list.into_any()
        }
        toml::Value::Table(t) => {
            let dict = PyDict::new(py);
            for (k, item) in t {
                dict.set_item(k, toml_to_python(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

/// A Python value as a TOML value: `bool`, `int`, `float`, `str`, and
/// lists and dicts of them.
pub fn python_to_toml(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract::<bool>()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract::<i64>()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract::<f64>()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract::<String>()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut table = toml::map::Map::new();
        for (k, item) in d.iter() {
            let k: String = k.extract()?;
            let value = python_to_toml(&format!("{key}.{k}"), &item)?;
            table.insert(k, value);
        }
        return Ok(toml::Value::Table(table));
    }
    if let Ok(l) = v.cast::<PyList>() {
        let items = l
            .iter()
            .map(|item| python_to_toml(key, &item))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    // numpy scalars and other numbers.
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(PyTypeError::new_err(format!(
        "`{key}`: a scenario value is a bool, int, float, str, list or dict, got {}",
        v.get_type().name()?
    )))
}

/// The columns of `table` as a dict of numpy float64 arrays, in column order.
pub fn table_to_dict<'py>(py: Python<'py>, table: &Table) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for name in table.names() {
        let column = table
            .column(name)
            .map_err(|e| DataError::new_err(e.to_string()))?;
        dict.set_item(name, PyArray1::from_slice(py, column))?;
    }
    Ok(dict)
}

/// Any float sequence (a numpy array of any numeric dtype, a list, a tuple)
/// as a vector; `what` names it in the message of a wrong type.
pub fn floats(what: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let array: PyArrayLike1<'_, f64, AllowTypeChange> = v.extract().map_err(|e| {
        PyTypeError::new_err(format!(
            "{what}: expected a one-dimensional sequence of numbers ({e})"
        ))
    })?;
    Ok(array.as_array().to_vec())
}
