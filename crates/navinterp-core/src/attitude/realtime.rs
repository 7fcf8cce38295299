//! The real-time (causal) attitude filter: each output sample uses the sensor samples up to it
//! only. Frames: body (sensor axes) and navigation ENU; q is **body → ENU** (Hamilton, w first),
//! offsets rad/s in the body frame (true rate ≈ measured − b).
//!
//! The structure follows VQF (D. Laidig and T. Seel, "VQF: Highly accurate IMU orientation
//! estimation with bias estimation and magnetic disturbance rejection", Information Fusion 91,
//! 2023, arXiv:2203.17024): the attitude is factored as q = R_z(ψ) ⊗ δ ⊗ q_g, with
//! - q_g the strapdown integral of the offset-corrected rate from q0, each rate sample held over
//!   the interval it ends (as VQF does; on BROAD's 1400 °/s rotations the trapezoid of the two
//!   rates, half a sample late, scored 2.0° instead of 1.7° on trial 07);
//! - δ the tilt correction: the specific force is rotated by q_g into this almost-inertial frame
//!   and low-passed there (second-order Butterworth, cut-off √2/(2π·`tau_acc`) as in VQF, the
//!   coefficients from the mean sample interval). Linear accelerations integrate to a bounded
//!   velocity change, so they average out of the low-passed vector while gravity, fixed in that
//!   frame, does not — the accelerometer is not trusted sample by sample during motion (the
//!   failure of a plain complementary filter under fast translation). Each sample δ is turned so
//!   that δ·ā points up, weighted by w_a = exp(−½((|ā| − g)/`acc_tolerance`)²) (a sustained
//!   acceleration leaves |ā| ≠ g; Fusion's acceleration rejection, x-io Technologies'
//!   Fusion README, gates the accelerometer the same way when it disagrees with the estimate);
//! - ψ the heading correction about ENU up, a first-order filter (`tau_mag`) of the heading
//!   offset that takes the horizontal field to magnetic north (`declination` east of true north);
//!   the magnetometer never tilts the estimate.
//!
//! Gyro offset: at rest (VQF's rest detection: the rate and the specific force stay within
//! `rest_gyro` rad/s and `rest_acc` m/s² of their low-passed values, time constant 0.5 s, for
//! `rest_time` s) the offset is the mean rate over the rest window so far minus the slow turn that
//! gravity saw over it (a hand-held board tilts a little while "at rest"; the same correction as
//! `static_gyro_offset` in the Python package). When a rest is first detected, what the strapdown
//! integrated over the window beyond that turn is offset error and is undone — from past samples
//! only, so still causal (VQF has no such step); in
//! motion each tilt correction, a rotation c_b (rad) in body axes, feeds the offset
//! b ← b − c_b·(1/`tau_bias`) — a residual offset δb makes the low-passed gravity drift by δb·Δt per
//! sample, which the tilt correction cancels, so the integral converges to it (horizontal axes
//! only: gravity cannot see the heading axis).
//!
//! Magnetic disturbances, causally (VQF's scheme): a reference field norm and dip angle are learned
//! from undisturbed samples (low-pass `tau_mag_ref`); a sample whose norm is off by more than
//! `mag_norm_tol` (relative) or dip by more than `mag_dip_tol` (rad) is disturbed and not used.
//! A new field that stays steady (within the same tolerances of its own running value) for
//! `mag_new_time` s while the board turns by at least `mag_new_min_turn` rad becomes the new
//! reference (a new place, not a magnet moving with the board — such a field's dip changes as the
//! board turns). The output's magnetometer weight is 1 where the heading was corrected, else 0.

use super::filter::FilterError;
use super::quat_ops::{exp_small, renorm, small_atan2};
use crate::nav::quaternion::Quaternion;
use crate::samples::SampleError;

