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

use crate::samples::{self, SampleError};

/// Number of unknowns of the linear model.
pub const N_PARAMS: usize = 12;
/// Integrands: for each body axis j, R[:, j]·a_j (3) and R[:, j] (3).
const N_INTEGRANDS: usize = 18;

/// Why the model cannot be evaluated. Indices are 0-based sample numbers.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    Samples(SampleError),
    EvalOutside { time: f64, start: f64, end: f64 },
    EvalNotSorted { index: usize },
}

impl From<SampleError> for ModelError {
    fn from(e: SampleError) -> Self {
        ModelError::Samples(e)
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::Samples(e) => e.fmt(f),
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
        let n = samples::check_time(self.t)?;
        samples::check_len("accelerometer", self.accel.len(), 3 * n)?;
        samples::check_finite("accelerometer", self.accel, 3)?;
        if let Some(q) = self.attitude {
            samples::check_len("attitude", q.len(), 4 * n)?;
            samples::check_finite("attitude", q, 4)?;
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

/// Error-free addition (Knuth's two-sum): s + e = a + b exactly. Branch-free, so the 18 lanes of
/// the integrator vectorise.
#[inline(always)]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// Compensated running sums of `L` integrands' first (F) and second (S) integrals from t_0 up
/// to the current sample, advanced interval by interval with the integrand linear in between.
struct Integrator<const L: usize> {
    first: [f64; L],
    first_err: [f64; L],
    second: [f64; L],
    second_err: [f64; L],
}

impl<const L: usize> Integrator<L> {
    fn new() -> Self {
        Integrator { first: [0.0; L], first_err: [0.0; L], second: [0.0; L], second_err: [0.0; L] }
    }

    #[inline]
    fn values(&self) -> ([f64; L], [f64; L]) {
        let mut f = [0.0; L];
        let mut s = [0.0; L];
        for k in 0..L {
            f[k] = self.first[k] + self.first_err[k];
            s[k] = self.second[k] + self.second_err[k];
        }
        (f, s)
    }

    /// Integrals at `d` seconds into the interval [t_i, t_i + h] whose end values are y0, y1,
    /// without advancing: F(d) = F_i + y0·d + (y1 − y0)·d²/(2h), S(d) = S_i + F_i·d + y0·d²/2 + (y1 − y0)·d³/(6h).
    fn partial(&self, y0: &[f64; L], y1: &[f64; L], h: f64, d: f64) -> ([f64; L], [f64; L]) {
        let (f, s) = self.values();
        let mut fo = [0.0; L];
        let mut so = [0.0; L];
        for k in 0..L {
            let slope = (y1[k] - y0[k]) / h;
            fo[k] = f[k] + y0[k] * d + slope * d * d / 2.0;
            so[k] = s[k] + f[k] * d + y0[k] * d * d / 2.0 + slope * d * d * d / 6.0;
        }
        (fo, so)
    }

    #[inline]
    fn advance(&mut self, y0: &[f64; L], y1: &[f64; L], h: f64) {
        let h2 = h * h / 6.0;
        let hh = h / 2.0;
        for k in 0..L {
            let f = self.first[k] + self.first_err[k];
            let (s, e) = two_sum(self.second[k], f * h + h2 * (2.0 * y0[k] + y1[k]));
            self.second[k] = s;
            self.second_err[k] += e;
            let (s, e) = two_sum(self.first[k], hh * (y0[k] + y1[k]));
            self.first[k] = s;
            self.first_err[k] += e;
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

/// Where the integrands come from: all 18 for a free-moving board, or only the 3 accelerometer
/// axes for a parallel board, whose L_j = e_j·τ²/2 are known in closed form (6× less work).
trait Source<const L: usize> {
    fn at(&self, i: usize) -> [f64; L];
    fn expand(&self, first: &[f64; L], second: &[f64; L], tau: f64) -> ([f64; N_INTEGRANDS], [f64; N_INTEGRANDS]);
}

struct Free<'a, 'b>(&'a Inputs<'b>);

impl Source<N_INTEGRANDS> for Free<'_, '_> {
    #[inline]
    fn at(&self, i: usize) -> [f64; N_INTEGRANDS] {
        self.0.integrands(i)
    }

    #[inline]
    fn expand(
        &self,
        first: &[f64; N_INTEGRANDS],
        second: &[f64; N_INTEGRANDS],
        _tau: f64,
    ) -> ([f64; N_INTEGRANDS], [f64; N_INTEGRANDS]) {
        (*first, *second)
    }
}

struct Parallel<'a, 'b>(&'a Inputs<'b>);

impl Source<3> for Parallel<'_, '_> {
    #[inline]
    fn at(&self, i: usize) -> [f64; 3] {
        [self.0.accel[3 * i], self.0.accel[3 * i + 1], self.0.accel[3 * i + 2]]
    }

    #[inline]
    fn expand(&self, first: &[f64; 3], second: &[f64; 3], tau: f64) -> ([f64; N_INTEGRANDS], [f64; N_INTEGRANDS]) {
        let mut f = [0.0; N_INTEGRANDS];
        let mut s = [0.0; N_INTEGRANDS];
        for j in 0..3 {
            f[4 * j] = first[j];
            s[4 * j] = second[j];
            f[9 + 4 * j] = tau;
            s[9 + 4 * j] = tau * tau / 2.0;
        }
        (f, s)
    }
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
    Ok(match inputs.attitude {
        Some(_) => rows_with(inputs, &Free(inputs), eval),
        None => rows_with(inputs, &Parallel(inputs), eval),
    })
}

fn rows_with<const L: usize>(inputs: &Inputs<'_>, src: &impl Source<L>, eval: &[f64]) -> Vec<Rows> {
    let n = inputs.t.len();
    let t0 = inputs.t[0];
    let mut out = Vec::with_capacity(eval.len());
    let mut integ = Integrator::<L>::new();
    let mut y0 = src.at(0);
    let mut k = 0;
    for i in 0..n - 1 {
        let h = inputs.t[i + 1] - inputs.t[i];
        let y1 = src.at(i + 1);
        while k < eval.len() && eval[k] < inputs.t[i + 1] {
            let (f, s) = integ.partial(&y0, &y1, h, eval[k] - inputs.t[i]);
            let (first, second) = src.expand(&f, &s, eval[k] - t0);
            out.push(rows(eval[k] - t0, &first, &second));
            k += 1;
        }
        integ.advance(&y0, &y1, h);
        y0 = y1;
    }
    // evaluation times exactly at the last sample
    while k < eval.len() {
        let (f, s) = integ.values();
        let (first, second) = src.expand(&f, &s, eval[k] - t0);
        out.push(rows(eval[k] - t0, &first, &second));
        k += 1;
    }
    out
}

/// The path at every sample for a solution `x` (and its covariance, row-major 12×12, for the
/// position standard deviation per axis). Outputs axis-major 3×N (x values, then y, then z: each
/// axis contiguous, as the columns of a path file want them): position (m), velocity (m/s),
/// position σ (m; NaN when no covariance is given).
pub struct Path {
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub position_sigma: Vec<f64>,
}

/// σ² = g·C·gᵀ for a design row g (skipping its zeros).
#[inline]
fn quadratic_form(g: &[f64; N_PARAMS], c: &[f64]) -> f64 {
    let mut var = 0.0;
    for (p, gp) in g.iter().enumerate() {
        if *gp != 0.0 {
            let row = &c[p * N_PARAMS..(p + 1) * N_PARAMS];
            var += gp * row.iter().zip(g).map(|(cv, gq)| cv * gq).sum::<f64>();
        }
    }
    var
}

/// White accelerometer noise between fixes: position variance density²·τ³/3 per axis, τ the time
/// to the nearest fix (after the last fix: since it), added to the parameters' variance.
#[derive(Debug, Clone, Copy)]
pub struct Noise<'a> {
    /// Sorted fix times (s).
    pub fix_times: &'a [f64],
    /// Accelerometer white-noise density, (m/s²)/√Hz.
    pub density: f64,
}

/// `sigma_stride`: the covariance is propagated at every `sigma_stride`-th sample (and the last)
/// and the variance interpolated linearly between — it changes slowly, and the quadratic form is
/// most of the cost. 1 = every sample. `noise` adds the white-noise term exactly at every sample.
pub fn path(
    inputs: &Inputs<'_>,
    x: &[f64; N_PARAMS],
    covariance: Option<&[f64]>,
    gravity: [f64; 3],
    sigma_stride: usize,
    noise: Option<&Noise<'_>>,
) -> Result<Path, ModelError> {
    inputs.check()?;
    if let Some(c) = covariance {
        samples::check_len("covariance", c.len(), N_PARAMS * N_PARAMS)?;
    }
    let stride = sigma_stride.max(1);
    Ok(match inputs.attitude {
        Some(_) => path_with(inputs, &Free(inputs), x, covariance, gravity, stride, noise),
        None => path_with(inputs, &Parallel(inputs), x, covariance, gravity, stride, noise),
    })
}

fn path_with<const L: usize>(
    inputs: &Inputs<'_>,
    src: &impl Source<L>,
    x: &[f64; N_PARAMS],
    covariance: Option<&[f64]>,
    gravity: [f64; 3],
    stride: usize,
    noise: Option<&Noise<'_>>,
) -> Path {
    let n = inputs.t.len();
    let t0 = inputs.t[0];
    let mut out =
        Path { position: vec![0.0; 3 * n], velocity: vec![0.0; 3 * n], position_sigma: vec![f64::NAN; 3 * n] };
    let mut integ = Integrator::<L>::new();
    let mut y0 = src.at(0);
    let mut last_var: Option<(usize, [f64; 3])> = None;
    for i in 0..n {
        let tau = inputs.t[i] - t0;
        let (f, s) = integ.values();
        let (first, second) = src.expand(&f, &s, tau);
        for a in 0..3 {
            let mut p = x[6 + a] + x[9 + a] * tau + gravity[a] * tau * tau / 2.0;
            let mut v = x[9 + a] + gravity[a] * tau;
            for j in 0..3 {
                p += x[j] * second[3 * j + a] - x[3 + j] * second[9 + 3 * j + a];
                v += x[j] * first[3 * j + a] - x[3 + j] * first[9 + 3 * j + a];
            }
            out.position[a * n + i] = p;
            out.velocity[a * n + i] = v;
        }
        if let Some(c) = covariance {
            if i % stride == 0 || i + 1 == n {
                let r = rows(tau, &first, &second);
                let var = [
                    quadratic_form(&r.position[0], c),
                    quadratic_form(&r.position[1], c),
                    quadratic_form(&r.position[2], c),
                ];
                if let Some((k, prev)) = last_var {
                    // fill the samples since the previous evaluation by linear interpolation
                    for m in k + 1..i {
                        let w = (m - k) as f64 / (i - k) as f64;
                        for a in 0..3 {
                            out.position_sigma[a * n + m] = (prev[a] + w * (var[a] - prev[a])).max(0.0);
                        }
                    }
                }
                for (a, v) in var.iter().enumerate() {
                    out.position_sigma[a * n + i] = v.max(0.0);
                }
                last_var = Some((i, var));
            }
        }
        if i + 1 < n {
            let h = inputs.t[i + 1] - inputs.t[i];
            let y1 = src.at(i + 1);
            integ.advance(&y0, &y1, h);
            y0 = y1;
        }
    }
    if covariance.is_some() {
        // variances so far; add the white-noise term and take the root
        let mut k = 0;
        for (i, &ti) in inputs.t.iter().enumerate() {
            let extra = match noise {
                Some(nz) if !nz.fix_times.is_empty() => {
                    while k < nz.fix_times.len() && nz.fix_times[k] <= ti {
                        k += 1;
                    }
                    let before = if k > 0 { ti - nz.fix_times[k - 1] } else { f64::INFINITY };
                    let after = if k < nz.fix_times.len() { nz.fix_times[k] - ti } else { f64::INFINITY };
                    let tau = before.min(after);
                    nz.density * nz.density * tau * tau * tau / 3.0
                }
                _ => 0.0,
            };
            for a in 0..3 {
                let v = &mut out.position_sigma[a * n + i];
                *v = (*v + extra).sqrt();
            }
        }
    }
    out
}

#[test]
fn parallel_fast_path_equals_identity_attitude() {
    let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.01 + (i as f64 * 0.37).sin() * 1e-3).collect();
    let accel: Vec<f64> = (0..500).flat_map(|i| [(i as f64 * 0.1).sin(), (i as f64 * 0.05).cos(), 0.3]).collect();
    let q: Vec<f64> = (0..500).flat_map(|_| [1.0, 0.0, 0.0, 0.0]).collect();
    let par = Inputs { t: &t, accel: &accel, attitude: None };
    let free = Inputs { t: &t, accel: &accel, attitude: Some(&q) };
    let eval = [0.0, 1.234, 3.3, t[499]];
    let (a, b) = (rows_at(&par, &eval).unwrap(), rows_at(&free, &eval).unwrap());
    for (ra, rb) in a.iter().zip(&b) {
        for r in 0..3 {
            for c in 0..N_PARAMS {
                assert!((ra.position[r][c] - rb.position[r][c]).abs() < 1e-12, "{r} {c}");
                assert!((ra.velocity[r][c] - rb.velocity[r][c]).abs() < 1e-12, "{r} {c}");
            }
        }
    }
    let x = [1.01, 0.98, 1.0, 0.01, -0.02, 0.03, 1.0, 2.0, 3.0, 0.1, 0.2, 0.3];
    let cov: Vec<f64> = (0..N_PARAMS * N_PARAMS).map(|k| if k % 13 == 0 { 1e-4 } else { 0.0 }).collect();
    let (pa, pb) = (
        path(&par, &x, Some(&cov), [0.0, 0.0, -9.8], 3, None).unwrap(),
        path(&free, &x, Some(&cov), [0.0, 0.0, -9.8], 3, None).unwrap(),
    );
    for k in 0..pa.position.len() {
        assert!((pa.position[k] - pb.position[k]).abs() < 1e-9);
        assert!((pa.position_sigma[k] - pb.position_sigma[k]).abs() < 1e-12);
    }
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
        let path = path(&inputs, &x, None, [0.0; 3], 1, None).unwrap();
        assert!((path.position[100] - (1.0 + 3.0 + 50.0)).abs() < 1e-10);
        assert!((path.velocity[101 + 100] - (-20.0)).abs() < 1e-10);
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
    fn white_noise_term_grows_with_the_distance_to_the_nearest_fix() {
        let t: Vec<f64> = (0..=100).map(|i| i as f64 * 0.1).collect();
        let accel = vec![0.0; 3 * t.len()];
        let inputs = Inputs { t: &t, accel: &accel, attitude: None };
        let cov = vec![0.0; N_PARAMS * N_PARAMS];
        let noise = Noise { fix_times: &[0.0, 4.0], density: 0.01 };
        let p = path(&inputs, &[1.0; N_PARAMS], Some(&cov), [0.0; 3], 7, Some(&noise)).unwrap();
        for (i, &ti) in t.iter().enumerate() {
            let tau: f64 = if ti <= 4.0 { ti.min(4.0 - ti) } else { ti - 4.0 };
            let expect = (1e-4 * tau.powi(3) / 3.0).sqrt();
            assert!((p.position_sigma[i] - expect).abs() < 1e-12, "{ti}: {} vs {expect}", p.position_sigma[i]);
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        let t = [0.0, 1.0, 1.0];
        let accel = [0.0; 9];
        let e = rows_at(&Inputs { t: &t, accel: &accel, attitude: None }, &[0.5]).unwrap_err();
        assert_eq!(e, ModelError::Samples(SampleError::TimeNotIncreasing { index: 2 }));
        let t = [0.0, 1.0, 2.0];
        let e = rows_at(&Inputs { t: &t, accel: &accel, attitude: None }, &[2.5]).unwrap_err();
        assert!(matches!(e, ModelError::EvalOutside { .. }));
        let e = rows_at(&Inputs { t: &t, accel: &accel[..6], attitude: None }, &[0.5]).unwrap_err();
        assert!(matches!(e, ModelError::Samples(SampleError::LengthMismatch { what: "accelerometer", .. })));
    }
}
