//! A rate gyro's calibration applied sample by sample: ω = (I − M)·(ω_m − b(t)) (rad/s, body).
//!
//! b(t) is the offset, linear in time between knots (a wandering offset; one knot: constant, and
//! constant beyond the first and last knot, as `numpy.interp`); M holds the small scale-factor and
//! cross-axis terms, to first order ((I + M)⁻¹ ≈ I − M). The free-strapdown fit re-integrates the
//! attitude under a new calibration at every trial: applied inside the integration's loop, it costs
//! no (N, 3) temporaries.

use std::fmt;

use crate::samples::{self, SampleError};

/// Why a calibration cannot be applied.
#[derive(Debug, Clone, PartialEq)]
pub enum GyroRateError {
    NoKnots,
    KnotCount { knots: usize, offsets: usize },
    KnotsNotIncreasing { index: usize },
    NotFinite { what: &'static str },
}

impl fmt::Display for GyroRateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GyroRateError::NoKnots => write!(f, "the gyro offset needs at least one knot"),
            GyroRateError::KnotCount { knots, offsets } => {
                write!(f, "{knots} offset knots but {offsets} offsets (one 3-vector per knot)")
            }
            GyroRateError::KnotsNotIncreasing { index } => {
                write!(f, "offset knot times must be strictly increasing (knot {index})")
            }
            GyroRateError::NotFinite { what } => write!(f, "gyro calibration: {what} not finite"),
        }
    }
}

impl std::error::Error for GyroRateError {}

/// The offset's knots (s) and values there (rad/s), and M (row-major: ω_i −= Σ_j M_ij·r_j).
#[derive(Debug, Clone, PartialEq)]
pub struct GyroRate {
    knots: Vec<f64>,
    offsets: Vec<[f64; 3]>,
    slopes: Vec<[f64; 3]>, // per knot interval (rad/s²), once: not a division per sample
    misalignment: [[f64; 3]; 3],
}

impl GyroRate {
    pub fn new(knots: Vec<f64>, offsets: Vec<[f64; 3]>, misalignment: [[f64; 3]; 3]) -> Result<Self, GyroRateError> {
        if knots.is_empty() {
            return Err(GyroRateError::NoKnots);
        }
        if knots.len() != offsets.len() {
            return Err(GyroRateError::KnotCount { knots: knots.len(), offsets: offsets.len() });
        }
        if !knots.iter().all(|k| k.is_finite()) {
            return Err(GyroRateError::NotFinite { what: "knot times" });
        }
        if let Some(i) = knots.windows(2).position(|w| w[1] <= w[0]) {
            return Err(GyroRateError::KnotsNotIncreasing { index: i + 1 });
        }
        if !offsets.as_flattened().iter().all(|v| v.is_finite()) {
            return Err(GyroRateError::NotFinite { what: "offsets" });
        }
        if !misalignment.as_flattened().iter().all(|v| v.is_finite()) {
            return Err(GyroRateError::NotFinite { what: "scale and cross-axis terms" });
        }
        let slopes = (1..knots.len())
            .map(|j| std::array::from_fn(|a| (offsets[j][a] - offsets[j - 1][a]) / (knots[j] - knots[j - 1])))
            .collect();
        Ok(GyroRate { knots, offsets, slopes, misalignment })
    }

    /// b(t); `hint`: the knot interval of the last call (times asked in increasing order walk it
    /// forward, so a pass over a recording costs no search).
    pub fn offset(&self, t: f64, hint: &mut usize) -> [f64; 3] {
        let (k, o) = (&self.knots, &self.offsets);
        let last = k.len() - 1;
        if t <= k[0] {
            return o[0];
        }
        if t >= k[last] {
            return o[last];
        }
        let mut j = (*hint).min(last - 1);
        if k[j] > t {
            j = 0;
        }
        while k[j + 1] <= t {
            j += 1;
        }
        *hint = j;
        let slope = self.slopes[j];
        std::array::from_fn(|a| slope[a] * (t - k[j]) + o[j][a])
    }

    /// ω_m − b(t) (the offset-corrected rate, before the scale and cross-axis terms).
    pub fn without_offset(&self, t: f64, w: [f64; 3], hint: &mut usize) -> [f64; 3] {
        let b = self.offset(t, hint);
        [w[0] - b[0], w[1] - b[1], w[2] - b[2]]
    }

