//! The forward error-state Kalman filter, the backward smoother (modified Bryson–Frazier: the
//! Rauch–Tung–Striebel estimate without the inverse) and the per-sample output.
//!
//! Forward: the nominal state is advanced at every IMU sample ([`Mechanization::step`]) and the
//! error transition accumulated ([`Transition`]); at an *epoch* — a sample with a fix, or
//! `epoch_interval` s after the last epoch — the covariance is propagated, the measurements of
//! that sample are applied (each group gated by its normalised innovation squared), and the
//! estimated errors are fed back into the nominal state (closed loop). Between epochs nothing but
//! the nominal state is stored: the memory grows with the epochs, not the samples.
//!
//! Backward: the modified Bryson–Frazier form of the smoother (Bierman), the same estimate and
//! covariance as Rauch–Tung–Striebel's without inverting P⁻. The forward pass keeps per epoch P⁺
//! (its upper triangle, double precision), per link the transition's blocks, and per applied
//! scalar row its Jacobian h, gain k, innovation variance s and innovation ν. Backward from zero
//! after the last epoch, the adjoint λ and its information Λ go back through each row
//! (λ ← −h·ν/s + (I − k·hᵀ)ᵀ·λ, Λ ← h·hᵀ/s + (I − k·hᵀ)ᵀ·Λ·(I − k·hᵀ)) and each link (λ ← Φᵀ·λ,
//! Λ ← Φᵀ·Λ·Φ, from Φ's blocks); at epoch j the smoothed correction is δs_j = −P⁺_j·λ and the
//! smoothed variances diag(P⁺_j − P⁺_j·Λ·P⁺_j). An epoch costs two structured products forward
//! and two backward (only Φ's position, velocity and attitude rows differ from I, and the bias rows
//! by a decay for Gauss–Markov biases) and one P·Λ·P
//! diagonal, where the RTS form needed a Cholesky factor and two substitutions forward and a
//! 15³ congruence backward.
//!
//! On x86-64 CPUs with AVX2 the pass runs as an AVX2 instance of the same code (four lanes instead
//! of two; no fused multiply-add, so every operation rounds as in the baseline instance: the same
//! numbers, bit for bit).
//!
//! Output: the nominal state is integrated once more from each epoch's stored state (bit for bit
//! the forward pass), and the smoothed correction, linear in time between two epochs, is added.
//!
//! The optional states ([`super::calibration`]) make the state size S = 15, 21, 27 or 33 (one more
//! with the clock offset's state), a const generic of the pass: [`run`] picks the instance, and the
//! 15-state one is the code it was before.
//!
//! The clock offset's state δτ (s, the error of `Settings::time_offset`: a fix at time t_f of the
//! fixes' clock was taken at IMU time t_f − τ): a fix's rows predict the antenna at t_f − τ̂, and
//! with the true τ = τ̂ + δτ it is −δτ·v_antenna from there, their column of δτ (a velocity
//! fix's: −δτ·a, the nominal acceleration). Corrections accumulate in τ̂ (the error-state reset),
//! and each fix is applied at the sample nearest to t_f − τ̂ as estimated when it comes due.

use std::fmt;

use super::aiding::{self, PositionFix, Row, VelocityFix};
use super::buffers;
use super::calibration::{Calibration, Extras};
use super::error_model::{Matrix, NoiseModel, Transition, Vector, ACC_BIAS, ATT, GYRO_BIAS, N, POS, VEL};
use super::linalg::{self, Rows};
use super::mechanization::{mat_vec, Interval, Mechanization, NominalState};
use crate::nav::quaternion::Quaternion;
use crate::samples::{self, SampleError};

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
    /// With the clock offset's state (`extras.time_offset`) this is its start (the prior's mean).
    pub time_offset: f64,
    /// The clock offset state's random walk (s/√s; 0: a random constant).
    pub time_offset_walk: f64,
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
    /// The optional error states (scale factors, temperature coefficients, misalignment, the
    /// clock offset).
    pub extras: Extras,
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
    /// Per sample: a speed (m/s) along the forward axis (row 0 of `vehicle_axes`, body frame) and
    /// its σ (m/s); NaN where none (a walker's speed from the steps).
    pub body_speed: Option<(&'a [f64], &'a [f64])>,
    /// Per sample: the temperature from the reference, T − T_ref (K), for the temperature
    /// coefficients (required when they run).
    pub temperature: Option<&'a [f64]>,
}

/// The state at the first sample and its standard deviation per error state (15, and 3 per
/// optional block in the layout of [`super::calibration`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Initial {
    pub state: NominalState,
    pub calibration: Calibration,
    pub sigma: Vec<f64>,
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
    /// Error states per epoch (15, 21, 27 or 33; one more with the clock offset's state).
    pub states: usize,
    /// Per epoch: time, and the (smoothed) state σ (`states`) and bias estimates (accelerometer,
    /// gyro), and with optional states their estimates (18 per epoch: accelerometer scale, gyro
    /// scale, accelerometer and gyro temperature coefficients, gyro misalignment m_xy, m_xz, m_yx,
    /// m_yz, m_zx, m_zy; the fixed initial values of a block that does not run).
    pub epoch_t: Vec<f64>,
    pub epoch_sigma: Vec<f64>,
    pub epoch_accel_bias: Vec<f64>,
    pub epoch_gyro_bias: Vec<f64>,
    pub epoch_calibration: Vec<f64>,
    pub fixes: Vec<FixReport>,
    pub velocities: Vec<FixReport>,
    pub zero_velocity: Counts,
    pub zero_rate: Counts,
    pub nonholonomic: Counts,
    pub magnetic_heading: Counts,
    pub body_speed: Counts,
    /// Log-likelihood of the position fixes' forward innovations (rejected ones at the gate).
    pub log_likelihood: f64,
    /// With the clock offset's state, per epoch: its smoothed estimate (s; the forward one without
    /// the smoother) and the forward filter's estimate and σ (s) after the epoch's update (the
    /// smoothed σ is `epoch_sigma`'s last column).
    pub epoch_time_offset: Vec<f64>,
    pub forward_time_offset: Vec<f64>,
    pub forward_time_offset_sigma: Vec<f64>,
}

struct Epoch<const S: usize> {
    k: usize,
    state: NominalState,
    calibration: Calibration,
    /// The clock offset (s) after this epoch's correction (`settings.time_offset` without its state).
    offset: f64,
    /// The correction the filter applied here.
    dx: Vector<S>,
    p_plus: [f64; S],
    p_minus: [f64; S],
    /// The end of this epoch's applied rows in the pass's gains.
    gains_end: usize,
}

/// One applied scalar row, for the backward pass: its Jacobian, the gain the filter used, the
/// innovation's variance and the innovation (of the filter's state before the row).
#[derive(Debug, Clone, Copy)]
struct Gain<const S: usize> {
    h: [f64; S],
    k: [f64; S],
    s: f64,
    nu: f64,
}

fn diag<const S: usize>(p: &Matrix<S>) -> [f64; S] {
    std::array::from_fn(|i| p[(i, i)])
}

