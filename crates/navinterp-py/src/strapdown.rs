//! Strapdown integration, the attitude alone, gyro calibration applied to the samples, rotations
//! of vector stacks, midpoint values.

use crate::arrays::{contiguous, rows3, vec_n, Trajectory};
use navinterp_core::corrections::gyro_rate::GyroRate;
use navinterp_core::nav::quaternion::Quaternion;
use navinterp_core::nav::rotation;
use navinterp_core::nav::strapdown::{NavState, Strapdown};
use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Strapdown integration (RK4, quintic midpoint interpolation) of body-frame angular rate
/// `gyro` (N×3, rad/s) and specific force `accel` (N×3, m/s²) sampled at `t` (N, s), from the
/// initial attitude `q0` (w, x, y, z; body → ENU), velocity `v0` (m/s) and position `p0` (m).
/// Returns (q N×4, v N×3, p N×3) in ENU.
#[pyfunction]
#[pyo3(signature = (t, gyro, accel, q0, v0, p0, gravity=vec![0.0, 0.0, -9.80665], window=6))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn strapdown<'py>(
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
pub(crate) fn strapdown_attitude<'py>(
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
pub(crate) fn gyro_rate_corrected<'py>(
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
pub(crate) fn rotate_vectors<'py>(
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
pub(crate) fn midpoint_values<'py>(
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
