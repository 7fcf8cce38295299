//! Binding of the navigation filter and smoother (`navinterp_core::filter`).

use navinterp_core::filter::aiding::{PositionFix, VelocityFix};
use navinterp_core::filter::calibration::{Calibration, Extras};
use navinterp_core::filter::error_model::NoiseModel;
use navinterp_core::filter::mechanization::{Mechanization, NominalState};
use navinterp_core::filter::smoother::{self, Counts, FixReport, Initial, Inputs, Settings};
use navinterp_core::nav::quaternion::Quaternion;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::vec_n as fixed;

fn triples<'a>(a: &'a PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<&'a [[f64; 3]]> {
    if a.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!("{what} must have shape (N, 3), got {:?}", a.shape())));
    }
    let flat = a.as_slice().map_err(|_| PyValueError::new_err(format!("{what} must be a C-contiguous array")))?;
    Ok(flat.as_chunks::<3>().0)
}

/// Times (M, s), values and σ (M × 3 each): the rows of one kind of fix.
type TimedRows<'a> = (Vec<f64>, &'a [[f64; 3]], &'a [[f64; 3]]);

/// One kind of fix from its three arrays, named `names` (times, values, σ) in errors.
fn timed_triples<'a>(
    t: &PyReadonlyArray1<'_, f64>,
    values: &'a PyReadonlyArray2<'_, f64>,
    sigma: &'a PyReadonlyArray2<'_, f64>,
    names: [&str; 3],
) -> PyResult<TimedRows<'a>> {
    let times = t.as_array().to_vec();
    let (v, s) = (triples(values, names[1])?, triples(sigma, names[2])?);
    if v.len() != times.len() || s.len() != times.len() {
        let [a, b, c] = names;
        return Err(PyValueError::new_err(format!("{a}, {b} and {c} must have the same length")));
    }
    Ok((times, v, s))
}

fn mask<'a>(a: &'a Option<PyReadonlyArray1<'_, bool>>, what: &str) -> PyResult<Option<&'a [bool]>> {
    a.as_ref()
        .map(|m| m.as_slice().map_err(|_| PyValueError::new_err(format!("{what} must be a C-contiguous array"))))
        .transpose()
}

fn reports<'py>(py: Python<'py>, r: &[FixReport]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = r.len();
    d.set_item("sample", PyArray1::from_vec(py, r.iter().map(|f| f.sample.map_or(-1, |k| k as i64)).collect()))?;
    let inn: Vec<f64> = r.iter().flat_map(|f| f.innovation).collect();
    d.set_item("innovation", PyArray1::from_vec(py, inn).reshape([n, 3])?)?;
    d.set_item("nis", PyArray1::from_vec(py, r.iter().map(|f| f.nis).collect()))?;
    d.set_item("rows", PyArray1::from_vec(py, r.iter().map(|f| f.rows as i64).collect()))?;
    d.set_item("accepted", PyArray1::from_vec(py, r.iter().map(|f| f.accepted).collect()))?;
    Ok(d)
}

fn contiguous<'a>(a: &'a Option<PyReadonlyArray1<'_, f64>>, what: &str) -> PyResult<Option<&'a [f64]>> {
    a.as_ref()
        .map(|a| a.as_slice().map_err(|_| PyValueError::new_err(format!("{what} must be a C-contiguous array"))))
        .transpose()
}

fn counts<'py>(py: Python<'py>, c: &Counts) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("applied", c.applied)?;
    d.set_item("rejected", c.rejected)?;
    d.set_item("nis_sum", c.nis_sum)?;
    d.set_item("rows", c.rows)?;
    Ok(d)
}

