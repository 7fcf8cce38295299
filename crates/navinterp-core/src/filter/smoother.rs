//! The forward error-state Kalman filter, the backward Rauch–Tung–Striebel smoother and the
//! per-sample output.
//!
//! Forward: the nominal state is advanced at every IMU sample ([`Mechanization::step`]) and the
//! error transition accumulated ([`Transition`]); at an *epoch* — a sample with a fix, or
//! `epoch_interval` s after the last epoch — the covariance is propagated, the measurements of
//! that sample are applied (each group gated by its normalised innovation squared), and the
//! estimated errors are fed back into the nominal state (closed loop). Between epochs nothing but
//! the nominal state is stored: the memory grows with the epochs, not the samples.
//!
//! Backward: per epoch link the forward pass keeps the smoother gain C = P⁺·Φᵀ·(P⁻)⁻¹ and
//! D = P⁺ − C·Φ·P⁺ (single precision: they only scale corrections and variances); the smoothed
//! error δs_j = C_j·(δs_{j+1} + δx_{j+1}) (δx_{j+1} the update the filter applied there) and
//! P^s_j = D_j + C_j·P^s_{j+1}·C_jᵀ.
//!
//! Output: the nominal state is integrated once more from each epoch's stored state (bit for bit
//! the forward pass), and the smoothed correction, linear in time between two epochs, is added.

use std::fmt;

use nalgebra::SMatrix;

use super::aiding::{self, PositionFix, Row, VelocityFix};
use super::error_model::{Matrix, NoiseModel, Transition, Vector, ACC_BIAS, ATT, GYRO_BIAS, N, POS, VEL};
use super::linalg;
use super::mechanization::{mat_vec, Mechanization, NominalState};
use crate::nav::quaternion::Quaternion;
use crate::samples::{self, SampleError};

type Stored = SMatrix<f32, N, N>;

/// Settings of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    pub mechanization: Mechanization,
    pub noise: NoiseModel,
    /// Longest time (s) between two epochs: the covariance is propagated and the constraints
    /// (zero velocity, non-holonomic) applied at least this often.
    pub epoch_interval: f64,
    /// The fixes' antenna from the IMU (m, body frame).
    pub lever_arm: [f64; 3],
    /// Clock offset (s): a fix at time t of the fixes' clock is applied at IMU time t − offset.
    pub time_offset: f64,
    /// χ² thresholds of the normalised innovation squared for 1, 2 and 3 rows (∞: no gating), for
    /// the constraints and velocity fixes, and for the position fixes.
    pub gate: [f64; 3],
    pub fix_gate: [f64; 3],
    /// After this many position fixes in a row rejected by the gate, the next is applied whatever
    /// its innovation (the filter, not the fixes, has gone astray; 0: never).
    pub gate_release: usize,
    /// Zero-velocity standard deviation (m/s).
    pub zero_velocity_sigma: f64,
    /// Zero-angular-rate standard deviation at rest (rad/s; ≤ 0: not applied).
    pub zero_rate_sigma: f64,
    /// Non-holonomic constraint standard deviation (m/s).
    pub nonholonomic_sigma: f64,
    /// Rows: the vehicle's forward, lateral and vertical axes as unit vectors in the body frame.
    pub vehicle_axes: [[f64; 3]; 3],
    /// ENU angle (rad, from east) of the field's horizontal direction: π/2 − declination.
    pub magnetic_reference: f64,
    /// Magnetometer heading standard deviation (rad).
    pub magnetic_sigma: f64,
    /// Run the backward smoother (false: the forward filter's solution is the output).
    pub smooth: bool,
    /// Also output the forward filter's position and its σ per sample.
    pub forward_output: bool,
}

/// The samples and the measurements.
#[derive(Debug, Clone, Copy)]
pub struct Inputs<'a> {
    pub t: &'a [f64],
    pub gyro: &'a [[f64; 3]],
    pub accel: &'a [[f64; 3]],
    pub positions: &'a [PositionFix],
    pub velocities: &'a [VelocityFix],
    /// Per sample: the IMU does not move (a stance, a rest).
    pub zero_velocity: Option<&'a [bool]>,
    /// Per sample: at rest (does not rotate either), for the zero-rate update.
    pub at_rest: Option<&'a [bool]>,
    /// Per sample: the non-holonomic constraint holds (a wheeled vehicle rolling, not sliding).
    pub nonholonomic: Option<&'a [bool]>,
    /// Magnetometer samples (body, calibrated; any unit) and where they may be used (undisturbed).
    pub magnetometer: Option<(&'a [[f64; 3]], &'a [bool])>,
}

/// The state at the first sample and its standard deviation per error state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Initial {
    pub state: NominalState,
    pub sigma: [f64; N],
}

