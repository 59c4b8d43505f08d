//! Numpy in and out: array-likes to checked nalgebra vectors, results to fresh numpy arrays.

use hammer_env::Error;
use hammer_env::error::check_finite;
use hammer_env::model::{DOF, JointVec};
use numpy::ndarray::Array2;
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLikeDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::errors::to_pyerr;

/// A shape as Python prints it: `(7,)`, `(3, 7)`, `()`.
pub fn py_shape(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// `obj` (any array-like convertible to float64) as a finite joint vector of shape (7,).
///
/// Errors: `ValueError("q: expected shape (7,), found (3,)")`,
/// `ValueError("q: expected finite values, found nan at index 2")`; an object numpy cannot
/// convert keeps numpy's exception type (`TypeError` or `ValueError`), prefixed with `what`.
pub fn joint_vec(what: &str, obj: &Bound<'_, PyAny>) -> PyResult<JointVec> {
    let array = obj
        .extract::<PyArrayLikeDyn<'_, f64, AllowTypeChange>>()
        .map_err(|e: PyErr| {
            let py = obj.py();
            let found = obj
                .get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "?".into());
            let reason = e.value(py).str().map(|s| s.to_string()).unwrap_or_default();
            let msg =
                format!("{what}: expected an array-like of {DOF} floats, found {found} ({reason})");
            let new = if e.is_instance_of::<PyTypeError>(py) {
                PyTypeError::new_err(msg)
            } else {
                PyValueError::new_err(msg)
            };
            new.set_cause(py, Some(e));
            new
        })?;
    if array.shape() != [DOF] {
        return Err(to_pyerr(Error::Shape {
            what: what.into(),
            expected: format!("shape {}", py_shape(&[DOF])),
            found: py_shape(array.shape()),
        }));
    }
    // Iterating the view handles any strides (e.g. `a[::2]`).
    let v = JointVec::from_iterator(array.as_array().iter().copied());
    check_finite(what, v.as_slice()).map_err(to_pyerr)?;
    Ok(v)
}

/// A fresh (owned, writable) float64 array of shape (n,).
pub fn vector<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A fresh float64 array of shape `(rows, cols)` with entries `at(i, j)`.
pub fn matrix<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    at: impl Fn(usize, usize) -> f64,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((rows, cols), |(i, j)| at(i, j)).into_pyarray(py)
}

#[cfg(test)]
mod tests {
    use super::py_shape;

    #[test]
    fn shapes_print_as_python_tuples() {
        assert_eq!(py_shape(&[7]), "(7,)");
        assert_eq!(py_shape(&[3, 7]), "(3, 7)");
        assert_eq!(py_shape(&[]), "()");
    }
}
