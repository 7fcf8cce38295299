//! Magnetic disturbance detection over a whole recording (the thesis's 4.5.6; the offline path of
//! `navinterp.attitude.orient`, whose Python module `attitude/disturbance.py` documents the tests).
//! Frames: the field `mag` in body axes (any unit), `q` body → ENU from a filter that did not use
//! the magnetometer. Per sample three tests, each a bit of `reason`:
//! - `RATE`: the heading φ of the field in ENU, unwrapped, differenced over a centred `window_s`
//!   (°/s), above `rate_tol_deg_s` + `rate_rel_tol`·(the board's rotation rate over that window);
//! - `NORM`: |m| off the expected norm (given, or the median) by more than `norm_tol` of it;
//! - `DIP`: the dip (°) off the expected one (given, or the median) by more than `dip_tol_deg`.
//!
//! A sample is flagged where the tests tripped on more than half of a centred `persist_s` window,
//! and the flags are widened by `margin_s` each side. Window ends are found as numpy's
//! `searchsorted` finds them (the same samples as the Python reference in the tests).

use super::filter::FilterError;
use super::quat_ops::matrix_of_unit;
use crate::nav::quaternion::Quaternion;
use crate::samples::{self, SampleError};

pub const RATE: u8 = 1;
pub const NORM: u8 = 2;
pub const DIP: u8 = 4;

/// Tolerances and windows (s) of the detection; `expected_norm` / `expected_dip_deg` None: the
/// recording's median.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceOptions {
    pub expected_norm: Option<f64>,
    pub expected_dip_deg: Option<f64>,
    pub window_s: f64,
    pub rate_tol_deg_s: f64,
    pub rate_rel_tol: f64,
    pub norm_tol: f64,
    pub dip_tol_deg: f64,
    pub persist_s: f64,
    pub margin_s: f64,
}

impl Default for DisturbanceOptions {
    fn default() -> Self {
        DisturbanceOptions {
            expected_norm: None,
            expected_dip_deg: None,
            window_s: 1.0,
            rate_tol_deg_s: 6.0,
            rate_rel_tol: 0.1,
            norm_tol: 0.05,
            dip_tol_deg: 4.0,
            persist_s: 0.5,
            margin_s: 0.5,
        }
    }
}

/// Per sample: the mask, the tests' bits (before widening), the heading-rate difference (°/s), the
/// field norm and the dip (°); and the expected norm and dip used.
#[derive(Debug, Clone, PartialEq)]
pub struct Disturbance {
    pub mask: Vec<bool>,
    pub reason: Vec<u8>,
    pub rate_deg_s: Vec<f64>,
    pub norm: Vec<f64>,
    pub dip_deg: Vec<f64>,
    pub expected_norm: f64,
    pub expected_dip_deg: f64,
}

/// The first index j with t_j ≥ t_i + d (`right` false) or t_j > t_i + d (`right` true), for
/// i = 0, 1, 2, … in turn: numpy's searchsorted(t, t + d, side) for sorted t, by a pointer that
/// only moves forward (t + d is non-decreasing in i), without an array of the indices.
struct ShiftedEdge<'a> {
    t: &'a [f64],
    d: f64,
    right: bool,
    j: usize,
}

impl<'a> ShiftedEdge<'a> {
    fn new(t: &'a [f64], d: f64, right: bool) -> Self {
        ShiftedEdge { t, d, right, j: 0 }
    }

    /// The edge for sample i (called with non-decreasing i).
    #[inline(always)]
    fn at(&mut self, i: usize) -> usize {
        let v = self.t[i] + self.d;
        while self.j < self.t.len() && (if self.right { self.t[self.j] <= v } else { self.t[self.j] < v }) {
            self.j += 1;
        }
        self.j
    }
}

/// numpy's median: the middle value, or the mean of the two middle ones; NaN if any is NaN.
fn median(x: &[f64]) -> f64 {
    if x.is_empty() || x.iter().any(|v| v.is_nan()) {
        return f64::NAN;
    }
    let mut v = x.to_vec();
    let n = v.len();
    let (_, hi, _) = v.select_nth_unstable_by(n / 2, |a, b| a.total_cmp(b));
    let hi = *hi;
    if n % 2 == 1 {
        return hi;
    }
    let lo = v[..n / 2].iter().copied().fold(f64::NEG_INFINITY, f64::max);
    0.5 * (lo + hi)
}