    /// The corrected rate (I − M)·(ω_m − b(t)).
    pub fn apply(&self, t: f64, w: [f64; 3], hint: &mut usize) -> [f64; 3] {
        let r = self.without_offset(t, w, hint);
        let m = &self.misalignment;
        std::array::from_fn(|i| r[i] - (m[i][0] * r[0] + m[i][1] * r[1] + m[i][2] * r[2]))
    }

    /// `apply` at every sample (times increasing, as a recording's).
    pub fn apply_all(&self, t: &[f64], w: &[[f64; 3]]) -> Result<Vec<[f64; 3]>, SampleError> {
        samples::check_len("angular rate", w.len(), t.len())?;
        samples::check_time(t)?;
        let mut hint = 0;
        Ok(t.iter().zip(w).map(|(&tk, &wk)| self.apply(tk, wk, &mut hint)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) {
        for i in 0..3 {
            assert!((a[i] - b[i]).abs() < 1e-15, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn offset_is_linear_between_knots_and_constant_beyond() {
        let g = GyroRate::new(
            vec![0.0, 10.0, 30.0],
            vec![[0.0, 1.0, 2.0], [1.0, 1.0, 0.0], [3.0, -1.0, 0.0]],
            [[0.0; 3]; 3],
        )
        .unwrap();
        let mut hint = 0;
        close(g.offset(-5.0, &mut hint), [0.0, 1.0, 2.0]);
        close(g.offset(5.0, &mut hint), [0.5, 1.0, 1.0]);
        close(g.offset(20.0, &mut hint), [2.0, 0.0, 0.0]);
        close(g.offset(30.0, &mut hint), [3.0, -1.0, 0.0]);
        close(g.offset(99.0, &mut hint), [3.0, -1.0, 0.0]);
        // asked out of order, the hint is not trusted
        let mut hint = 1;
        close(g.offset(2.0, &mut hint), [0.2, 1.0, 1.6]);
    }

    #[test]
    fn scale_and_cross_axis_terms_act_on_the_offset_corrected_rate() {
        // ω = (I − M)(w − b): M = scale 0.1 on x, 0.02 of z on y
        let mut m = [[0.0; 3]; 3];
        m[0][0] = 0.1;
        m[1][2] = 0.02;
        let g = GyroRate::new(vec![0.0], vec![[0.5, 0.0, -1.0]], m).unwrap();
        let mut hint = 0;
        close(g.apply(3.0, [1.5, 2.0, 1.0], &mut hint), [1.0 - 0.1, 2.0 - 0.04, 2.0]);
    }

    #[test]
    fn every_sample_alike() {
        let g = GyroRate::new(vec![0.0, 1.0], vec![[0.0; 3], [1.0, 2.0, 3.0]], [[0.0, 0.5, 0.0], [0.0; 3], [0.0; 3]])
            .unwrap();
        let t = [0.0, 0.25, 0.5, 2.0];
        let w = [[1.0, 1.0, 1.0]; 4];
        let all = g.apply_all(&t, &w).unwrap();
        let mut hint = 0;
        for k in 0..4 {
            assert_eq!(all[k], g.apply(t[k], w[k], &mut hint));
        }
        // after the last knot b = (1, 2, 3): r = (0, −1, −2), and ω_x = r_x − 0.5·r_y
        assert_eq!(all[3], [0.5, -1.0, -2.0]);
        assert!(g.apply_all(&t[..3], &w).is_err());
        assert!(g.apply_all(&[0.0, 0.0, 1.0, 2.0], &w).is_err());
    }

    #[test]
    fn bad_calibrations_are_errors() {
        let z = [[0.0; 3]; 3];
        assert_eq!(GyroRate::new(vec![], vec![], z), Err(GyroRateError::NoKnots));
        assert_eq!(
            GyroRate::new(vec![0.0, 1.0], vec![[0.0; 3]], z),
            Err(GyroRateError::KnotCount { knots: 2, offsets: 1 })
        );
        assert_eq!(
            GyroRate::new(vec![0.0, 2.0, 2.0], vec![[0.0; 3]; 3], z),
            Err(GyroRateError::KnotsNotIncreasing { index: 2 })
        );
        assert!(GyroRate::new(vec![0.0], vec![[f64::NAN, 0.0, 0.0]], z).is_err());
        let mut bad = z;
        bad[2][1] = f64::INFINITY;
        assert!(GyroRate::new(vec![0.0], vec![[0.0; 3]], bad).is_err());
    }
}
