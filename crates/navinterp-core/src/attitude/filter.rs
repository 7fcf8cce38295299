//! A gyro-aided attitude filter: the explicit complementary filter on SO(3) (Mahony, Hamel &
//! Pflimlin, IEEE TAC 53(5), 2008) with gyro-offset estimation, and a heading-only magnetometer
//! correction.
//!
//! Frames: body (the board's sensor axes), navigation ENU (x east, y north, z up). The state is the
//! attitude q **body → ENU** (Hamilton, scalar first; `q.rotate(v_b)` gives ENU coordinates) and
//! the gyro offset b (rad/s, body frame), so that the true rate is ω ≈ ω_measured − b.
//!
//! Per sample interval [t_k, t_{k+1}], with R = R(q_k) and v̂ = Rᵀ·(0, 0, 1) the estimated up
//! direction in the body frame:
//! - tilt error e_a = â × v̂ (â the measured specific force, normalised; at rest it points up).
//!   Its weight w_a = exp(−½((|a| − g)/tol)²) falls off when the board accelerates, so that linear
//!   accelerations do not pull the tilt;
//! - heading error: the magnetic field rotated into ENU, m_n = R·m_b, is projected onto the
//!   horizontal plane and compared with magnetic north (declination δ east of true north:
//!   (sin δ, cos δ) in east/north); δψ = the signed angle (rad, about up) from the projection to north.
//!   A rotation of the estimate by δψ about ENU up is, in the body frame, the rate δψ·v̂, so
//!   e_m = δψ·v̂: the magnetometer corrects **only the heading**, never the tilt (a disturbed or
//!   badly calibrated field cannot tilt the estimate). `mag_weight` (0..1 per sample) down-weights
//!   it, e.g. 0 where a disturbance was detected;
//! - the rate ω = ½(ω_k + ω_{k+1}) − b + k_a·w_a·e_a + k_m·w_m·e_m (the trapezoid of the two
//!   measured rates: the rate gyros are integrated **once**), q_{k+1} = q_k ⊗ exp(ω·Δt);
//! - the offset b_{k+1} = b_k − Δt·(k_ia·w_a·e_a + k_im·w_m·e_m), limited to ±`bias_limit`.
//!
//! Why a complementary filter rather than an error-state Kalman filter: it has four gains with a
//! plain meaning (time constants of the tilt and heading corrections and of the offset estimate),
//! is stable for any initial error below 180°, needs no noise model of a 2006 board nobody
//! characterised, and costs a few dozen flops per sample (10⁷ samples in well under a second).
//!
//! Aiding samples that are not finite (a dropped accelerometer or magnetometer reading) only skip
//! their correction; non-finite time or gyro samples are errors.

use std::fmt;

use super::quat_ops::{exp_small, matrix_of_unit, renorm_product, small_atan2};
use crate::nav::quaternion::Quaternion;
use crate::samples::{self, SampleError};

/// Why the filter cannot run (indices are 0-based sample numbers).
#[derive(Debug, Clone, PartialEq)]
pub enum FilterError {
    Samples(SampleError),
    ZeroQuaternion,
    BadOption { name: &'static str, value: f64 },
}

impl fmt::Display for FilterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FilterError::Samples(e) => e.fmt(f),
            FilterError::ZeroQuaternion => write!(f, "initial quaternion has zero (or non-finite) norm"),
            FilterError::BadOption { name, value } => write!(f, "option {name} = {value} is out of range"),
        }
    }
}

impl std::error::Error for FilterError {}

impl From<SampleError> for FilterError {
    fn from(e: SampleError) -> Self {
        FilterError::Samples(e)
    }
}

/// Gains (SI: 1/s for proportional, 1/s² for integral), tolerances and the local field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterOptions {
    /// Tilt correction gain k_a (1/s): the tilt follows gravity with time constant ≈ 1/k_a.
    pub kp_acc: f64,
    /// Heading correction gain k_m (1/s).
    pub kp_mag: f64,
    /// Offset integral gain from the tilt error k_ia (1/s²).
    pub ki_acc: f64,
    /// Offset integral gain from the heading error k_im (1/s²).
    pub ki_mag: f64,
    /// Gravity magnitude g (m/s²) the accelerometer norm is compared with.
    pub gravity: f64,
    /// tol (m/s²) of the accelerometer weight exp(−½((|a| − g)/tol)²).
    pub acc_tolerance: f64,
    /// Magnetic declination δ (rad, east of true north); 0 = headings relative to magnetic north.
    pub declination: f64,
    /// Limit of each estimated offset component (rad/s).
    pub bias_limit: f64,
    /// The heading correction is skipped when the horizontal part of the field is below this
    /// fraction of its norm (the field nearly along the estimated vertical).
    pub min_horizontal: f64,
}

