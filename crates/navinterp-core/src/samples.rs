//! Checks shared by every per-sample algorithm (strapdown, attitude filter, double integration):
//! a strictly increasing, finite time vector, series of the same length, finite values. One error
//! type for them, so that every algorithm words the same defect the same way.

use std::fmt;

/// Why a series of samples cannot be processed. Indices are 0-based sample numbers.
#[derive(Debug, Clone, PartialEq)]
pub enum SampleError {
    TooFewSamples { n: usize },
    LengthMismatch { what: &'static str, len: usize, n: usize },
    TimeNotIncreasing { index: usize },
    NotFinite { what: &'static str, index: usize },
}

impl fmt::Display for SampleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SampleError::TooFewSamples { n } => write!(f, "need at least 2 samples, got {n}"),
            SampleError::LengthMismatch { what, len, n } => write!(f, "{what} has {len} values, expected {n}"),
            SampleError::TimeNotIncreasing { index } => write!(f, "time is not strictly increasing at sample {index}"),
            SampleError::NotFinite { what, index } => write!(f, "{what} is not finite at sample {index}"),
        }
    }
}

impl std::error::Error for SampleError {}

/// At least two finite, strictly increasing times; returns their number.
pub fn check_time(t: &[f64]) -> Result<usize, SampleError> {
    let n = t.len();
    if n < 2 {
        return Err(SampleError::TooFewSamples { n });
    }
    // one branch-free pass for the common case (all finite and increasing), the search for the
    // first bad sample only when there is one
    let increasing = t.windows(2).fold(true, |ok, w| ok & (w[1] > w[0]));
    if !(increasing && all_finite(t)) {
        if let Some(i) = t.iter().position(|v| !v.is_finite()) {
            return Err(SampleError::NotFinite { what: "time", index: i });
        }
        if let Some(i) = t.windows(2).position(|w| w[1] <= w[0]) {
            return Err(SampleError::TimeNotIncreasing { index: i + 1 });
        }
    }
    Ok(n)
}

/// Whether every value is finite: 0·v is ±0 for finite v and NaN otherwise, summed in eight
/// independent lanes (no early exit, so it vectorises).
fn all_finite(values: &[f64]) -> bool {
    let mut acc = [0.0f64; 8];
    let chunks = values.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for i in 0..8 {
            acc[i] += c[i] * 0.0;
        }
    }
    let tail: f64 = rest.iter().map(|v| v * 0.0).sum();
    (acc.iter().sum::<f64>() + tail) == 0.0
}

/// `len` values where `n` were expected.
pub fn check_len(what: &'static str, len: usize, n: usize) -> Result<(), SampleError> {
    if len == n {
        Ok(())
    } else {
        Err(SampleError::LengthMismatch { what, len, n })
    }
}

/// Every value of a series of `width`-wide samples (row-major) finite.
pub fn check_finite(what: &'static str, values: &[f64], width: usize) -> Result<(), SampleError> {
    if all_finite(values) {
        return Ok(());
    }
    match values.chunks_exact(width).position(|c| c.iter().any(|v| !v.is_finite())) {
        Some(index) => Err(SampleError::NotFinite { what, index }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_checks_name_the_first_bad_sample() {
        assert_eq!(check_time(&[0.0]), Err(SampleError::TooFewSamples { n: 1 }));
        assert_eq!(check_time(&[0.0, f64::NAN, 2.0]), Err(SampleError::NotFinite { what: "time", index: 1 }));
        assert_eq!(check_time(&[0.0, 1.0, 1.0, 0.5]), Err(SampleError::TimeNotIncreasing { index: 2 }));
        assert_eq!(check_time(&[0.0, 1.0, 2.0]), Ok(3));
        assert_eq!(
            check_finite("gyro", &[0.0, 1.0, f64::INFINITY, 2.0], 2),
            Err(SampleError::NotFinite { what: "gyro", index: 1 })
        );
        assert_eq!(check_len("accel", 4, 3).unwrap_err().to_string(), "accel has 4 values, expected 3");
    }

    /// The one-pass test sees a bad value in the eight-wide body and in the tail, of any kind.
    #[test]
    fn the_fast_finite_pass_misses_nothing() {
        let ok: Vec<f64> = (0..21).map(|i| i as f64 - 10.0).collect();
        assert!(all_finite(&ok) && all_finite(&[]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in [0, 7, 8, 15, 16, 20] {
                let mut v = ok.clone();
                v[i] = bad;
                assert!(!all_finite(&v), "{bad} at {i}");
                assert_eq!(check_finite("x", &v, 3), Err(SampleError::NotFinite { what: "x", index: i / 3 }));
            }
        }
        let t: Vec<f64> = (0..19).map(|i| i as f64 * 0.01).collect();
        let mut back = t.clone();
        back[17] = back[16];
        assert_eq!(check_time(&back), Err(SampleError::TimeNotIncreasing { index: 17 }));
        let mut inf = t.clone();
        inf[18] = f64::INFINITY;
        assert_eq!(check_time(&inf), Err(SampleError::NotFinite { what: "time", index: 18 }));
    }
}
