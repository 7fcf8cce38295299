//! The thesis board log parser: lines, bad lines and the board-log error.

use std::path::PathBuf;

use navinterp_core::readers::board_log::{self, BadLine, Edge, Mode, ParseError, ParseOptions};
use numpy::{PyArray1, PyArrayMethods};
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
pub(crate) fn parse_board_log<'py>(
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
