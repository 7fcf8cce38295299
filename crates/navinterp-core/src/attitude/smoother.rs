//! Offline attitude: still-period detection and the forward–backward smoother around the
//! complementary filter (`super::filter`).
//!
//! Frames as in the filter: attitude q **body → ENU** (x east, y north, z up), offsets rad/s body.
//!
//! - `still_masks`: over a centred window of `window` s, the standard deviation of |a| (m/s²) and
//!   the root of the summed per-axis variances of the measured rate (rad/s). `acc_still`: |a|
//!   steady (no linear acceleration — still, or turning in place about the sensor); `still`: the
//!   rate steady as well (at rest: the rate is the offset plus the hand's slow tilt).
//! - `smooth`: the filter forward in time from `q0`, and backward — on the time-reversed record
//!   (time −t, rate −ω, offset −b) from the forward pass's final attitude, the end of these
//!   recordings being at rest too — then per sample the rotation from the forward to the
//!   backward estimate is applied in the fraction w_b = E_f/(E_f + E_b), E the pass's expected
//!   error: ε (s) where it starts, growing by Δt while moving (a residual offset integrates) and
//!   decaying by exp(−kp_still·Δt) while `acc_still` (the accelerometer pulls the tilt in). Between
//!   two still periods E_f ≈ τ_f, the time since the last one, and E_b ≈ τ_b, the time to the next:
//!   for a constant residual offset δb the two errors are δb·τ_f and −δb·τ_b, and this linear
//!   blend cancels them (to first order); inside a still period it takes the converged pass.

use super::filter::{check_aided, pass, Aiding, Direction, FilterError, FilterOptions, Inputs, Output};
use super::quat_ops::{exp_small, renorm, small_atan2};
use crate::nav::quaternion::Quaternion;

/// Per-sample still flags (see the module text).
#[derive(Debug, Clone, PartialEq)]
pub struct Masks {
    pub acc_still: Vec<bool>,
    pub still: Vec<bool>,
}

/// Still-period detection: `window` (s, centred), `acc_std_max` (m/s²) on the std of |a|,
/// `gyro_std_max` (rad/s) on √(Σ per-axis variance of the rate). Non-finite accelerometer samples
/// are never still.
pub fn still_masks(
    t: &[f64],
    gyro: &[[f64; 3]],
    accel: &[[f64; 3]],
    window: f64,
    acc_std_max: f64,
    gyro_std_max: f64,
) -> Result<Masks, FilterError> {
    let n = t.len();
    let inp = Inputs { t, gyro, accel, mag: None, mag_weight: None };
    super::filter::check_inputs(&inp)?;
    for (name, value) in [("window", window), ("acc_std_max", acc_std_max), ("gyro_std_max", gyro_std_max)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(FilterError::BadOption { name, value });
        }
    }
    // prefix sums of |a|, |a|², ω, ω² (non-finite |a| counted separately)
    let mut s = vec![[0.0f64; 9]; n + 1];
    for k in 0..n {
        let a = accel[k];
        let an = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        let (an, bad) = if an.is_finite() { (an, 0.0) } else { (0.0, 1.0) };
        let g = gyro[k];
        let row = [an, an * an, g[0], g[1], g[2], g[0] * g[0], g[1] * g[1], g[2] * g[2], bad];
        for i in 0..9 {
            s[k + 1][i] = s[k][i] + row[i];
        }
    }
    let half = 0.5 * window;
    let (mut lo, mut hi) = (0usize, 0usize);
    let mut acc_still = vec![false; n];
    let mut still = vec![false; n];
    for k in 0..n {
        while t[lo] < t[k] - half {
            lo += 1;
        }
        while hi < n && t[hi] <= t[k] + half {
            hi += 1;
        }
        let m = (hi - lo) as f64;
        if hi - lo < 3 {
            continue;
        }
        let d = |i: usize| s[hi][i] - s[lo][i];
        if d(8) > 0.0 {
            continue;
        }
        let var_a = (d(1) / m - (d(0) / m).powi(2)).max(0.0);
        let var_g: f64 = (0..3).map(|i| (d(5 + i) / m - (d(2 + i) / m).powi(2)).max(0.0)).sum();
        acc_still[k] = var_a < acc_std_max * acc_std_max;
        still[k] = acc_still[k] && var_g < gyro_std_max * gyro_std_max;
    }
    Ok(Masks { acc_still, still })
}

