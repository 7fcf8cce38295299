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

/// The tilt-corrected mean rate of one still stretch (rad/s, body).
fn segment_offset(t: &[f64], w: &[[f64; 3]], a: &[[f64; 3]], first: usize) -> Result<[f64; 3], FilterError> {
    let mut u = Vec::with_capacity(a.len());
    for (k, v) in a.iter().enumerate() {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if !(n > 0.0 && n.is_finite()) {
            return Err(SampleError::NotFinite { what: "accelerometer (zero or not finite)", index: first + k }.into());
        }
        u.push(v.map(|c| c / n));
    }
    let offset = mean3(w);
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
    let s = sxu.map(|c| c / sxx); // du/dt (1/s)
                                  // minus the true rate ω⊥ = −u × du/dt: + u × du/dt
    let c = [um[1] * s[2] - um[2] * s[1], um[2] * s[0] - um[0] * s[2], um[0] * s[1] - um[1] * s[0]];
    Ok([offset[0] + c[0], offset[1] + c[1], offset[2] + c[2]])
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
