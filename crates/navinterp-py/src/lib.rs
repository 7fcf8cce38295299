//! Thin PyO3 binding of navinterp-core. Arrays cross as NumPy arrays; every hot loop runs in the
//! core with the GIL released. Input checks that the core expresses as asserts are made here first,
//! so that bad input raises `ValueError` instead of a panic.

mod filter;

use std::path::PathBuf;

use navinterp_core::attitude::filter as att_filter;
use navinterp_core::attitude::realtime as att_realtime;
use navinterp_core::attitude::smoother as att_smoother;
use navinterp_core::corrections::gyro_rate::GyroRate;
use navinterp_core::corrections::{block_average as blocks, counts as triad, temperature};
use navinterp_core::estimate::{attitude_errors, double_integration};
use navinterp_core::nav::quaternion::Quaternion;
use navinterp_core::nav::rotation;
use navinterp_core::nav::strapdown::{NavState, Strapdown};
use navinterp_core::readers::board_log::{self, BadLine, Edge, Mode, ParseError, ParseOptions};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
    PyReadwriteArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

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

/// a_corr = coefficient·(T − reference)·a + a, in place, for a C-contiguous N×K float64 array
/// and N temperatures.
#[pyfunction]
fn compensate_linear<'py>(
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
fn convert_triad<'py>(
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

fn rows3(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<[f64; 3]>> {
    if a.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!("{what} must have shape (N, 3), got {:?}", a.shape())));
    }
    Ok(a.as_array().rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect())
}

pub(crate) fn vec_n<const K: usize>(a: &[f64], what: &str) -> PyResult<[f64; K]> {
    a.try_into().map_err(|_| PyValueError::new_err(format!("{what} must have {K} elements, got {}", a.len())))
}

/// Three 2-D arrays: the strapdown's attitude (N×4), velocity and position (N×3); the model
/// path's position, velocity and position σ (N×3).
type Trajectory<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// Strapdown integration (RK4, quintic midpoint interpolation) of body-frame angular rate
/// `gyro` (N×3, rad/s) and specific force `accel` (N×3, m/s²) sampled at `t` (N, s), from the
/// initial attitude `q0` (w, x, y, z; body → ENU), velocity `v0` (m/s) and position `p0` (m).
/// Returns (q N×4, v N×3, p N×3) in ENU.
#[pyfunction]
#[pyo3(signature = (t, gyro, accel, q0, v0, p0, gravity=vec![0.0, 0.0, -9.80665], window=6))]
#[allow(clippy::too_many_arguments)]
fn strapdown<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    gyro: PyReadonlyArray2<'py, f64>,
    accel: PyReadonlyArray2<'py, f64>,
    q0: Vec<f64>,
    v0: Vec<f64>,
    p0: Vec<f64>,
    gravity: Vec<f64>,
    window: usize,
) -> PyResult<Trajectory<'py>> {
    let tv = t.as_array().to_vec();
    let g = rows3(&gyro, "gyro")?;
    let a = rows3(&accel, "accel")?;
    let q = vec_n::<4>(&q0, "q0")?;
    let initial =
        NavState { q: Quaternion::new(q[0], q[1], q[2], q[3]), v: vec_n::<3>(&v0, "v0")?, p: vec_n::<3>(&p0, "p0")? };
    if initial.v.iter().chain(initial.p.iter()).any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err("v0 and p0 must be finite"));
    }
    let integrator = Strapdown { gravity: vec_n::<3>(&gravity, "gravity")?, window };
    let states =
        py.detach(|| integrator.integrate(&tv, &g, &a, initial)).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let n = states.len();
    let mut qs = Vec::with_capacity(4 * n);
    let mut vs = Vec::with_capacity(3 * n);
    let mut ps = Vec::with_capacity(3 * n);
    for s in &states {
        qs.extend_from_slice(&[s.q.w, s.q.x, s.q.y, s.q.z]);
        vs.extend_from_slice(&s.v);
        ps.extend_from_slice(&s.p);
    }
    Ok((
        PyArray1::from_vec(py, qs).reshape([n, 4])?,
        PyArray1::from_vec(py, vs).reshape([n, 3])?,
        PyArray1::from_vec(py, ps).reshape([n, 3])?,
    ))
}

type AttitudeAlone<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray3<f64>>);

