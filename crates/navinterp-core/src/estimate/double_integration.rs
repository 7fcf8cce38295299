//! The linear double-integration model behind the parallel/double and free/double methods.
//!
//! Navigation frame ENU, body frame of the board. With `R_i` the attitude (body → ENU) at sample
//! `i`, `a_i` the measured specific force (m/s², body, already *centered*: a first offset estimate
//! subtracted so that long sums do not lose precision, DIGEST error 3) and per-axis unknowns scale
//! `σ_j` and `c_j = σ_j·δo_j` (δo the residual offset), the calibrated acceleration in ENU is
//!
//! ```text
//!     ä(t) = Σ_j σ_j · R(t)[:, j] · a_j(t)  −  Σ_j c_j · R(t)[:, j]  +  g_n
//! ```
//!
//! rotated *before* gravity is removed (DIGEST error 4), so the position is linear in
//! `x = [σ_x σ_y σ_z, c_x c_y c_z, s0 (3), v0 (3)]`:
//!
//! ```text
//!     p(t) = s0 + v0·τ + Σ_j σ_j·K_j(τ) − Σ_j c_j·L_j(τ) + g_n·τ²/2,   τ = t − t_0,
//! ```
//!
//! with `K_j = ∬ R[:, j]·a_j` and `L_j = ∬ R[:, j]` (3-vectors). The integrands are taken as linear
//! between samples and integrated exactly, so an evaluation between two samples is consistent with
//! the samples. Sums use Neumaier's compensated summation: a 37-hour log adds 10⁷ terms to totals
//! that grow like τ².

use std::fmt;

/// Number of unknowns of the linear model.
pub const N_PARAMS: usize = 12;
/// Integrands: for each body axis j, R[:, j]·a_j (3) and R[:, j] (3).
const N_INTEGRANDS: usize = 18;

/// Why the model cannot be evaluated. Indices are 0-based sample numbers.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    TooFewSamples { n: usize },
    LengthMismatch { what: &'static str, expected: usize, found: usize },
    TimeNotIncreasing { index: usize },
    NotFinite { what: &'static str, index: usize },
    EvalOutside { time: f64, start: f64, end: f64 },
    EvalNotSorted { index: usize },
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::TooFewSamples { n } => write!(f, "need at least 2 samples, got {n}"),
            ModelError::LengthMismatch { what, expected, found } => {
                write!(f, "{what} has {found} values, expected {expected}")
            }
            ModelError::TimeNotIncreasing { index } => write!(f, "time is not strictly increasing at sample {index}"),
            ModelError::NotFinite { what, index } => write!(f, "{what} is not finite at sample {index}"),
            ModelError::EvalOutside { time, start, end } => {
                write!(f, "time {time} s is outside the recording ({start} .. {end} s)")
            }
            ModelError::EvalNotSorted { index } => write!(f, "evaluation times are not sorted at {index}"),
        }
    }
}

impl std::error::Error for ModelError {}

/// Inputs of the model: sample times (s), centered specific force (m/s², body, row-major N×3) and
/// optionally the attitude per sample (quaternion w, x, y, z, body → ENU, N×4; `None` = the body
/// axes are the ENU axes, the parallel board).
#[derive(Debug, Clone, Copy)]
pub struct Inputs<'a> {
    pub t: &'a [f64],
    pub accel: &'a [f64],
    pub attitude: Option<&'a [f64]>,
}

impl Inputs<'_> {
    fn check(&self) -> Result<usize, ModelError> {
        let n = self.t.len();
        if n < 2 {
            return Err(ModelError::TooFewSamples { n });
        }
        if self.accel.len() != 3 * n {
            return Err(ModelError::LengthMismatch { what: "accelerometer", expected: 3 * n, found: self.accel.len() });
        }
        if let Some(q) = self.attitude {
            if q.len() != 4 * n {
                return Err(ModelError::LengthMismatch { what: "attitude", expected: 4 * n, found: q.len() });
            }
            if let Some(i) = q.chunks_exact(4).position(|c| c.iter().any(|v| !v.is_finite())) {
                return Err(ModelError::NotFinite { what: "attitude", index: i });
            }
        }
        if let Some(i) = self.t.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::NotFinite { what: "time", index: i });
        }
        if let Some(i) = self.t.windows(2).position(|w| w[1] <= w[0]) {
            return Err(ModelError::TimeNotIncreasing { index: i + 1 });
        }
        if let Some(i) = self.accel.chunks_exact(3).position(|c| c.iter().any(|v| !v.is_finite())) {
            return Err(ModelError::NotFinite { what: "accelerometer", index: i });
        }
        Ok(n)
    }

    /// The 18 integrands at sample i: [R[:,0]·a_0, R[:,1]·a_1, R[:,2]·a_2, R[:,0], R[:,1], R[:,2]].
    #[inline]
    fn integrands(&self, i: usize) -> [f64; N_INTEGRANDS] {
        let a = &self.accel[3 * i..3 * i + 3];
        let m = match self.attitude {
            Some(q) => rotation(&q[4 * i..4 * i + 4]),
            None => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        };
        let mut y = [0.0; N_INTEGRANDS];
        for j in 0..3 {
            for r in 0..3 {
                y[3 * j + r] = m[r][j] * a[j];
                y[9 + 3 * j + r] = m[r][j];
            }
        }
        y
    }
}