/// Why a run cannot be made.
#[derive(Debug, Clone, PartialEq)]
pub enum FilterError {
    Samples(SampleError),
    Setting(String),
    Fix { what: &'static str, index: usize, reason: &'static str },
    NotPositiveDefinite { t: f64 },
}

impl From<SampleError> for FilterError {
    fn from(e: SampleError) -> Self {
        FilterError::Samples(e)
    }
}

impl fmt::Display for FilterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FilterError::Samples(e) => e.fmt(f),
            FilterError::Setting(s) => f.write_str(s),
            FilterError::Fix { what, index, reason } => write!(f, "{what} {index}: {reason}"),
            FilterError::NotPositiveDefinite { t } => {
                write!(f, "the predicted covariance is not positive definite at t = {t} s (noise settings too small?)")
            }
        }
    }
}

impl std::error::Error for FilterError {}

/// What happened to one fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixReport {
    /// The sample it was applied at (`None`: outside the recording).
    pub sample: Option<usize>,
    /// Measured − predicted (forward filter, before the update), NaN on unknown axes.
    pub innovation: [f64; 3],
    pub nis: f64,
    pub rows: usize,
    pub accepted: bool,
}

/// Counts of a constraint's updates.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Counts {
    pub applied: usize,
    pub rejected: usize,
    /// Sum of the normalised innovations squared of the applied updates, and their rows.
    pub nis_sum: f64,
    pub rows: usize,
}

/// The result. Per-sample arrays are flat, row-major (N × 3 or N × 4).
#[derive(Debug, Clone, Default)]
pub struct Output {
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    /// w, x, y, z body → ENU.
    pub quaternion: Vec<f64>,
    pub position_sigma: Vec<f64>,
    pub forward_position: Vec<f64>,
    pub forward_position_sigma: Vec<f64>,
    /// Per epoch: time, and the (smoothed) state σ (15) and bias estimates (accelerometer, gyro).
    pub epoch_t: Vec<f64>,
    pub epoch_sigma: Vec<f64>,
    pub epoch_accel_bias: Vec<f64>,
    pub epoch_gyro_bias: Vec<f64>,
    pub fixes: Vec<FixReport>,
    pub velocities: Vec<FixReport>,
    pub zero_velocity: Counts,
    pub zero_rate: Counts,
    pub nonholonomic: Counts,
    pub magnetic_heading: Counts,
    /// Log-likelihood of the position fixes' forward innovations (rejected ones at the gate).
    pub log_likelihood: f64,
}

struct Epoch {
    k: usize,
    state: NominalState,
    /// The correction the filter applied here.
    dx: Vector,
    p_plus: [f64; N],
    p_minus: [f64; N],
}

fn diag(p: &Matrix) -> [f64; N] {
    std::array::from_fn(|i| p[(i, i)])
}

/// (P + Pᵀ)/2 in place (no temporaries: an epoch symmetrizes three times).
fn symmetrize(p: &mut Matrix) {
    for j in 0..N {
        for i in 0..j {
            let m = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = m;
            p[(j, i)] = m;
        }
    }
}

/// One gated group of rows (≤ 3): the normalised innovation squared from the joint covariance,
/// then sequential scalar updates (exact for the diagonal noise here). Returns (nis, ln det S,
/// accepted).
fn update(p: &mut Matrix, dx: &mut Vector, rows: &[Row], gate: &[f64; 3]) -> (f64, f64, bool) {
    let m = rows.len();
    debug_assert!((1..=3).contains(&m));
    let mut s = nalgebra::Matrix3::<f64>::identity();
    let mut nu = nalgebra::Vector3::<f64>::zeros();
    let mut ph = [Vector::zeros(); 3];
    for (a, r) in rows.iter().enumerate() {
        ph[a] = *p * r.h;
    }
    for a in 0..m {
        nu[a] = rows[a].residual - rows[a].h.dot(dx);
        for b in 0..m {
            s[(a, b)] = rows[a].h.dot(&ph[b]) + if a == b { rows[a].variance } else { 0.0 };
        }
    }
    let Some(chol) = s.cholesky() else { return (f64::INFINITY, f64::INFINITY, false) };
    let nis = nu.dot(&chol.solve(&nu));
    let logdet = 2.0 * (0..3).map(|i| chol.l_dirty()[(i, i)].ln()).sum::<f64>();
    if nis.is_nan() || nis > gate[m - 1] {
        return (nis, logdet, false);
    }
    for r in rows {
        let ph = *p * r.h;
        let s = r.h.dot(&ph) + r.variance;
        let k = ph / s;
        let nu = r.residual - r.h.dot(dx);
        *dx += k * nu;
        *p -= k * ph.transpose();
    }
    symmetrize(p);
    (nis, logdet, true)
}