impl Default for FilterOptions {
    fn default() -> Self {
        FilterOptions {
            kp_acc: 0.1,
            kp_mag: 0.1,
            ki_acc: 0.002,
            ki_mag: 0.002,
            gravity: crate::nav::strapdown::STANDARD_GRAVITY,
            acc_tolerance: 2.0,
            declination: 0.0,
            bias_limit: 0.2,
            min_horizontal: 0.05,
        }
    }
}

impl FilterOptions {
    fn check(&self) -> Result<(), FilterError> {
        let nonneg = [
            ("kp_acc", self.kp_acc),
            ("kp_mag", self.kp_mag),
            ("ki_acc", self.ki_acc),
            ("ki_mag", self.ki_mag),
            ("bias_limit", self.bias_limit),
            ("min_horizontal", self.min_horizontal),
        ];
        for (name, value) in nonneg {
            if !(value.is_finite() && value >= 0.0) {
                return Err(FilterError::BadOption { name, value });
            }
        }
        for (name, value) in [("gravity", self.gravity), ("acc_tolerance", self.acc_tolerance)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(FilterError::BadOption { name, value });
            }
        }
        if !self.declination.is_finite() {
            return Err(FilterError::BadOption { name: "declination", value: self.declination });
        }
        Ok(())
    }
}

/// The filter's inputs: `t` (s), `gyro` (rad/s, body), `accel` (m/s², body), optional `mag`
/// (body, any unit: only its direction is used) and optional per-sample magnetometer weights
/// (0..1; absent = 1 everywhere).
#[derive(Debug, Clone, Copy)]
pub struct Inputs<'a> {
    pub t: &'a [f64],
    pub gyro: &'a [[f64; 3]],
    pub accel: &'a [[f64; 3]],
    pub mag: Option<&'a [[f64; 3]]>,
    pub mag_weight: Option<&'a [f64]>,
}

/// Per-sample output: attitude body → ENU, the estimated gyro offset (rad/s, body) and the
/// accelerometer weight w_a that was applied (0..1).
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    pub q: Vec<Quaternion>,
    pub bias: Vec<[f64; 3]>,
    pub acc_weight: Vec<f64>,
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn finite3(a: [f64; 3]) -> bool {
    a.iter().all(|x| x.is_finite())
}

pub(crate) fn check_inputs(inp: &Inputs<'_>) -> Result<(), FilterError> {
    check(inp)
}

fn check(inp: &Inputs<'_>) -> Result<(), FilterError> {
    let n = inp.t.len();
    samples::check_len("gyro", inp.gyro.len(), n)?;
    samples::check_len("accel", inp.accel.len(), n)?;
    if let Some(m) = inp.mag {
        samples::check_len("mag", m.len(), n)?;
    }
    if let Some(w) = inp.mag_weight {
        samples::check_len("mag_weight", w.len(), n)?;
    }
    samples::check_time(inp.t)?;
    samples::check_finite("angular rate", inp.gyro.as_flattened(), 3)?;
    if let Some(w) = inp.mag_weight {
        if let Some(i) = w.iter().position(|x| !(x.is_finite() && (0.0..=1.0).contains(x))) {
            return Err(SampleError::NotFinite { what: "mag_weight (must be finite, 0..1)", index: i }.into());
        }
    }
    Ok(())
}

/// Offline aiding of the filter (all optional): `acc_still` marks samples with no linear
/// acceleration (still, or turning in place), where the accelerometer is trusted fully for tilt
/// (weight 1, gain `kp_still` instead of `kp_acc`, no offset integration: a short still period
/// would leave the proportional transient in the offset); `bias` (rad/s, body, per sample) is a
/// known gyro offset (e.g. interpolated between still periods) that replaces the integral estimate.
#[derive(Debug, Clone, Copy, Default)]
pub struct Aiding<'a> {
    pub acc_still: Option<&'a [bool]>,
    pub kp_still: f64,
    pub bias: Option<&'a [[f64; 3]]>,
}

