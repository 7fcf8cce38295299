//! Rest periods and the gyro offsets measured at them, over whole arrays (the offline attitude's
//! steps before the smoother; `navinterp.attitude.tilt.rest_at_start` and
//! `navinterp.attitude.smoother.still_offsets` call these). Frames: rates (rad/s) and specific
//! force (m/s²) in body axes.
//!
//! - `rest_at_start`: consecutive windows of `window_s` from the start whose per-axis rate standard
//!   deviation stays below `gyro_std_max` and whose |a| standard deviation stays below
//!   `accel_std_max`; the number of samples they cover (0: no initial rest).
//! - `still_offsets`: per still segment (≥ 10 samples and `min_still_s`), the mean rate minus the
//!   slow tilt gravity saw, ω⊥ = −u × du/dt with du/dt the least-squares slope of u = a/|a|, taken
//!   about the mean u (as `static_gyro_offset`); knots at the segments' mid-times.

use super::filter::FilterError;
use crate::samples::{self, SampleError};

fn mean3(x: &[[f64; 3]]) -> [f64; 3] {
    let mut s = [0.0; 3];
    for v in x {
        for i in 0..3 {
            s[i] += v[i];
        }
    }
    s.map(|c| c / x.len() as f64)
}

/// Population standard deviation (two-pass, as numpy's `std`).
fn std1(x: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = x.clone().count() as f64;
    let m = x.clone().sum::<f64>() / n;
    (x.map(|v| (v - m) * (v - m)).sum::<f64>() / n).sqrt()
}

/// The number of samples of the initial rest period (see the module text); `max_seconds` None:
/// the whole recording may be rest.
pub fn rest_at_start(
    t: &[f64],
    gyro: &[[f64; 3]],
    accel: &[[f64; 3]],
    window_s: f64,
    gyro_std_max: f64,
    accel_std_max: f64,
    max_seconds: Option<f64>,
) -> Result<usize, FilterError> {
    let n = t.len();
    samples::check_len("gyro", gyro.len(), n)?;
    samples::check_len("accel", accel.len(), n)?;
    samples::check_time(t)?;
    if !(window_s.is_finite() && window_s > 0.0) {
        return Err(FilterError::BadOption { name: "window_s", value: window_s });
    }
    if n == 0 {
        return Ok(0);
    }
    let end = match max_seconds {
        None => n,
        Some(s) => t.partition_point(|&x| x <= t[0] + s),
    };
    if end == 0 {
        return Ok(0);
    }
    // the window edges: numpy's searchsorted(t, arange(t0, t[end−1] + w, w))
    let (start, stop) = (t[0], t[end - 1] + window_s);
    let count = ((stop - start) / window_s).ceil().max(0.0) as usize;
    let delta = (start + window_s) - start; // numpy's arange steps by its first difference
    let mut n_rest = 0;
    let mut i0 = t.partition_point(|&x| x < start);
    for k in 1..count {
        let edge = start + k as f64 * delta;
        let i1 = t.partition_point(|&x| x < edge).min(end);
        if i1 < i0 + 3 {
            break;
        }
        let (w, a) = (&gyro[i0..i1], &accel[i0..i1]);
        let still_rate = (0..3).all(|j| std1(w.iter().map(|v| v[j])) < gyro_std_max);
        let still_force = std1(a.iter().map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())) < accel_std_max;
        if still_rate && still_force {
            n_rest = i1;
        } else {
            break;
        }
        i0 = i1;
    }
    Ok(n_rest)
}

/// A still stretch's gyro offset (rad/s, body): the mean rate, tilt-corrected when the
/// accelerometer is given; its standard error (the mean's std/√n and, tilt-corrected, the slope
/// fit's) and the per-axis sample std (ddof 1) of the rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticOffset {
    pub offset: [f64; 3],
    pub standard_error: [f64; 3],
    pub std: [f64; 3],
}

