//! numpy in and out: any array-like of numbers as `f64` rows of a fixed width, and
//! `f64` rows back as a numpy array.

use crate::errors::usage;
use numpy::ndarray::{Array, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// `value` (any array-like of numbers) as a contiguous `f64` array.
fn as_f64<'py>(
    py: Python<'py>,
    value: &Bound<'py, PyAny>,
    argument: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let np = py.import("numpy")?;
    let array = np
        .call_method1("ascontiguousarray", (value, "float64"))
        .map_err(|e| usage(argument, format!("is not an array of numbers: {e}")))?;
    array
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|e| usage(argument, format!("is not an array of numbers: {e}")))
}

/// `value` as rows of `width` numbers: a 1-D array of `width` (one row, `single` true) or
/// an `(n, width)` array.
pub fn rows(
    py: Python<'_>,
    value: &Bound<'_, PyAny>,
    width: usize,
    argument: &str,
) -> PyResult<(Vec<f64>, usize, bool)> {
    let array = as_f64(py, value, argument)?;
    let ro: PyReadonlyArrayDyn<f64> = array.readonly();
    let shape = ro.shape().to_vec();
    let (n, single) = match shape.as_slice() {
        [w] if *w == width => (1, true),
        [n, w] if *w == width => (*n, false),
        _ => {
            return Err(usage(
                argument,
                format!("has shape {shape:?}; expected ({width},) or (n, {width})"),
            ));
        }
    };
    let data = ro.as_array().iter().copied().collect();
    Ok((data, n, single))
}

/// `value` as 3×3 matrices: a `(3, 3)` array (one, `single` true) or `(n, 3, 3)`.
pub fn matrices(
    py: Python<'_>,
    value: &Bound<'_, PyAny>,
    argument: &str,
) -> PyResult<(Vec<f64>, usize, bool)> {
    let array = as_f64(py, value, argument)?;
    let ro: PyReadonlyArrayDyn<f64> = array.readonly();
    let shape = ro.shape().to_vec();
    let (n, single) = match shape.as_slice() {
        [3, 3] => (1, true),
        [n, 3, 3] => (*n, false),
        _ => {
            return Err(usage(
                argument,
                format!("has shape {shape:?}; expected (3, 3) or (n, 3, 3)"),
            ));
        }
    };
    let data = ro.as_array().iter().copied().collect();
    Ok((data, n, single))
}

/// `data` (row-major) as a numpy array of `shape`.
pub fn out<'py>(py: Python<'py>, data: Vec<f64>, shape: &[usize]) -> Bound<'py, PyArrayDyn<f64>> {
    // The shapes are built from the data's own lengths.
    Array::from_shape_vec(IxDyn(shape), data)
        .expect("the data fills the shape")
        .into_pyarray(py)
}