/// Run the filter from attitude `q0` (body → ENU) and gyro offset `b0` (rad/s) at t[0].
pub fn run(inp: &Inputs<'_>, q0: Quaternion, b0: [f64; 3], opt: &FilterOptions) -> Result<Output, FilterError> {
    run_aided(inp, &Aiding::default(), q0, b0, opt)
}

/// `run` with offline aiding (see `Aiding`); with a known `bias`, `b0` is ignored.
pub fn run_aided(
    inp: &Inputs<'_>,
    aid: &Aiding<'_>,
    q0: Quaternion,
    b0: [f64; 3],
    opt: &FilterOptions,
) -> Result<Output, FilterError> {
    check_aided(inp, aid, opt)?;
    let n = inp.t.len();
    let mut out = Output { q: Vec::with_capacity(n), bias: Vec::with_capacity(n), acc_weight: Vec::with_capacity(n) };
    pass(inp, aid, q0, b0, opt, Direction::Forward, |_, q, b, w_a| {
        out.q.push(q);
        out.bias.push(b);
        out.acc_weight.push(w_a);
    })?;
    Ok(out)
}

/// The checks of `run_aided` that do not depend on the start (inputs, aiding, options).
pub(crate) fn check_aided(inp: &Inputs<'_>, aid: &Aiding<'_>, opt: &FilterOptions) -> Result<(), FilterError> {
    check(inp)?;
    opt.check()?;
    let n = inp.t.len();
    if let Some(s) = aid.acc_still {
        samples::check_len("acc_still", s.len(), n)?;
    }
    if let Some(b) = aid.bias {
        samples::check_len("bias", b.len(), n)?;
        samples::check_finite("bias", b.as_flattened(), 3)?;
    }
    if !(aid.kp_still.is_finite() && aid.kp_still >= 0.0) {
        return Err(FilterError::BadOption { name: "kp_still", value: aid.kp_still });
    }
    Ok(())
}

/// The way a pass runs through the record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Direction {
    Forward,
    /// The time-reversed record (time −t, rate −ω, known offset −b) from its last sample to its
    /// first, read in place: the same arithmetic as a forward pass over reversed, negated copies.
    Backward,
}