/// (P + Pᵀ)/2 in place (no temporaries: an epoch symmetrizes three times).
#[inline(always)]
fn symmetrize<const S: usize>(p: &mut Matrix<S>) {
    for j in 0..S {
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
#[inline(always)] // in the pass's AVX2 instance too
fn update<const S: usize>(
    p: &mut Matrix<S>,
    dx: &mut Vector<S>,
    rows: &[Row<S>],
    gate: &[f64; 3],
    gains: Option<&mut Vec<Gain<S>>>,
) -> (f64, f64, bool) {
    let m = rows.len();
    debug_assert!((1..=3).contains(&m));
    let mut s = nalgebra::Matrix3::<f64>::identity();
    let mut nu = nalgebra::Vector3::<f64>::zeros();
    let mut ph = [Vector::<S>::zeros(); 3];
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
    let mut gains = gains;
    for r in rows {
        let ph = *p * r.h;
        let s = r.h.dot(&ph) + r.variance;
        let k = ph / s;
        let nu = r.residual - r.h.dot(dx);
        *dx += k * nu;
        *p -= k * ph.transpose();
        if let Some(g) = gains.as_deref_mut() {
            g.push(Gain { h: r.h.into(), k: k.into(), s, nu });
        }
    }
    symmetrize(p);
    (nis, logdet, true)
}

/// Gauss–Markov biases: the nominal (estimated) biases decay over the epoch as the true ones'
/// mean does, so that the error states' decay (Φ's bias blocks) is that of the biases.
#[inline(always)]
fn decay_biases<const S: usize, const E: usize>(s: &mut NominalState, trans: &Transition<S, E>) {
    if trans.acc_decay != 1.0 {
        s.accel_bias.iter_mut().for_each(|b| *b *= trans.acc_decay);
    }
    if trans.gyro_decay != 1.0 {
        s.gyro_bias.iter_mut().for_each(|b| *b *= trans.gyro_decay);
    }
}

#[inline(always)]
fn reset<const S: usize>(s: &mut NominalState, dx: &Vector<S>) {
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
    if let Some((speed, sigma)) = inputs.body_speed {
        samples::check_len("body_speed", speed.len(), n)?;
        samples::check_len("body_speed_sigma", sigma.len(), n)?;
        if let Some(k) = (0..n).find(|&k| speed[k].is_finite() && !(sigma[k].is_finite() && sigma[k] > 0.0)) {
            return Err(FilterError::Setting(format!(
                "body speed sigma must be > 0 m/s where a speed is given (sample {k})"
            )));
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
    let states = settings.extras.states();
    if initial.sigma.len() != states {
        return Err(FilterError::Setting(format!(
            "{states} initial standard deviations needed (15, 3 per optional block, 1 for the clock offset), got {}",
            initial.sigma.len()
        )));
    }
    if settings.extras.temperature {
        let Some(temp) = inputs.temperature else {
            return Err(FilterError::Setting("the temperature coefficients need the temperature per sample".into()));
        };
        samples::check_len("temperature", temp.len(), n)?;
        samples::check_finite("temperature", temp, 1)?;
    }
    let c = initial.calibration.to_array();
    if !c.iter().all(|x| x.is_finite()) || c[..6].iter().any(|&s| s <= -0.5) {
        return Err(FilterError::Setting(
            "initial scale factors must be finite and > −0.5, coefficients finite".into(),
        ));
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
    if !(settings.time_offset_walk.is_finite() && settings.time_offset_walk >= 0.0) {
        return Err(FilterError::Setting("the time offset's random walk must be finite and >= 0 s/√s".into()));
    }
    if ![nm.accel_bias_time, nm.gyro_bias_time].iter().all(|&x| x > 0.0) {
        return Err(FilterError::Setting("bias correlation times must be > 0 s (infinite: random walks)".into()));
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
    // the clock offset's state, where it runs, is one more (the last): S = 15 + 3·E + 1
    match (settings.extras.blocks(), settings.extras.time_offset) {
        (0, false) => run_states::<15, 0>(n, inputs, initial, settings),
        (2, false) => run_states::<21, 2>(n, inputs, initial, settings),
        (4, false) => run_states::<27, 4>(n, inputs, initial, settings),
        (_, false) => run_states::<33, 6>(n, inputs, initial, settings),
        (0, true) => run_states::<16, 0>(n, inputs, initial, settings),
        (2, true) => run_states::<22, 2>(n, inputs, initial, settings),
        (4, true) => run_states::<28, 4>(n, inputs, initial, settings),
        (_, true) => run_states::<34, 6>(n, inputs, initial, settings),
    }
}

/// The nominal state over the sample interval ending at sample `k`, and the sensitivities of the
/// optional blocks over it (the calibration's corrections applied to both samples first).
#[inline(always)] // once per sample: for E = 0 it must be the bare mechanization step
fn advance<const E: usize>(
    mech: &Mechanization,
    state: &mut NominalState,
    calibration: &Calibration,
    extras: &Extras,
    inputs: &Inputs,
    k: usize,
) -> (Interval, [[f64; 3]; E]) {
    let (t, gyro, accel) = (inputs.t, inputs.gyro, inputs.accel);
    let dt = t[k] - t[k - 1];
    if E == 0 {
        return (mech.step(state, gyro[k - 1], gyro[k], accel[k - 1], accel[k], dt), [[0.0; 3]; E]);
    }
    let dtemp = |i: usize| inputs.temperature.map_or(0.0, |d| d[i]);
    let (d0, d1) = (dtemp(k - 1), dtemp(k));
    let (c0, c1) = (calibration.gyro_scaled(gyro[k - 1], d0), calibration.gyro_scaled(gyro[k], d1));
    let (w0, w1) = (calibration.aligned(c0), calibration.aligned(c1));
    let (f0, f1) = (calibration.accel(accel[k - 1], d0), calibration.accel(accel[k], d1));
    let interval = mech.step(state, w0, w1, f0, f1, dt);
    let s0 = calibration.sensitivities::<E>(extras, f0, c0, d0);
    let s1 = calibration.sensitivities::<E>(extras, f1, c1, d1);
    (interval, std::array::from_fn(|j| std::array::from_fn(|a| 0.5 * (s0[j][a] + s1[j][a]))))
}

/// The pass with S error states, E optional blocks of 3 (S = 15 + 3·E): its AVX2 instance where
/// the CPU has AVX2.
fn run_states<const S: usize, const E: usize>(
    n: usize,
    inputs: &Inputs,
    initial: &Initial,
    settings: &Settings,
) -> Result<Output, FilterError> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (detected just now); the body is the same safe code.
            return unsafe { run_states_avx2::<S, E>(n, inputs, initial, settings) };
        }
    }
    run_states_body::<S, E>(n, inputs, initial, settings)
}

/// `run_states_body` compiled for AVX2 (no FMA: each operation rounds as in the baseline).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_states_avx2<const S: usize, const E: usize>(
    n: usize,
    inputs: &Inputs,
    initial: &Initial,
    settings: &Settings,
) -> Result<Output, FilterError> {
    run_states_body::<S, E>(n, inputs, initial, settings)
}

/// P⁺'s upper triangle, the f64s an epoch keeps for the backward pass.
const fn packed_len(s: usize) -> usize {
    s * (s + 1) / 2
}

#[inline(always)]
fn run_states_body<const S: usize, const E: usize>(
    n: usize,
    inputs: &Inputs,
    initial: &Initial,
    settings: &Settings,
) -> Result<Output, FilterError> {
    let (t, gyro) = (inputs.t, inputs.gyro);
    let mech = settings.mechanization;
    let extras = settings.extras;
    let (fix_at, mut fix_reports) = schedule(t, inputs.positions.iter().map(|f| f.t), settings.time_offset);
    let (vel_at, mut vel_reports) = schedule(t, inputs.velocities.iter().map(|f| f.t), settings.time_offset);
    let flag = |m: Option<&[bool]>, k: usize| m.is_some_and(|m| m[k]);

    let mut out = Output { states: S, ..Output::default() };
    let mut state = initial.state;
    let mut calibration = initial.calibration;
    let mut p = Matrix::<S>::from_diagonal(&Vector::<S>::from_iterator(initial.sigma.iter().map(|s| s * s)));
    let mut trans = Transition::<S, E>::new(extras.gyro_blocks::<E>())
        .with_bias_times(settings.noise.accel_bias_time, settings.noise.gyro_bias_time);
    // epochs: one per interval, fix and velocity fix (reserved, so that growing never copies them)
    let expected = ((t[n - 1] - t[0]) / settings.epoch_interval) as usize + fix_at.len() + vel_at.len() + 2;
    let mut epochs: Vec<Epoch<S>> = buffers::with_capacity(expected);
    // the backward pass's inputs: per epoch P⁺ (upper triangle), per link the transition, per
    // applied row its gain
    let smooth = settings.smooth;
    let mut covariances: Vec<f64> = buffers::with_capacity(if smooth { expected * packed_len(S) } else { 0 });
    let mut transitions: Vec<Transition<S, E>> = buffers::with_capacity(if smooth { expected } else { 0 });
    let constraints = inputs.zero_velocity.is_some()
        || inputs.nonholonomic.is_some()
        || inputs.at_rest.is_some()
        || inputs.magnetometer.is_some()
        || inputs.body_speed.is_some();
    let row_guess = 3 * (fix_at.len() + vel_at.len() + if constraints { expected } else { 0 });
    let mut gains: Vec<Gain<S>> = buffers::with_capacity(if smooth { row_guess } else { 0 });
    let (mut fi, mut vi) = (0usize, 0usize);
    let mut rows: Vec<Row<S>> = Vec::with_capacity(3);
    let mut last_epoch_t = t[0];
    let mut rejected_in_a_row = 0usize;
    // the clock offset's state (the last), where it runs (a constant of the instance: the pass
    // without it is compiled as before). The offset's estimate moves the fixes: each is applied at
    // the sample nearest to t − offset with the offset as estimated when it comes due (not only
    // the offset it started from), so that the fixes' rows extrapolate p + v·dt over half a sample
    // at most, as without the state.
    let timed = S > N + 3 * E;
    let tc = S - 1;
    let mut offset = settings.time_offset;
    // the nominal acceleration (ENU, m/s²) over the last interval: the velocity fixes' column
    let mut accel_n = [0.0f64; 3];
    let comes_due = |tf: f64, offset: f64, k: usize| k + 1 >= n || tf - offset <= 0.5 * (t[k] + t[k + 1]);

    for k in 0..n {
        if k > 0 {
            let (interval, sensitivity) = advance::<E>(&mech, &mut state, &calibration, &extras, inputs, k);
            trans.step(&interval, &sensitivity);
            if timed {
                accel_n = std::array::from_fn(|i| interval.specific_force_n[i] + mech.gravity_n[i]);
            }
        }
        let fix_due = |fi: usize, offset: f64| {
            fi < fix_at.len()
                && if timed { comes_due(inputs.positions[fix_at[fi].1].t, offset, k) } else { fix_at[fi].0 == k }
        };
        let vel_due = |vi: usize, offset: f64| {
            vi < vel_at.len()
                && if timed { comes_due(inputs.velocities[vel_at[vi].1].t, offset, k) } else { vel_at[vi].0 == k }
        };
        let has_fix = fix_due(fi, offset);
        let has_vel = vel_due(vi, offset);
        let due = t[k] - last_epoch_t >= settings.epoch_interval * (1.0 - 1e-9);
        if !(k == 0 || k == n - 1 || has_fix || has_vel || due) {
            continue;
        }
        // propagate the covariance over the epoch, keep the smoother's link from the last one
        if k > 0 {
            let (mut pm, _) = trans.propagate_rows(&p);
            settings.noise.add_discrete(&mut pm, trans.elapsed);
            if timed {
                pm[(tc, tc)] += settings.time_offset_walk.powi(2) * trans.elapsed;
            }
            symmetrize(&mut pm);
            if smooth {
                // a covariance gone astray (a huge gap, noise settings far too small) would give
                // the smoother garbage: named, as when the RTS form's Cholesky factor refused it
                if !(0..S).all(|i| pm[(i, i)] > 0.0 && pm[(i, i)].is_finite()) {
                    return Err(FilterError::NotPositiveDefinite { t: t[k] });
                }
                transitions.push(trans);
            }
            p = pm;
            decay_biases(&mut state, &trans);
            trans.restart();
        }
        let p_minus = diag(&p);
        let mut dx = Vector::<S>::zeros();
        while fix_due(fi, offset) {
            let i = fix_at[fi].1;
            let fix = &inputs.positions[i];
            rows.clear();
            aiding::position_rows(&state, fix, fix.t - offset - t[k], settings.lever_arm, &mut rows);
            if timed {
                // the fix was taken δτ later than believed: the antenna −δτ·v further back (the
                // body rate from the gyro less its bias; scale factors and the Earth rate, parts in
                // 10³ of it, left out)
                let omega = std::array::from_fn(|a| gyro[k][a] - state.gyro_bias[a]);
                let v = aiding::antenna_velocity(&state, omega, settings.lever_arm);
                let axes = (0..3).filter(|&a| fix.position[a].is_finite());
                for (row, axis) in rows.iter_mut().zip(axes) {
                    row.h[tc] = -v[axis];
                }
            }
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
                let (nis, logdet, accepted) =
                    update(&mut p, &mut dx, &rows, &gate, settings.smooth.then_some(&mut gains));
                rejected_in_a_row = if accepted { 0 } else { rejected_in_a_row + 1 };
                let m = rows.len();
                out.log_likelihood -= 0.5 * (nis.min(gate[m - 1]) + logdet + m as f64 * LN_2PI);
                fix_reports[i] = FixReport { sample: Some(k), innovation, nis, rows: m, accepted };
            }
            fi += 1;
        }
        while vel_due(vi, offset) {
            let i = vel_at[vi].1;
            rows.clear();
            aiding::velocity_rows(&state, &inputs.velocities[i], &mut rows);
            if timed {
                let axes = (0..3).filter(|&a| inputs.velocities[i].velocity[a].is_finite());
                for (row, axis) in rows.iter_mut().zip(axes) {
                    row.h[tc] = -accel_n[axis];
                }
            }
            if !rows.is_empty() {
                let innovation = std::array::from_fn(|a| {
                    if inputs.velocities[i].velocity[a].is_finite() {
                        inputs.velocities[i].velocity[a] - state.v[a]
                    } else {
                        f64::NAN
                    }
                });
                let (nis, _, accepted) =
                    update(&mut p, &mut dx, &rows, &settings.fix_gate, settings.smooth.then_some(&mut gains));
                vel_reports[i] = FixReport { sample: Some(k), innovation, nis, rows: rows.len(), accepted };
            }
            vi += 1;
        }
        let constraint =
            |rows: &[Row<S>], counts: &mut Counts, p: &mut Matrix<S>, dx: &mut Vector<S>, gains: &mut Vec<Gain<S>>| {
                let (nis, _, accepted) = update(p, dx, rows, &settings.gate, settings.smooth.then_some(gains));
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
            constraint(&rows, &mut out.zero_velocity, &mut p, &mut dx, &mut gains);
        }
        if settings.zero_rate_sigma > 0.0 && flag(inputs.at_rest, k) {
            rows.clear();
            let earth_b = mat_vec(&transpose(&state.q.to_matrix()), mech.earth_rate_n);
            if E == 0 {
                aiding::zero_rate_rows(&state, gyro[k], earth_b, settings.zero_rate_sigma, &[], &mut rows);
            } else {
                let dtemp = inputs.temperature.map_or(0.0, |d| d[k]);
                let c = calibration.gyro_scaled(gyro[k], dtemp);
                let w = calibration.aligned(c);
                let columns = calibration.gyro_columns(&extras, c, dtemp);
                aiding::zero_rate_rows(&state, w, earth_b, settings.zero_rate_sigma, &columns, &mut rows);
            }
            constraint(&rows, &mut out.zero_rate, &mut p, &mut dx, &mut gains);
        }
        if flag(inputs.nonholonomic, k) {
            rows.clear();
            aiding::nonholonomic_rows(&state, &settings.vehicle_axes, settings.nonholonomic_sigma, &mut rows);
            constraint(&rows, &mut out.nonholonomic, &mut p, &mut dx, &mut gains);
        }
        if let Some((speed, sigma)) = inputs.body_speed {
            if speed[k].is_finite() {
                rows.clear();
                aiding::body_speed_rows(&state, settings.vehicle_axes[0], speed[k], sigma[k], &mut rows);
                constraint(&rows, &mut out.body_speed, &mut p, &mut dx, &mut gains);
            }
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
                    constraint(&rows, &mut out.magnetic_heading, &mut p, &mut dx, &mut gains);
                }
            }
        }
        reset(&mut state, &dx);
        if E > 0 {
            calibration.add(&extras, dx.as_slice());
        }
        if timed {
            offset += dx[tc];
        }
        if smooth {
            // P is symmetric: its columns are its rows
            for (i, col) in p.data.0.iter().enumerate() {
                covariances.extend_from_slice(&col[i..]);
            }
        }
        epochs.push(Epoch { k, state, calibration, offset, dx, p_plus: diag(&p), p_minus, gains_end: gains.len() });
        last_epoch_t = t[k];
    }

    // backward (the modified Bryson–Frazier form of the smoother): the adjoint λ and its
    // information Λ after epoch j's update give the smoothed correction δs_j = −P⁺_j·λ and
    // covariance P⁺_j − P⁺_j·Λ·P⁺_j; back through epoch j's rows, then through its link,
    // λ ← Φᵀ·λ, Λ ← Φᵀ·Λ·Φ. Zero after the last epoch (no later information).
    let ne = epochs.len();
    let mut ds = vec![Vector::<S>::zeros(); ne];
    let mut ps: Vec<[f64; S]> = epochs.iter().map(|e| e.p_plus).collect();
    if smooth {
        let mut lam = [0.0f64; S];
        let mut info: Rows<S> = [[0.0f64; S]; S];
        let mut informed = false; // λ, Λ still zero: nothing to subtract
        for j in (0..ne).rev() {
            if informed {
                let mut pp: Rows<S> = [[0.0f64; S]; S];
                let mut packed = covariances[j * packed_len(S)..(j + 1) * packed_len(S)].iter();
                for (i, row) in pp.iter_mut().enumerate() {
                    for (v, &x) in row[i..].iter_mut().zip(&mut packed) {
                        *v = x;
                    }
                }
                linalg::mirror_upper(&mut pp);
                let c = linalg::sym_mat_vec(&pp, &lam);
                ds[j] = Vector::<S>::from(c.map(|x| -x));
                let q = linalg::quadratic_diagonal(&pp, &info);
                ps[j] = std::array::from_fn(|i| pp[i][i] - q[i]);
            }
            if j == 0 {
                break;
            }
            for g in gains[epochs[j - 1].gains_end..epochs[j].gains_end].iter().rev() {
                linalg::row_backward(&mut lam, &mut info, &g.h, &g.k, g.s, g.nu);
                informed = true;
            }
            if informed {
                let tr = &transitions[j - 1];
                lam = tr.transpose_vec(&lam);
                info = tr.congruence_transpose_rows(&info);
            }
        }
    }
    drop(covariances);
    drop(transitions);
    drop(gains);
    write_output::<S, E>(inputs, &mech, &extras, settings.forward_output, &epochs, &ds, &ps, &mut out);
    out.fixes = fix_reports;
    out.velocities = vel_reports;
    Ok(out)
}