/// numpy's unwrap (discontinuity π) of angles (rad), in place.
fn unwrap(p: &mut [f64]) {
    use std::f64::consts::{PI, TAU};
    let mut correction = 0.0;
    let mut prev = match p.first() {
        Some(&v) => v,
        None => return,
    };
    for x in p.iter_mut().skip(1) {
        let d = *x - prev;
        prev = *x;
        // numpy corrects only jumps of at least π (the fmod below is then needed; a step is rarely one)
        if d.abs() >= PI {
            // np.mod(d + π, 2π): fmod with the divisor's sign
            let mut m = (d + PI) % TAU;
            if m != 0.0 && m < 0.0 {
                m += TAU;
            }
            let mut dd = m - PI;
            if dd == -PI && d > 0.0 {
                dd = PI;
            }
            correction += dd - d;
        }
        *x += correction;
    }
}

/// The rotation angle (rad) between unit quaternions a and b: 2·atan2(|v|, |w|) of conj(a) ⊗ b.
fn angle_between(a: [f64; 4], b: [f64; 4]) -> f64 {
    let w = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]).abs();
    let (av, bv) = ([a[1], a[2], a[3]], [b[1], b[2], b[3]]);
    let c = [av[1] * bv[2] - av[2] * bv[1], av[2] * bv[0] - av[0] * bv[2], av[0] * bv[1] - av[1] * bv[0]];
    let v =
        [a[0] * bv[0] - b[0] * av[0] - c[0], a[0] * bv[1] - b[0] * av[1] - c[1], a[0] * bv[2] - b[0] * av[2] - c[2]];
    2.0 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().atan2(w)
}

/// Flag the samples where the magnetometer disagrees with the gyro or the expected field.
pub fn detect(t: &[f64], mag: &[[f64; 3]], q: &[[f64; 4]], o: &DisturbanceOptions) -> Result<Disturbance, FilterError> {
    let n = t.len();
    samples::check_len("mag", mag.len(), n)?;
    samples::check_len("q_gyro", q.len(), n)?;
    samples::check_time(t)?;
    for (name, value) in [
        ("window_s", o.window_s),
        ("rate_tol_deg_s", o.rate_tol_deg_s),
        ("rate_rel_tol", o.rate_rel_tol),
        ("norm_tol", o.norm_tol),
        ("dip_tol_deg", o.dip_tol_deg),
        ("persist_s", o.persist_s),
        ("margin_s", o.margin_s),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(FilterError::BadOption { name, value });
        }
    }
    if let Some(i) = q.iter().position(|v| !v.iter().all(|x| x.is_finite())) {
        return Err(SampleError::NotFinite { what: "q_gyro", index: i }.into());
    }
    let mut norm = Vec::with_capacity(n);
    let mut dip = Vec::with_capacity(n);
    let mut phi = Vec::with_capacity(n);
    for (m, qk) in mag.iter().zip(q) {
        // normalised once (`rotate` would normalise again); the horizontal norm by its square root
        // (hypot's overflow care is not needed for a field)
        let r = matrix_of_unit(Quaternion::new(qk[0], qk[1], qk[2], qk[3]).normalized());
        let m_n = [
            r[0][0] * m[0] + r[0][1] * m[1] + r[0][2] * m[2],
            r[1][0] * m[0] + r[1][1] * m[1] + r[1][2] * m[2],
            r[2][0] * m[0] + r[2][1] * m[1] + r[2][2] * m[2],
        ];
        norm.push((m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt());
        dip.push((-m_n[2]).atan2((m_n[0] * m_n[0] + m_n[1] * m_n[1]).sqrt()).to_degrees());
        phi.push(m_n[1].atan2(m_n[0]));
    }
    unwrap(&mut phi);
    // the centred window's ends, clipped to the record
    let last = n.saturating_sub(1);
    let (mut lo, mut hi) = (ShiftedEdge::new(t, -o.window_s / 2.0, false), ShiftedEdge::new(t, o.window_s / 2.0, true));
    let b0 = o.expected_norm.unwrap_or_else(|| median(&norm));
    let d0 = o.expected_dip_deg.unwrap_or_else(|| median(&dip));
    let mut rate = Vec::with_capacity(n);
    let mut reason = Vec::with_capacity(n);
    for i in 0..n {
        let (l, h) = (lo.at(i).min(last), hi.at(i).saturating_sub(1).min(last));
        let dt = t[h] - t[l];
        let r = if dt > 0.0 { ((phi[h] - phi[l]) / dt).to_degrees() } else { 0.0 };
        let mut bits = 0u8;
        // the board's turn over the window only matters once the rate exceeds the fixed tolerance
        // (the spin term is ≥ 0): its atan2 is skipped on most samples
        if r.abs() > o.rate_tol_deg_s {
            let spin = if h > l { (angle_between(q[l], q[h]) / dt).to_degrees() } else { 0.0 };
            if r.abs() > o.rate_tol_deg_s + o.rate_rel_tol * spin {
                bits |= RATE;
            }
        }
        if (norm[i] - b0).abs() > o.norm_tol * b0 {
            bits |= NORM;
        }
        if (dip[i] - d0).abs() > o.dip_tol_deg {
            bits |= DIP;
        }
        rate.push(r);
        reason.push(bits);
    }
    // persistence: more than half of the centred window tripped
    let tripped = prefix_counts(reason.iter().map(|&r| r > 0));
    let (mut plo, mut phi_) =
        (ShiftedEdge::new(t, -o.persist_s / 2.0, false), ShiftedEdge::new(t, o.persist_s / 2.0, true));
    let steady: Vec<bool> = (0..n)
        .map(|i| {
            let (l, h) = (plo.at(i), phi_.at(i));
            (tripped[h] - tripped[l]) as f64 > 0.5 * (h - l) as f64
        })
        .collect();
    let mask = if o.margin_s <= 0.0 || !steady.iter().any(|&s| s) {
        steady
    } else {
        let c = prefix_counts(steady.iter().copied());
        let (mut wlo, mut whi) = (ShiftedEdge::new(t, -o.margin_s, false), ShiftedEdge::new(t, o.margin_s, true));
        (0..n).map(|i| c[whi.at(i)] > c[wlo.at(i)]).collect()
    };
    Ok(Disturbance { mask, reason, rate_deg_s: rate, norm, dip_deg: dip, expected_norm: b0, expected_dip_deg: d0 })
}