/// The error-state Kalman filter forward and (with `smooth`) the Rauch–Tung–Striebel smoother
/// backward over IMU samples `t` (N, s), `gyro` (N×3, rad/s) and `accel` (N×3, m/s²), body frame.
///
/// Position fixes: `fix_t` (M, s), `fix_position` (M×3, m ENU, NaN = axis unknown), `fix_sigma`
/// (M×3, m); velocity fixes likewise (m/s). Masks per sample: `zero_velocity`, `at_rest` (zero
/// angular rate), `nonholonomic`. Initial state: `q0` (w, x, y, z body → ENU), `v0` (m/s), `p0`
/// (m), biases `accel_bias0` (m/s²) and `gyro_bias0` (rad/s), `sigma0` (15: position m, velocity
/// m/s, attitude rad, accelerometer bias m/s², gyro bias rad/s). `noise` = (accelerometer m/s²/√Hz,
/// gyro rad/s/√Hz, accelerometer bias walk m/s²/√s, gyro bias walk rad/s/√s[, accelerometer and gyro
/// bias correlation times s: Gauss–Markov biases; omitted or ∞: random walks]). `gate`, `fix_gate`: χ² bounds
/// for 1, 2, 3 rows of the constraints and velocity fixes, and of the position fixes; `gate_release`: after so many position fixes rejected in a row the next is applied. `vehicle_axes` (3×3): rows forward, lateral, vertical in the body frame.
/// `magnetometer` (N×3, body, calibrated) with `magnetometer_use` (N, bool: undisturbed): heading
/// updates toward `magnetic_reference` (rad, ENU angle of the field's horizontal direction), σ
/// `magnetic_sigma` (rad). `body_speed` with `body_speed_sigma` (N, m/s; NaN = none): the speed along
/// row 0 of `vehicle_axes` (a walker's from the steps). Optional error states: `scale_factors` (accelerometer and gyro, 3 + 3,
/// fractions) and `temperature_coefficients` (of the accelerometer and gyro biases, m/s²/K and
/// rad/s/K, 3 + 3; `temperature` (N): T − T_ref per sample, K) and `misalignment` (the gyro's, 6,
/// rad: in the state's order m_xy, m_yz, m_zx, m_xz, m_yx, m_zy, m_ij the part of the rate about j
/// axis i reads), their σ appended to `sigma0` in that order, their start values in
/// `calibration0` (12: accelerometer scale, gyro scale, accelerometer and gyro coefficients, or 18:
/// and the misalignment m_xy, m_xz, m_yx, m_yz, m_zx, m_zy; default 0). `time_offset_state`: the
/// clock offset's error state (1, last; its σ last in `sigma0`, s), started at `time_offset`, a
/// random constant or a random walk of `time_offset_walk` (s/√s): the fixes' rows get the antenna's
/// velocity (position fixes) or the acceleration (velocity fixes) as its column.
///
/// Returns a dict of arrays: position, velocity, position_sigma (N×3), quaternion (N×4),
/// forward_position and forward_position_sigma (N×3, with `forward_output`), epoch_t (E),
/// epoch_sigma (E×15), epoch_accel_bias, epoch_gyro_bias (E×3), fixes / velocities (per fix:
/// sample (−1 = outside), innovation, nis, rows, accepted), counts of the constraints and the
/// fixes' log_likelihood; with optional states also epoch_accel_scale, epoch_gyro_scale,
/// epoch_accel_temperature, epoch_gyro_temperature (E×3, those that run), epoch_gyro_misalignment
/// (E×6: m_xy, m_xz, m_yx, m_yz, m_zx, m_zy); with `time_offset_state` epoch_time_offset (E, s,
/// smoothed; its σ epoch_sigma's last column), forward_time_offset and forward_time_offset_sigma
/// (E, s, the forward filter's after each epoch).
#[pyfunction]
#[pyo3(signature = (t, gyro, accel, fix_t, fix_position, fix_sigma, velocity_t, velocity, velocity_sigma, q0, v0, p0,
    accel_bias0, gyro_bias0, sigma0, *, zero_velocity=None, at_rest=None, nonholonomic=None,
    gravity=vec![0.0, 0.0, -9.80665], earth_rate=vec![0.0, 0.0, 0.0], noise=vec![1e-3, 1e-4, 1e-4, 1e-5],
    epoch_interval=0.05, lever_arm=vec![0.0, 0.0, 0.0], time_offset=0.0, gate=vec![f64::INFINITY; 3], fix_gate=vec![f64::INFINITY; 3], gate_release=0,
    zero_velocity_sigma=0.01, zero_rate_sigma=0.0, nonholonomic_sigma=0.1, vehicle_axes=None, magnetometer=None,
    magnetometer_use=None, magnetic_reference=std::f64::consts::FRAC_PI_2, magnetic_sigma=0.1, smooth=true,
    forward_output=false, scale_factors=false, temperature_coefficients=false, temperature=None, calibration0=None,
    body_speed=None, body_speed_sigma=None, misalignment=false, time_offset_state=false, time_offset_walk=0.0))]