fn reset(s: &mut NominalState, dx: &Vector) {
    for i in 0..3 {
        s.p[i] += dx[POS + i];
        s.v[i] += dx[VEL + i];
        s.accel_bias[i] += dx[ACC_BIAS + i];
        s.gyro_bias[i] += dx[GYRO_BIAS + i];
    }
    s.q = (Quaternion::from_rotation_vector([dx[ATT], dx[ATT + 1], dx[ATT + 2]]) * s.q).normalized();
}

/// Index of the sample nearest to time `tau`, if `tau` lies within half a sample interval of the
/// recording.
fn nearest_sample(t: &[f64], tau: f64) -> Option<usize> {
    let n = t.len();
    let first_half = 0.5 * (t[1] - t[0]);
    let last_half = 0.5 * (t[n - 1] - t[n - 2]);
    if !(tau >= t[0] - first_half && tau <= t[n - 1] + last_half) {
        return None;
    }
    let i = t.partition_point(|&x| x < tau);
    Some(if i == 0 {
        0
    } else if i >= n || tau - t[i - 1] <= t[i] - tau {
        i - 1
    } else {
        i
    })
}

fn check(inputs: &Inputs, initial: &Initial, settings: &Settings) -> Result<usize, FilterError> {
    let n = samples::check_time(inputs.t)?;
    samples::check_len("gyro", inputs.gyro.len(), n)?;
    samples::check_len("accel", inputs.accel.len(), n)?;
    samples::check_finite("gyro", inputs.gyro.as_flattened(), 3)?;
    samples::check_finite("accel", inputs.accel.as_flattened(), 3)?;
    for (what, mask) in
        [("zero_velocity", inputs.zero_velocity), ("at_rest", inputs.at_rest), ("nonholonomic", inputs.nonholonomic)]
    {
        if let Some(m) = mask {
            samples::check_len(what, m.len(), n)?;
        }
    }
    for (i, f) in inputs.positions.iter().enumerate() {
        if !f.t.is_finite() {
            return Err(FilterError::Fix { what: "position fix", index: i, reason: "time not finite" });
        }
        if (0..3).any(|a| f.position[a].is_finite() && !(f.sigma[a].is_finite() && f.sigma[a] > 0.0)) {
            return Err(FilterError::Fix { what: "position fix", index: i, reason: "sigma must be finite and > 0" });
        }
    }
    for (i, f) in inputs.velocities.iter().enumerate() {
        if !f.t.is_finite() {
            return Err(FilterError::Fix { what: "velocity fix", index: i, reason: "time not finite" });
        }
        if (0..3).any(|a| f.velocity[a].is_finite() && !(f.sigma[a].is_finite() && f.sigma[a] > 0.0)) {
            return Err(FilterError::Fix { what: "velocity fix", index: i, reason: "sigma must be finite and > 0" });
        }
    }
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if !positive(settings.epoch_interval) {
        return Err(FilterError::Setting(format!("epoch interval must be > 0 s, got {}", settings.epoch_interval)));
    }
    if !initial.sigma.iter().all(|&s| positive(s)) {
        return Err(FilterError::Setting("initial standard deviations must be finite and > 0".into()));
    }
    let nm = settings.noise;
    if ![nm.accel_noise, nm.gyro_noise, nm.accel_bias_walk, nm.gyro_bias_walk]
        .iter()
        .all(|x| x.is_finite() && *x >= 0.0)
    {
        return Err(FilterError::Setting("noise densities must be finite and >= 0".into()));
    }
    if inputs.zero_velocity.is_some() && !positive(settings.zero_velocity_sigma) {
        return Err(FilterError::Setting("zero-velocity sigma must be > 0 m/s".into()));
    }
    if let Some((m, usable)) = inputs.magnetometer {
        samples::check_len("magnetometer", m.len(), n)?;
        samples::check_len("magnetometer mask", usable.len(), n)?;
        if let Some(i) = m.iter().zip(usable).position(|(v, &u)| u && v.iter().any(|x| !x.is_finite())) {
            return Err(SampleError::NotFinite { what: "magnetometer", index: i }.into());
        }
        if !positive(settings.magnetic_sigma) || !settings.magnetic_reference.is_finite() {
            return Err(FilterError::Setting("magnetic heading sigma must be > 0 rad and its reference finite".into()));
        }
    }
    if inputs.nonholonomic.is_some() && !positive(settings.nonholonomic_sigma) {
        return Err(FilterError::Setting("non-holonomic sigma must be > 0 m/s".into()));
    }
    let s = &initial.state;
    if ![s.q.w, s.q.x, s.q.y, s.q.z]
        .iter()
        .chain(&s.v)
        .chain(&s.p)
        .chain(&s.accel_bias)
        .chain(&s.gyro_bias)
        .all(|x| x.is_finite())
        || s.q.norm() == 0.0
    {
        return Err(FilterError::Setting("initial state must be finite (and its quaternion non-zero)".into()));
    }
    Ok(n)
}

