//! The attitude bindings: the complementary filter and the real-time (causal) filter per sample,
//! the still masks, and the offline forward-backward smoother.

use navinterp_core::attitude::disturbance as att_disturbance;
use navinterp_core::attitude::filter as att_filter;
use navinterp_core::attitude::realtime as att_realtime;
use navinterp_core::attitude::rest as att_rest;
use navinterp_core::attitude::smoother as att_smoother;
use navinterp_core::nav::quaternion::Quaternion;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::borrow::Cow;

use crate::arrays::{contiguous, rows3, vec_n};

/// The attitude filter's per-sample inputs and start for the filter bindings: borrowed from numpy
/// where the arrays are C-contiguous (the Python package passes them so), copied otherwise.
struct FilterArrays<'a> {
    t: Cow<'a, [f64]>,
    gyro: Cow<'a, [[f64; 3]]>,
    accel: Cow<'a, [[f64; 3]]>,
    mag: Option<Cow<'a, [[f64; 3]]>>,
    mag_weight: Option<Cow<'a, [f64]>>,
    q0: Quaternion,
    b0: [f64; 3],
}

/// An (N, 3) array as rows of three: borrowed when C-contiguous, else copied.
fn rows3_cow<'a>(a: &'a PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Cow<'a, [[f64; 3]]>> {
    if a.is_c_contiguous() {
        Ok(Cow::Borrowed(rows3_borrowed(a, what)?))
    } else {
        Ok(Cow::Owned(rows3(a, what)?))
    }
}

/// A 1-D array: borrowed when contiguous, else copied.
fn slice_cow<'a, T: numpy::Element + Clone>(a: &'a PyReadonlyArray1<'_, T>) -> Cow<'a, [T]> {
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().to_vec()),
    }
}