/// Time constants (s), tolerances and the local field of the real-time filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealtimeOptions {
    /// Low-pass time constant of the specific force in the gyro frame (s); VQF's τ_acc default 3 s.
    pub tau_acc: f64,
    /// Heading correction time constant (s); VQF's τ_mag default is 9 s, 20 s scored better on the
    /// BROAD trials in shared/datasets (benchmarks/bench_attitude.py).
    pub tau_mag: f64,
    /// Motion offset estimate time constant (s).
    pub tau_bias: f64,
    /// Gravity magnitude g (m/s²).
    pub gravity: f64,
    /// Tolerance (m/s²) of |ā| − g for the accelerometer weight.
    pub acc_tolerance: f64,
    /// Magnetic declination (rad, east of true north).
    pub declination: f64,
    /// Limit of each offset component (rad/s).
    pub bias_limit: f64,
    /// Rest thresholds: rate (rad/s), specific force (m/s²), least duration (s).
    pub rest_gyro: f64,
    pub rest_acc: f64,
    pub rest_time: f64,
    /// Disturbance tolerances: relative field norm, dip (rad).
    pub mag_norm_tol: f64,
    pub mag_dip_tol: f64,
    /// Reference field low-pass time constant (s).
    pub tau_mag_ref: f64,
    /// A steady new field becomes the reference after this long (s) and this much turning (rad).
    pub mag_new_time: f64,
    pub mag_new_min_turn: f64,
    /// Skip the heading correction when the field's horizontal part is below this fraction of it.
    pub min_horizontal: f64,
}

impl Default for RealtimeOptions {
    fn default() -> Self {
        RealtimeOptions {
            tau_acc: 3.0,
            tau_mag: 20.0,
            tau_bias: 100.0,
            gravity: crate::nav::strapdown::STANDARD_GRAVITY,
            acc_tolerance: 1.0,
            declination: 0.0,
            bias_limit: 0.2,
            rest_gyro: 2f64.to_radians(),
            rest_acc: 0.5,
            rest_time: 1.5,
            mag_norm_tol: 0.1,
            mag_dip_tol: 10f64.to_radians(),
            tau_mag_ref: 20.0,
            mag_new_time: 20.0,
            mag_new_min_turn: 1.0,
            min_horizontal: 0.05,
        }
    }
}

impl RealtimeOptions {
    fn check(&self) -> Result<(), FilterError> {
        let positive = [
            ("tau_acc", self.tau_acc),
            ("tau_mag", self.tau_mag),
            ("tau_bias", self.tau_bias),
            ("gravity", self.gravity),
            ("acc_tolerance", self.acc_tolerance),
            ("rest_gyro", self.rest_gyro),
            ("rest_acc", self.rest_acc),
            ("mag_norm_tol", self.mag_norm_tol),
            ("mag_dip_tol", self.mag_dip_tol),
            ("tau_mag_ref", self.tau_mag_ref),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(FilterError::BadOption { name, value });
            }
        }
        let nonneg = [
            ("bias_limit", self.bias_limit),
            ("rest_time", self.rest_time),
            ("mag_new_time", self.mag_new_time),
            ("mag_new_min_turn", self.mag_new_min_turn),
            ("min_horizontal", self.min_horizontal),
        ];
        for (name, value) in nonneg {
            if !(value.is_finite() && value >= 0.0) {
                return Err(FilterError::BadOption { name, value });
            }
        }
        if !self.declination.is_finite() {
            return Err(FilterError::BadOption { name: "declination", value: self.declination });
        }
        Ok(())
    }
}

/// Per-sample output: attitude (w, x, y, z; body → ENU), offset (rad/s, body), accelerometer
/// weight w_a, magnetometer weight (1 used, 0 not: disturbed, missing or not given), rest flag.
/// Rows of plain arrays so that the binding hands them to numpy without a copy.
#[derive(Debug, Clone, PartialEq)]
pub struct RealtimeOutput {
    pub q: Vec<[f64; 4]>,
    pub bias: Vec<[f64; 3]>,
    pub acc_weight: Vec<f64>,
    pub mag_weight: Vec<f64>,
    pub rest: Vec<bool>,
}

/// How long before the end of a rest its offset estimate is taken from (s).
const REST_GUARD: f64 = 0.5;

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn finite3(a: [f64; 3]) -> bool {
    a.iter().all(|x| x.is_finite())
}