/// The attitude alone from body angular rate `gyro` (N×3, rad/s) from `q0` (w, x, y, z; body → ENU),
/// the quaternion part of `strapdown`: (q N×4, rotation matrices N×3×3 body → ENU). `midpoints`
/// ((N−1)×3): the rates at the interval midpoints, if had already (`midpoint_values`). A gyro
/// calibration, if given, is applied to the samples and midpoints first: ω = (I − M)(ω_m − b(t)),
/// b linear between `offset_knots` (K, s) with values `offsets` (K×3, rad/s), M `misalignment` (3×3).
#[pyfunction]
#[pyo3(signature = (t, gyro, q0, window=6, midpoints=None, offset_knots=None, offsets=None, misalignment=None))]
#[allow(clippy::too_many_arguments)] // the integration's inputs and the calibration's three parts
fn strapdown_attitude<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    gyro: PyReadonlyArray2<'py, f64>,
    q0: Vec<f64>,
    window: usize,
    midpoints: Option<PyReadonlyArray2<'py, f64>>,
    offset_knots: Option<PyReadonlyArray1<'py, f64>>,
    offsets: Option<PyReadonlyArray2<'py, f64>>,
    misalignment: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<AttitudeAlone<'py>> {
    if gyro.shape()[1] != 3 || midpoints.as_ref().is_some_and(|m| m.shape()[1] != 3) {
        return Err(PyValueError::new_err("gyro and midpoints must be (N, 3) and (N - 1, 3)"));
    }
    let tv = contiguous(&t, "t")?;
    let (g, _) = contiguous(&gyro, "gyro")?.as_chunks::<3>();
    let q = vec_n::<4>(&q0, "q0")?;
    let q0 = Quaternion::new(q[0], q[1], q[2], q[3]);
    let integrator = Strapdown { window, ..Strapdown::default() };
    let calibration = gyro_rate(offset_knots.as_ref(), offsets.as_ref(), misalignment.as_ref())?;
    let mid = match &midpoints {
        Some(m) => Some(contiguous(m, "midpoints")?.as_chunks::<3>().0),
        None => None,
    };
    let qs = py
        .detach(|| {
            let computed;
            let mid = match mid {
                Some(m) => m,
                None => {
                    computed = integrator.midpoints(tv, g)?;
                    &computed
                }
            };
            match &calibration {
                Some(c) => integrator.integrate_attitude_corrected(tv, g, mid, q0, c),
                None => integrator.integrate_attitude_with(tv, g, mid, q0),
            }
        })
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let n = qs.len();
    let mut flat = Vec::with_capacity(4 * n);
    let mut matrices = Vec::with_capacity(9 * n);
    for q in &qs {
        flat.extend_from_slice(&[q.w, q.x, q.y, q.z]);
        matrices.extend(q.to_matrix().as_flattened());
    }
    Ok((PyArray1::from_vec(py, flat).reshape([n, 4])?, PyArray1::from_vec(py, matrices).reshape([n, 3, 3])?))
}

/// The gyro calibration of `strapdown_attitude`, checked; None when none of its parts is given
/// (a part left out: no offset, or M = 0).
fn gyro_rate(
    knots: Option<&PyReadonlyArray1<'_, f64>>,
    offsets: Option<&PyReadonlyArray2<'_, f64>>,
    misalignment: Option<&PyReadonlyArray2<'_, f64>>,
) -> PyResult<Option<GyroRate>> {
    if knots.is_none() && offsets.is_none() && misalignment.is_none() {
        return Ok(None);
    }
    let (knots, offsets) = match (knots, offsets) {
        (Some(k), Some(o)) => {
            if o.shape()[1] != 3 {
                return Err(PyValueError::new_err("offsets must be (K, 3): one offset (rad/s) per knot"));
            }
            (contiguous(k, "offset_knots")?.to_vec(), contiguous(o, "offsets")?.as_chunks::<3>().0.to_vec())
        }
        (None, None) => (vec![0.0], vec![[0.0; 3]]),
        _ => return Err(PyValueError::new_err("offset_knots and offsets go together")),
    };
    let m = match misalignment {
        Some(m) if m.shape() == [3, 3] => {
            let (rows, _) = contiguous(m, "misalignment")?.as_chunks::<3>();
            [rows[0], rows[1], rows[2]]
        }
        Some(_) => return Err(PyValueError::new_err("misalignment must be 3×3")),
        None => [[0.0; 3]; 3],
    };
    GyroRate::new(knots, offsets, m).map(Some).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// A gyro calibration applied to the samples (rad/s): (I − M)(ω_m − b(t)), b linear between
/// `offset_knots` (K, s) with values `offsets` (K×3, rad/s), M `misalignment` (3×3, none: 0).
#[pyfunction]
#[pyo3(signature = (t, gyro, offset_knots, offsets, misalignment=None))]
fn gyro_rate_corrected<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    gyro: PyReadonlyArray2<'py, f64>,
    offset_knots: PyReadonlyArray1<'py, f64>,
    offsets: PyReadonlyArray2<'py, f64>,
    misalignment: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if gyro.shape()[1] != 3 {
        return Err(PyValueError::new_err("gyro must be (N, 3)"));
    }
    let tv = contiguous(&t, "t")?;
    let (g, _) = contiguous(&gyro, "gyro")?.as_chunks::<3>();
    let calibration = gyro_rate(Some(&offset_knots), Some(&offsets), misalignment.as_ref())?
        .ok_or_else(|| PyValueError::new_err("no gyro calibration"))?;
    let out = py.detach(|| calibration.apply_all(tv, g)).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let n = out.len();
    PyArray1::from_vec(py, out.into_flattened()).reshape([n, 3])
}