#[allow(clippy::too_many_arguments)]
pub fn navigation_filter<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    gyro: PyReadonlyArray2<'py, f64>,
    accel: PyReadonlyArray2<'py, f64>,
    fix_t: PyReadonlyArray1<'py, f64>,
    fix_position: PyReadonlyArray2<'py, f64>,
    fix_sigma: PyReadonlyArray2<'py, f64>,
    velocity_t: PyReadonlyArray1<'py, f64>,
    velocity: PyReadonlyArray2<'py, f64>,
    velocity_sigma: PyReadonlyArray2<'py, f64>,
    q0: Vec<f64>,
    v0: Vec<f64>,
    p0: Vec<f64>,
    accel_bias0: Vec<f64>,
    gyro_bias0: Vec<f64>,
    sigma0: Vec<f64>,
    zero_velocity: Option<PyReadonlyArray1<'py, bool>>,
    at_rest: Option<PyReadonlyArray1<'py, bool>>,
    nonholonomic: Option<PyReadonlyArray1<'py, bool>>,
    gravity: Vec<f64>,
    earth_rate: Vec<f64>,
    noise: Vec<f64>,
    epoch_interval: f64,
    lever_arm: Vec<f64>,
    time_offset: f64,
    gate: Vec<f64>,
    fix_gate: Vec<f64>,
    gate_release: usize,
    zero_velocity_sigma: f64,
    zero_rate_sigma: f64,
    nonholonomic_sigma: f64,
    vehicle_axes: Option<PyReadonlyArray2<'py, f64>>,
    magnetometer: Option<PyReadonlyArray2<'py, f64>>,
    magnetometer_use: Option<PyReadonlyArray1<'py, bool>>,
    magnetic_reference: f64,
    magnetic_sigma: f64,
    smooth: bool,
    forward_output: bool,
    scale_factors: bool,
    temperature_coefficients: bool,
    temperature: Option<PyReadonlyArray1<'py, f64>>,
    calibration0: Option<Vec<f64>>,
    body_speed: Option<PyReadonlyArray1<'py, f64>>,
    body_speed_sigma: Option<PyReadonlyArray1<'py, f64>>,
    misalignment: bool,
    time_offset_state: bool,
    time_offset_walk: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let ts = t.as_slice().map_err(|_| PyValueError::new_err("t must be a C-contiguous array"))?;
    let gyro = triples(&gyro, "gyro")?;
    let accel = triples(&accel, "accel")?;
    let (fix_times, fp, fs) = timed_triples(&fix_t, &fix_position, &fix_sigma, ["fix_t", "fix_position", "fix_sigma"])?;
    let positions: Vec<PositionFix> =
        (0..fp.len()).map(|i| PositionFix { t: fix_times[i], position: fp[i], sigma: fs[i] }).collect();
    let (vel_times, vp, vs) =
        timed_triples(&velocity_t, &velocity, &velocity_sigma, ["velocity_t", "velocity", "velocity_sigma"])?;
    let velocities: Vec<VelocityFix> =
        (0..vp.len()).map(|i| VelocityFix { t: vel_times[i], velocity: vp[i], sigma: vs[i] }).collect();
    let axes = match &vehicle_axes {
        Some(a) => {
            let rows = triples(a, "vehicle_axes")?;
            if rows.len() != 3 {
                return Err(PyValueError::new_err("vehicle_axes must have shape (3, 3)"));
            }
            [rows[0], rows[1], rows[2]]
        }
        None => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };
    let q = fixed::<4>(&q0, "q0")?;
    let extras =
        Extras { scale_factors, temperature: temperature_coefficients, misalignment, time_offset: time_offset_state };
    let mut c = [0.0; 18];
    if let Some(v) = &calibration0 {
        if v.len() != 12 && v.len() != 18 {
            return Err(PyValueError::new_err(format!("calibration0 must have 12 or 18 values, got {}", v.len())));
        }
        c[..v.len()].copy_from_slice(v);
    }
    let calibration = Calibration::from_array(&c);
    if noise.len() != 4 && noise.len() != 6 {
        return Err(PyValueError::new_err(format!("noise must have 4 or 6 values, got {}", noise.len())));
    }
    let nz: Vec<f64> = noise.iter().copied().chain([f64::INFINITY; 2]).take(6).collect();
    let initial = Initial {
        state: NominalState::new(
            Quaternion::new(q[0], q[1], q[2], q[3]),
            fixed(&v0, "v0")?,
            fixed(&p0, "p0")?,
            fixed(&accel_bias0, "accel_bias0")?,
            fixed(&gyro_bias0, "gyro_bias0")?,
        ),
        calibration,
        sigma: sigma0,
    };
    let settings = Settings {
        mechanization: Mechanization {
            gravity_n: fixed(&gravity, "gravity")?,
            earth_rate_n: fixed(&earth_rate, "earth_rate")?,
        },
        noise: NoiseModel {
            accel_noise: nz[0],
            gyro_noise: nz[1],
            accel_bias_walk: nz[2],
            gyro_bias_walk: nz[3],
            accel_bias_time: nz[4],
            gyro_bias_time: nz[5],
        },
        epoch_interval,
        lever_arm: fixed(&lever_arm, "lever_arm")?,
        time_offset,
        time_offset_walk,
        gate: fixed(&gate, "gate")?,
        fix_gate: fixed(&fix_gate, "fix_gate")?,
        gate_release,
        zero_velocity_sigma,
        zero_rate_sigma,
        nonholonomic_sigma,
        vehicle_axes: axes,
        magnetic_reference,
        magnetic_sigma,
        smooth,
        forward_output,
        extras,
    };
    let mag = match (&magnetometer, mask(&magnetometer_use, "magnetometer_use")?) {
        (Some(m), Some(u)) => Some((triples(m, "magnetometer")?, u)),
        (None, None) => None,
        _ => return Err(PyValueError::new_err("give magnetometer and magnetometer_use together")),
    };
    let speed = match (contiguous(&body_speed, "body_speed")?, contiguous(&body_speed_sigma, "body_speed_sigma")?) {
        (Some(v), Some(s)) => Some((v, s)),
        (None, None) => None,
        _ => return Err(PyValueError::new_err("give body_speed and body_speed_sigma together")),
    };
    let inputs = Inputs {
        t: ts,
        gyro,
        accel,
        positions: &positions,
        velocities: &velocities,
        zero_velocity: mask(&zero_velocity, "zero_velocity")?,
        at_rest: mask(&at_rest, "at_rest")?,
        nonholonomic: mask(&nonholonomic, "nonholonomic")?,
        magnetometer: mag,
        body_speed: speed,
        temperature: temperature
            .as_ref()
            .map(|a| a.as_slice().map_err(|_| PyValueError::new_err("temperature must be a C-contiguous array")))
            .transpose()?,
    };
    let out =
        py.detach(|| smoother::run(&inputs, &initial, &settings)).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let n = ts.len();
    let ne = out.epoch_t.len();
    let d = PyDict::new(py);
    d.set_item("position", PyArray1::from_vec(py, out.position).reshape([n, 3])?)?;
    d.set_item("velocity", PyArray1::from_vec(py, out.velocity).reshape([n, 3])?)?;
    d.set_item("quaternion", PyArray1::from_vec(py, out.quaternion).reshape([n, 4])?)?;
    d.set_item("position_sigma", PyArray1::from_vec(py, out.position_sigma).reshape([n, 3])?)?;
    if forward_output {
        d.set_item("forward_position", PyArray1::from_vec(py, out.forward_position).reshape([n, 3])?)?;
        d.set_item("forward_position_sigma", PyArray1::from_vec(py, out.forward_position_sigma).reshape([n, 3])?)?;
    }
    d.set_item("epoch_t", PyArray1::from_vec(py, out.epoch_t))?;
    d.set_item("epoch_sigma", PyArray1::from_vec(py, out.epoch_sigma).reshape([ne, out.states])?)?;
    d.set_item("epoch_accel_bias", PyArray1::from_vec(py, out.epoch_accel_bias).reshape([ne, 3])?)?;
    d.set_item("epoch_gyro_bias", PyArray1::from_vec(py, out.epoch_gyro_bias).reshape([ne, 3])?)?;
    if extras.blocks() > 0 {
        let cal = &out.epoch_calibration;
        let names = ["epoch_accel_scale", "epoch_gyro_scale", "epoch_accel_temperature", "epoch_gyro_temperature"];
        for (b, name) in names.iter().enumerate() {
            if (b < 2 && scale_factors) || (b >= 2 && temperature_coefficients) {
                let col: Vec<f64> = cal.chunks_exact(18).flat_map(|e| e[3 * b..3 * b + 3].to_vec()).collect();
                d.set_item(*name, PyArray1::from_vec(py, col).reshape([ne, 3])?)?;
            }
        }
        if misalignment {
            let col: Vec<f64> = cal.chunks_exact(18).flat_map(|e| e[12..18].to_vec()).collect();
            d.set_item("epoch_gyro_misalignment", PyArray1::from_vec(py, col).reshape([ne, 6])?)?;
        }
    }
    if time_offset_state {
        d.set_item("epoch_time_offset", PyArray1::from_vec(py, out.epoch_time_offset))?;
        d.set_item("forward_time_offset", PyArray1::from_vec(py, out.forward_time_offset))?;
        d.set_item("forward_time_offset_sigma", PyArray1::from_vec(py, out.forward_time_offset_sigma))?;
    }
    d.set_item("fixes", reports(py, &out.fixes)?)?;
    d.set_item("velocities", reports(py, &out.velocities)?)?;
    d.set_item("zero_velocity", counts(py, &out.zero_velocity)?)?;
    d.set_item("zero_rate", counts(py, &out.zero_rate)?)?;
    d.set_item("nonholonomic", counts(py, &out.nonholonomic)?)?;
    d.set_item("magnetic_heading", counts(py, &out.magnetic_heading)?)?;
    d.set_item("body_speed", counts(py, &out.body_speed)?)?;
    d.set_item("log_likelihood", out.log_likelihood)?;
    Ok(d)
}