/// Rotation matrix of a (not necessarily unit) quaternion w, x, y, z.
#[inline]
fn rotation(q: &[f64]) -> [[f64; 3]; 3] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ]
}

/// Neumaier's compensated running sum.
#[derive(Debug, Clone, Copy, Default)]
struct Sum {
    s: f64,
    c: f64,
}

impl Sum {
    #[inline]
    fn add(&mut self, x: f64) {
        let t = self.s + x;
        if self.s.abs() >= x.abs() {
            self.c += (self.s - t) + x;
        } else {
            self.c += (x - t) + self.s;
        }
        self.s = t;
    }

    #[inline]
    fn value(&self) -> f64 {
        self.s + self.c
    }
}

/// The first (F) and second (S) integrals of the integrands from t_0 up to the current sample,
/// advanced interval by interval with the integrand linear in between.
struct Integrator {
    first: [Sum; N_INTEGRANDS],
    second: [Sum; N_INTEGRANDS],
}

impl Integrator {
    fn new() -> Self {
        Integrator { first: [Sum::default(); N_INTEGRANDS], second: [Sum::default(); N_INTEGRANDS] }
    }

    /// Integrals at `d` seconds into the interval [t_i, t_i + h] whose end values are y0, y1,
    /// without advancing: F(d) = F_i + y0·d + (y1 − y0)·d²/(2h), S(d) = S_i + F_i·d + y0·d²/2 + (y1 − y0)·d³/(6h).
    #[inline]
    fn partial(&self, y0: &[f64; N_INTEGRANDS], y1: &[f64; N_INTEGRANDS], h: f64, d: f64, k: usize) -> (f64, f64) {
        let f = self.first[k].value();
        let slope = (y1[k] - y0[k]) / h;
        (f + y0[k] * d + slope * d * d / 2.0, self.second[k].value() + f * d + y0[k] * d * d / 2.0 + slope * d * d * d / 6.0)
    }

    #[inline]
    fn advance(&mut self, y0: &[f64; N_INTEGRANDS], y1: &[f64; N_INTEGRANDS], h: f64) {
        for k in 0..N_INTEGRANDS {
            let f = self.first[k].value();
            self.second[k].add(f * h + h * h * (2.0 * y0[k] + y1[k]) / 6.0);
            self.first[k].add(h * (y0[k] + y1[k]) / 2.0);
        }
    }
}

/// The design rows of the model at one time: `p = P·x + g_n τ²/2` and `v = V·x + g_n τ`,
/// P and V row-major 3 × [`N_PARAMS`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rows {
    pub tau: f64,
    pub position: [[f64; N_PARAMS]; 3],
    pub velocity: [[f64; N_PARAMS]; 3],
}

fn rows(tau: f64, first: &[f64; N_INTEGRANDS], second: &[f64; N_INTEGRANDS]) -> Rows {
    let mut position = [[0.0; N_PARAMS]; 3];
    let mut velocity = [[0.0; N_PARAMS]; 3];
    for r in 0..3 {
        for j in 0..3 {
            position[r][j] = second[3 * j + r];
            velocity[r][j] = first[3 * j + r];
            position[r][3 + j] = -second[9 + 3 * j + r];
            velocity[r][3 + j] = -first[9 + 3 * j + r];
        }
        position[r][6 + r] = 1.0;
        position[r][9 + r] = tau;
        velocity[r][9 + r] = 1.0;
    }
    Rows { tau, position, velocity }
}