/// C_k·v_k for rotation matrices `rotation` (N×3×3) and vectors `v` (N×3).
#[pyfunction]
fn rotate_vectors<'py>(
    py: Python<'py>,
    rotation: PyReadonlyArray3<'py, f64>,
    v: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if rotation.shape()[1..] != [3, 3] || v.shape()[1] != 3 {
        return Err(PyValueError::new_err("rotation must be (N, 3, 3) and v (N, 3)"));
    }
    let c = contiguous(&rotation, "rotation")?;
    let (x, _) = contiguous(&v, "v")?.as_chunks::<3>();
    let out = py.detach(|| rotation::rotate_each(c, x)).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let n = out.len();
    PyArray1::from_vec(py, out.into_flattened()).reshape([n, 3])
}

/// The values of `x` (N×3) at the midpoints of the sample intervals ((N−1)×3), by the Lagrange
/// interpolation through `window` samples that the strapdown integration uses.
#[pyfunction]
#[pyo3(signature = (t, x, window=6))]
fn midpoint_values<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    x: PyReadonlyArray2<'py, f64>,
    window: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if x.shape()[1] != 3 {
        return Err(PyValueError::new_err("x must be (N, 3)"));
    }
    let tv = contiguous(&t, "t")?;
    let (xv, _) = contiguous(&x, "x")?.as_chunks::<3>();
    let integrator = Strapdown { window, ..Strapdown::default() };
    let mid = py.detach(|| integrator.midpoints(tv, xv)).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let n = mid.len();
    PyArray1::from_vec(py, mid.into_flattened()).reshape([n, 3])
}

fn contiguous<'a, T: numpy::Element, D: numpy::ndarray::Dimension>(
    a: &'a numpy::PyReadonlyArray<'_, T, D>,
    what: &str,
) -> PyResult<&'a [T]> {
    a.as_slice().map_err(|_| PyValueError::new_err(format!("{what} must be a C-contiguous array")))
}

fn model_inputs<'a>(
    t: &'a PyReadonlyArray1<'_, f64>,
    accel: &'a PyReadonlyArray2<'_, f64>,
    attitude: &'a Option<PyReadonlyArray2<'_, f64>>,
) -> PyResult<double_integration::Inputs<'a>> {
    if accel.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!("accel must have shape (N, 3), got {:?}", accel.shape())));
    }
    let attitude = match attitude {
        Some(q) if q.shape()[1] != 4 => {
            return Err(PyValueError::new_err(format!("attitude must have shape (N, 4), got {:?}", q.shape())))
        }
        Some(q) => Some(contiguous(q, "attitude")?),
        None => None,
    };
    Ok(double_integration::Inputs { t: contiguous(t, "t")?, accel: contiguous(accel, "accel")?, attitude })
}