/// q/|q| with one square root and one division.
#[inline(always)]
fn unit(q: Quaternion) -> Quaternion {
    let r = 1.0 / (q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
    Quaternion::new(q.w * r, q.x * r, q.y * r, q.z * r)
}

/// A unit 2-vector (cos, sin of an angle) moved a fraction `f` toward (c, s), renormalised: the
/// running mean / low-pass of an angle without its trig (the same to first order in the spread).
#[inline(always)]
fn blend_dir(d: [f64; 2], c: f64, s: f64, f: f64) -> [f64; 2] {
    let v = [d[0] + f * (c - d[0]), d[1] + f * (s - d[1])];
    let r = 1.0 / (v[0] * v[0] + v[1] * v[1]).sqrt();
    [v[0] * r, v[1] * r]
}

/// q·v·q* for a unit q (no renormalisation: the loop keeps its quaternions unit).
fn rot(q: Quaternion, v: [f64; 3]) -> [f64; 3] {
    let u = [q.x, q.y, q.z];
    let t = cross(u, v);
    let t = [2.0 * t[0], 2.0 * t[1], 2.0 * t[2]];
    let c = cross(u, t);
    [v[0] + q.w * t[0] + c[0], v[1] + q.w * t[1] + c[1], v[2] + q.w * t[2] + c[2]]
}

/// A second-order Butterworth low-pass (bilinear transform, pre-warped), per axis, in transposed
/// direct form II.
struct Butter2 {
    b: [f64; 3],
    a: [f64; 2],
    s: [[f64; 2]; 3],
}

impl Butter2 {
    fn new(tau: f64, ts: f64, x0: [f64; 3]) -> Self {
        let fc = std::f64::consts::SQRT_2 / (std::f64::consts::TAU * tau);
        let k = (std::f64::consts::PI * fc * ts).tan();
        let d = 1.0 + std::f64::consts::SQRT_2 * k + k * k;
        let b0 = k * k / d;
        let b = [b0, 2.0 * b0, b0];
        let a = [2.0 * (k * k - 1.0) / d, (1.0 - std::f64::consts::SQRT_2 * k + k * k) / d];
        // the state of a filter that has seen x0 for ever (DC gain 1)
        let s = x0.map(|x| [x * (1.0 - b[0]), x * (b[2] - a[1])]);
        Butter2 { b, a, s }
    }

    /// Turn the filter's memory by r (a change of the frame its input is expressed in).
    fn rotate(&mut self, r: Quaternion) {
        for j in 0..2 {
            let v = rot(r, [self.s[0][j], self.s[1][j], self.s[2][j]]);
            for (s, vi) in self.s.iter_mut().zip(v) {
                s[j] = vi;
            }
        }
    }

    fn step(&mut self, x: [f64; 3]) -> [f64; 3] {
        let mut y = [0.0; 3];
        for i in 0..3 {
            let s = &mut self.s[i];
            y[i] = self.b[0] * x[i] + s[0];
            s[0] = self.b[1] * x[i] - self.a[0] * y[i] + s[1];
            s[1] = self.b[2] * x[i] - self.a[1] * y[i];
        }
        y
    }
}

/// The magnetic reference and the candidate for a new one (norm; dip as its unit (cos, sin) pair,
/// so that the dip test |dip − dip_ref| ≤ tol is a dot product against cos(tol), no asin), with
/// the time a candidate has been steady and how far the board turned meanwhile.
struct MagState {
    norm: f64,
    dip: [f64; 2],
    learned: f64, // samples in the reference's running mean while it is young
    cand_norm: f64,
    cand_dip: [f64; 2],
    cand_time: f64,
    cand_turn: f64,
    psi_updates: f64,
}

/// Run the real-time filter from attitude `q0` (body → ENU) and offset `b0` (rad/s). Inputs as
/// the complementary filter's (`super::filter::Inputs`; `mag_weight` multiplies the detector's).
pub fn run(
    inp: &super::filter::Inputs<'_>,
    q0: Quaternion,
    b0: [f64; 3],
    opt: &RealtimeOptions,
) -> Result<RealtimeOutput, FilterError> {
    super::filter::check_inputs(inp)?;
    opt.check()?;
    let qn = q0.norm();
    if !qn.is_finite() || qn == 0.0 {
        return Err(FilterError::ZeroQuaternion);
    }
    if !finite3(b0) {
        return Err(SampleError::NotFinite { what: "initial offset b0", index: 0 }.into());
    }
    let n = inp.t.len();
    let lim = opt.bias_limit;
    let (sd, cd) = opt.declination.sin_cos();
    // |dip − dip_ref| ≤ tol ⟺ cos(dip − dip_ref) ≥ cos(tol) (both dips in [−π/2, π/2])
    let (cos_dip_tol, norm_tol) = (opt.mag_dip_tol.min(std::f64::consts::PI).cos(), opt.mag_norm_tol);
    let inv_tau_bias = 1.0 / opt.tau_bias;
    let inv_acc_tol = 1.0 / opt.acc_tolerance;
    let (rest_gyro2, rest_acc2) = (opt.rest_gyro * opt.rest_gyro, opt.rest_acc * opt.rest_acc);
    let mut out = RealtimeOutput {
        q: Vec::with_capacity(n),
        bias: Vec::with_capacity(n),
        acc_weight: Vec::with_capacity(n),
        mag_weight: Vec::with_capacity(n),
        rest: Vec::with_capacity(n),
    };
    let mut qg = unit(q0);
    let mut delta = Quaternion::IDENTITY;
    let (mut hc, mut hs) = (1.0f64, 0.0f64); // cos, sin of ψ/2
    let mut b = b0.map(|x| x.clamp(-lim, lim));
    // the offset the strapdown subtracts: b as it was a sample earlier. The motion update of b
    // (time constant `tau_bias`, 100 s) then reaches the strapdown one sample (~3 ms) later, so
    // that the chain tilt correction → b → q_g → next correction spans two samples and the CPU
    // overlaps them (the loop's longest per-sample dependency)
    let (mut b_lag, mut b_last) = (b, b);
    // filter coefficients from the mean sample interval (computed once: no exp per sample)
    let ts = (inp.t[n - 1] - inp.t[0]) / (n - 1) as f64;
    let alpha_r = 1.0 - (-ts / 0.5).exp();
    let alpha_ref = 1.0 - (-ts / opt.tau_mag_ref).exp();
    let k_mag0 = 1.0 - (-ts / opt.tau_mag).exp();
    let young_n = 1.0 / alpha_ref;
    let mut a_lp: Option<Butter2> = None;
    let (mut g_rest, mut a_rest) = (inp.gyro[0], inp.accel[0]);
    let mut rest_t = 0.0f64;
    let (mut win_w, mut win_e, mut win_t, mut was_rest) = ([0.0f64; 3], [0.0f64; 3], 0.0f64, false);
    let (mut u_start, mut u_t) = ([0.0f64, 0.0, 1.0], 0.0f64);
    // at most one entry per sample: a recording of tiny intervals must not ask for a huge buffer
    let mut ring = vec![[0.0f64; 3]; ((REST_GUARD / ts).round() as usize).clamp(1, n)];
    let mut ring_at = 0usize;
    let mut mag = MagState {
        norm: 0.0,
        dip: [1.0, 0.0],
        learned: 0.0,
        cand_norm: 0.0,
        cand_dip: [1.0, 0.0],
        cand_time: 0.0,
        cand_turn: 0.0,
        psi_updates: 0.0,
    };
    for k in 0..n {
        let dt = if k == 0 { 0.0 } else { inp.t[k] - inp.t[k - 1] };
        let g = inp.gyro[k];
        // 1. strapdown: the rate sample at t_k held over (t_{k−1}, t_k], minus the offset
        if k > 0 {
            let w = [g[0] - b_lag[0], g[1] - b_lag[1], g[2] - b_lag[2]];
            qg = renorm(qg * exp_small([w[0] * dt, w[1] * dt, w[2] * dt]));
            if mag.cand_time > 0.0 {
                mag.cand_turn += (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt() * dt;
            }
        }
        let a = inp.accel[k];
        let a_ok = finite3(a);
        // 2. rest detection and the offset at rest
        let mut rest = false;
        if a_ok {
            for i in 0..3 {
                g_rest[i] += alpha_r * (g[i] - g_rest[i]);
                a_rest[i] += alpha_r * (a[i] - a_rest[i]);
            }
            let dg = [g[0] - g_rest[0], g[1] - g_rest[1], g[2] - g_rest[2]];
            let da = [a[0] - a_rest[0], a[1] - a_rest[1], a[2] - a_rest[2]];
            if dot(dg, dg) < rest_gyro2 && dot(da, da) < rest_acc2 {
                rest_t += dt;
            } else {
                rest_t = 0.0;
            }
            rest = rest_t >= opt.rest_time && k > 0;
        } else {
            rest_t = 0.0;
        }
        // the rest window so far: Σ ω·Δt, Σ (ω − b)·Δt (what the strapdown turned) and the
        // direction of gravity (body) where it began
        if rest_t > 0.0 && k > 0 {
            for i in 0..3 {
                win_w[i] += g[i] * dt;
                win_e[i] += (g[i] - b_lag[i]) * dt;
            }
            win_t += dt;
            if u_t == 0.0 && win_t >= REST_GUARD {
                // gravity's direction once the 0.5 s low-pass has settled on the still samples
                let n0 = dot(a_rest, a_rest).sqrt();
                u_start = a_rest.map(|x| x / n0);
                u_t = win_t;
            }
        } else {
            (win_w, win_e, win_t, u_t) = ([0.0; 3], [0.0; 3], 0.0, 0.0);
        }
        if rest && win_t > 0.0 {
            // a hand-held "rest" still tilts slowly: the turn gravity saw over the window,
            // ω⊥ = (Δu × u)/T (du/dt = −ω × u; Δu from REST_GUARD s into the window, when the
            // low-pass has settled), is motion, not offset (as `static_gyro_offset`)
            let n1 = dot(a_rest, a_rest).sqrt();
            let du = [a_rest[0] / n1 - u_start[0], a_rest[1] / n1 - u_start[1], a_rest[2] / n1 - u_start[2]];
            let c = cross(du, u_start);
            let f = if win_t > u_t { win_t / (win_t - u_t) } else { 0.0 };
            let turn = c.map(|x| x * f); // ω⊥·T over the whole window
            let offset = [
                ((win_w[0] - turn[0]) / win_t).clamp(-lim, lim),
                ((win_w[1] - turn[1]) / win_t).clamp(-lim, lim),
                ((win_w[2] - turn[2]) / win_t).clamp(-lim, lim),
            ];
            if !was_rest {
                // rest just detected: what the strapdown turned over the window beyond the
                // board's own slow tilt is offset error — undo it (past samples only: causal)
                let e = [win_e[0] - turn[0], win_e[1] - turn[1], win_e[2] - turn[2]];
                let q_new = unit(qg * exp_small([-e[0], -e[1], -e[2]]));
                let r = q_new * qg.conj(); // the same turn as a rotation of the gyro frame
                qg = q_new;
                if let Some(f) = a_lp.as_mut() {
                    f.rotate(r);
                }
            }
            b = offset;
            let slot = ring_at % ring.len();
            ring[slot] = offset;
            ring_at += 1;
        } else if was_rest && ring_at >= ring.len() {
            // the rest just ended: its last `REST_GUARD` s may hold the start of the motion (the
            // detector needs time to see it), so the offset is the one from that long before
            b = ring[ring_at % ring.len()];
        }
        if !rest {
            ring_at = 0;
        }
        was_rest = rest;
        // 3. tilt: low-pass the specific force in the gyro frame, turn δ to put it up
        let mut w_a = 0.0;
        let mut q6 = None;
        if a_ok {
            let a_i = rot(qg, a);
            let lp = match a_lp.as_mut() {
                None => {
                    a_lp = Some(Butter2::new(opt.tau_acc, ts, a_i));
                    a_i
                }
                Some(f) => f.step(a_i),
            };
            let a_e = rot(delta, lp);
            // |a_e| = |lp| (a rotation): taken from lp, the norm and w_a's exp are off δ's
            // sample-to-sample dependency chain
            let an = dot(lp, lp).sqrt();
            if an > 0.0 {
                let d = (an - opt.gravity) * inv_acc_tol;
                // below e^(−0.5·1500) the weight is 0 in f64 anyway: skip the exp
                w_a = if d * d < 1500.0 { (-0.5 * d * d).exp() } else { 0.0 };
                // half-angle form of the rotation taking u = a_e/|a_e| to up: (1 + u·z, u × z)
                // normalised, here scaled by |a_e| (no division by it), the axis weighted by w_a
                let c = Quaternion::new(an + a_e[2], w_a * a_e[1], -w_a * a_e[0], 0.0);
                let cn2 = c.w * c.w + c.x * c.x + c.y * c.y;
                if cn2 > 1e-18 * an * an {
                    let r = 1.0 / cn2.sqrt();
                    let c = Quaternion::new(c.w * r, c.x * r, c.y * r, 0.0);
                    delta = renorm(c * delta);
                    let p = delta * qg;
                    if !rest && k > 0 {
                        // the correction as a rotation vector in body axes: 2·(vector part)
                        let c_b = rot(p.conj(), [2.0 * c.x, 2.0 * c.y, 0.0]);
                        for i in 0..3 {
                            b[i] = (b[i] - c_b[i] * inv_tau_bias).clamp(-lim, lim);
                        }
                    }
                    q6 = Some(p);
                }
            }
        }
        let q6 = q6.unwrap_or_else(|| delta * qg);
        // 4. heading from the magnetometer, disturbances rejected
        let mut w_m = 0.0;
        if let Some(ms) = inp.mag {
            let m = ms[k];
            let given = inp.mag_weight.map_or(1.0, |w| w[k]);
            let mn = dot(m, m).sqrt();
            if finite3(m) && mn > 0.0 && given > 0.0 {
                let m_e = rot(q6, m);
                let h = (m_e[0] * m_e[0] + m_e[1] * m_e[1]).sqrt();
                // the dip as its (cos, sin): (h, −m_z)/|m|, of unit length since |m_e| = |m|
                let im = 1.0 / mn;
                let (dc, ds) = (h * im, -m_e[2] * im);
                let dip_ok = |d: [f64; 2]| dc * d[0] + ds * d[1] >= cos_dip_tol;
                // the reference: a running mean while young, then a low-pass of undisturbed samples
                let undisturbed = mag.learned > 0.0 && (mn - mag.norm).abs() <= norm_tol * mag.norm && dip_ok(mag.dip);
                if mag.learned == 0.0 || (undisturbed && mag.learned < young_n) {
                    mag.learned += 1.0;
                    let f = 1.0 / mag.learned;
                    mag.norm += (mn - mag.norm) * f;
                    mag.dip = blend_dir(mag.dip, dc, ds, f);
                    mag.cand_time = 0.0;
                } else if undisturbed {
                    mag.norm += alpha_ref * (mn - mag.norm);
                    mag.dip = blend_dir(mag.dip, dc, ds, alpha_ref);
                    mag.cand_time = 0.0;
                } else {
                    // a candidate new field: steady relative to its own running value?
                    let steady = mag.cand_time > 0.0
                        && (mn - mag.cand_norm).abs() <= norm_tol * mag.cand_norm
                        && dip_ok(mag.cand_dip);
                    if steady {
                        mag.cand_norm += alpha_ref * (mn - mag.cand_norm);
                        mag.cand_dip = blend_dir(mag.cand_dip, dc, ds, alpha_ref);
                        mag.cand_time += dt;
                    } else {
                        mag.cand_norm = mn;
                        mag.cand_dip = [dc, ds];
                        mag.cand_time = dt.max(1e-12);
                        mag.cand_turn = 0.0;
                    }
                    if mag.cand_time >= opt.mag_new_time && mag.cand_turn >= opt.mag_new_min_turn {
                        mag.norm = mag.cand_norm;
                        mag.dip = mag.cand_dip;
                        mag.learned = young_n;
                        mag.cand_time = 0.0;
                    }
                }
                let use_it = mag.learned > 0.0 && (mn - mag.norm).abs() <= norm_tol * mag.norm && dip_ok(mag.dip);
                if use_it && h > opt.min_horizontal * mn {
                    // the heading error: the angle from the field, turned by the current ψ, to
                    // north (sin δ, cos δ); cos ψ, sin ψ from the half-angle pair
                    let (cps, sps) = (hc * hc - hs * hs, 2.0 * hc * hs);
                    let (mx, my) = (cps * m_e[0] - sps * m_e[1], sps * m_e[0] + cps * m_e[1]);
                    let err = small_atan2(mx * cd - my * sd, mx * sd + my * cd);
                    mag.psi_updates += 1.0;
                    // a running mean at first (fast initial heading), then the first-order filter
                    let k_mag = k_mag0.max(1.0 / mag.psi_updates);
                    let step = exp_small([0.0, 0.0, given * k_mag * err]);
                    let (c2, s2) = (hc * step.w - hs * step.z, hc * step.z + hs * step.w);
                    let r = 1.5 - 0.5 * (c2 * c2 + s2 * s2); // unit to rounding: as `renorm`
                    (hc, hs) = (c2 * r, s2 * r);
                    w_m = given;
                }
            }
        }
        // q = R_z(ψ) ⊗ q6, the product with (hc, 0, 0, hs) written out
        out.q.push([hc * q6.w - hs * q6.z, hc * q6.x - hs * q6.y, hc * q6.y + hs * q6.x, hc * q6.z + hs * q6.w]);
        out.bias.push(b);
        (b_lag, b_last) = (b_last, b);
        out.acc_weight.push(w_a);
        out.mag_weight.push(w_m);
        out.rest.push(rest);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::filter::{self, FilterOptions, Inputs};
    use crate::attitude::tilt_deg;
    use crate::nav::strapdown::STANDARD_GRAVITY as G;

    const FIELD: [f64; 3] = [0.0, 21.6, -43.4]; // µT, ENU, dip 63.5°

    fn quat(q: &[f64; 4]) -> Quaternion {
        Quaternion::new(q[0], q[1], q[2], q[3])
    }

    /// A level board, still for 2 s, then shaken along x for 58 s (x = 0.2 m·(1 − cos 2πt): ±8 m/s² at 1 Hz, no mean velocity): the low-passed
    /// specific force keeps the tilt within 0.35° (from 20 s on), where the per-sample complementary
    /// filter with the same settling time tilts three times as much.
    #[test]
    fn fast_translation_does_not_tilt() {
        let rate = 200.0;
        let n = (60.0 * rate) as usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
        let accel: Vec<[f64; 3]> = t
            .iter()
            .map(|&ti| [if ti < 2.0 { 0.0 } else { 8.0 * (std::f64::consts::TAU * (ti - 2.0)).cos() }, 0.0, G])
            .collect();
        let gyro = vec![[0.0; 3]; n];
        let inp = Inputs { t: &t, gyro: &gyro, accel: &accel, mag: None, mag_weight: None };
        let out = run(&inp, Quaternion::IDENTITY, [0.0; 3], &RealtimeOptions::default()).unwrap();
        let k20 = (20.0 * rate) as usize; // the periodic steady state
        let worst = out.q[k20..].iter().map(|q| tilt_deg(quat(q), Quaternion::IDENTITY)).fold(0.0, f64::max);
        let old = filter::run(
            &inp,
            Quaternion::IDENTITY,
            [0.0; 3],
            &FilterOptions { kp_acc: 1.0 / 3.0, ..FilterOptions::default() },
        )
        .unwrap();
        let old_worst = old.q[k20..].iter().map(|&q| tilt_deg(q, Quaternion::IDENTITY)).fold(0.0, f64::max);
        assert!(worst < 0.35 && old_worst > 3.0 * worst, "tilt {worst}° vs {old_worst}°");
    }

    /// At rest for 8 s then turning about a tilted axis with a constant offset: the rest estimate
    /// takes the offset to within 1e-4 rad/s before the motion, and from 40 s on (the error of the
    /// first 1.5 s before rest is detected worked off by the 20 s heading correction) the attitude stays within 0.5°.
    #[test]
    fn rest_then_motion_learns_the_offset() {
        let rate = 200.0;
        let n = (60.0 * rate) as usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
        let bias = [0.02, -0.015, 0.01];
        let rate_of = |ti: f64| if ti < 8.0 { [0.0; 3] } else { [0.3 * (0.7 * ti).sin(), 0.2, 0.4 * (0.5 * ti).cos()] };
        // the true attitude: integrate the true rate finely
        let mut q = Quaternion::IDENTITY;
        let mut truth = Vec::with_capacity(n);
        let mut accel = Vec::with_capacity(n);
        let mut mag = Vec::with_capacity(n);
        let mut gyro = Vec::with_capacity(n);
        for k in 0..n {
            if k > 0 {
                let (w0, w1) = (rate_of(t[k - 1]), rate_of(t[k]));
                let dt = t[k] - t[k - 1];
                let w = [0.5 * (w0[0] + w1[0]), 0.5 * (w0[1] + w1[1]), 0.5 * (w0[2] + w1[2])];
                q = (q * Quaternion::from_rotation_vector([w[0] * dt, w[1] * dt, w[2] * dt])).normalized();
            }
            truth.push(q);
            accel.push(q.conj().rotate([0.0, 0.0, G]));
            mag.push(q.conj().rotate(FIELD));
            let w = rate_of(t[k]);
            gyro.push([w[0] + bias[0], w[1] + bias[1], w[2] + bias[2]]);
        }
        let inp = Inputs { t: &t, gyro: &gyro, accel: &accel, mag: Some(&mag), mag_weight: None };
        let out = run(&inp, Quaternion::IDENTITY, [0.0; 3], &RealtimeOptions::default()).unwrap();
        let k5 = (7.9 * rate) as usize;
        assert!(out.rest[k5] && !out.rest[(12.0 * rate) as usize]);
        for (got, want) in out.bias[k5].iter().zip(bias) {
            assert!((got - want).abs() < 1e-4, "{:?}", out.bias[k5]);
        }
        let k40 = (40.0 * rate) as usize;
        let worst =
            out.q[k40..].iter().zip(&truth[k40..]).map(|(a, b)| quat(a).angle_to(*b).to_degrees()).fold(0.0, f64::max);
        assert!(worst < 0.5, "worst {worst}° after 40 s");
        assert!(out.mag_weight.iter().all(|&w| w == 1.0));
    }

    /// A field whose norm jumps by 40 % for 10 s is not used there, and the heading holds.
    #[test]
    fn disturbed_field_is_rejected() {
        let rate = 100.0;
        let n = (40.0 * rate) as usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
        let gyro = vec![[0.0; 3]; n];
        let accel = vec![[0.0, 0.0, G]; n];
        let turned = Quaternion::from_rotation_vector([0.0, 0.0, 0.8]).conj().rotate(FIELD);
        let mag: Vec<[f64; 3]> =
            t.iter().map(|&ti| if (20.0..30.0).contains(&ti) { turned.map(|x| 1.4 * x) } else { FIELD }).collect();
        let inp = Inputs { t: &t, gyro: &gyro, accel: &accel, mag: Some(&mag), mag_weight: None };
        let out = run(&inp, Quaternion::IDENTITY, [0.0; 3], &RealtimeOptions::default()).unwrap();
        let worst = out.q.iter().map(|q| quat(q).angle_to(Quaternion::IDENTITY).to_degrees()).fold(0.0, f64::max);
        assert!(worst < 1e-6, "moved {worst}°");
        assert_eq!(out.mag_weight[(25.0 * rate) as usize], 0.0);
        assert_eq!(out.mag_weight[(35.0 * rate) as usize], 1.0);
    }

    #[test]
    fn bad_options_are_errors() {
        let t = [0.0, 0.01, 0.02];
        let z = [[0.0; 3]; 3];
        let a = [[0.0, 0.0, G]; 3];
        let inp = Inputs { t: &t, gyro: &z, accel: &a, mag: None, mag_weight: None };
        let bad = RealtimeOptions { tau_acc: 0.0, ..RealtimeOptions::default() };
        assert_eq!(
            run(&inp, Quaternion::IDENTITY, [0.0; 3], &bad),
            Err(FilterError::BadOption { name: "tau_acc", value: 0.0 })
        );
        assert_eq!(
            run(&inp, Quaternion::new(0.0, 0.0, 0.0, 0.0), [0.0; 3], &RealtimeOptions::default()),
            Err(FilterError::ZeroQuaternion)
        );
    }
}