/// Design rows at sorted times `eval` inside the recording (the fix times).
pub fn rows_at(inputs: &Inputs<'_>, eval: &[f64]) -> Result<Vec<Rows>, ModelError> {
    let n = inputs.check()?;
    let (t0, tn) = (inputs.t[0], inputs.t[n - 1]);
    if let Some(i) = eval.windows(2).position(|w| w[1] < w[0]) {
        return Err(ModelError::EvalNotSorted { index: i + 1 });
    }
    if let Some(&bad) = eval.iter().find(|&&e| !(e >= t0 && e <= tn)) {
        return Err(ModelError::EvalOutside { time: bad, start: t0, end: tn });
    }
    let mut out = Vec::with_capacity(eval.len());
    let mut integ = Integrator::new();
    let mut y0 = inputs.integrands(0);
    let mut k = 0;
    let emit = |integ: &Integrator, y0: &[f64; N_INTEGRANDS], y1: &[f64; N_INTEGRANDS], ti: f64, h: f64, e: f64| {
        let mut first = [0.0; N_INTEGRANDS];
        let mut second = [0.0; N_INTEGRANDS];
        for m in 0..N_INTEGRANDS {
            (first[m], second[m]) = integ.partial(y0, y1, h, e - ti, m);
        }
        rows(e - t0, &first, &second)
    };
    for i in 0..n - 1 {
        let h = inputs.t[i + 1] - inputs.t[i];
        let y1 = inputs.integrands(i + 1);
        while k < eval.len() && eval[k] < inputs.t[i + 1] {
            out.push(emit(&integ, &y0, &y1, inputs.t[i], h, eval[k]));
            k += 1;
        }
        integ.advance(&y0, &y1, h);
        y0 = y1;
    }
    // evaluation times exactly at the last sample
    while k < eval.len() {
        let mut first = [0.0; N_INTEGRANDS];
        let mut second = [0.0; N_INTEGRANDS];
        for m in 0..N_INTEGRANDS {
            first[m] = integ.first[m].value();
            second[m] = integ.second[m].value();
        }
        out.push(rows(eval[k] - t0, &first, &second));
        k += 1;
    }
    Ok(out)
}

/// The path at every sample for a solution `x` (and its covariance, row-major 12×12, for the
/// position standard deviation per axis). Outputs row-major N×3: position (m), velocity (m/s),
/// position σ (m; NaN when no covariance is given).
pub struct Path {
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub position_sigma: Vec<f64>,
}