/// Design rows of the linear double-integration model at sorted times `eval` (s): returns
/// (P, V, tau) with P, V of shape (M, 3, 12) — position (m) and velocity (m/s) per unknown
/// [σ (3), c (3), s0 (3), v0 (3)] — and tau = eval − t[0]. `accel` is the centered specific force
/// (N×3, m/s², body); `attitude` (N×4, w x y z, body → ENU) or None for a parallel board.
#[pyfunction]
#[pyo3(signature = (t, accel, attitude, eval))]
fn double_integration_rows<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    accel: PyReadonlyArray2<'py, f64>,
    attitude: Option<PyReadonlyArray2<'py, f64>>,
    eval: PyReadonlyArray1<'py, f64>,
) -> PyResult<DesignRows<'py>> {
    let inputs = model_inputs(&t, &accel, &attitude)?;
    let e = contiguous(&eval, "eval")?;
    let rows =
        py.detach(|| double_integration::rows_at(&inputs, e)).map_err(|err| PyValueError::new_err(err.to_string()))?;
    let m = rows.len();
    let np = double_integration::N_PARAMS;
    let mut p = Vec::with_capacity(m * 3 * np);
    let mut v = Vec::with_capacity(m * 3 * np);
    let mut tau = Vec::with_capacity(m);
    for r in &rows {
        r.position.iter().for_each(|row| p.extend_from_slice(row));
        r.velocity.iter().for_each(|row| v.extend_from_slice(row));
        tau.push(r.tau);
    }
    Ok((
        PyArray1::from_vec(py, p).reshape([m, 3, np])?,
        PyArray1::from_vec(py, v).reshape([m, 3, np])?,
        PyArray1::from_vec(py, tau),
    ))
}

/// (position, velocity, ψ) columns of the attitude errors.
type ErrorColumns<'py> = (Bound<'py, PyArray3<f64>>, Bound<'py, PyArray3<f64>>, Bound<'py, PyArray3<f64>>);

/// Columns of small attitude errors (see `navinterp.estimate.attitude_errors`): per unknown, its
/// position and velocity effect at sorted `times` ((M, 3, P) each) and its ψ at sorted sample
/// indices `samples` ((K, 3, P); with `directions` (K, 3), ψ along each: (K, 1, P)). `rotation`
/// (N, 3, 3) body → navigation, `force` (N, 3) navigation frame (m/s²), `rate` (N, 3) body (rad/s). Each unknown is (kind, axis, rate_axis, start, end):
/// kind 0 initial error about navigation `axis`, 1 gyro offset on body `axis`, 2 its sensitivity to
/// the rate about `rate_axis`, 3 an offset change ramping from `start` to `end` (s).
#[pyfunction]
#[pyo3(signature = (t, rotation, force, rate, bases, times, samples, directions=None))]
#[allow(clippy::too_many_arguments)]
fn attitude_error_columns<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    rotation: PyReadonlyArray3<'py, f64>,
    force: PyReadonlyArray2<'py, f64>,
    rate: PyReadonlyArray2<'py, f64>,
    bases: Vec<(u8, usize, usize, f64, f64)>,
    times: PyReadonlyArray1<'py, f64>,
    samples: Vec<usize>,
    directions: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<ErrorColumns<'py>> {
    if rotation.shape()[1..] != [3, 3] || force.shape()[1] != 3 || rate.shape()[1] != 3 {
        return Err(PyValueError::new_err("rotation must be (N, 3, 3), force and rate (N, 3)"));
    }
    let bases = bases
        .into_iter()
        .map(|(kind, axis, rate_axis, start, end)| match kind {
            0 => Ok(attitude_errors::Basis::Initial { axis }),
            1 => Ok(attitude_errors::Basis::Offset { axis }),
            2 => Ok(attitude_errors::Basis::Rate { axis, rate_axis }),
            3 => Ok(attitude_errors::Basis::Ramp { axis, start, end }),
            _ => Err(PyValueError::new_err(format!("unknown attitude-error kind {kind}"))),
        })
        .collect::<PyResult<Vec<_>>>()?;
    let inputs = attitude_errors::Inputs {
        t: contiguous(&t, "t")?,
        rotation: contiguous(&rotation, "rotation")?,
        force: contiguous(&force, "force")?,
        rate: contiguous(&rate, "rate")?,
    };
    let q = contiguous(&times, "times")?;
    let along = match &directions {
        Some(d) if d.shape()[1] == 3 => Some(contiguous(d, "directions")?.as_chunks::<3>().0),
        Some(_) => return Err(PyValueError::new_err("directions must be (K, 3): one per sample index")),
        None => None,
    };
    let out =
        py.detach(|| attitude_errors::columns(&inputs, &bases, q, &samples, along)).map_err(PyValueError::new_err)?;
    let p = bases.len();
    let width = if along.is_some() { 1 } else { 3 };
    Ok((
        PyArray1::from_vec(py, out.position).reshape([q.len(), 3, p])?,
        PyArray1::from_vec(py, out.velocity).reshape([q.len(), 3, p])?,
        PyArray1::from_vec(py, out.psi).reshape([samples.len(), width, p])?,
    ))
}

