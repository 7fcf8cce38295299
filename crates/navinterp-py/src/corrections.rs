//! Corrections of raw samples: the temperature sensor, temperature compensation, counts to SI
//! values per three-axis sensor, block averages.

use crate::arrays::{contiguous, vec_n};
use navinterp_core::corrections::{block_average as blocks, counts as triad, temperature};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray2,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// AD22103 temperature in °C from ADC counts.
#[pyfunction]
pub(crate) fn ad22103_celsius<'py>(
    py: Python<'py>,
    counts: PyReadonlyArray1<'py, f64>,
    volts_per_count: f64,
    ground_offset_v: f64,
    supply_v: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let sensor = temperature::Ad22103 { volts_per_count, ground_offset_v, supply_v };
    let counts = counts.as_array().to_vec();
    Ok(py.detach(|| sensor.celsius_series(&counts)).into_pyarray(py))
}

/// a_corr = coefficient·(T − reference)·a + a, in place, for a C-contiguous N×K float64 array
/// and N temperatures.
#[pyfunction]
pub(crate) fn compensate_linear<'py>(
    py: Python<'py>,
    mut values: PyReadwriteArray2<'py, f64>,
    temperature: PyReadonlyArray1<'py, f64>,
    coefficient: f64,
    reference: f64,
) -> PyResult<()> {
    let [n, k] = [values.shape()[0], values.shape()[1]];
    if temperature.len() != n {
        return Err(PyValueError::new_err(format!(
            "temperature has {} samples but values have {n} rows",
            temperature.len()
        )));
    }
    if k == 0 {
        return Err(PyValueError::new_err("values have no columns"));
    }
    let v = values.as_slice_mut().map_err(|_| PyValueError::new_err("values must be C-contiguous"))?;
    let t = temperature.as_slice().map_err(|_| PyValueError::new_err("temperature must be contiguous"))?;
    py.detach(|| temperature::compensate_linear(v, k, t, coefficient, reference));
    Ok(())
}

/// One three-axis sensor's counts (columns of the N×K uint16 `counts`, 0-based) to values:
/// temperature compensation with the raw counts of `temperature_column`, zero subtraction, the
/// optional 3×3 `matrix`, then `scale` (sign × unit per count). Returns N×3 float64.
#[pyfunction]
#[pyo3(signature = (counts, columns, zero, scale, matrix=None, temperature_column=None, coefficient=0.0, reference=0.0))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn convert_triad<'py>(
    py: Python<'py>,
    counts: PyReadonlyArray2<'py, u16>,
    columns: Vec<usize>,
    zero: Vec<f64>,
    scale: Vec<f64>,
    matrix: Option<PyReadonlyArray2<'py, f64>>,
    temperature_column: Option<usize>,
    coefficient: f64,
    reference: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let [n, k] = [counts.shape()[0], counts.shape()[1]];
    if columns.len() != 3 {
        return Err(PyValueError::new_err(format!("columns must have 3 elements, got {}", columns.len())));
    }
    if columns.iter().chain(temperature_column.iter()).any(|&c| c >= k) {
        return Err(PyValueError::new_err(format!("columns must be < {k} (0-based)")));
    }
    let m = match &matrix {
        Some(m) if m.shape() != [3, 3] => return Err(PyValueError::new_err("matrix must be 3x3")),
        Some(m) => {
            let a = m.as_array();
            Some([
                [a[[0, 0]], a[[0, 1]], a[[0, 2]]],
                [a[[1, 0]], a[[1, 1]], a[[1, 2]]],
                [a[[2, 0]], a[[2, 1]], a[[2, 2]]],
            ])
        }
        None => None,
    };
    let conv = triad::TriadConversion {
        columns: [columns[0], columns[1], columns[2]],
        zero: vec_n::<3>(&zero, "zero")?,
        matrix: m,
        scale: vec_n::<3>(&scale, "scale")?,
        temperature: temperature_column.map(|c| (c, coefficient, reference)),
    };
    let c = contiguous(&counts, "counts")?;
    let out = py.detach(|| triad::convert_triad(c, k, &conv));
    PyArray1::from_vec(py, out).reshape([n, 3])
}

/// Mean of each block of `block` rows; a final partial block is the mean of its rows.
#[pyfunction]
pub(crate) fn block_average<'py>(
    py: Python<'py>,
    values: PyReadonlyArray2<'py, f64>,
    block: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let [n, k] = [values.shape()[0], values.shape()[1]];
    if block == 0 {
        return Err(PyValueError::new_err("block size must be at least 1 sample"));
    }
    if k == 0 {
        return Err(PyValueError::new_err("values have no columns"));
    }
    let v: Vec<f64> = values.as_array().iter().copied().collect();
    let m = py.detach(|| blocks::block_average(&v, k, block));
    PyArray1::from_vec(py, m).reshape([n.div_ceil(block), k])
}