/// One pass of the filter over inputs already checked (`check_aided`): from q0, b0 at the pass's
/// first sample, `sink(k, q_k, b_k, w_a)` for every sample index k in the pass's order (b_k in the
/// pass's own time direction: negated offsets backward).
pub(crate) fn pass(
    inp: &Inputs<'_>,
    aid: &Aiding<'_>,
    q0: Quaternion,
    b0: [f64; 3],
    opt: &FilterOptions,
    dir: Direction,
    mut sink: impl FnMut(usize, Quaternion, [f64; 3], f64),
) -> Result<(), FilterError> {
    let n = inp.t.len();
    let qn = q0.norm();
    if !qn.is_finite() || qn == 0.0 {
        return Err(FilterError::ZeroQuaternion);
    }
    if !finite3(b0) {
        return Err(SampleError::NotFinite { what: "initial offset b0", index: 0 }.into());
    }
    let backward = dir == Direction::Backward;
    // the j-th sample of the pass and the sign of rates and offsets in its time direction
    let at = |j: usize| if backward { n - 1 - j } else { j };
    let sign = if backward { -1.0 } else { 1.0 };
    let signed = |v: [f64; 3]| [sign * v[0], sign * v[1], sign * v[2]];
    let north = [opt.declination.sin(), opt.declination.cos()];
    let lim = opt.bias_limit;
    let mut q = q0.normalized();
    let mut b = match aid.bias {
        Some(bias) => signed(bias[at(0)]),
        None => b0.map(|x| x.clamp(-lim, lim)),
    };
    let inv_acc_tol = 1.0 / opt.acc_tolerance;
    for j in 0..n {
        let k = at(j);
        let r = matrix_of_unit(q); // q is kept unit
        let up = [r[2][0], r[2][1], r[2][2]]; // Rᵀ·(0, 0, 1): ENU up in body coordinates
                                              // tilt from gravity
        let a = inp.accel[k];
        let an = norm(a);
        let (mut e_a, mut w_a) = ([0.0; 3], 0.0);
        let still = aid.acc_still.is_some_and(|s| s[k]);
        if finite3(a) && an > 0.0 {
            let d = (an - opt.gravity) * inv_acc_tol;
            w_a = if still { 1.0 } else { (-0.5 * d * d).exp() };
            let ia = 1.0 / an;
            e_a = cross([a[0] * ia, a[1] * ia, a[2] * ia], up);
        }
        // heading from the magnetic field
        let (mut e_m, mut w_m) = ([0.0; 3], 0.0);
        if let Some(mag) = inp.mag {
            let m = mag[k];
            let w = inp.mag_weight.map_or(1.0, |w| w[k]);
            let mn = norm(m);
            if w > 0.0 && finite3(m) && mn > 0.0 {
                // R·m with the matrix already formed for `up` (q.rotate would form it again)
                let m_n = [
                    r[0][0] * m[0] + r[0][1] * m[1] + r[0][2] * m[2],
                    r[1][0] * m[0] + r[1][1] * m[1] + r[1][2] * m[2],
                    r[2][0] * m[0] + r[2][1] * m[1] + r[2][2] * m[2],
                ];
                let h = (m_n[0] * m_n[0] + m_n[1] * m_n[1]).sqrt();
                if h > opt.min_horizontal * mn {
                    // signed angle (about up) from the field's horizontal projection to north
                    let s = m_n[0] * north[1] - m_n[1] * north[0];
                    let c = m_n[0] * north[0] + m_n[1] * north[1];
                    let dpsi = small_atan2(s, c);
                    e_m = [dpsi * up[0], dpsi * up[1], dpsi * up[2]];
                    w_m = w;
                }
            }
        }
        sink(k, q, b, w_a);
        if j + 1 == n {
            break;
        }
        let k1 = at(j + 1);
        let dt = sign * (inp.t[k1] - inp.t[k]);
        let g0 = signed(inp.gyro[k]);
        let g1 = signed(inp.gyro[k1]);
        let (kp_a, ki_a) = if still { (aid.kp_still, 0.0) } else { (opt.kp_acc, opt.ki_acc) };
        let mut w = [0.0; 3];
        for i in 0..3 {
            let corr = kp_a * w_a * e_a[i] + opt.kp_mag * w_m * e_m[i];
            match aid.bias {
                // the known offset, trapezoid over the interval like the rates
                Some(bias) => {
                    let (bk, bk1) = (sign * bias[k][i], sign * bias[k1][i]);
                    let bm = 0.5 * (bk + bk1);
                    w[i] = 0.5 * (g0[i] + g1[i]) - bm + corr;
                    b[i] = bk1;
                }
                None => {
                    w[i] = 0.5 * (g0[i] + g1[i]) - b[i] + corr;
                    let db = ki_a * w_a * e_a[i] + opt.ki_mag * w_m * e_m[i];
                    b[i] = (b[i] - dt * db).clamp(-lim, lim);
                }
            }
        }
        // the per-sample step's exp by its series (trig above 0.05 rad), the product renormalised
        // by a Newton step (both to rounding: `quat_ops`)
        q = renorm_product(q, exp_small([w[0] * dt, w[1] * dt, w[2] * dt]));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::tilt_deg;
    use crate::nav::strapdown::STANDARD_GRAVITY as G;

    /// Body-frame specific force at rest and the field for attitude q (body → ENU).
    fn sensors(q: Quaternion, field_enu: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        (q.conj().rotate([0.0, 0.0, G]), q.conj().rotate(field_enu))
    }

    const FIELD: [f64; 3] = [0.0, 21.6, -43.4]; // µT, ENU, inclination 63.5°, no declination

    /// A board turning about up at 0.3 rad/s while rocking ±20° in roll, with a gyro offset: the
    /// filter converges to the true attitude and the offset from a 30° initial error.
    #[test]
    fn converges_to_attitude_and_gyro_offset() {
        let (rate, secs) = (100.0, 300.0);
        let n = (rate * secs) as usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
        let bias = [0.03, -0.05, 0.02];
        let att = |ti: f64| {
            let yaw = Quaternion::from_rotation_vector([0.0, 0.0, 0.3 * ti]);
            let roll = Quaternion::from_rotation_vector([0.35 * (0.5 * ti).sin(), 0.0, 0.0]);
            yaw * roll
        };
        // body rate of q = Rz(0.3 t)·Rx(φ(t)): ω_b = Rx(φ)ᵀ·(0, 0, 0.3) + (φ̇, 0, 0)
        let gyro: Vec<[f64; 3]> = t
            .iter()
            .map(|&ti| {
                let phi = 0.35 * (0.5 * ti).sin();
                let dphi = 0.35 * 0.5 * (0.5 * ti).cos();
                [dphi + bias[0], 0.3 * phi.sin() + bias[1], 0.3 * phi.cos() + bias[2]]
            })
            .collect();
        let (accel, mag): (Vec<_>, Vec<_>) = t.iter().map(|&ti| sensors(att(ti), FIELD)).unzip();
        let inp = Inputs { t: &t, gyro: &gyro, accel: &accel, mag: Some(&mag), mag_weight: None };
        let q0 = Quaternion::from_rotation_vector([0.3, 0.2, 0.4]); // ~30° off
        let fast = FilterOptions { kp_acc: 0.5, kp_mag: 0.3, ki_acc: 0.02, ki_mag: 0.01, ..FilterOptions::default() };
        let out = run(&inp, q0, [0.0; 3], &fast).unwrap();
        let last = n - 1;
        let e = out.q[last].angle_to(att(t[last])).to_degrees();
        assert!(e < 0.05, "final attitude error {e}°, offset {:?}", out.bias[last]);
        for (got, want) in out.bias[last].iter().zip(bias) {
            assert!((got - want).abs() < 2e-4, "{:?}", out.bias[last]);
        }
        // the rocking board is not accelerating: full accelerometer weight
        assert!(out.acc_weight.iter().all(|&w| (w - 1.0).abs() < 1e-9));
    }

    /// Without magnetometer, the heading is the gyro's, relative to the start; the tilt still
    /// converges and a level-board z offset stays unobservable (its estimate stays at b0).
    #[test]
    fn without_magnetometer_heading_is_gyro_only() {
        let n = 3000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let gyro = vec![[0.0, 0.0, 0.1]; n];
        let accel = vec![[0.0, 0.0, G]; n];
        let inp = Inputs { t: &t, gyro: &gyro, accel: &accel, mag: None, mag_weight: None };
        let out = run(&inp, Quaternion::IDENTITY, [0.0, 0.0, 0.02], &FilterOptions::default()).unwrap();
        let want = Quaternion::from_rotation_vector([0.0, 0.0, (0.1 - 0.02) * t[n - 1]]);
        assert!(out.q[n - 1].angle_to(want) < 1e-9);
        assert_eq!(out.bias[n - 1], [0.0, 0.0, 0.02]);
    }

    /// A disturbed field with weight 0 does not move the estimate; with weight 1 it does (heading
    /// only: the tilt stays exact).
    #[test]
    fn mag_weight_zero_ignores_a_disturbed_field() {
        let n = 2000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let gyro = vec![[0.0; 3]; n];
        let (a, _) = sensors(Quaternion::IDENTITY, FIELD);
        let accel = vec![a; n];
        let disturbed = Quaternion::from_rotation_vector([0.0, 0.0, 0.8]).conj().rotate(FIELD);
        let mag = vec![disturbed; n];
        let zero = vec![0.0; n];
        let opts = FilterOptions { kp_mag: 0.3, ki_mag: 0.01, ..FilterOptions::default() };
        let inp = Inputs { t: &t, gyro: &gyro, accel: &accel, mag: Some(&mag), mag_weight: Some(&zero) };
        let out = run(&inp, Quaternion::IDENTITY, [0.0; 3], &opts).unwrap();
        assert!(out.q[n - 1].angle_to(Quaternion::IDENTITY) < 1e-12);
        let inp = Inputs { mag_weight: None, ..inp };
        let out = run(&inp, Quaternion::IDENTITY, [0.0; 3], &opts).unwrap();
        let moved = out.q[n - 1].angle_to(Quaternion::IDENTITY).to_degrees();
        assert!(moved > 30.0, "heading moved {moved}°");
        assert!(tilt_deg(out.q[n - 1], Quaternion::IDENTITY) < 1e-9);
    }

    /// A linear acceleration (|a| ≠ g) is down-weighted: 4 m/s² forward for 2 s tilts the estimate
    /// by less than half of what an unweighted correction does.
    #[test]
    fn linear_acceleration_is_down_weighted() {
        let n = 200;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let gyro = vec![[0.0; 3]; n];
        let accel = vec![[4.0, 0.0, G]; n];
        let inp = Inputs { t: &t, gyro: &gyro, accel: &accel, mag: None, mag_weight: None };
        let tight = FilterOptions { kp_acc: 0.5, acc_tolerance: 0.5, ..FilterOptions::default() };
        let out = run(&inp, Quaternion::IDENTITY, [0.0; 3], &tight).unwrap();
        let d = (16.0 + G * G).sqrt() - G;
        let want_w = (-0.5 * d * d / 0.25).exp();
        assert!((out.acc_weight[0] - want_w).abs() < 1e-12 && want_w < 0.3);
        let tilt = tilt_deg(out.q[n - 1], Quaternion::IDENTITY);
        let flat = FilterOptions { acc_tolerance: 1e6, ..tight };
        let unweighted =
            tilt_deg(run(&inp, Quaternion::IDENTITY, [0.0; 3], &flat).unwrap().q[n - 1], Quaternion::IDENTITY);
        assert!(unweighted > 8.0 && tilt < 0.5 * unweighted && tilt > 0.1, "tilt {tilt}° vs {unweighted}°");
    }

    #[test]
    fn bad_inputs_are_errors() {
        let t = [0.0, 0.01, 0.02];
        let z = [[0.0; 3]; 3];
        let a = [[0.0, 0.0, G]; 3];
        let o = FilterOptions::default();
        let inp = Inputs { t: &t, gyro: &z, accel: &a, mag: None, mag_weight: None };
        assert!(run(&inp, Quaternion::IDENTITY, [0.0; 3], &o).is_ok());
        let short = Inputs { accel: &a[..2], ..inp };
        assert_eq!(
            run(&short, Quaternion::IDENTITY, [0.0; 3], &o),
            Err(FilterError::Samples(SampleError::LengthMismatch { what: "accel", len: 2, n: 3 }))
        );
        let back = [0.0, 0.02, 0.01];
        assert_eq!(
            run(&Inputs { t: &back, ..inp }, Quaternion::IDENTITY, [0.0; 3], &o),
            Err(FilterError::Samples(SampleError::TimeNotIncreasing { index: 2 }))
        );
        let mut g = z;
        g[1][0] = f64::NAN;
        assert_eq!(
            run(&Inputs { gyro: &g, ..inp }, Quaternion::IDENTITY, [0.0; 3], &o),
            Err(FilterError::Samples(SampleError::NotFinite { what: "angular rate", index: 1 }))
        );
        assert_eq!(run(&inp, Quaternion::new(0.0, 0.0, 0.0, 0.0), [0.0; 3], &o), Err(FilterError::ZeroQuaternion));
        let bad = FilterOptions { acc_tolerance: 0.0, ..o };
        assert_eq!(
            run(&inp, Quaternion::IDENTITY, [0.0; 3], &bad),
            Err(FilterError::BadOption { name: "acc_tolerance", value: 0.0 })
        );
        let w = [0.0, 2.0, 1.0];
        assert!(matches!(
            run(&Inputs { mag: Some(&a), mag_weight: Some(&w), ..inp }, Quaternion::IDENTITY, [0.0; 3], &o),
            Err(FilterError::Samples(SampleError::NotFinite { index: 1, .. }))
        ));
        assert_eq!(
            run(&Inputs { t: &t[..1], gyro: &z[..1], accel: &a[..1], ..inp }, Quaternion::IDENTITY, [0.0; 3], &o),
            Err(FilterError::Samples(SampleError::TooFewSamples { n: 1 }))
        );
        // a NaN accelerometer sample only skips its correction
        let mut an = a;
        an[1][2] = f64::NAN;
        let out = run(&Inputs { accel: &an, ..inp }, Quaternion::IDENTITY, [0.0; 3], &o).unwrap();
        assert_eq!(out.acc_weight[1], 0.0);
    }
}