pub fn path(
    inputs: &Inputs<'_>,
    x: &[f64; N_PARAMS],
    covariance: Option<&[f64]>,
    gravity: [f64; 3],
) -> Result<Path, ModelError> {
    let n = inputs.check()?;
    if let Some(c) = covariance {
        if c.len() != N_PARAMS * N_PARAMS {
            return Err(ModelError::LengthMismatch { what: "covariance", expected: N_PARAMS * N_PARAMS, found: c.len() });
        }
    }
    let t0 = inputs.t[0];
    let mut out = Path { position: vec![0.0; 3 * n], velocity: vec![0.0; 3 * n], position_sigma: vec![f64::NAN; 3 * n] };
    let mut integ = Integrator::new();
    let mut y0 = inputs.integrands(0);
    for i in 0..n {
        let mut first = [0.0; N_INTEGRANDS];
        let mut second = [0.0; N_INTEGRANDS];
        for m in 0..N_INTEGRANDS {
            first[m] = integ.first[m].value();
            second[m] = integ.second[m].value();
        }
        let tau = inputs.t[i] - t0;
        let r = rows(tau, &first, &second);
        for (a, g_a) in gravity.iter().enumerate() {
            let p: f64 = r.position[a].iter().zip(x).map(|(g, v)| g * v).sum();
            let v: f64 = r.velocity[a].iter().zip(x).map(|(g, v)| g * v).sum();
            out.position[3 * i + a] = p + g_a * tau * tau / 2.0;
            out.velocity[3 * i + a] = v + g_a * tau;
            if let Some(c) = covariance {
                // σ² = g·C·gᵀ for the axis's design row g
                let g = &r.position[a];
                let mut var = 0.0;
                for (p, gp) in g.iter().enumerate() {
                    if *gp != 0.0 {
                        let row = &c[p * N_PARAMS..(p + 1) * N_PARAMS];
                        var += gp * row.iter().zip(g).map(|(cv, gq)| cv * gq).sum::<f64>();
                    }
                }
                out.position_sigma[3 * i + a] = var.max(0.0).sqrt();
            }
        }
        if i + 1 < n {
            let h = inputs.t[i + 1] - inputs.t[i];
            let y1 = inputs.integrands(i + 1);
            integ.advance(&y0, &y1, h);
            y0 = y1;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn apply(r: &Rows, x: &[f64; N_PARAMS], g: [f64; 3]) -> [f64; 3] {
        let mut p = [0.0; 3];
        for a in 0..3 {
            p[a] = r.position[a].iter().zip(x).map(|(u, v)| u * v).sum::<f64>() + g[a] * r.tau * r.tau / 2.0;
        }
        p
    }

    #[test]
    fn constant_acceleration_is_integrated_exactly() {
        // a = (1, -2, 0.5) m/s² body, identity attitude, σ = 1, c = 0, v0 = (0.3, 0, 0), s0 = (1, 2, 3)
        let n = 101;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.1).collect();
        let accel: Vec<f64> = (0..n).flat_map(|_| [1.0, -2.0, 0.5]).collect();
        let inputs = Inputs { t: &t, accel: &accel, attitude: None };
        let x = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 0.3, 0.0, 0.0];
        let rows = rows_at(&inputs, &[2.05, 10.0]).unwrap();
        for r in &rows {
            let p = apply(r, &x, [0.0; 3]);
            let tau = r.tau;
            let expect = [1.0 + 0.3 * tau + 0.5 * tau * tau, 2.0 - tau * tau, 3.0 + 0.25 * tau * tau];
            for a in 0..3 {
                assert!((p[a] - expect[a]).abs() < 1e-12, "{a}: {} vs {}", p[a], expect[a]);
            }
        }
        let path = path(&inputs, &x, None, [0.0; 3]).unwrap();
        assert!((path.position[3 * 100] - (1.0 + 3.0 + 50.0)).abs() < 1e-10);
        assert!((path.velocity[3 * 100 + 1] - (-20.0)).abs() < 1e-10);
    }

    #[test]
    fn offsets_enter_through_the_attitude() {
        // body x points north (yaw +90°): a body-x offset c_x shows as −c_x·τ²/2 on north
        let n = 11;
        let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let accel = vec![0.0; 3 * n];
        let (s, c) = (std::f64::consts::FRAC_PI_4.sin(), std::f64::consts::FRAC_PI_4.cos());
        let q: Vec<f64> = (0..n).flat_map(|_| [c, 0.0, 0.0, s]).collect();
        let inputs = Inputs { t: &t, accel: &accel, attitude: Some(&q) };
        let mut x = [0.0; N_PARAMS];
        x[3] = 0.2;
        let r = rows_at(&inputs, &[10.0]).unwrap();
        let p = apply(&r[0], &x, [0.0; 3]);
        assert!(p[0].abs() < 1e-12 && (p[1] + 0.2 * 50.0).abs() < 1e-9, "{p:?}");
    }

    #[test]
    fn linear_acceleration_between_samples_is_exact() {
        // a(t) = t on x: p = t³/6 exactly, also between samples
        let t: Vec<f64> = (0..=20).map(|i| 0.5 * i as f64).collect();
        let accel: Vec<f64> = t.iter().flat_map(|&v| [v, 0.0, 0.0]).collect();
        let inputs = Inputs { t: &t, accel: &accel, attitude: None };
        let mut x = [0.0; N_PARAMS];
        x[0] = 1.0;
        for r in rows_at(&inputs, &[0.0, 0.3, 4.75, 10.0]).unwrap() {
            let p = apply(&r, &x, [0.0; 3]);
            assert!((p[0] - r.tau.powi(3) / 6.0).abs() < 1e-12, "{} {}", r.tau, p[0]);
        }
    }

    #[test]
    fn long_recordings_keep_their_precision() {
        // 37 h in 10^6 samples (7.5 Hz: the test must stay quick in debug builds) of a tiny constant
        // acceleration: the compensated sums stay exact to 1e-9 relative
        let n = 1_000_000;
        let dt = 37.0 * 3600.0 / n as f64;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let accel: Vec<f64> = (0..n).flat_map(|_| [1e-6, 0.0, 0.0]).collect();
        let inputs = Inputs { t: &t, accel: &accel, attitude: None };
        let mut x = [0.0; N_PARAMS];
        x[0] = 1.0;
        let tn = t[n - 1];
        let r = rows_at(&inputs, &[tn]).unwrap();
        let p = apply(&r[0], &x, [0.0; 3]);
        let expect = 1e-6 * tn * tn / 2.0;
        assert!(((p[0] - expect) / expect).abs() < 1e-9, "{} vs {expect}", p[0]);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let t = [0.0, 1.0, 1.0];
        let accel = [0.0; 9];
        let e = rows_at(&Inputs { t: &t, accel: &accel, attitude: None }, &[0.5]).unwrap_err();
        assert_eq!(e, ModelError::TimeNotIncreasing { index: 2 });
        let t = [0.0, 1.0, 2.0];
        let e = rows_at(&Inputs { t: &t, accel: &accel, attitude: None }, &[2.5]).unwrap_err();
        assert!(matches!(e, ModelError::EvalOutside { .. }));
        let e = rows_at(&Inputs { t: &t, accel: &accel[..6], attitude: None }, &[0.5]).unwrap_err();
        assert!(matches!(e, ModelError::LengthMismatch { what: "accelerometer", .. }));
    }
}