/// Measurements by sample: (sample, index) sorted by sample, and a report per fix.
fn schedule(t: &[f64], times: impl Iterator<Item = f64>, offset: f64) -> (Vec<(usize, usize)>, Vec<FixReport>) {
    let mut at = Vec::new();
    let mut reports = Vec::new();
    for (i, tf) in times.enumerate() {
        let sample = nearest_sample(t, tf - offset);
        if let Some(k) = sample {
            at.push((k, i));
        }
        reports.push(FixReport { sample, innovation: [f64::NAN; 3], nis: f64::NAN, rows: 0, accepted: false });
    }
    at.sort_by_key(|&(k, i)| (k, i));
    (at, reports)
}

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Run the filter (and the smoother, if `settings.smooth`) over the recording.
pub fn run(inputs: &Inputs, initial: &Initial, settings: &Settings) -> Result<Output, FilterError> {
    let n = check(inputs, initial, settings)?;
    let (t, gyro, accel) = (inputs.t, inputs.gyro, inputs.accel);
    let mech = settings.mechanization;
    let (fix_at, mut fix_reports) = schedule(t, inputs.positions.iter().map(|f| f.t), settings.time_offset);
    let (vel_at, mut vel_reports) = schedule(t, inputs.velocities.iter().map(|f| f.t), settings.time_offset);
    let flag = |m: Option<&[bool]>, k: usize| m.is_some_and(|m| m[k]);

    let mut out = Output::default();
    let mut state = initial.state;
    let mut p = Matrix::from_diagonal(&Vector::from_iterator(initial.sigma.iter().map(|s| s * s)));
    let mut trans = Transition::default();
    // epochs: one per interval, fix and velocity fix (reserved, so that growing never copies them)
    let expected = ((t[n - 1] - t[0]) / settings.epoch_interval) as usize + fix_at.len() + vel_at.len() + 2;
    let mut epochs: Vec<Epoch> = Vec::with_capacity(expected);
    let mut gains: Vec<(Stored, Stored)> = Vec::with_capacity(if settings.smooth { expected } else { 0 });
    let (mut fi, mut vi) = (0usize, 0usize);
    let mut rows: Vec<Row> = Vec::with_capacity(3);
    let mut last_epoch_t = t[0];
    let mut rejected_in_a_row = 0usize;

    for k in 0..n {
        if k > 0 {
            let interval = mech.step(&mut state, gyro[k - 1], gyro[k], accel[k - 1], accel[k], t[k] - t[k - 1]);
            trans.step(&interval);
        }
        let has_fix = fi < fix_at.len() && fix_at[fi].0 == k;
        let has_vel = vi < vel_at.len() && vel_at[vi].0 == k;
        let due = t[k] - last_epoch_t >= settings.epoch_interval * (1.0 - 1e-9);
        if !(k == 0 || k == n - 1 || has_fix || has_vel || due) {
            continue;
        }
        // propagate the covariance over the epoch, keep the smoother's link from the last one
        if k > 0 {
            // p is still the last epoch's P⁺: Φ·P⁺ serves the prediction and the smoother's gain
            let (mut pm, phi_p) = trans.propagate(&p);
            settings.noise.add_discrete(&mut pm, trans.elapsed);
            symmetrize(&mut pm);
            if settings.smooth {
                let gain = linalg::cholesky_solve(&pm, &phi_p)
                    .ok_or(FilterError::NotPositiveDefinite { t: t[k] })?
                    .transpose(); // C = P⁺·Φᵀ·(P⁻)⁻¹
                let mut d = p - gain * phi_p;
                symmetrize(&mut d);
                gains.push((gain.cast::<f32>(), d.cast::<f32>()));
            }
            p = pm;
            trans = Transition::default();
        }
        let p_minus = diag(&p);
        let mut dx = Vector::zeros();
        while fi < fix_at.len() && fix_at[fi].0 == k {
            let i = fix_at[fi].1;
            let fix = &inputs.positions[i];
            rows.clear();
            aiding::position_rows(&state, fix, fix.t - settings.time_offset - t[k], settings.lever_arm, &mut rows);
            if !rows.is_empty() {
                let mut innovation = [f64::NAN; 3];
                let mut r = 0;
                for (axis, inn) in innovation.iter_mut().enumerate() {
                    if fix.position[axis].is_finite() {
                        *inn = rows[r].residual;
                        r += 1;
                    }
                }
                let release = settings.gate_release > 0 && rejected_in_a_row >= settings.gate_release;
                let gate = if release { [f64::INFINITY; 3] } else { settings.fix_gate };
                let (nis, logdet, accepted) = update(&mut p, &mut dx, &rows, &gate);
                rejected_in_a_row = if accepted { 0 } else { rejected_in_a_row + 1 };
                let m = rows.len();
                out.log_likelihood -= 0.5 * (nis.min(gate[m - 1]) + logdet + m as f64 * LN_2PI);
                fix_reports[i] = FixReport { sample: Some(k), innovation, nis, rows: m, accepted };
            }
            fi += 1;
        }
        while vi < vel_at.len() && vel_at[vi].0 == k {
            let i = vel_at[vi].1;
            rows.clear();
            aiding::velocity_rows(&state, &inputs.velocities[i], &mut rows);
            if !rows.is_empty() {
                let innovation = std::array::from_fn(|a| {
                    if inputs.velocities[i].velocity[a].is_finite() {
                        inputs.velocities[i].velocity[a] - state.v[a]
                    } else {
                        f64::NAN
                    }
                });
                let (nis, _, accepted) = update(&mut p, &mut dx, &rows, &settings.fix_gate);
                vel_reports[i] = FixReport { sample: Some(k), innovation, nis, rows: rows.len(), accepted };
            }
            vi += 1;
        }
        let constraint = |rows: &[Row], counts: &mut Counts, p: &mut Matrix, dx: &mut Vector| {
            let (nis, _, accepted) = update(p, dx, rows, &settings.gate);
            if accepted {
                counts.applied += 1;
                counts.nis_sum += nis;
                counts.rows += rows.len();
            } else {
                counts.rejected += 1;
            }
        };
        if flag(inputs.zero_velocity, k) {
            rows.clear();
            aiding::zero_velocity_rows(&state, settings.zero_velocity_sigma, &mut rows);
            constraint(&rows, &mut out.zero_velocity, &mut p, &mut dx);
        }
        if settings.zero_rate_sigma > 0.0 && flag(inputs.at_rest, k) {
            rows.clear();
            let earth_b = mat_vec(&transpose(&state.q.to_matrix()), mech.earth_rate_n);
            aiding::zero_rate_rows(&state, gyro[k], earth_b, settings.zero_rate_sigma, &mut rows);
            constraint(&rows, &mut out.zero_rate, &mut p, &mut dx);
        }
        if flag(inputs.nonholonomic, k) {
            rows.clear();
            aiding::nonholonomic_rows(&state, &settings.vehicle_axes, settings.nonholonomic_sigma, &mut rows);
            constraint(&rows, &mut out.nonholonomic, &mut p, &mut dx);
        }
        if let Some((m, usable)) = inputs.magnetometer {
            if usable[k] {
                rows.clear();
                aiding::magnetic_heading_rows(
                    &state,
                    m[k],
                    settings.magnetic_reference,
                    settings.magnetic_sigma,
                    &mut rows,
                );
                if !rows.is_empty() {
                    constraint(&rows, &mut out.magnetic_heading, &mut p, &mut dx);
                }
            }
        }
        reset(&mut state, &dx);
        epochs.push(Epoch { k, state, dx, p_plus: diag(&p), p_minus });
        last_epoch_t = t[k];
    }

    // backward: smoothed corrections and variances per epoch
    let ne = epochs.len();
    let mut ds = vec![Vector::zeros(); ne];
    let mut ps: Vec<[f64; N]> = epochs.iter().map(|e| e.p_plus).collect();
    if settings.smooth {
        let mut ps_full = p;
        for j in (0..ne - 1).rev() {
            let (c, d) = (&gains[j].0.cast::<f64>(), &gains[j].1.cast::<f64>());
            ds[j] = c * (ds[j + 1] + epochs[j + 1].dx);
            ps_full = d + c * ps_full * c.transpose();
            symmetrize(&mut ps_full);
            ps[j] = diag(&ps_full);
        }
    }
    drop(gains);
    write_output(inputs, &mech, settings.forward_output, &epochs, &ds, &ps, &mut out);
    out.fixes = fix_reports;
    out.velocities = vel_reports;
    Ok(out)
}