/// The offset of one still stretch `w` (rates) with `a` (specific force, or None: no tilt
/// correction): as `navinterp.attitude.tilt.static_gyro_offset` (module text); `first` the
/// stretch's first index, for errors. Needs at least 2 samples.
pub fn static_offset(
    t: &[f64],
    w: &[[f64; 3]],
    a: Option<&[[f64; 3]]>,
    first: usize,
) -> Result<StaticOffset, FilterError> {
    let n = t.len();
    samples::check_len("gyro", w.len(), n)?;
    if let Some(a) = a {
        samples::check_len("accel", a.len(), n)?;
    }
    if n < 2 {
        return Err(SampleError::TooFewSamples { n }.into());
    }
    let mean = mean3(w);
    let mut ss = [0.0; 3];
    for v in w {
        for i in 0..3 {
            ss[i] += (v[i] - mean[i]) * (v[i] - mean[i]);
        }
    }
    let std = ss.map(|c| (c / (n - 1) as f64).sqrt());
    let mut var = std.map(|c| c * c / n as f64);
    let mut offset = mean;
    if let Some(a) = a {
        let fit = tilt_fit(t, a, first)?;
        let um = fit.u_mean;
        // minus the true rate ω⊥ = −u × du/dt: + u × du/dt, with [u]× the cross-product matrix
        let ux = [[0.0, -um[2], um[1]], [um[2], 0.0, -um[0]], [-um[1], um[0], 0.0]];
        for i in 0..3 {
            offset[i] += ux[i][0] * fit.slope[0] + ux[i][1] * fit.slope[1] + ux[i][2] * fit.slope[2];
            var[i] += (0..3).map(|j| ux[i][j] * ux[i][j] * fit.slope_var[j]).sum::<f64>();
        }
    }
    Ok(StaticOffset { offset, standard_error: var.map(f64::sqrt), std })
}

/// The least-squares line of u = a/|a| over a stretch: its mean, slope du/dt (1/s) and the
/// slope's variance per axis.
struct TiltFit {
    u_mean: [f64; 3],
    slope: [f64; 3],
    slope_var: [f64; 3],
}

fn tilt_fit(t: &[f64], a: &[[f64; 3]], first: usize) -> Result<TiltFit, FilterError> {
    let mut u = Vec::with_capacity(a.len());
    for (k, v) in a.iter().enumerate() {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if !(n > 0.0 && n.is_finite()) {
            return Err(SampleError::NotFinite { what: "accelerometer (zero or not finite)", index: first + k }.into());
        }
        u.push(v.map(|c| c / n));
    }
    let tm = t.iter().sum::<f64>() / t.len() as f64;
    let um = mean3(&u);
    let (mut sxx, mut sxu) = (0.0, [0.0; 3]);
    for (&tk, uk) in t.iter().zip(&u) {
        let tc = tk - tm;
        sxx += tc * tc;
        for i in 0..3 {
            sxu[i] += tc * (uk[i] - um[i]);
        }
    }
    let slope = sxu.map(|c| c / sxx);
    let mut rss = [0.0; 3];
    for (&tk, uk) in t.iter().zip(&u) {
        let tc = tk - tm;
        for i in 0..3 {
            let r = uk[i] - um[i] - tc * slope[i];
            rss[i] += r * r;
        }
    }
    let dof = (t.len().saturating_sub(2)).max(1) as f64;
    Ok(TiltFit { u_mean: um, slope, slope_var: rss.map(|c| c / dof / sxx) })
}

/// The tilt-corrected mean rate of one still stretch (rad/s, body).
fn segment_offset(t: &[f64], w: &[[f64; 3]], a: &[[f64; 3]], first: usize) -> Result<[f64; 3], FilterError> {
    let offset = mean3(w);
    let fit = tilt_fit(t, a, first)?;
    let (um, s) = (fit.u_mean, fit.slope); // s = du/dt (1/s)
                                           // minus the true rate ω⊥ = −u × du/dt: + u × du/dt
    let c = [um[1] * s[2] - um[2] * s[1], um[2] * s[0] - um[0] * s[2], um[0] * s[1] - um[1] * s[0]];
    Ok([offset[0] + c[0], offset[1] + c[1], offset[2] + c[2]])
}