/// The smoother's result: the blended attitude, both passes (backward offsets already turned
/// back into forward-time offsets) and the backward fraction w_b per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Smoothed {
    pub q: Vec<Quaternion>,
    pub forward: Output,
    pub backward: Output,
    pub weight_backward: Vec<f64>,
}

fn rotation_vector(q: Quaternion) -> [f64; 3] {
    let q = if q.w < 0.0 { Quaternion::new(-q.w, -q.x, -q.y, -q.z) } else { q };
    let s = (q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
    if s < 1e-12 {
        return [2.0 * q.x, 2.0 * q.y, 2.0 * q.z];
    }
    // the two passes differ by a small rotation: atan2 by its series (`small_atan2`, to rounding)
    let k = 2.0 * small_atan2(s, q.w) / s;
    [k * q.x, k * q.y, k * q.z]
}

/// A pass's expected error growth, in its own time direction: `eps` (s) at its start, + Δt per
/// moving interval (a residual offset integrates), × exp(−kp_still·Δt) per still interval (the
/// accelerometer pulls the tilt in at kp_still). Stepped sample by sample inside the pass.
struct ErrorGrowth<'a> {
    t: &'a [f64],
    still: &'a [bool],
    kp_still: f64,
    e: f64,
    prev: Option<usize>,
}

impl<'a> ErrorGrowth<'a> {
    fn new(t: &'a [f64], still: &'a [bool], kp_still: f64, eps: f64) -> Self {
        ErrorGrowth { t, still, kp_still, e: eps, prev: None }
    }

    /// The expected error at sample k, the pass's next sample.
    #[inline(always)]
    fn step(&mut self, k: usize) -> f64 {
        if let Some(p) = self.prev {
            let dt = (self.t[k] - self.t[p]).abs();
            self.e = if self.still[p] { self.e * (-self.kp_still * dt).exp() } else { self.e + dt };
        }
        self.prev = Some(k);
        self.e.max(1e-300)
    }
}