/// The path of the linear double-integration model for unknowns `x` (12) at every sample:
/// (position 3×N m, velocity 3×N m/s, position σ N×3 m from `covariance` (12×12), NaN without it;
/// axis-major: each axis contiguous; propagated every `sigma_stride` samples and interpolated
/// between, plus the white-noise term
/// density²·τ³/3 of `noise_density` ((m/s²)/√Hz) with τ the time to the nearest of `noise_fix_times`).
#[pyfunction]
#[pyo3(signature = (t, accel, attitude, x, covariance=None, gravity=vec![0.0, 0.0, -9.80665], sigma_stride=1,
    noise_fix_times=None, noise_density=0.0))]
#[allow(clippy::too_many_arguments)]
fn double_integration_path<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    accel: PyReadonlyArray2<'py, f64>,
    attitude: Option<PyReadonlyArray2<'py, f64>>,
    x: Vec<f64>,
    covariance: Option<PyReadonlyArray2<'py, f64>>,
    gravity: Vec<f64>,
    sigma_stride: usize,
    noise_fix_times: Option<PyReadonlyArray1<'py, f64>>,
    noise_density: f64,
) -> PyResult<Trajectory<'py>> {
    let inputs = model_inputs(&t, &accel, &attitude)?;
    let x = vec_n::<{ double_integration::N_PARAMS }>(&x, "x")?;
    let g = vec_n::<3>(&gravity, "gravity")?;
    let cov = match &covariance {
        Some(c) => Some(contiguous(c, "covariance")?),
        None => None,
    };
    let noise = match &noise_fix_times {
        Some(ft) => {
            let fix_times = contiguous(ft, "noise_fix_times")?;
            let sorted = fix_times.iter().all(|v| v.is_finite()) && fix_times.windows(2).all(|w| w[1] >= w[0]);
            if !(sorted && noise_density.is_finite() && noise_density >= 0.0) {
                return Err(PyValueError::new_err("noise_fix_times must be sorted and noise_density finite, >= 0"));
            }
            Some(double_integration::Noise { fix_times, density: noise_density })
        }
        None => None,
    };
    let path = py
        .detach(|| double_integration::path(&inputs, &x, cov, g, sigma_stride, noise.as_ref()))
        .map_err(|err| PyValueError::new_err(err.to_string()))?;
    let n = inputs.t.len();
    // axis-major from the core: (3, N) here, (N, 3) column-contiguous views in Python
    Ok((
        PyArray1::from_vec(py, path.position).reshape([3, n])?,
        PyArray1::from_vec(py, path.velocity).reshape([3, n])?,
        PyArray1::from_vec(py, path.position_sigma).reshape([3, n])?,
    ))
}

/// Design rows (M×3×12 position, M×3×12 velocity) and τ (M).
type DesignRows<'py> = (Bound<'py, PyArray3<f64>>, Bound<'py, PyArray3<f64>>, Bound<'py, PyArray1<f64>>);

/// The attitude filter's per-sample inputs and start, converted once for both filter bindings.
struct FilterArrays {
    t: Vec<f64>,
    gyro: Vec<[f64; 3]>,
    accel: Vec<[f64; 3]>,
    mag: Option<Vec<[f64; 3]>>,
    mag_weight: Option<Vec<f64>>,
    q0: Quaternion,
    b0: [f64; 3],
}