fn transpose(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[j][i]))
}

fn write_output(
    inputs: &Inputs,
    mech: &Mechanization,
    forward: bool,
    epochs: &[Epoch],
    ds: &[Vector],
    ps: &[[f64; N]],
    out: &mut Output,
) {
    let (t, gyro, accel) = (inputs.t, inputs.gyro, inputs.accel);
    let n = t.len();
    out.position = Vec::with_capacity(3 * n);
    out.velocity = Vec::with_capacity(3 * n);
    out.quaternion = Vec::with_capacity(4 * n);
    out.position_sigma = Vec::with_capacity(3 * n);
    if forward {
        out.forward_position = Vec::with_capacity(3 * n);
        out.forward_position_sigma = Vec::with_capacity(3 * n);
    }
    let emit = |s: &NominalState, corr: &Vector, var: [f64; 3], fvar: [f64; 3], out: &mut Output| {
        for i in 0..3 {
            out.position.push(s.p[i] + corr[POS + i]);
            out.velocity.push(s.v[i] + corr[VEL + i]);
            out.position_sigma.push(var[i].max(0.0).sqrt());
        }
        let q = (Quaternion::from_rotation_vector([corr[ATT], corr[ATT + 1], corr[ATT + 2]]) * s.q).normalized();
        out.quaternion.extend_from_slice(&[q.w, q.x, q.y, q.z]);
        if forward {
            out.forward_position.extend_from_slice(&s.p);
            out.forward_position_sigma.extend(fvar.iter().map(|v| v.max(0.0).sqrt()));
        }
    };
    let pos_var = |d: &[f64; N]| [d[POS], d[POS + 1], d[POS + 2]];
    for (j, e) in epochs.iter().enumerate() {
        let mut s = e.state;
        emit(&s, &ds[j], pos_var(&ps[j]), pos_var(&e.p_plus), out);
        let Some(next) = epochs.get(j + 1) else { break };
        let end = ds[j + 1] + next.dx;
        let span = t[next.k] - t[e.k];
        for i in e.k + 1..next.k {
            mech.step(&mut s, gyro[i - 1], gyro[i], accel[i - 1], accel[i], t[i] - t[i - 1]);
            let a = (t[i] - t[e.k]) / span;
            let corr = ds[j] * (1.0 - a) + end * a;
            let var = std::array::from_fn(|x| (1.0 - a) * ps[j][POS + x] + a * ps[j + 1][POS + x]);
            let fvar = std::array::from_fn(|x| (1.0 - a) * e.p_plus[POS + x] + a * next.p_minus[POS + x]);
            emit(&s, &corr, var, fvar, out);
        }
    }
    for (j, e) in epochs.iter().enumerate() {
        out.epoch_t.push(t[e.k]);
        out.epoch_sigma.extend(ps[j].iter().map(|v| v.max(0.0).sqrt()));
        for i in 0..3 {
            out.epoch_accel_bias.push(e.state.accel_bias[i] + ds[j][ACC_BIAS + i]);
            out.epoch_gyro_bias.push(e.state.gyro_bias[i] + ds[j][GYRO_BIAS + i]);
        }
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // index arithmetic over axes and samples reads best as such
mod tests {
    use super::*;

    /// A deterministic sequence in [−1, 1) (no dependency for tests).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    struct Case {
        t: Vec<f64>,
        gyro: Vec<[f64; 3]>,
        accel: Vec<[f64; 3]>,
        truth: Vec<NominalState>,
    }

    /// A board accelerating and turning (100 Hz, 10 s); the truth is the mechanization of the
    /// samples with the true biases removed.
    fn case(true_state: NominalState) -> Case {
        let n = 1001;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        let gyro: Vec<[f64; 3]> =
            t.iter().map(|&s| [0.05 * (0.7 * s).sin(), 0.03 * (1.3 * s).cos(), 0.3 * (0.4 * s).sin()]).collect();
        let accel: Vec<[f64; 3]> = t
            .iter()
            .map(|&s| [0.5 * (0.5 * s).cos(), 0.2 * (0.9 * s).sin(), 9.80665 + 0.1 * (1.1 * s).sin()])
            .collect();
        let mech = Mechanization::default();
        let mut s = true_state;
        let mut truth = vec![s];
        for k in 1..n {
            mech.step(&mut s, gyro[k - 1], gyro[k], accel[k - 1], accel[k], t[k] - t[k - 1]);
            truth.push(s);
        }
        Case { t, gyro, accel, truth }
    }

    /// The case's samples with these position fixes and no other aiding.
    fn case_inputs<'a>(c: &'a Case, positions: &'a [PositionFix]) -> Inputs<'a> {
        Inputs {
            t: &c.t,
            gyro: &c.gyro,
            accel: &c.accel,
            positions,
            velocities: &[],
            zero_velocity: None,
            at_rest: None,
            nonholonomic: None,
            magnetometer: None,
        }
    }

    fn settings(smooth: bool) -> Settings {
        Settings {
            mechanization: Mechanization::default(),
            noise: NoiseModel { accel_noise: 0.0, gyro_noise: 0.0, accel_bias_walk: 0.0, gyro_bias_walk: 0.0 },
            epoch_interval: 0.05,
            lever_arm: [0.0; 3],
            time_offset: 0.0,
            gate: [f64::INFINITY; 3],
            fix_gate: [f64::INFINITY; 3],
            gate_release: 0,
            zero_velocity_sigma: 0.01,
            zero_rate_sigma: 0.0,
            nonholonomic_sigma: 0.1,
            vehicle_axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            magnetic_reference: std::f64::consts::FRAC_PI_2,
            magnetic_sigma: 0.1,
            smooth,
            forward_output: true,
        }
    }

    fn perturb(s: &NominalState, dx: &[f64; N]) -> NominalState {
        let mut out = *s;
        reset(&mut out, &Vector::from_row_slice(dx));
        out
    }

    /// With no process noise the whole path is a function of the initial state, and the smoother
    /// must give the batch maximum a posteriori estimate: Gauss–Newton on the 15 initial errors
    /// with the same prior and fixes.
    #[test]
    fn smoother_equals_batch_least_squares_without_process_noise() {
        let truth0 = NominalState::new(
            Quaternion::from_rotation_vector([0.001, -0.002, 0.5]),
            [1.05, 0.45, 0.02],
            [2.2, -1.1, 0.3],
            [0.003, -0.002, 0.005],
            [0.0002, -0.0001, 0.0003],
        );
        let c = case(truth0);
        let guess = NominalState::new(
            Quaternion::from_rotation_vector([0.0, 0.0, 0.5]),
            [1.0, 0.5, 0.0],
            [2.0, -1.0, 0.3],
            [0.0; 3],
            [0.0; 3],
        );
        let sigma = [0.5, 0.5, 0.5, 0.2, 0.2, 0.2, 0.03, 0.03, 0.03, 0.1, 0.1, 0.1, 0.01, 0.01, 0.01];
        let mut rng = Lcg(7);
        let positions: Vec<PositionFix> = (0..=20)
            .map(|i| {
                let k = i * 50;
                let p = c.truth[k].p;
                PositionFix {
                    t: c.t[k],
                    position: [p[0] + 0.01 * rng.next(), p[1] + 0.01 * rng.next(), p[2] + 0.01 * rng.next()],
                    sigma: [0.02; 3],
                }
            })
            .collect();
        let inputs = case_inputs(&c, &positions);
        let out = run(&inputs, &Initial { state: guess, sigma }, &settings(true)).unwrap();

        // batch: positions at the fixes as a function of the initial error x
        let mech = Mechanization::default();
        let path = |x: &[f64; N]| -> Vec<[f64; 3]> {
            let mut s = perturb(&guess, x);
            let mut ps = vec![s.p];
            for k in 1..c.t.len() {
                mech.step(&mut s, c.gyro[k - 1], c.gyro[k], c.accel[k - 1], c.accel[k], c.t[k] - c.t[k - 1]);
                ps.push(s.p);
            }
            ps
        };
        let mut x = [0.0; N];
        for _ in 0..4 {
            let base = path(&x);
            let m = positions.len() * 3;
            let mut a = nalgebra::DMatrix::<f64>::zeros(m + N, N);
            let mut b = nalgebra::DVector::<f64>::zeros(m + N);
            for j in 0..N {
                let mut xp = x;
                xp[j] += 1e-6;
                let pp = path(&xp);
                for (i, _) in positions.iter().enumerate() {
                    for ax in 0..3 {
                        a[(3 * i + ax, j)] = (pp[i * 50][ax] - base[i * 50][ax]) / 1e-6 / 0.02;
                    }
                }
                a[(m + j, j)] = 1.0 / sigma[j];
                b[m + j] = -x[j] / sigma[j];
            }
            for (i, f) in positions.iter().enumerate() {
                for ax in 0..3 {
                    b[3 * i + ax] = (f.position[ax] - base[i * 50][ax]) / 0.02;
                }
            }
            let step = a.svd(true, true).solve(&b, 1e-12).unwrap();
            for j in 0..N {
                x[j] += step[j];
            }
        }
        let batch = path(&x);
        let mut worst: f64 = 0.0;
        let mut truth_err: f64 = 0.0;
        for k in 0..c.t.len() {
            for ax in 0..3 {
                worst = worst.max((out.position[3 * k + ax] - batch[k][ax]).abs());
                truth_err = truth_err.max((batch[k][ax] - c.truth[k].p[ax]).abs());
            }
        }
        assert!(truth_err < 0.05, "batch is {truth_err} m from the truth");
        assert!(worst < 1e-3, "smoother differs from the batch solution by up to {worst} m");
        // the forward filter alone does not: at the start it has seen only the first fix
        let fwd_start = (0..3).map(|ax| (out.forward_position[3 * 25 + ax] - batch[25][ax]).abs()).fold(0.0, f64::max);
        assert!(fwd_start > 10.0 * worst, "forward {fwd_start} vs smoothed {worst}");
        // biases: smoothed at the start equal the batch's, to a small part of their own σ
        for ax in 0..3 {
            let (sa, sg) = (out.epoch_sigma[ACC_BIAS + ax], out.epoch_sigma[GYRO_BIAS + ax]);
            assert!((out.epoch_accel_bias[ax] - x[ACC_BIAS + ax]).abs() < 0.02 * sa);
            assert!(
                (out.epoch_gyro_bias[ax] - x[GYRO_BIAS + ax]).abs() < 0.02 * sg,
                "{:?} vs {:?} (σ {sg})",
                &out.epoch_gyro_bias[..3],
                &x[GYRO_BIAS..]
            );
            assert!(sg < 0.5 * sigma[GYRO_BIAS + ax], "the fixes say something of the gyro bias");
        }
    }

    #[test]
    fn zero_velocity_holds_a_board_at_rest_and_finds_its_gyro_bias() {
        let n = 2001;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.005).collect();
        let bias = [0.01, -0.02, 0.005];
        let gyro = vec![bias; n];
        let accel = vec![[0.0, 0.0, 9.80665]; n];
        let still = vec![true; n];
        let inputs = Inputs {
            t: &t,
            gyro: &gyro,
            accel: &accel,
            positions: &[PositionFix { t: 0.0, position: [0.0; 3], sigma: [0.01; 3] }],
            velocities: &[],
            zero_velocity: Some(&still),
            at_rest: Some(&still),
            nonholonomic: None,
            magnetometer: None,
        };
        let mut s = settings(true);
        s.noise = NoiseModel { accel_noise: 0.01, gyro_noise: 0.001, accel_bias_walk: 1e-4, gyro_bias_walk: 1e-5 };
        s.zero_rate_sigma = 0.001;
        let init = Initial {
            state: NominalState::new(Quaternion::IDENTITY, [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]),
            sigma: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.01, 0.01, 0.1, 0.1, 0.1, 0.1, 0.05, 0.05, 0.05],
        };
        let out = run(&inputs, &init, &s).unwrap();
        let last = out.position.len() - 3;
        assert!(out.position[last..].iter().all(|p| p.abs() < 1e-3), "{:?}", &out.position[last..]);
        for ax in 0..3 {
            assert!((out.epoch_gyro_bias[ax] - bias[ax]).abs() < 1e-4, "{:?}", &out.epoch_gyro_bias[..3]);
        }
        assert_eq!(out.zero_velocity.rejected, 0);
        assert!(out.zero_velocity.applied >= 200);
    }

    #[test]
    fn fixes_outside_the_recording_are_reported_not_used() {
        let c = case(NominalState::new(Quaternion::IDENTITY, [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]));
        let positions = [
            PositionFix { t: -1.0, position: [0.0; 3], sigma: [1.0; 3] },
            PositionFix { t: 5.0, position: [0.0; 3], sigma: [1.0; 3] },
        ];
        let inputs = case_inputs(&c, &positions);
        let init = Initial { state: c.truth[0], sigma: [1.0; N] };
        let out = run(&inputs, &init, &settings(true)).unwrap();
        assert_eq!(out.fixes[0].sample, None);
        assert_eq!(out.fixes[1].sample, Some(500));
        assert!(out.fixes[1].accepted && out.fixes[1].rows == 3);
    }

    #[test]
    fn bad_inputs_are_named() {
        let c = case(NominalState::new(Quaternion::IDENTITY, [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]));
        let mut accel = c.accel.clone();
        accel[700][1] = f64::NAN;
        let inputs = Inputs { accel: &accel, ..case_inputs(&c, &[]) };
        let init = Initial { state: c.truth[0], sigma: [1.0; N] };
        let err = run(&inputs, &init, &settings(true)).unwrap_err();
        assert_eq!(err.to_string(), "accel is not finite at sample 700");
        let bad = [PositionFix { t: 1.0, position: [0.0; 3], sigma: [0.0; 3] }];
        let inputs = Inputs { accel: &c.accel, positions: &bad, ..inputs };
        assert_eq!(
            run(&inputs, &init, &settings(true)).unwrap_err().to_string(),
            "position fix 0: sigma must be finite and > 0"
        );
    }
}