impl<'a> FilterArrays<'a> {
    fn new(
        t: &'a PyReadonlyArray1<'_, f64>,
        gyro: &'a PyReadonlyArray2<'_, f64>,
        accel: &'a PyReadonlyArray2<'_, f64>,
        mag: &'a Option<PyReadonlyArray2<'_, f64>>,
        mag_weight: &'a Option<PyReadonlyArray1<'_, f64>>,
        q0: &[f64],
        b0: &[f64],
    ) -> PyResult<Self> {
        let q = vec_n::<4>(q0, "q0")?;
        Ok(FilterArrays {
            t: slice_cow(t),
            gyro: rows3_cow(gyro, "gyro")?,
            accel: rows3_cow(accel, "accel")?,
            mag: match mag {
                Some(m) => Some(rows3_cow(m, "mag")?),
                None => None,
            },
            mag_weight: mag_weight.as_ref().map(slice_cow),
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

/// An (N, 3) C-contiguous array borrowed as N rows of three (no copy), or a ValueError naming `what`.
fn rows3_borrowed<'a>(a: &'a PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<&'a [[f64; 3]]> {
    if a.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!("{what} must have shape (N, 3), got {:?}", a.shape())));
    }
    let (rows, rest) = contiguous(a, what)?.as_chunks::<3>();
    debug_assert!(rest.is_empty());
    Ok(rows)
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
pub(crate) fn attitude_filter<'py>(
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
    Ok((
        PyArray1::from_vec(py, qs).reshape([n, 4])?,
        PyArray1::from_vec(py, out.bias.into_flattened()).reshape([n, 3])?,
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
pub(crate) fn attitude_realtime<'py>(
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
    // the inputs borrowed from numpy and the outputs handed over as they are: no copies
    let inputs = att_filter::Inputs {
        t: contiguous(&t, "t")?,
        gyro: rows3_borrowed(&gyro, "gyro")?,
        accel: rows3_borrowed(&accel, "accel")?,
        mag: match &mag {
            Some(m) => Some(rows3_borrowed(m, "mag")?),
            None => None,
        },
        mag_weight: match &mag_weight {
            Some(w) => Some(contiguous(w, "mag_weight")?),
            None => None,
        },
    };
    let q = vec_n::<4>(&q0, "q0")?;
    let (q0, b0) = (Quaternion::new(q[0], q[1], q[2], q[3]), vec_n::<3>(&b0, "b0")?);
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
    let out =
        py.detach(|| att_realtime::run(&inputs, q0, b0, &options)).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let n = out.q.len();
    Ok((
        PyArray1::from_vec(py, out.q.into_flattened()).reshape([n, 4])?,
        PyArray1::from_vec(py, out.bias.into_flattened()).reshape([n, 3])?,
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
pub(crate) fn still_masks<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    gyro: PyReadonlyArray2<'py, f64>,
    accel: PyReadonlyArray2<'py, f64>,
    window: f64,
    acc_std_max: f64,
    gyro_std_max: f64,
) -> PyResult<StillMasks<'py>> {
    // borrowed from numpy (copied only where not C-contiguous)
    let (tv, g, a) = (slice_cow(&t), rows3_cow(&gyro, "gyro")?, rows3_cow(&accel, "accel")?);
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
pub(crate) fn attitude_smoother<'py>(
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
    let still = slice_cow(&acc_still);
    let bias = match &bias {
        Some(b) => Some(rows3_cow(b, "bias")?),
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
    // offsets handed over as they are (rows of three are already the flat layout)
    let vecs = |bs: Vec<[f64; 3]>| -> PyResult<Bound<'py, PyArray2<f64>>> {
        PyArray1::from_vec(py, bs.into_flattened()).reshape([n, 3])
    };
    let items: Vec<Bound<'py, PyAny>> = vec![
        quats(&out.q)?.into_any(),
        quats(&out.forward.q)?.into_any(),
        quats(&out.backward.q)?.into_any(),
        vecs(out.forward.bias)?.into_any(),
        vecs(out.backward.bias)?.into_any(),
        PyArray1::from_vec(py, out.weight_backward).into_any(),
    ];
    PyTuple::new(py, items)
}

/// (mask N bool, reason N uint8, rate_deg_s N, norm N, dip_deg N, expected_norm, expected_dip_deg).
type DisturbanceOut<'py> = (
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<u8>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    f64,
    f64,
);

/// Magnetic disturbance detection over whole arrays (see `navinterp_core::attitude::disturbance`):
/// `t` (N, s), `mag` (N×3, body, any unit), `q_gyro` (N×4, w x y z, body → ENU, from a filter that
/// did not use the magnetometer); `expected_norm` / `expected_dip_deg` None: the medians.
#[pyfunction]
#[pyo3(signature = (t, mag, q_gyro, expected_norm=None, expected_dip_deg=None, window_s=1.0, rate_tol_deg_s=6.0,
    rate_rel_tol=0.1, norm_tol=0.05, dip_tol_deg=4.0, persist_s=0.5, margin_s=0.5))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn magnetic_disturbance<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    mag: PyReadonlyArray2<'py, f64>,
    q_gyro: PyReadonlyArray2<'py, f64>,
    expected_norm: Option<f64>,
    expected_dip_deg: Option<f64>,
    window_s: f64,
    rate_tol_deg_s: f64,
    rate_rel_tol: f64,
    norm_tol: f64,
    dip_tol_deg: f64,
    persist_s: f64,
    margin_s: f64,
) -> PyResult<DisturbanceOut<'py>> {
    if q_gyro.shape()[1] != 4 {
        return Err(PyValueError::new_err(format!("q_gyro must have shape (N, 4), got {:?}", q_gyro.shape())));
    }
    let (q, _) = contiguous(&q_gyro, "q_gyro")?.as_chunks::<4>();
    let (tv, m) = (contiguous(&t, "t")?, rows3_borrowed(&mag, "mag")?);
    let o = att_disturbance::DisturbanceOptions {
        expected_norm,
        expected_dip_deg,
        window_s,
        rate_tol_deg_s,
        rate_rel_tol,
        norm_tol,
        dip_tol_deg,
        persist_s,
        margin_s,
    };
    let d = py.detach(|| att_disturbance::detect(tv, m, q, &o)).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((
        PyArray1::from_vec(py, d.mask),
        PyArray1::from_vec(py, d.reason),
        PyArray1::from_vec(py, d.rate_deg_s),
        PyArray1::from_vec(py, d.norm),
        PyArray1::from_vec(py, d.dip_deg),
        d.expected_norm,
        d.expected_dip_deg,
    ))
}