/// The per-sample offset at times `t` between the knots (t_mid, offset): linear in time between
/// them, constant before the first and after the last (numpy's `interp` per axis). Knot times
/// must increase; no knots: None.
pub fn interpolate_offsets(t: &[f64], knots: &[(f64, [f64; 3])]) -> Option<Vec<[f64; 3]>> {
    let (first, last) = (knots.first()?, knots.last()?);
    let mut out = Vec::with_capacity(t.len());
    let mut j = 0usize; // knots[j].0 <= x < knots[j + 1].0 once x is inside
    for &x in t {
        if x <= first.0 {
            out.push(first.1);
            continue;
        }
        if x >= last.0 {
            out.push(last.1);
            continue;
        }
        while knots[j + 1].0 <= x {
            j += 1;
        }
        let (x0, f0) = knots[j];
        let (x1, f1) = knots[j + 1];
        let dx = x - x0;
        out.push([0, 1, 2].map(|i| (f1[i] - f0[i]) / (x1 - x0) * dx + f0[i]));
    }
    Some(out)
}

/// (t_mid, offset) of every `still` segment of at least 10 samples and `min_still_s` seconds.
pub fn still_offsets(
    t: &[f64],
    gyro: &[[f64; 3]],
    accel: &[[f64; 3]],
    still: &[bool],
    min_still_s: f64,
) -> Result<Vec<(f64, [f64; 3])>, FilterError> {
    let n = t.len();
    samples::check_len("gyro", gyro.len(), n)?;
    samples::check_len("accel", accel.len(), n)?;
    samples::check_len("still", still.len(), n)?;
    samples::check_time(t)?;
    let mut knots = Vec::new();
    let mut k = 0;
    while k < n {
        if !still[k] {
            k += 1;
            continue;
        }
        let i = k;
        while k < n && still[k] {
            k += 1;
        }
        let j = k;
        if j - i >= 10 && t[j - 1] - t[i] >= min_still_s {
            knots.push((0.5 * (t[i] + t[j - 1]), segment_offset(&t[i..j], &gyro[i..j], &accel[i..j], i)?));
        }
    }
    Ok(knots)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nav::strapdown::STANDARD_GRAVITY as G;

    /// Still for 3 s with an offset and a slow tilt about x (0.01 rad/s, seen by gravity), then
    /// moving: the initial rest is the 3 s (its 0.25 s windows), the segment's offset is the
    /// offset, the tilt removed (to 1e-6 rad/s, the slope fit of a small-angle arc).
    #[test]
    fn rest_and_its_offset() {
        let rate = 100.0;
        let n = 600;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
        let bias = [0.01, -0.02, 0.005];
        let tilt_rate = 0.01;
        let still = |ti: f64| ti < 3.0;
        let gyro: Vec<[f64; 3]> =
            t.iter()
                .map(|&ti| {
                    if still(ti) {
                        [tilt_rate + bias[0], bias[1], bias[2]]
                    } else {
                        [2.0 * (5.0 * ti).sin(), 0.0, 1.0]
                    }
                })
                .collect();
        // gravity in body axes for a roll φ = tilt_rate·t: (0, sin φ, cos φ)·g
        let accel: Vec<[f64; 3]> = t
            .iter()
            .map(|&ti| {
                let phi = tilt_rate * ti;
                let shake = if still(ti) { 0.0 } else { 3.0 * (7.0 * ti).sin() };
                [shake, G * phi.sin(), G * phi.cos()]
            })
            .collect();
        let n_rest = rest_at_start(&t, &gyro, &accel, 0.25, 0.03, 0.2, None).unwrap();
        assert_eq!(n_rest, 300);
        let flags: Vec<bool> = t.iter().map(|&ti| still(ti)).collect();
        let knots = still_offsets(&t, &gyro, &accel, &flags, 0.3).unwrap();
        assert_eq!(knots.len(), 1);
        assert!((knots[0].0 - 1.495).abs() < 1e-12);
        for (got, want) in knots[0].1.iter().zip(bias) {
            assert!((got - want).abs() < 1e-6, "{:?}", knots[0].1);
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        let t = [0.0, 0.01, 0.02];
        let z = [[0.0; 3]; 3];
        assert!(rest_at_start(&t, &z, &z[..2], 0.25, 0.03, 0.2, None).is_err());
        assert!(rest_at_start(&t, &z, &z, 0.0, 0.03, 0.2, None).is_err());
        let still = [true; 3];
        assert!(still_offsets(&t, &z, &z, &still[..2], 0.0).is_err());
    }
}
