//! Array conversions and checks shared by the bindings: rows of three, fixed-size vectors,
//! C-contiguous slices, and the (N×4 or N×3) trajectory tuple type.

use numpy::{PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// An (N, 3) array as N rows of three, or a ValueError naming `what`.
pub(crate) fn rows3(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<[f64; 3]>> {
    if a.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!("{what} must have shape (N, 3), got {:?}", a.shape())));
    }
    Ok(a.as_array().rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect())
}

/// A K-element slice as a fixed-size array, or a ValueError naming `what`.
pub(crate) fn vec_n<const K: usize>(a: &[f64], what: &str) -> PyResult<[f64; K]> {
    a.try_into().map_err(|_| PyValueError::new_err(format!("{what} must have {K} elements, got {}", a.len())))
}

/// Three 2-D arrays: the strapdown's attitude (N×4), velocity and position (N×3); the model
/// path's position, velocity and position σ (N×3).
pub(crate) type Trajectory<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// The C-contiguous data of an array, or a ValueError naming `what` (a strided view).
pub(crate) fn contiguous<'a, T: numpy::Element, D: numpy::ndarray::Dimension>(
    a: &'a numpy::PyReadonlyArray<'_, T, D>,
    what: &str,
) -> PyResult<&'a [T]> {
    a.as_slice().map_err(|_| PyValueError::new_err(format!("{what} must be a C-contiguous array")))
}
