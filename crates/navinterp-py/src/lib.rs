//! Thin PyO3 binding of navinterp-core. Arrays cross as NumPy arrays; every hot loop runs in the
//! core with the GIL released. Input checks that the core expresses as asserts are made here first,
//! so that bad input raises `ValueError` instead of a panic.

use std::path::PathBuf;

use navinterp_core::corrections::{block_average as blocks, temperature};
use navinterp_core::readers::board_log::{self, BadLine, Edge, Mode, ParseError, ParseOptions};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

pyo3::create_exception!(_core, BoardLogError, PyValueError, "Malformed thesis board log.");

fn bad_line_tuple(py: Python<'_>, b: &BadLine) -> PyResult<Py<PyAny>> {
    let truncated = match b.truncated {
        Some(Edge::First) => Some("first"),
        Some(Edge::Last) => Some("last"),
        None => None,
    };
    Ok((b.line, b.reason.to_string(), truncated).into_pyobject(py)?.into_any().unbind())
}

fn bad_lines_list<'py>(py: Python<'py>, bad: &[BadLine]) -> PyResult<Bound<'py, PyList>> {
    let items = bad.iter().map(|b| bad_line_tuple(py, b)).collect::<PyResult<Vec<_>>>()?;
    PyList::new(py, items)
}

/// Parse a thesis board log. Returns a dict with `counts` (N×12 uint16, file column order),
/// `line_numbers` (N uint64, 1-based), `bad_lines` [(line, reason, truncated)], `n_bad_lines`,
/// `n_lines`, `n_bytes`, `saturated` (12 ints). Raises `BoardLogError(message, bad_lines)`.
#[pyfunction]
#[pyo3(signature = (path, skip=false, progress=None))]
fn parse_board_log<'py>(
    py: Python<'py>,
    path: PathBuf,
    skip: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let options = ParseOptions { mode: if skip { Mode::Skip } else { Mode::Strict } };
    let result = py.detach(|| {
        let mut report = |done: u64, total: u64| {
            if let Some(cb) = &progress {
                // A failing progress callback must not abort the parse.
                Python::attach(|py| {
                    if let Err(e) = cb.call1(py, (done, total)) {
                        e.print(py);
                    }
                });
            }
        };
        board_log::parse_file(&path, options, &mut report)
    });
    let log = match result {
        Ok(log) => log,
        Err(err @ ParseError::Io { .. }) => return Err(PyOSError::new_err(err.to_string())),
        Err(ref err @ (ParseError::BadLines { ref bad, .. } | ParseError::NoSamples { ref bad, .. })) => {
            let list = bad_lines_list(py, bad)?;
            return Err(BoardLogError::new_err((err.to_string(), list.unbind())));
        }
    };
    let n = log.n_samples();
    let out = PyDict::new(py);
    out.set_item("bad_lines", bad_lines_list(py, &log.bad_lines)?)?;
    out.set_item("n_bad_lines", log.n_bad_lines)?;
    out.set_item("n_lines", log.n_lines)?;
    out.set_item("n_bytes", log.n_bytes)?;
    out.set_item("saturated", log.saturated.to_vec())?;
    // from_vec hands the buffers to NumPy without copying
    out.set_item("counts", PyArray1::from_vec(py, log.counts).reshape([n, board_log::COLUMNS])?)?;
    out.set_item("line_numbers", PyArray1::from_vec(py, log.line_numbers))?;
    Ok(out)
}

/// AD22103 temperature in °C from ADC counts.
#[pyfunction]
fn ad22103_celsius<'py>(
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

/// a_corr = coefficient·(T − reference)·a + a for an N×K array and N temperatures.
#[pyfunction]
fn compensate_linear<'py>(
    py: Python<'py>,
    values: PyReadonlyArray2<'py, f64>,
    temperature: PyReadonlyArray1<'py, f64>,
    coefficient: f64,
    reference: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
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
    let mut v: Vec<f64> = values.as_array().iter().copied().collect();
    let t = temperature.as_array().to_vec();
    py.detach(|| temperature::compensate_linear(&mut v, k, &t, coefficient, reference));
    PyArray1::from_vec(py, v).reshape([n, k])
}

/// Mean of each block of `block` rows; a final partial block is the mean of its rows.
#[pyfunction]
fn block_average<'py>(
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

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("BoardLogError", m.py().get_type::<BoardLogError>())?;
    m.add("BOARD_LOG_COLUMNS", board_log::COLUMNS)?;
    m.add("ADC_MAX", board_log::ADC_MAX)?;
    m.add_function(wrap_pyfunction!(parse_board_log, m)?)?;
    m.add_function(wrap_pyfunction!(ad22103_celsius, m)?)?;
    m.add_function(wrap_pyfunction!(compensate_linear, m)?)?;
    m.add_function(wrap_pyfunction!(block_average, m)?)?;
    Ok(())
}