impl FilterArrays {
    fn new(
        t: &PyReadonlyArray1<'_, f64>,
        gyro: &PyReadonlyArray2<'_, f64>,
        accel: &PyReadonlyArray2<'_, f64>,
        mag: &Option<PyReadonlyArray2<'_, f64>>,
        mag_weight: &Option<PyReadonlyArray1<'_, f64>>,
        q0: &[f64],
        b0: &[f64],
    ) -> PyResult<Self> {
        let q = vec_n::<4>(q0, "q0")?;
        Ok(FilterArrays {
            t: t.as_array().to_vec(),
            gyro: rows3(gyro, "gyro")?,
            accel: rows3(accel, "accel")?,
            mag: match mag {
                Some(m) => Some(rows3(m, "mag")?),
                None => None,
            },
            mag_weight: mag_weight.as_ref().map(|w| w.as_array().to_vec()),
            q0: Quaternion::new(q[0], q[1], q[2], q[3]),
            b0: vec_n::<3>(b0, "b0")?,
        })
    }

    fn inputs(&self) -> att_filter::Inputs<'_> {
        att_filter::Inputs {
            t: &self.t,
            gyro: &self.gyro,
            accel: &self.accel,
            mag: self.mag.as_deref(),
            mag_weight: self.mag_weight.as_deref(),
        }
    }
}

/// Attitude (N×4), gyro offset (N×3) and accelerometer weight (N) of the attitude filter.
type AttitudeOut<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// The gyro-aided attitude filter (explicit complementary filter with gyro-offset estimation,
/// heading-only magnetometer correction; see `navinterp_core::attitude::filter`). `t` (N, s),
/// `gyro` (N×3, rad/s, body), `accel` (N×3, m/s², body), `mag` (N×3, body, any unit) or None,
/// `mag_weight` (N, 0..1) or None, `q0` (w, x, y, z; body → ENU), `b0` (rad/s). Gains in 1/s
/// (kp_*) and 1/s² (ki_*), `acc_tolerance` and `gravity` in m/s², `declination` in rad east of
/// north, `bias_limit` in rad/s. Returns (q N×4 body → ENU, bias N×3 rad/s, acc_weight N).
#[pyfunction]
#[pyo3(signature = (t, gyro, accel, mag, mag_weight, q0, b0, kp_acc=0.1, kp_mag=0.1, ki_acc=0.002, ki_mag=0.002,
    acc_tolerance=2.0, gravity=9.80665, declination=0.0, bias_limit=0.2, min_horizontal=0.05))]
#[allow(clippy::too_many_arguments)]
fn attitude_filter<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    gyro: PyReadonlyArray2<'py, f64>,
    accel: PyReadonlyArray2<'py, f64>,
    mag: Option<PyReadonlyArray2<'py, f64>>,
    mag_weight: Option<PyReadonlyArray1<'py, f64>>,
    q0: Vec<f64>,
    b0: Vec<f64>,
    kp_acc: f64,
    kp_mag: f64,
    ki_acc: f64,
    ki_mag: f64,
    acc_tolerance: f64,
    gravity: f64,
    declination: f64,
    bias_limit: f64,
    min_horizontal: f64,
) -> PyResult<AttitudeOut<'py>> {
    let arrays = FilterArrays::new(&t, &gyro, &accel, &mag, &mag_weight, &q0, &b0)?;
    let options = att_filter::FilterOptions {
        kp_acc,
        kp_mag,
        ki_acc,
        ki_mag,
        gravity,
        acc_tolerance,
        declination,
        bias_limit,
        min_horizontal,
    };
    let out = py
        .detach(|| att_filter::run(&arrays.inputs(), arrays.q0, arrays.b0, &options))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let n = out.q.len();
    let qs: Vec<f64> = out.q.iter().flat_map(|q| [q.w, q.x, q.y, q.z]).collect();
    let bs: Vec<f64> = out.bias.iter().flat_map(|b| *b).collect();
    Ok((
        PyArray1::from_vec(py, qs).reshape([n, 4])?,
        PyArray1::from_vec(py, bs).reshape([n, 3])?,
        PyArray1::from_vec(py, out.acc_weight),
    ))
}

/// Attitude (N×4), gyro offset (N×3), accelerometer and magnetometer weights (N), rest flags (N).
type RealtimeOut<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
);