/// The initial rest's sample count (see `navinterp_core::attitude::rest::rest_at_start`).
#[pyfunction]
#[pyo3(signature = (t, gyro, accel, window_s=0.25, gyro_std_max=0.03, accel_std_max=0.2, max_seconds=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn rest_at_start(
    py: Python<'_>,
    t: PyReadonlyArray1<'_, f64>,
    gyro: PyReadonlyArray2<'_, f64>,
    accel: PyReadonlyArray2<'_, f64>,
    window_s: f64,
    gyro_std_max: f64,
    accel_std_max: f64,
    max_seconds: Option<f64>,
) -> PyResult<usize> {
    let (tv, g, a) = (slice_cow(&t), rows3_cow(&gyro, "gyro")?, rows3_cow(&accel, "accel")?);
    py.detach(|| att_rest::rest_at_start(&tv, &g, &a, window_s, gyro_std_max, accel_std_max, max_seconds))
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The still segments' mid-times (K, s), tilt-corrected offsets (K×3, rad/s) and the offset
/// interpolated at every sample (N×3, rad/s; None without segments).
type Knots<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>, Option<Bound<'py, PyArray2<f64>>>);

/// The still segments' tilt-corrected offsets and their per-sample interpolation: (t_mid K,
/// offset K×3 rad/s, per-sample offset N×3 rad/s or None when there is no segment).
#[pyfunction]
#[pyo3(signature = (t, gyro, accel, still, min_still_s=0.3))]
pub(crate) fn still_offsets<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    gyro: PyReadonlyArray2<'py, f64>,
    accel: PyReadonlyArray2<'py, f64>,
    still: PyReadonlyArray1<'py, bool>,
    min_still_s: f64,
) -> PyResult<Knots<'py>> {
    let (tv, g, a, s) = (slice_cow(&t), rows3_cow(&gyro, "gyro")?, rows3_cow(&accel, "accel")?, slice_cow(&still));
    let (knots, per_sample) = py
        .detach(|| {
            att_rest::still_offsets(&tv, &g, &a, &s, min_still_s).map(|k| {
                let p = att_rest::interpolate_offsets(&tv, &k);
                (k, p)
            })
        })
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let k = knots.len();
    let tm: Vec<f64> = knots.iter().map(|x| x.0).collect();
    let off: Vec<f64> = knots.iter().flat_map(|x| x.1).collect();
    let n = tv.len();
    let per_sample = match per_sample {
        Some(p) => Some(PyArray1::from_vec(py, p.into_flattened()).reshape([n, 3])?),
        None => None,
    };
    Ok((PyArray1::from_vec(py, tm), PyArray1::from_vec(py, off).reshape([k, 3])?, per_sample))
}

/// The gyro offset of a still stretch (see `navinterp_core::attitude::rest::static_offset`):
/// (offset, standard error, per-axis std), each 3 values in rad/s; `accel` None: no tilt
/// correction.
#[pyfunction]
#[pyo3(signature = (t, gyro, accel=None))]
pub(crate) fn static_offset(
    py: Python<'_>,
    t: PyReadonlyArray1<'_, f64>,
    gyro: PyReadonlyArray2<'_, f64>,
    accel: Option<PyReadonlyArray2<'_, f64>>,
) -> PyResult<([f64; 3], [f64; 3], [f64; 3])> {
    let (tv, g) = (slice_cow(&t), rows3_cow(&gyro, "gyro")?);
    let a = match &accel {
        Some(a) => Some(rows3_cow(a, "accel")?),
        None => None,
    };
    let o = py
        .detach(|| att_rest::static_offset(&tv, &g, a.as_deref(), 0))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((o.offset, o.standard_error, o.std))
}