/// Forward–backward smoothing (module text). `aid.acc_still` is required (it sets the blend);
/// `eps` (s, > 0) keeps the weights finite at the still samples. Without `aid.bias` the backward
/// pass starts from the negated final forward offset. The backward pass reads the record in place
/// (`Direction::Backward`) and blends each sample as it reaches it.
pub fn smooth(
    inp: &Inputs<'_>,
    aid: &Aiding<'_>,
    q0: Quaternion,
    b0: [f64; 3],
    opt: &FilterOptions,
    eps: f64,
) -> Result<Smoothed, FilterError> {
    if !(eps.is_finite() && eps > 0.0) {
        return Err(FilterError::BadOption { name: "eps", value: eps });
    }
    let Some(acc_still) = aid.acc_still else {
        return Err(FilterError::BadOption { name: "acc_still (required)", value: f64::NAN });
    };
    check_aided(inp, aid, opt)?;
    let n = inp.t.len();
    let mut forward =
        Output { q: Vec::with_capacity(n), bias: Vec::with_capacity(n), acc_weight: Vec::with_capacity(n) };
    let mut ef = Vec::with_capacity(n);
    let mut grow_f = ErrorGrowth::new(inp.t, acc_still, aid.kp_still, eps);
    pass(inp, aid, q0, b0, opt, Direction::Forward, |k, q, b, w_a| {
        forward.q.push(q);
        forward.bias.push(b);
        forward.acc_weight.push(w_a);
        ef.push(grow_f.step(k));
    })?;
    let b_end = forward.bias[n - 1].map(|c| -c);
    let mut backward = Output { q: vec![Quaternion::IDENTITY; n], bias: vec![[0.0; 3]; n], acc_weight: vec![0.0; n] };
    let mut q = vec![Quaternion::IDENTITY; n];
    let mut wb = vec![0.0; n];
    let mut grow_b = ErrorGrowth::new(inp.t, acc_still, aid.kp_still, eps);
    pass(inp, aid, forward.q[n - 1], b_end, opt, Direction::Backward, |k, qb, b, w_a| {
        // the backward offset back in forward time
        backward.q[k] = qb;
        backward.bias[k] = b.map(|c| -c);
        backward.acc_weight[k] = w_a;
        let eb = grow_b.step(k);
        let w = ef[k] / (ef[k] + eb);
        let qf = forward.q[k];
        let d = rotation_vector(qf.conj() * qb); // body-frame rotation forward → backward
        q[k] = renorm(qf * exp_small(d.map(|c| w * c)));
        wb[k] = w;
    })?;
    Ok(Smoothed { q, forward, backward, weight_backward: wb })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::filter::run_aided;
    use crate::attitude::tilt_deg;
    use crate::nav::strapdown::STANDARD_GRAVITY as G;
    use crate::samples::SampleError;
    use std::f64::consts::PI;

    /// Rest 3 s, 20 s of "walking" (|a| oscillating ±1.5 m/s² along up, rocking in roll), rest 3 s;
    /// the gyro has an offset error the filter is not told about (0.002 rad/s on x). The forward
    /// pass drifts by up to 0.002·20 s = 2.3°, the backward pass likewise, the smoother cancels it.
    #[test]
    fn forward_backward_cancels_a_constant_offset_error() {
        let rate = 100.0;
        let n = (26.0 * rate) as usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
        let moving = |ti: f64| (3.0..23.0).contains(&ti);
        let att = |ti: f64| {
            let r = if moving(ti) { 0.1 * (0.5 * PI * (ti - 3.0)).sin() } else { 0.0 };
            Quaternion::from_rotation_vector([r, 0.0, 0.0])
        };
        let gyro: Vec<[f64; 3]> = t
            .iter()
            .map(|&ti| {
                let dr = if moving(ti) { 0.05 * PI * (0.5 * PI * (ti - 3.0)).cos() } else { 0.0 };
                [dr + 0.002, 0.0, 0.0]
            })
            .collect();
        let accel: Vec<[f64; 3]> = t
            .iter()
            .map(|&ti| {
                let bob = if moving(ti) { 1.5 * (4.0 * PI * (ti - 3.0)).sin() } else { 0.0 };
                // vertical bounce seen along body up, plus a forward push that would tilt a naive filter
                att(ti).conj().rotate([0.0, if moving(ti) { 0.8 } else { 0.0 }, G + bob])
            })
            .collect();
        let masks = still_masks(&t, &gyro, &accel, 0.5, 0.1, 0.05).unwrap();
        assert!(masks.still[100] && masks.still[n - 100] && !masks.still[n / 2] && !masks.acc_still[n / 2]);
        let inp = Inputs { t: &t, gyro: &gyro, accel: &accel, mag: None, mag_weight: None };
        let opt = FilterOptions { kp_acc: 0.0, ki_acc: 0.0, ki_mag: 0.0, ..FilterOptions::default() };
        let aid = Aiding { acc_still: Some(&masks.acc_still), kp_still: 3.0, bias: None };
        let s = smooth(&inp, &aid, Quaternion::IDENTITY, [0.0; 3], &opt, 0.1).unwrap();
        let worst = |q: &[Quaternion]| (0..n).map(|k| tilt_deg(q[k], att(t[k]))).fold(0.0, f64::max);
        let (ef, eb, es) = (worst(&s.forward.q), worst(&s.backward.q), worst(&s.q));
        assert!(ef > 2.0 && eb > 2.0, "forward {ef}°, backward {eb}°");
        assert!(es < 0.1, "smoothed {es}° (forward {ef}°, backward {eb}°)");
        // the blend weight runs from 0 (just after the first rest) to 1 (just before the last)
        assert!(s.weight_backward[100] < 0.05 && s.weight_backward[n - 100] > 0.95);
        assert!((s.weight_backward[n / 2] - 0.5).abs() < 0.02);
    }

    /// With the offset known per sample (`bias`), still samples pull the tilt at `kp_still` and do
    /// not touch the offset.
    #[test]
    fn known_bias_and_still_gain() {
        let n = 500;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let gyro = vec![[0.01, 0.0, 0.0]; n];
        let accel = vec![[0.0, 0.0, G]; n];
        let bias = vec![[0.01, 0.0, 0.0]; n];
        let still = vec![true; n];
        let inp = Inputs { t: &t, gyro: &gyro, accel: &accel, mag: None, mag_weight: None };
        let q0 = Quaternion::from_rotation_vector([0.05, 0.0, 0.0]);
        let aid = Aiding { acc_still: Some(&still), kp_still: 2.0, bias: Some(&bias) };
        let out = run_aided(&inp, &aid, q0, [0.0; 3], &FilterOptions::default()).unwrap();
        // e^{-2·4.99} of 0.05 rad
        let left = tilt_deg(out.q[n - 1], Quaternion::IDENTITY).to_radians();
        assert!((left - 0.05 * (-2.0 * 4.99f64).exp()).abs() < 2e-6, "{left}");
        assert!(out.bias.iter().all(|b| *b == [0.01, 0.0, 0.0]));
    }

    #[test]
    fn bad_inputs_are_errors() {
        let t = [0.0, 0.01, 0.02];
        let z = [[0.0; 3]; 3];
        let a = [[0.0, 0.0, G]; 3];
        assert!(matches!(still_masks(&t, &z, &a, 0.0, 0.1, 0.1), Err(FilterError::BadOption { name: "window", .. })));
        assert!(matches!(
            still_masks(&t, &z, &a[..2], 0.5, 0.1, 0.1),
            Err(FilterError::Samples(SampleError::LengthMismatch { .. }))
        ));
        let inp = Inputs { t: &t, gyro: &z, accel: &a, mag: None, mag_weight: None };
        let o = FilterOptions::default();
        let short = [true; 2];
        let aid = Aiding { acc_still: Some(&short), kp_still: 1.0, bias: None };
        assert!(matches!(
            smooth(&inp, &aid, Quaternion::IDENTITY, [0.0; 3], &o, 0.1),
            Err(FilterError::Samples(SampleError::LengthMismatch { .. }))
        ));
        let none = Aiding::default();
        assert!(smooth(&inp, &none, Quaternion::IDENTITY, [0.0; 3], &o, 0.1).is_err());
        let s = [true; 3];
        let nanb = [[f64::NAN; 3]; 3];
        let aid = Aiding { acc_still: Some(&s), kp_still: 1.0, bias: Some(&nanb) };
        assert!(matches!(
            run_aided(&inp, &aid, Quaternion::IDENTITY, [0.0; 3], &o),
            Err(FilterError::Samples(SampleError::NotFinite { .. }))
        ));
        let aid = Aiding { acc_still: Some(&s), kp_still: -1.0, bias: None };
        assert!(matches!(
            run_aided(&inp, &aid, Quaternion::IDENTITY, [0.0; 3], &o),
            Err(FilterError::BadOption { .. })
        ));
        let aid = Aiding { acc_still: Some(&s), kp_still: 1.0, bias: None };
        assert!(smooth(&inp, &aid, Quaternion::IDENTITY, [0.0; 3], &o, 0.0).is_err());
        assert!(smooth(&inp, &aid, Quaternion::IDENTITY, [0.0; 3], &o, 0.1).is_ok());
    }
}