fn transpose(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[j][i]))
}

#[allow(clippy::too_many_arguments)]
#[inline(always)] // the per-sample loop, in the pass's AVX2 instance too
fn write_output<const S: usize, const E: usize>(
    inputs: &Inputs,
    mech: &Mechanization,
    extras: &Extras,
    forward: bool,
    epochs: &[Epoch<S>],
    ds: &[Vector<S>],
    ps: &[[f64; S]],
    out: &mut Output,
) {
    let t = inputs.t;
    let n = t.len();
    out.position = buffers::with_capacity(3 * n);
    out.velocity = buffers::with_capacity(3 * n);
    out.quaternion = buffers::with_capacity(4 * n);
    out.position_sigma = buffers::with_capacity(3 * n);
    if forward {
        out.forward_position = buffers::with_capacity(3 * n);
        out.forward_position_sigma = buffers::with_capacity(3 * n);
    }
    let emit = |s: &NominalState, corr: &Vector<S>, var: [f64; 3], fvar: [f64; 3], out: &mut Output| {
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
    let pos_var = |d: &[f64; S]| [d[POS], d[POS + 1], d[POS + 2]];
    for (j, e) in epochs.iter().enumerate() {
        let mut s = e.state;
        emit(&s, &ds[j], pos_var(&ps[j]), pos_var(&e.p_plus), out);
        let Some(next) = epochs.get(j + 1) else { break };
        let end = ds[j + 1] + next.dx;
        let span = t[next.k] - t[e.k];
        for i in e.k + 1..next.k {
            advance::<E>(mech, &mut s, &e.calibration, extras, inputs, i);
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
        if E > 0 {
            let mut c = e.calibration;
            c.add(extras, ds[j].as_slice());
            out.epoch_calibration.extend_from_slice(&c.to_array());
        }
        if S > N + 3 * E {
            out.epoch_time_offset.push(e.offset + ds[j][S - 1]);
            out.forward_time_offset.push(e.offset);
            out.forward_time_offset_sigma.push(e.p_plus[S - 1].max(0.0).sqrt());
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
        /// T − T_ref (K): a ramp of 3 K over the 10 s
        dtemp: Vec<f64>,
        truth: Vec<NominalState>,
    }

    /// A board accelerating and turning (100 Hz, 10 s); the truth is the mechanization of the
    /// samples with the true biases (and scale factors and temperature coefficients) removed.
    fn case_with(true_state: NominalState, true_calibration: Calibration) -> Case {
        case_moving(true_state, true_calibration, false)
    }

    /// `brisk`: the board speeds up, brakes and swerves (1.5–2 m/s² at 0.2–0.4 Hz, turning at up to
    /// 0.5 rad/s), so that a clock offset shows: a shifted fix disagrees with the samples by the
    /// jerk times the shift (3 m/s³ · 20 ms), which the slow case's 0.25 m/s³ hides among the biases.
    fn case_moving(true_state: NominalState, true_calibration: Calibration, brisk: bool) -> Case {
        let n = 1001;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        let gyro: Vec<[f64; 3]> = if brisk {
            t.iter().map(|&s| [0.05 * (0.7 * s).sin(), 0.03 * (1.3 * s).cos(), 0.5 * (1.7 * s).sin()]).collect()
        } else {
            t.iter().map(|&s| [0.05 * (0.7 * s).sin(), 0.03 * (1.3 * s).cos(), 0.3 * (0.4 * s).sin()]).collect()
        };
        let accel: Vec<[f64; 3]> = if brisk {
            t.iter().map(|&s| [2.0 * (1.5 * s).cos(), 1.5 * (2.1 * s).sin(), 9.80665 + 0.3 * (1.1 * s).sin()]).collect()
        } else {
            t.iter().map(|&s| [0.5 * (0.5 * s).cos(), 0.2 * (0.9 * s).sin(), 9.80665 + 0.1 * (1.1 * s).sin()]).collect()
        };
        let dtemp: Vec<f64> = t.iter().map(|&s| 0.3 * s).collect();
        let mut c = Case { t, gyro, accel, dtemp, truth: vec![true_state] };
        let all = Extras { scale_factors: true, temperature: true, misalignment: true, time_offset: false };
        let mech = Mechanization::default();
        let mut s = true_state;
        for k in 1..n {
            advance::<6>(&mech, &mut s, &true_calibration, &all, &case_inputs(&c, &[]), k);
            c.truth.push(s);
        }
        c
    }

    fn case(true_state: NominalState) -> Case {
        case_with(true_state, Calibration::default())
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
            body_speed: None,
            temperature: Some(&c.dtemp),
        }
    }

    fn settings(smooth: bool) -> Settings {
        Settings {
            mechanization: Mechanization::default(),
            noise: NoiseModel {
                accel_noise: 0.0,
                gyro_noise: 0.0,
                accel_bias_walk: 0.0,
                gyro_bias_walk: 0.0,
                accel_bias_time: f64::INFINITY,
                gyro_bias_time: f64::INFINITY,
            },
            epoch_interval: 0.05,
            lever_arm: [0.0; 3],
            time_offset: 0.0,
            time_offset_walk: 0.0,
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
            extras: Extras::default(),
        }
    }

    fn perturb(s: &NominalState, dx: &[f64]) -> NominalState {
        let mut out = *s;
        reset(&mut out, &Vector::<N>::from_row_slice(&dx[..N]));
        out
    }

    /// With no process noise the whole path is a function of the initial state, and the smoother
    /// must give the batch maximum a posteriori estimate: Gauss–Newton on the S initial errors
    /// with the same prior and fixes. Returns the batch's initial error and the smoother's output.
    fn smoother_and_batch(extras: Extras, true_calibration: Calibration, sigma: &[f64]) -> (Vec<f64>, Output) {
        smoother_and_batch_with(extras, true_calibration, sigma, 0.0, false, 1e-3)
    }

    /// The same with the fixes' clock `true_offset` s ahead of the IMU's (a fix of the position at
    /// IMU time t is stamped t + offset, the last taken early enough that its stamp lies inside); the
    /// batch predicts a fix at t_f − δτ (δτ its state, where `extras.time_offset`; 0 else),
    /// interpolating its path between samples.
    fn smoother_and_batch_with(
        extras: Extras,
        true_calibration: Calibration,
        sigma: &[f64],
        true_offset: f64,
        brisk: bool,
        batch_tol: f64,
    ) -> (Vec<f64>, Output) {
        let truth0 = NominalState::new(
            Quaternion::from_rotation_vector([0.001, -0.002, 0.5]),
            [1.05, 0.45, 0.02],
            [2.2, -1.1, 0.3],
            [0.003, -0.002, 0.005],
            [0.0002, -0.0001, 0.0003],
        );
        let c = case_moving(truth0, true_calibration, brisk);
        let mut guess = NominalState::new(
            Quaternion::from_rotation_vector([0.0, 0.0, 0.5]),
            [1.0, 0.5, 0.0],
            [2.0, -1.0, 0.3],
            [0.0; 3],
            [0.0; 3],
        );
        if brisk {
            // a fifth of the errors: the brisk motion's larger specific force makes the filter's
            // single linearisation of the attitude error differ from the batch's iterations more
            let part = |g: [f64; 3], t: [f64; 3]| std::array::from_fn(|i| t[i] + 0.2 * (g[i] - t[i]));
            guess = NominalState::new(
                Quaternion::from_rotation_vector([0.0008, -0.0016, 0.5]),
                part(guess.v, truth0.v),
                part(guess.p, truth0.p),
                part(guess.accel_bias, truth0.accel_bias),
                part(guess.gyro_bias, truth0.gyro_bias),
            );
        }
        let ns = extras.states();
        assert_eq!(sigma.len(), ns);
        let mut rng = Lcg(7);
        // the last fix's position a few samples before the end, so that its stamp lies inside
        let last = c.t.len() - 1 - (true_offset / 0.01).ceil() as usize;
        let positions: Vec<PositionFix> = (0..=20)
            .map(|i| {
                let k = (i * 50).min(last);
                let p = c.truth[k].p;
                PositionFix {
                    t: c.t[k] + true_offset,
                    position: [p[0] + 0.01 * rng.next(), p[1] + 0.01 * rng.next(), p[2] + 0.01 * rng.next()],
                    sigma: [0.02; 3],
                }
            })
            .collect();
        let inputs = case_inputs(&c, &positions);
        let mut set = settings(true);
        set.extras = extras;
        let initial = Initial { state: guess, calibration: Calibration::default(), sigma: sigma.to_vec() };
        let out = run(&inputs, &initial, &set).unwrap();

        // batch: positions at the fixes as a function of the initial error x
        let mech = Mechanization::default();
        let all = Extras { scale_factors: true, temperature: true, misalignment: true, time_offset: false };
        let path = |x: &[f64]| -> Vec<[f64; 3]> {
            let mut s = perturb(&guess, x);
            let mut cal = Calibration::default();
            cal.add(&extras, x);
            let mut ps = vec![s.p];
            for k in 1..c.t.len() {
                advance::<6>(&mech, &mut s, &cal, &all, &inputs, k);
                ps.push(s.p);
            }
            ps
        };
        // the positions at the fixes: at t_f − δτ, between two samples
        let offset_col = extras.time_offset_column();
        let predict = |x: &[f64]| -> Vec<[f64; 3]> {
            let ps = path(x);
            let shift = offset_col.map_or(0.0, |col| x[col]);
            positions
                .iter()
                .map(|f| {
                    let tau = f.t - shift;
                    let j = c.t.partition_point(|&s| s <= tau).clamp(1, c.t.len() - 1) - 1;
                    let w = (tau - c.t[j]) / (c.t[j + 1] - c.t[j]);
                    std::array::from_fn(|ax| ps[j][ax] * (1.0 - w) + ps[j + 1][ax] * w)
                })
                .collect()
        };
        let mut x = vec![0.0; ns];
        for _ in 0..4 {
            let base = predict(&x);
            let m = positions.len() * 3;
            let mut a = nalgebra::DMatrix::<f64>::zeros(m + ns, ns);
            let mut b = nalgebra::DVector::<f64>::zeros(m + ns);
            for j in 0..ns {
                let mut xp = x.clone();
                xp[j] += 1e-6;
                let pp = predict(&xp);
                for (i, _) in positions.iter().enumerate() {
                    for ax in 0..3 {
                        a[(3 * i + ax, j)] = (pp[i][ax] - base[i][ax]) / 1e-6 / 0.02;
                    }
                }
                a[(m + j, j)] = 1.0 / sigma[j];
                b[m + j] = -x[j] / sigma[j];
            }
            for (i, f) in positions.iter().enumerate() {
                for ax in 0..3 {
                    b[3 * i + ax] = (f.position[ax] - base[i][ax]) / 0.02;
                }
            }
            let step = a.svd(true, true).solve(&b, 1e-12).unwrap();
            for j in 0..ns {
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
        assert!(worst < batch_tol, "smoother differs from the batch solution by up to {worst} m");
        // the forward filter alone does not: at the start it has seen only the first fix
        let fwd_start = (0..3).map(|ax| (out.forward_position[3 * 25 + ax] - batch[25][ax]).abs()).fold(0.0, f64::max);
        assert!(fwd_start > 10.0 * worst, "forward {fwd_start} vs smoothed {worst}");
        // biases: smoothed at the start equal the batch's, to a small part of their own σ (the
        // brisk motion's: to a tenth, its gyro bias told to 2·10⁻⁴ rad/s, where the one
        // linearisation and the iterations differ by some 10⁻⁶)
        let part = if brisk { 0.1 } else { 0.02 };
        for ax in 0..3 {
            let (sa, sg) = (out.epoch_sigma[ACC_BIAS + ax], out.epoch_sigma[GYRO_BIAS + ax]);
            assert!(
                (out.epoch_accel_bias[ax] - guess.accel_bias[ax] - x[ACC_BIAS + ax]).abs() < part * sa,
                "{:?} vs {:?} (σ {sa})",
                &out.epoch_accel_bias[..3],
                &x[ACC_BIAS..ACC_BIAS + 3]
            );
            assert!(
                (out.epoch_gyro_bias[ax] - guess.gyro_bias[ax] - x[GYRO_BIAS + ax]).abs() < part * sg,
                "{:?} vs {:?} (σ {sg})",
                &out.epoch_gyro_bias[..3],
                &x[GYRO_BIAS..GYRO_BIAS + 3]
            );
        }
        (x, out)
    }

    /// The pass (the modified Bryson–Frazier smoother) against the Rauch–Tung–Striebel textbook
    /// computation in double precision with dense matrices (Φ formed, P⁻ = Φ·P⁺·Φᵀ + Q, the gain
    /// C = P⁺·Φᵀ·(P⁻)⁻¹ by an inverse, P^s = P⁺ + C·(P^s_{j+1} − P⁻)·Cᵀ), on the accelerating,
    /// turning board with process noise and fixes every 0.5 s: the smoothed positions at the
    /// epochs agree to 1e-12 of the corrections' size, the σ to 1e-9 relative, the forward filter
    /// to rounding (1e-9).
    #[test]
    fn smoother_equals_the_dense_textbook_recursion() {
        dense_textbook_recursion(f64::INFINITY, f64::INFINITY);
    }

    /// The same with Gauss–Markov biases (correlation times 2 s and 3 s over the 10 s: the bias
    /// blocks of Φ decay to e^(−5) and e^(−3.3) and every structured product must carry them).
    #[test]
    fn smoother_equals_the_dense_textbook_recursion_with_gauss_markov_biases() {
        dense_textbook_recursion(2.0, 3.0);
    }

    fn dense_textbook_recursion(tau_a: f64, tau_g: f64) {
        let truth0 = NominalState::new(
            Quaternion::from_rotation_vector([0.01, -0.02, 0.5]),
            [1.0, 0.5, 0.0],
            [2.0, -1.0, 0.3],
            [0.003, -0.002, 0.005],
            [0.0002, -0.0001, 0.0003],
        );
        let c = case(truth0);
        let mut rng = Lcg(3);
        let positions: Vec<PositionFix> = (0..=20)
            .map(|i| {
                let p = c.truth[i * 50].p;
                PositionFix { t: c.t[i * 50], position: p.map(|x| x + 0.05 * rng.next()), sigma: [0.05; 3] }
            })
            .collect();
        let inputs = case_inputs(&c, &positions);
        let mut set = settings(true);
        set.noise = NoiseModel {
            accel_noise: 0.02,
            gyro_noise: 0.002,
            accel_bias_walk: 1e-3,
            gyro_bias_walk: 1e-4,
            accel_bias_time: tau_a,
            gyro_bias_time: tau_g,
        };
        set.epoch_interval = 0.1;
        let guess = NominalState::new(
            Quaternion::from_rotation_vector([0.0, 0.0, 0.45]),
            [1.1, 0.4, 0.0],
            [2.1, -0.9, 0.2],
            [0.0; 3],
            [0.0; 3],
        );
        let init = Initial { state: guess, calibration: Calibration::default(), sigma: SIGMA15.to_vec() };
        let out = run(&inputs, &init, &set).unwrap();

        // the reference: forward with dense products, then the textbook backward recursion
        let (t, n) = (&c.t, c.t.len());
        let mech = Mechanization::default();
        let mut state = guess;
        let mut p = Matrix::<N>::from_diagonal(&Vector::<N>::from_iterator(SIGMA15.iter().map(|s| s * s)));
        let mut trans = Transition::<N, 0>::default().with_bias_times(tau_a, tau_g);
        let mut epochs: Vec<(usize, NominalState, Vector<N>, Matrix<N>)> = Vec::new();
        let mut links: Vec<(Matrix<N>, Matrix<N>, Matrix<N>)> = Vec::new(); // Φ, P⁺ before, P⁻ after
        let mut last = t[0];
        let mut rows: Vec<Row<N>> = Vec::new();
        for k in 0..n {
            if k > 0 {
                let (interval, sens) =
                    advance::<0>(&mech, &mut state, &Calibration::default(), &Extras::default(), &inputs, k);
                trans.step(&interval, &sens);
            }
            let fix = positions.iter().find(|f| f.t == t[k]);
            if !(k == 0 || k == n - 1 || fix.is_some() || t[k] - last >= set.epoch_interval * (1.0 - 1e-9)) {
                continue;
            }
            if k > 0 {
                let phi = trans.matrix();
                let mut pm = phi * p * phi.transpose();
                set.noise.add_discrete(&mut pm, trans.elapsed);
                pm = (pm + pm.transpose()) * 0.5;
                links.push((phi, p, pm));
                p = pm;
                // the nominal biases decay as Φ's bias blocks (the epoch's e^(−Δt/τ))
                for i in 0..3 {
                    state.accel_bias[i] *= (-trans.elapsed / tau_a).exp();
                    state.gyro_bias[i] *= (-trans.elapsed / tau_g).exp();
                }
                trans = Transition::default().with_bias_times(tau_a, tau_g);
            }
            let mut dx = Vector::<N>::zeros();
            if let Some(f) = fix {
                rows.clear();
                aiding::position_rows(&state, f, 0.0, [0.0; 3], &mut rows);
                assert!(update(&mut p, &mut dx, &rows, &[f64::INFINITY; 3], None).2);
            }
            reset(&mut state, &dx);
            epochs.push((k, state, dx, p));
            last = t[k];
        }
        let ne = epochs.len();
        assert_eq!(out.epoch_t.len(), ne);
        let mut ds = vec![Vector::<N>::zeros(); ne];
        let mut ps = vec![epochs[ne - 1].3; ne];
        for j in (0..ne - 1).rev() {
            let (phi, pp, pm) = &links[j];
            let gain = pp * phi.transpose() * pm.try_inverse().unwrap();
            ds[j] = gain * (ds[j + 1] + epochs[j + 1].2);
            ps[j] = pp + gain * (ps[j + 1] - pm) * gain.transpose();
        }
        let size = ds.iter().map(|d| d.fixed_rows::<3>(POS).abs().max()).fold(0.0, f64::max);
        assert!(size > 0.01, "the smoother corrects the path by {size} m");
        let (mut worst_p, mut worst_s, mut worst_f) = (0.0f64, 0.0f64, 0.0f64);
        for (j, (k, s, _, pplus)) in epochs.iter().enumerate() {
            for ax in 0..3 {
                worst_p = worst_p.max((out.position[3 * k + ax] - (s.p[ax] + ds[j][POS + ax])).abs());
                worst_f = worst_f.max((out.forward_position[3 * k + ax] - s.p[ax]).abs());
                let fsig = pplus[(POS + ax, POS + ax)].sqrt();
                worst_f = worst_f.max((out.forward_position_sigma[3 * k + ax] - fsig).abs() / fsig);
            }
            for i in 0..N {
                let sig = ps[j][(i, i)].sqrt();
                worst_s = worst_s.max((out.epoch_sigma[N * j + i] - sig).abs() / sig);
            }
        }
        // all in double precision (3.6e-15 m and 2.3e-12 here): the two forms of the smoother
        // are the same algebra, rounded differently
        assert!(worst_p < 1e-12 * size, "smoothed positions differ by {worst_p} m (corrections {size} m)");
        assert!(worst_s < 1e-9, "smoothed σ differ by {worst_s} (relative)");
        assert!(worst_f < 1e-9, "forward filter differs by {worst_f}");
    }

    const SIGMA15: [f64; 15] = [0.5, 0.5, 0.5, 0.2, 0.2, 0.2, 0.03, 0.03, 0.03, 0.1, 0.1, 0.1, 0.01, 0.01, 0.01];

    #[test]
    fn smoother_equals_batch_least_squares_without_process_noise() {
        let (_, out) = smoother_and_batch(Extras::default(), Calibration::default(), &SIGMA15);
        assert_eq!(out.states, 15);
        for ax in 0..3 {
            let sg = out.epoch_sigma[GYRO_BIAS + ax];
            assert!(sg < 0.5 * SIGMA15[GYRO_BIAS + ax], "the fixes say something of the gyro bias");
        }
        assert!(out.epoch_calibration.is_empty());
    }

    /// The same with the 12 optional states, a true scale error on every axis and a true
    /// temperature coefficient under a 3 K ramp: the smoothed constants at the start equal the
    /// batch's, and those the fixes see (the gyro z scale of a 0.3 rad/s turn, the temperature
    /// coefficients of the accelerometer's x and y) come out near the truth.
    #[test]
    fn smoother_equals_batch_with_scale_factors_and_temperature_coefficients() {
        let truth = Calibration {
            accel_scale: [0.004, -0.003, 0.002],
            gyro_scale: [0.01, -0.008, 0.01],
            accel_temperature: [0.004, -0.003, 0.002],
            gyro_temperature: [2e-5, -1e-5, 3e-5],
            ..Calibration::default()
        };
        let mut sigma = SIGMA15.to_vec();
        sigma.extend([0.01; 3]); // accelerometer scale
        sigma.extend([0.02; 3]); // gyro scale
        sigma.extend([0.01; 3]); // accelerometer m/s²/K
        sigma.extend([1e-4; 3]); // gyro rad/s/K
        let extras = Extras { scale_factors: true, temperature: true, misalignment: false, time_offset: false };
        let (x, out) = smoother_and_batch(extras, truth, &sigma);
        assert_eq!(out.states, 27);
        let est = &out.epoch_calibration[..12];
        for j in 0..12 {
            let s = out.epoch_sigma[N + j];
            assert!((est[j] - x[N + j]).abs() < 0.02 * s, "state {}: {} vs batch {} (σ {s})", N + j, est[j], x[N + j]);
        }
        // consistent with the truth (within 3σ), and the fixes tell the vertical accelerometer's
        // scale and temperature coefficient (the 1 g it reads under a 3 K ramp) better than the
        // prior; over 10 s the rest stay near their priors (the Python tests recover them on
        // longer simulated walks)
        let t = truth.to_array();
        for j in 0..12 {
            let s = out.epoch_sigma[N + j];
            assert!((est[j] - t[j]).abs() < 3.0 * s, "state {}: {} vs truth {} (σ {s})", N + j, est[j], t[j]);
        }
        assert!(out.epoch_sigma[N + 8] < 0.5 * sigma[N + 8] && out.epoch_sigma[N + 2] < 0.8 * sigma[N + 2]);
        // and the smaller problems: scale factors alone, temperature coefficients alone
        for (extras, from) in [
            (Extras { scale_factors: true, temperature: false, misalignment: false, time_offset: false }, 0),
            (Extras { scale_factors: false, temperature: true, misalignment: false, time_offset: false }, 6),
        ] {
            let mut sig = SIGMA15.to_vec();
            sig.extend_from_slice(&sigma[N + from..N + from + 6]);
            let (x, out) = smoother_and_batch(extras, truth, &sig);
            assert_eq!(out.states, 21);
            for j in 0..6 {
                let s = out.epoch_sigma[N + j];
                assert!((out.epoch_calibration[from + j] - x[N + j]).abs() < 0.02 * s);
            }
        }
    }

    /// The gyro's misalignment alone (21 states) and with the other blocks (33): the smoothed
    /// constants at the start equal the batch's and lie within 3σ of the truth, and the two the
    /// 0.3 rad/s turn about z shows most (m_xz, m_yz: x and y read a part of it, a tilt rate of
    /// 10⁻³ rad/s) come out within half their true value of it (the prior's mean, 0, is a whole
    /// value off; their σ, below the prior's, is wider: it also covers the biases they trade with).
    #[test]
    fn smoother_equals_batch_with_gyro_misalignment() {
        // small (0.03–0.17°), so that the filter's linearisation is the batch's
        let truth =
            Calibration { gyro_misalignment: [0.001, 0.003, -0.001, -0.002, 0.0005, 0.0015], ..Calibration::default() };
        let prior = 0.01;
        for extras in [
            Extras { misalignment: true, ..Extras::default() },
            Extras { scale_factors: true, temperature: true, misalignment: true, time_offset: false },
        ] {
            let mut sigma = SIGMA15.to_vec();
            if extras.scale_factors {
                sigma.extend([0.01; 3]);
                sigma.extend([0.02; 3]);
                sigma.extend([0.01; 3]);
                sigma.extend([1e-4; 3]);
            }
            sigma.extend([prior; 6]);
            let (x, out) = smoother_and_batch(extras, truth, &sigma);
            let col = extras.misalignment_column().unwrap();
            assert_eq!(out.states, col + 6);
            // the states' order: (m_xy, m_yz, m_zx), (m_xz, m_yx, m_zy); epoch_calibration's the struct's
            let mut batch = Calibration::default();
            batch.add(&extras, &x);
            let est = &out.epoch_calibration[12..18];
            let t = truth.gyro_misalignment;
            for (m, &j) in [0usize, 3, 4, 1, 2, 5].iter().enumerate() {
                let s = out.epoch_sigma[col + m];
                let b = batch.gyro_misalignment[j];
                assert!((est[j] - b).abs() < 0.02 * s, "misalignment {j}: {} vs batch {b} (σ {s})", est[j]);
                assert!((est[j] - t[j]).abs() < 3.0 * s, "misalignment {j}: {} vs truth {} (σ {s})", est[j], t[j]);
            }
            for (j, m) in [(1usize, 3usize), (3, 1)] {
                let s = out.epoch_sigma[col + m];
                assert!(
                    s < prior && (est[j] - t[j]).abs() < 0.5 * t[j].abs(),
                    "misalignment {j}: {} vs truth {} (σ {s})",
                    est[j],
                    t[j]
                );
            }
        }
    }

    /// The clock offset's state on the brisk board, its prior 0 ± 50 ms, fixes stamped 4 ms (within
    /// half a sample: the fixes stay at their samples) and 23 ms (2.3 samples: they move as the
    /// estimate does) after the positions they give. Alone (16 states) and after the
    /// misalignment's blocks (22): the smoothed path equals the batch's (to 0.5 mm at 4 ms; to 2 mm
    /// at 23 ms, where the filter's one linearisation about its forward estimate, still off by the
    /// shift at the first fixes, meets the batch's iterations), the smoothed offset equals the
    /// batch's (to 2 %, 10 % of its σ) and the truth (within 3σ), its σ (6 ms: 21 fixes of 2 cm
    /// 0.5 s apart on a board at 2–4 m/s) below 0.15 of the prior's; the forward filter ends within σ
    /// of it with the same σ.
    #[test]
    fn smoother_equals_batch_with_the_clock_offset() {
        let prior = 0.05;
        for (true_offset, batch_tol, part) in [(0.004, 5e-4, 0.02), (0.023, 2e-3, 0.1)] {
            for extras in [
                Extras { time_offset: true, ..Extras::default() },
                Extras { misalignment: true, time_offset: true, ..Extras::default() },
            ] {
                let mut sigma = SIGMA15.to_vec();
                if extras.misalignment {
                    sigma.extend([0.01; 6]);
                }
                sigma.push(prior);
                let (x, out) =
                    smoother_and_batch_with(extras, Calibration::default(), &sigma, true_offset, true, batch_tol);
                let col = extras.time_offset_column().unwrap();
                assert_eq!(out.states, col + 1);
                let ne = out.epoch_t.len();
                assert_eq!(out.epoch_time_offset.len(), ne);
                let (est, s) = (out.epoch_time_offset[0], out.epoch_sigma[col]);
                assert!((est - x[col]).abs() < part * s, "offset {est} vs batch {} (σ {s})", x[col]);
                assert!((est - true_offset).abs() < 3.0 * s, "offset {est} vs truth {true_offset} (σ {s})");
                assert!(s < 0.15 * prior, "σ {s}");
                // a random constant: the same smoothed value at every epoch; the forward one converges to it
                assert!((out.epoch_time_offset[ne - 1] - est).abs() < 1e-9);
                let (fwd, fs) = (out.forward_time_offset[ne - 1], out.forward_time_offset_sigma[ne - 1]);
                assert!((fwd - est).abs() < s && (fs - s).abs() < 0.1 * s, "forward {fwd} ± {fs} vs {est} ± {s}");
            }
        }
    }

    /// The clock offset's random walk: the forward σ of the offset grows between the fixes (and
    /// the smoothed estimate may vary), where a random constant's only shrinks.
    #[test]
    fn clock_offset_random_walk_adds_its_noise() {
        let mut sigma = SIGMA15.to_vec();
        sigma.push(0.05);
        let c = case(NominalState::new(Quaternion::IDENTITY, [1.0, 0.0, 0.0], [0.0; 3], [0.0; 3], [0.0; 3]));
        let positions: Vec<PositionFix> =
            (0..=4).map(|i| PositionFix { t: c.t[i * 250], position: c.truth[i * 250].p, sigma: [0.02; 3] }).collect();
        let inputs = case_inputs(&c, &positions);
        let init = Initial { state: c.truth[0], calibration: Calibration::default(), sigma };
        let mut set = settings(true);
        set.extras = Extras { time_offset: true, ..Extras::default() };
        let constant = run(&inputs, &init, &set).unwrap();
        set.time_offset_walk = 0.01;
        let walk = run(&inputs, &init, &set).unwrap();
        let f = |o: &Output| o.forward_time_offset_sigma.clone();
        let (fc, fw) = (f(&constant), f(&walk));
        assert!(fc.windows(2).all(|w| w[1] <= w[0] + 1e-15), "a constant's σ never grows");
        // between two fixes 2.5 s apart the walk adds 0.01²·2.5 s² of variance: σ grows
        let grows = fw.windows(2).filter(|w| w[1] > w[0]).count();
        assert!(grows > 10, "{grows} epochs with a growing σ");
        let last = fw.len() - 1;
        assert!(fw[last] > fc[last], "{} vs {}", fw[last], fc[last]);
        set.time_offset_walk = -1.0;
        assert!(run(&inputs, &init, &set).is_err());
    }

    /// The transition's columns of the biases and of the optional states against finite
    /// differences of the mechanization itself (the samples corrected by a perturbed
    /// calibration, or with perturbed biases, integrated over 0.2 s, 20 samples): what is
    /// integrated once (velocity rows of the accelerometer's columns, attitude rows of the gyro's)
    /// to 0.5 % of the column (each interval's attitude is taken at its start: the bias columns
    /// differ by 0.15 %), what is integrated twice (position rows; velocity rows of the gyro's
    /// columns) to 10 %: Φ's first-order steps (δp += δv·dt) lag the trapezoid by half a sample
    /// in 20 (the gyro bias column differs by 5 %).
    #[test]
    fn transition_of_biases_and_optional_states_matches_finite_differences() {
        let start = NominalState::new(
            Quaternion::from_rotation_vector([0.1, -0.2, 0.7]),
            [1.0, 0.5, 0.1],
            [0.0; 3],
            [0.01, -0.02, 0.03],
            [0.001, 0.002, -0.001],
        );
        let c = case(start);
        let inputs = case_inputs(&c, &[]);
        // every block at a calibration without misalignment (the scale factors' and temperature
        // coefficients' columns leave out what passes through it), and the misalignment alone at one
        let all = Extras { scale_factors: true, temperature: true, misalignment: true, time_offset: false };
        let scaled = Calibration {
            accel_scale: [0.01, -0.02, 0.005],
            gyro_scale: [0.02, 0.01, -0.01],
            accel_temperature: [0.003, 0.001, -0.002],
            gyro_temperature: [1e-4, -2e-4, 5e-5],
            ..Calibration::default()
        };
        let misaligned =
            Calibration { gyro_misalignment: [0.01, -0.008, 0.005, 0.012, -0.006, 0.009], ..Calibration::default() };
        transition_matches_finite_differences::<33, 6>(&start, &inputs, all, scaled);
        let alone = Extras { misalignment: true, ..Extras::default() };
        transition_matches_finite_differences::<21, 2>(&start, &inputs, alone, misaligned);
    }

    fn transition_matches_finite_differences<const S: usize, const E: usize>(
        start: &NominalState,
        inputs: &Inputs,
        extras: Extras,
        cal: Calibration,
    ) {
        let start = *start;
        let gyro_block = extras.gyro_blocks::<E>();
        let mech = Mechanization::default();
        let steps = 20;
        let integrate = |s0: NominalState, cal: &Calibration| {
            let mut s = s0;
            let mut tr = Transition::<S, E>::new(gyro_block);
            for k in 301..=300 + steps {
                let (iv, sens) = advance::<E>(&mech, &mut s, cal, &extras, inputs, k);
                tr.step(&iv, &sens);
            }
            (s, tr)
        };
        let (base, tr) = integrate(start, &cal);
        let phi = tr.matrix();
        let eps = 1e-7;
        for j in ACC_BIAS..S {
            let mut dx = [0.0; S];
            dx[j] = eps;
            let mut cal2 = cal;
            cal2.add(&extras, &dx);
            let (moved, _) = integrate(perturb(&start, &dx), &cal2);
            // true (moved) minus estimated (base): δp, δv, φ with R_moved = exp([φ×])·R_base
            let dq = moved.q * base.q.conj();
            let sign = if dq.w < 0.0 { -2.0 } else { 2.0 };
            let numeric: Vec<f64> = (0..3)
                .map(|a| moved.p[a] - base.p[a])
                .chain((0..3).map(|a| moved.v[a] - base.v[a]))
                .chain([dq.x, dq.y, dq.z].map(|x| sign * x))
                .map(|d| d / eps)
                .collect();
            let column: Vec<f64> = (0..9).map(|i| phi[(i, j)]).collect();
            let scale = column.iter().chain(&numeric).fold(0.0f64, |m, x| m.max(x.abs())).max(1e-12);
            for i in 0..9 {
                // a gyro-like column reaches the velocity through the attitude: integrated twice
                let gyro_like = if j < N { j >= GYRO_BIAS } else { gyro_block[(j - N) / 3] };
                let tol = if i < 3 || (i < 6 && gyro_like) { 0.1 } else { 5e-3 };
                assert!(
                    (numeric[i] - column[i]).abs() < tol * scale,
                    "state {j}, row {i}: numeric {} vs Φ {} (column scale {scale})",
                    numeric[i],
                    column[i]
                );
            }
        }
    }

    /// The zero-rate row's columns of the gyro's optional states against finite differences of
    /// the corrected sample: every block at a calibration without misalignment (the scale
    /// factors' columns leave out what passes through it), and the misalignment alone at one.
    #[test]
    fn zero_rate_jacobian_of_optional_states_matches_finite_differences() {
        let all = Extras { scale_factors: true, temperature: true, misalignment: true, time_offset: false };
        let scaled = Calibration {
            gyro_scale: [0.02, 0.01, -0.01],
            gyro_temperature: [1e-4, -2e-4, 5e-5],
            ..Calibration::default()
        };
        let misaligned =
            Calibration { gyro_misalignment: [0.01, -0.008, 0.005, 0.012, -0.006, 0.009], ..Calibration::default() };
        let alone = Extras { misalignment: true, ..Extras::default() };
        let s = NominalState::new(Quaternion::IDENTITY, [0.0; 3], [0.0; 3], [0.0; 3], [0.01, -0.02, 0.005]);
        let raw = [0.3, -0.2, 0.5];
        let dtemp = 2.5;
        for (extras, cal) in [(all, scaled), (alone, misaligned)] {
            let ns = extras.states();
            let rows_of = |s: &NominalState, cal: &Calibration| {
                let c = cal.gyro_scaled(raw, dtemp);
                let mut rows: Vec<Row<33>> = Vec::new();
                let columns = cal.gyro_columns(&extras, c, dtemp);
                aiding::zero_rate_rows(s, cal.aligned(c), [0.0; 3], 0.1, &columns, &mut rows);
                rows
            };
            let a = rows_of(&s, &cal);
            let eps = 1e-7;
            for j in GYRO_BIAS..ns {
                let mut dx = [0.0; 33];
                dx[j] = eps;
                let mut cal2 = cal;
                cal2.add(&extras, &dx);
                let b = rows_of(&perturb(&s, &dx), &cal2);
                for (ra, rb) in a.iter().zip(&b) {
                    let numeric = -(rb.residual - ra.residual) / eps;
                    assert!((numeric - ra.h[j]).abs() < 1e-6, "state {j}: numeric {numeric} vs h {}", ra.h[j]);
                }
            }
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
            body_speed: None,
            temperature: None,
        };
        let mut s = settings(true);
        s.noise = NoiseModel {
            accel_noise: 0.01,
            gyro_noise: 0.001,
            accel_bias_walk: 1e-4,
            gyro_bias_walk: 1e-5,
            accel_bias_time: f64::INFINITY,
            gyro_bias_time: f64::INFINITY,
        };
        s.zero_rate_sigma = 0.001;
        let init = Initial {
            state: NominalState::new(Quaternion::IDENTITY, [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]),
            calibration: Calibration::default(),
            sigma: vec![0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.01, 0.01, 0.1, 0.1, 0.1, 0.1, 0.05, 0.05, 0.05],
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
        let init = Initial { state: c.truth[0], calibration: Calibration::default(), sigma: vec![1.0; N] };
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
        let init = Initial { state: c.truth[0], calibration: Calibration::default(), sigma: vec![1.0; N] };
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
