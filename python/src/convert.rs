//! Numpy in and out: array-likes to checked nalgebra vectors, results to fresh numpy arrays.

use hammer_env::Error;
use hammer_env::error::check_finite;
use hammer_env::model::{DOF, JointVec};
use numpy::ndarray::Array2;
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLikeDyn, PyReadonlyArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBool;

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
    reject_complex(what, obj, &format!("an array-like of {DOF} real floats"))?;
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

/// The type name of `v` as Python prints it (`float`, `complex128`, `bool`).
pub fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// Whether `v` is a bool: Python's `bool` or numpy's `bool_` (which is no `int`).
fn is_bool(v: &Bound<'_, PyAny>) -> bool {
    if v.is_instance_of::<PyBool>() {
        return true;
    }
    let ty = v.get_type();
    let module = ty.module().map(|m| m.to_string()).unwrap_or_default();
    let name = type_name(v);
    module == "numpy" && (name == "bool" || name == "bool_")
}

/// `v` as a real number (`int`, `float` or a numpy integer or float scalar): a bool, a complex
/// number or a string is a `TypeError` naming `what`, the expectation `expected` and what was
/// found (`target_force_N: expected a force in N (float), found bool True`).
pub fn real(what: &str, v: &Bound<'_, PyAny>, expected: &str) -> PyResult<f64> {
    let err = || {
        let repr = v.repr().map(|r| r.to_string()).unwrap_or_default();
        PyTypeError::new_err(format!(
            "{what}: expected {expected}, found {} {repr}",
            type_name(v)
        ))
    };
    let numbers = v.py().import("numbers")?;
    if is_bool(v) || !v.is_instance(&numbers.getattr("Real")?)? {
        return Err(err());
    }
    v.extract::<f64>().map_err(|_| err())
}

/// `v` as an integer (`int` or a numpy integer; not a bool, not a float such as 7.9): a
/// `TypeError` naming `what` otherwise; one outside `u64` is a `ValueError` with `expected`.
pub fn integer(what: &str, v: &Bound<'_, PyAny>, expected: &str) -> PyResult<u64> {
    let repr = v.repr().map(|r| r.to_string()).unwrap_or_default();
    let index = if is_bool(v) {
        None
    } else {
        v.call_method0("__index__").ok()
    };
    let Some(index) = index else {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected {expected}, found {} {repr}",
            type_name(v)
        )));
    };
    index
        .extract::<u64>()
        .map_err(|_| PyValueError::new_err(format!("{what}: expected {expected}, found {repr}")))
}

/// The accepted range of a seed, as the errors print it.
pub const SEED_RANGE: &str = "an int in [0, 2**64)";

/// `v` as a seed: an integer in [0, 2**64) (`TypeError` for another type, `ValueError` out of
/// range, both naming `what`: `seed: expected an int in [0, 2**64), found 18446744073709551616`).
pub fn seed(what: &str, v: &Bound<'_, PyAny>) -> PyResult<u64> {
    integer(what, v, SEED_RANGE)
}

/// `seed` as a `numpy.uint64` scalar: the info value of an episode seed (a full 64-bit unsigned
/// seed does not fit the int64 arrays Gymnasium's vector environments build for Python ints;
/// for a `numpy.uint64` they build a uint64 array).
pub fn uint64<'py>(py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyAny>> {
    py.import("numpy")?.getattr("uint64")?.call1((seed,))
}

/// A `TypeError` if `obj` holds complex numbers (numpy's cast to float64 would drop their
/// imaginary parts with no more than a `ComplexWarning`). A float64 array passes at once.
fn reject_complex(what: &str, obj: &Bound<'_, PyAny>, expected: &str) -> PyResult<()> {
    if obj.extract::<PyReadonlyArrayDyn<'_, f64>>().is_ok() {
        return Ok(());
    }
    let np = obj.py().import("numpy")?;
    // Anything numpy cannot read as an array is left to the caller's conversion (its error).
    let Ok(arr) = np.call_method1("asarray", (obj,)) else {
        return Ok(());
    };
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if kind == "c" {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected {expected}, found {} of dtype {} (complex numbers: the imaginary parts would be dropped)",
            type_name(obj),
            dtype.str()?
        )));
    }
    Ok(())
}

/// `obj` as a float64 array of real numbers: a float64 array is read in place; anything else
/// goes through `numpy.asarray` and must hold integers or floats (a complex, bool, string or
/// object array is a `TypeError` naming `what` and the dtype found, not a silent cast that drops
/// the imaginary part or parses the string).
pub fn real_array<'py>(
    what: &str,
    obj: &Bound<'py, PyAny>,
    expected: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'py, f64>>() {
        return Ok(a);
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    let found = type_name(obj);
    let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
        PyTypeError::new_err(format!("{what}: expected {expected}, found {found} ({e})"))
    })?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "i" | "u" | "f") {
        let dtype = dtype.str()?.to_string();
        return Err(PyTypeError::new_err(format!(
            "{what}: expected {expected}, found {found} of dtype {dtype} (not real numbers)"
        )));
    }
    let arr = arr.call_method1("astype", ("float64",))?;
    arr.extract::<PyReadonlyArrayDyn<'py, f64>>()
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
