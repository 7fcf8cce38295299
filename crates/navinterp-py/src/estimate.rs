//! The linear double-integration model: its design rows, its path with σ, and the columns of
//! small attitude errors.

use crate::arrays::{contiguous, vec_n, Trajectory};
use navinterp_core::estimate::{attitude_errors, double_integration};
use numpy::{
    PyArray1, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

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
pub(crate) fn double_integration_rows<'py>(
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
pub(crate) fn attitude_error_columns<'py>(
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
pub(crate) fn double_integration_path<'py>(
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