/// [0, f₀, f₀+f₁, …]: the count of true flags before each index.
fn prefix_counts(flags: impl Iterator<Item = bool>) -> Vec<usize> {
    let mut c = vec![0usize];
    let mut s = 0usize;
    for f in flags {
        s += f as usize;
        c.push(s);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A still, level board in a steady field but for a magnet (norm +40 %, dip +7°, heading turned
    /// 21°) from 10 to 12 s: flagged from 9 to 13 s only — the heading step trips the rate test for
    /// the 1 s rate window's half either side of each edge, the 0.5 s margin widens that — and
    /// inside it for its norm and dip.
    #[test]
    fn a_magnet_is_flagged_and_nothing_else() {
        let rate = 100.0;
        let n = (30.0 * rate) as usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
        let field = [0.0, 21.6, -43.4];
        let mag: Vec<[f64; 3]> =
            t.iter().map(|&ti| if (10.0..12.0).contains(&ti) { [12.0, 30.2, -50.0] } else { field }).collect();
        let q = vec![[1.0, 0.0, 0.0, 0.0]; n];
        let d = detect(&t, &mag, &q, &DisturbanceOptions::default()).unwrap();
        let flagged: Vec<f64> = t.iter().zip(&d.mask).filter(|(_, &m)| m).map(|(&ti, _)| ti).collect();
        assert!((flagged[0] - 9.0).abs() < 1e-9 && (flagged[flagged.len() - 1] - 12.99).abs() < 1e-9, "{flagged:?}");
        assert_eq!(flagged.len(), 400);
        assert_eq!(d.reason[1100] & (NORM | DIP), NORM | DIP);
        assert!((d.expected_norm - (21.6f64.hypot(43.4))).abs() < 1e-12);
    }

    #[test]
    fn unwrap_and_median_as_numpy() {
        let mut p = vec![3.0, -3.0, 3.1, -3.1];
        unwrap(&mut p);
        let tau = std::f64::consts::TAU;
        assert_eq!(p, vec![3.0, -3.0 + tau, 3.1, -3.1 + tau]);
        assert_eq!(median(&[3.0, 1.0, 2.0, 10.0]), 2.5);
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert!(median(&[1.0, f64::NAN]).is_nan());
    }

    #[test]
    fn mismatched_and_bad_options_are_errors() {
        let t = [0.0, 0.01];
        let m = [[1.0, 0.0, 0.0]; 2];
        let q = [[1.0, 0.0, 0.0, 0.0]; 1];
        assert!(detect(&t, &m, &q, &DisturbanceOptions::default()).is_err());
        let q = [[1.0, 0.0, 0.0, 0.0]; 2];
        let bad = DisturbanceOptions { norm_tol: -1.0, ..DisturbanceOptions::default() };
        assert_eq!(detect(&t, &m, &q, &bad), Err(FilterError::BadOption { name: "norm_tol", value: -1.0 }));
    }
}