/// The real-time (causal) attitude filter (see `navinterp_core::attitude::realtime`): inputs as
/// `attitude_filter`; time constants in s, `acc_tolerance`/`rest_acc` in m/s², `rest_gyro` and
/// `bias_limit` in rad/s, `mag_dip_tol`, `mag_new_min_turn` and `declination` in rad,
/// `mag_norm_tol` relative. Returns (q N×4 body → ENU, bias N×3 rad/s, acc_weight N,
/// mag_weight N, rest N bool).
#[pyfunction]
#[pyo3(signature = (t, gyro, accel, mag, mag_weight, q0, b0, tau_acc=3.0, tau_mag=20.0, tau_bias=100.0,
    gravity=9.80665, acc_tolerance=1.0, declination=0.0, bias_limit=0.2,
    rest_gyro=0.03490658503988659, rest_acc=0.5, rest_time=1.5, mag_norm_tol=0.1,
    mag_dip_tol=0.17453292519943295, tau_mag_ref=20.0, mag_new_time=20.0, mag_new_min_turn=1.0,
    min_horizontal=0.05))]
#[allow(clippy::too_many_arguments)]
fn attitude_realtime<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    gyro: PyReadonlyArray2<'py, f64>,
    accel: PyReadonlyArray2<'py, f64>,
    mag: Option<PyReadonlyArray2<'py, f64>>,
    mag_weight: Option<PyReadonlyArray1<'py, f64>>,
    q0: Vec<f64>,
    b0: Vec<f64>,
    tau_acc: f64,
    tau_mag: f64,
    tau_bias: f64,
    gravity: f64,
    acc_tolerance: f64,
    declination: f64,
    bias_limit: f64,
    rest_gyro: f64,
    rest_acc: f64,
    rest_time: f64,
    mag_norm_tol: f64,
    mag_dip_tol: f64,
    tau_mag_ref: f64,
    mag_new_time: f64,
    mag_new_min_turn: f64,
    min_horizontal: f64,
) -> PyResult<RealtimeOut<'py>> {
    let arrays = FilterArrays::new(&t, &gyro, &accel, &mag, &mag_weight, &q0, &b0)?;
    let options = att_realtime::RealtimeOptions {
        tau_acc,
        tau_mag,
        tau_bias,
        gravity,
        acc_tolerance,
        declination,
        bias_limit,
        rest_gyro,
        rest_acc,
        rest_time,
        mag_norm_tol,
        mag_dip_tol,
        tau_mag_ref,
        mag_new_time,
        mag_new_min_turn,
        min_horizontal,
    };
    let out = py
        .detach(|| att_realtime::run(&arrays.inputs(), arrays.q0, arrays.b0, &options))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let n = out.q.len();
    let qs: Vec<f64> = out.q.iter().flat_map(|q| [q.w, q.x, q.y, q.z]).collect();
    let bs: Vec<f64> = out.bias.iter().flat_map(|b| *b).collect();
    Ok((
        PyArray1::from_vec(py, qs).reshape([n, 4])?,
        PyArray1::from_vec(py, bs).reshape([n, 3])?,
        PyArray1::from_vec(py, out.acc_weight),
        PyArray1::from_vec(py, out.mag_weight),
        PyArray1::from_vec(py, out.rest),
    ))
}

/// Two boolean arrays (N): acc_still, still.
type StillMasks<'py> = (Bound<'py, PyArray1<bool>>, Bound<'py, PyArray1<bool>>);

/// Still-period flags: (acc_still N bool, still N bool) — the std of |a| (m/s²) and the root of
/// the summed per-axis rate variances (rad/s) over a centred `window` (s) below the limits.
#[pyfunction]
#[pyo3(signature = (t, gyro, accel, window=0.5, acc_std_max=0.1, gyro_std_max=0.04))]
fn still_masks<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    gyro: PyReadonlyArray2<'py, f64>,
    accel: PyReadonlyArray2<'py, f64>,
    window: f64,
    acc_std_max: f64,
    gyro_std_max: f64,
) -> PyResult<StillMasks<'py>> {
    let tv = t.as_array().to_vec();
    let g = rows3(&gyro, "gyro")?;
    let a = rows3(&accel, "accel")?;
    let m = py
        .detach(|| att_smoother::still_masks(&tv, &g, &a, window, acc_std_max, gyro_std_max))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((PyArray1::from_vec(py, m.acc_still), PyArray1::from_vec(py, m.still)))
}

/// Forward–backward smoothed attitude (see `navinterp_core::attitude::smoother`). Arguments as
/// `attitude_filter`, plus `acc_still` (N bool, required), `bias` (N×3 rad/s known offsets, or
/// None), `kp_still` (1/s), `eps` (s). Returns (q, q_forward, q_backward N×4, bias_forward,
/// bias_backward N×3, weight_backward N).
#[pyfunction]
#[pyo3(signature = (t, gyro, accel, mag, mag_weight, acc_still, bias, q0, b0, kp_still=3.0, eps=0.5, kp_acc=0.0,
    kp_mag=0.1, ki_acc=0.0, ki_mag=0.0, acc_tolerance=2.0, gravity=9.80665, declination=0.0, bias_limit=0.2,
    min_horizontal=0.05))]
#[allow(clippy::too_many_arguments)]
fn attitude_smoother<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    gyro: PyReadonlyArray2<'py, f64>,
    accel: PyReadonlyArray2<'py, f64>,
    mag: Option<PyReadonlyArray2<'py, f64>>,
    mag_weight: Option<PyReadonlyArray1<'py, f64>>,
    acc_still: PyReadonlyArray1<'py, bool>,
    bias: Option<PyReadonlyArray2<'py, f64>>,
    q0: Vec<f64>,
    b0: Vec<f64>,
    kp_still: f64,
    eps: f64,
    kp_acc: f64,
    kp_mag: f64,
    ki_acc: f64,
    ki_mag: f64,
    acc_tolerance: f64,
    gravity: f64,
    declination: f64,
    bias_limit: f64,
    min_horizontal: f64,
) -> PyResult<Bound<'py, PyTuple>> {
    let arrays = FilterArrays::new(&t, &gyro, &accel, &mag, &mag_weight, &q0, &b0)?;
    let still = acc_still.as_array().to_vec();
    let bias = match &bias {
        Some(b) => Some(rows3(b, "bias")?),
        None => None,
    };
    let options = att_filter::FilterOptions {
        kp_acc,
        kp_mag,
        ki_acc,
        ki_mag,
        gravity,
        acc_tolerance,
        declination,
        bias_limit,
        min_horizontal,
    };
    let out = py
        .detach(|| {
            let aid = att_filter::Aiding { acc_still: Some(&still), kp_still, bias: bias.as_deref() };
            att_smoother::smooth(&arrays.inputs(), &aid, arrays.q0, arrays.b0, &options, eps)
        })
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let n = out.q.len();
    let quats = |qs: &[Quaternion]| -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v: Vec<f64> = qs.iter().flat_map(|q| [q.w, q.x, q.y, q.z]).collect();
        PyArray1::from_vec(py, v).reshape([n, 4])
    };
    let vecs = |bs: &[[f64; 3]]| -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v: Vec<f64> = bs.iter().flat_map(|b| *b).collect();
        PyArray1::from_vec(py, v).reshape([n, 3])
    };
    let items: Vec<Bound<'py, PyAny>> = vec![
        quats(&out.q)?.into_any(),
        quats(&out.forward.q)?.into_any(),
        quats(&out.backward.q)?.into_any(),
        vecs(&out.forward.bias)?.into_any(),
        vecs(&out.backward.bias)?.into_any(),
        PyArray1::from_vec(py, out.weight_backward).into_any(),
    ];
    PyTuple::new(py, items)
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
    m.add_function(wrap_pyfunction!(convert_triad, m)?)?;
    m.add_function(wrap_pyfunction!(strapdown, m)?)?;
    m.add_function(wrap_pyfunction!(double_integration_rows, m)?)?;
    m.add_function(wrap_pyfunction!(attitude_error_columns, m)?)?;
    m.add_function(wrap_pyfunction!(strapdown_attitude, m)?)?;
    m.add_function(wrap_pyfunction!(midpoint_values, m)?)?;
    m.add_function(wrap_pyfunction!(gyro_rate_corrected, m)?)?;
    m.add_function(wrap_pyfunction!(rotate_vectors, m)?)?;
    m.add_function(wrap_pyfunction!(double_integration_path, m)?)?;
    m.add_function(wrap_pyfunction!(attitude_filter, m)?)?;
    m.add_function(wrap_pyfunction!(attitude_realtime, m)?)?;
    m.add_function(wrap_pyfunction!(still_masks, m)?)?;
    m.add_function(wrap_pyfunction!(attitude_smoother, m)?)?;
    m.add_function(wrap_pyfunction!(filter::navigation_filter, m)?)?;
    Ok(())
}
