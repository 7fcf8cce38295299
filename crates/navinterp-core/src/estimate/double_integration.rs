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
//! that grow like τ². The running totals take one compensated addition per block of [`BLOCK`]
//! samples, whose own (small, local) integrals are plain weighted sums of the samples.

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
        // Fast path: one branch-free (vectorised) pass per array when everything is in order, which
        // is the normal case; otherwise the exact checks below name the first defect.
        let n = self.t.len();
        let valid = n >= 2
            && self.accel.len() == 3 * n
            && self.attitude.is_none_or(|q| q.len() == 4 * n)
            && all_finite(self.t)
            && strictly_increasing(self.t)
            && all_finite(self.accel)
            && self.attitude.is_none_or(all_finite);
        if valid {
            return Ok(n);
        }
        let n = samples::check_time(self.t)?;
        samples::check_len("accelerometer", self.accel.len(), 3 * n)?;
        samples::check_finite("accelerometer", self.accel, 3)?;
        if let Some(q) = self.attitude {
            samples::check_len("attitude", q.len(), 4 * n)?;
            samples::check_finite("attitude", q, 4)?;
        }
        Ok(n)
    }
}

/// Every value finite (no NaN, no ±∞), without early exit so that it vectorises: `v·0` is 0 for
/// finite v and NaN otherwise.
fn all_finite(v: &[f64]) -> bool {
    let mut acc = [0.0f64; 8];
    let chunks = v.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..8 {
            acc[k] += c[k] * 0.0;
        }
    }
    acc.iter().all(|a| *a == 0.0) && rest.iter().all(|x| x.is_finite())
}

/// t[i+1] > t[i] for every i (false on NaN), without early exit.
fn strictly_increasing(t: &[f64]) -> bool {
    t[1..].iter().zip(t).map(|(b, a)| usize::from(b > a)).sum::<usize>() == t.len() - 1
}

/// Rotation matrix (body → ENU) of a (not necessarily unit) quaternion w, x, y, z, as
/// `R = I + s·(…)` with s = 2/|q|² (one division, no square root).
#[inline(always)]
fn rotation(q: &[f64; 4]) -> [[f64; 3]; 3] {
    let [w, x, y, z] = *q;
    let s = 2.0 / (w * w + x * x + y * y + z * z);
    [
        [1.0 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y)],
        [s * (x * y + w * z), 1.0 - s * (x * x + z * z), s * (y * z - w * x)],
        [s * (x * z - w * y), s * (y * z + w * x), 1.0 - s * (x * x + y * y)],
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

/// Samples per block of the integration. Within a block the integrals are summed plainly from zero
/// (local magnitudes: 64 samples are under a second at 75 Hz); each block's totals
/// then enter the running sums from t_0 with compensated (two-sum) additions. That keeps the
/// precision of compensating every sample (the block sums have ≤ 64 terms, relative error
/// ~1e-15 of a block's own increment, which is tiny next to the totals that grow like τ²) at a
/// fraction of the cost.
const BLOCK: usize = 64;

/// Compensated running sums of `L` integrands' first (F) and second (S) integrals from t_0 up
/// to the current sample, advanced block by block with the integrand linear between samples.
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

    /// Advance over a block of duration `d` with local integrals `df` = ∫ y and
    /// `ds` = ∫ (t_end − τ)·y(τ) dτ (both from zero at the block's start):
    /// S += F·d + ds, F += df, compensated.
    #[inline]
    fn add_block(&mut self, df: &[f64; L], ds: &[f64; L], d: f64) {
        for k in 0..L {
            let f = self.first[k] + self.first_err[k];
            let (s, e) = two_sum(self.second[k], f * d + ds[k]);
            self.second[k] = s;
            self.second_err[k] += e;
            let (s, e) = two_sum(self.first[k], df[k]);
            self.first[k] = s;
            self.first_err[k] += e;
        }
    }
}

/// Local first and second integrals over samples p..=q (plain sums, see [`BLOCK`]):
/// `df = ∫ y`, `ds = ∫ (t_q − τ)·y(τ) dτ`, y linear between samples. Both are weighted sums of
/// the samples, the weights per interval [t_m, t_m+1] of length h with r = t_q − t being
/// h/2 and h/6·(2r_m + r_m+1) for y_m, h/2 and h/6·(r_m + 2r_m+1) for y_m+1; no running
/// first integral is needed, so each sample costs one multiply-add per integrand and sum.
/// `yp`: the integrands at p (already known to the caller); returns df, ds and those at q.
#[inline]
fn block_sums<const L: usize>(
    src: &impl Source<L>,
    t: &[f64],
    p: usize,
    q: usize,
    yp: &[f64; L],
) -> ([f64; L], [f64; L], [f64; L]) {
    let t = &t[p..=q];
    let tq = t[t.len() - 1];
    let mut df = [0.0; L];
    let mut ds = [0.0; L];
    // weights of the current sample from the interval on its left
    let (mut wl, mut ul) = (0.0, 0.0);
    let mut y = *yp;
    for (m, w) in t.windows(2).enumerate() {
        let h = w[1] - w[0];
        let (r0, r1) = (tq - w[0], tq - w[1]);
        let hw = h / 2.0;
        let h6 = h / 6.0;
        let (wy, uy) = (wl + hw, ul + h6 * (2.0 * r0 + r1));
        for k in 0..L {
            df[k] += wy * y[k];
            ds[k] += uy * y[k];
        }
        (wl, ul) = (hw, h6 * (r0 + 2.0 * r1));
        y = src.at(p + m + 1);
    }
    for k in 0..L {
        df[k] += wl * y[k];
        ds[k] += ul * y[k];
    }
    (df, ds, y)
}

/// The sample i ≥ `from` with t_i ≤ e < t_i+1, or n − 1 when e ≥ t_n−1 (given t_from ≤ e):
/// galloping from `from` (sorted evaluation times are found in time logarithmic in their gap).
fn interval_of(t: &[f64], from: usize, e: f64) -> usize {
    let mut lo = from;
    let mut step = 1;
    while lo + step < t.len() && t[lo + step] <= e {
        lo += step;
        step *= 2;
    }
    let hi = (lo + step).min(t.len());
    lo + t[lo..hi].partition_point(|&v| v <= e) - 1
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

/// Specific force (N×3) and attitude (N×4) of a free-moving board.
struct Free<'a> {
    accel: &'a [f64],
    attitude: &'a [f64],
}

impl Source<N_INTEGRANDS> for Free<'_> {
    /// The 18 integrands at sample i: [R[:,0]·a_0, R[:,1]·a_1, R[:,2]·a_2, R[:,0], R[:,1], R[:,2]].
    #[inline(always)]
    fn at(&self, i: usize) -> [f64; N_INTEGRANDS] {
        let a: &[f64; 3] = self.accel[3 * i..3 * i + 3].try_into().unwrap();
        let m = rotation(self.attitude[4 * i..4 * i + 4].try_into().unwrap());
        let mut y = [0.0; N_INTEGRANDS];
        for j in 0..3 {
            for r in 0..3 {
                y[3 * j + r] = m[r][j] * a[j];
                y[9 + 3 * j + r] = m[r][j];
            }
        }
        y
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

struct Parallel<'a>(&'a [f64]);

impl Source<3> for Parallel<'_> {
    #[inline(always)]
    fn at(&self, i: usize) -> [f64; 3] {
        self.0[3 * i..3 * i + 3].try_into().unwrap()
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
        Some(q) => rows_with(inputs.t, &Free { accel: inputs.accel, attitude: q }, eval),
        None => rows_with(inputs.t, &Parallel(inputs.accel), eval),
    })
}

fn rows_with<const L: usize>(t: &[f64], src: &impl Source<L>, eval: &[f64]) -> Vec<Rows> {
    let n = t.len();
    let t0 = t[0];
    let mut out = Vec::with_capacity(eval.len());
    let mut integ = Integrator::<L>::new();
    // the integrator holds the integrals from t_0 to t[at], whose integrands are y_at
    let mut at = 0;
    let mut y_at = src.at(0);
    for &e in eval {
        // the interval [t_i, t_i+1) holding e, or i = n − 1 for e = t_n−1 (t_0 ≤ e ≤ t_n−1, sorted)
        let i = interval_of(t, at, e);
        while at < i {
            let q = (at + BLOCK).min(i);
            let (df, ds, yq) = block_sums(src, t, at, q, &y_at);
            integ.add_block(&df, &ds, t[q] - t[at]);
            (at, y_at) = (q, yq);
        }
        let (f, s) =
            if i + 1 < n { integ.partial(&y_at, &src.at(i + 1), t[i + 1] - t[i], e - t[i]) } else { integ.values() };
        let (first, second) = src.expand(&f, &s, e - t0);
        out.push(rows(e - t0, &first, &second));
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

/// Columns of the unknowns a position row of axis r can depend on: σ (3), c (3), s0_r, v0_r.
const ROW_COLUMNS: usize = 8;

fn row_columns(r: usize) -> [usize; ROW_COLUMNS] {
    [0, 1, 2, 3, 4, 5, 6 + r, 9 + r]
}

/// [`quadratic_form`] for the position rows of a finite covariance, per axis on the 8 columns a
/// row can have nonzero (the other 4 are structural zeros): the same sums in the same order, only
/// without the products that are exactly 0 (c·0 = 0 changes no sum when c is finite), so the
/// same values; with the 8×8 block stored transposed, the 8 row products vectorise.
struct PositionVariance {
    /// For axis r: `block[r][q][p] = C[cols[p]][cols[q]]`.
    block: [[[f64; ROW_COLUMNS]; ROW_COLUMNS]; 3],
}

impl PositionVariance {
    fn new(c: &[f64]) -> Self {
        let mut block = [[[0.0; ROW_COLUMNS]; ROW_COLUMNS]; 3];
        for (r, b) in block.iter_mut().enumerate() {
            let cols = row_columns(r);
            for (q, bq) in b.iter_mut().enumerate() {
                for (p, v) in bq.iter_mut().enumerate() {
                    *v = c[cols[p] * N_PARAMS + cols[q]];
                }
            }
        }
        PositionVariance { block }
    }

    /// σ² of axis r's position for that row's nonzero columns `g` (see [`row_columns`]).
    #[inline]
    fn at(&self, r: usize, g: &[f64; ROW_COLUMNS]) -> f64 {
        let b = &self.block[r];
        let mut dot = [0.0; ROW_COLUMNS];
        for q in 0..ROW_COLUMNS {
            for p in 0..ROW_COLUMNS {
                dot[p] += b[q][p] * g[q];
            }
        }
        let mut var = 0.0;
        for p in 0..ROW_COLUMNS {
            var += g[p] * dot[p];
        }
        var
    }
}

/// The position variances of the three axes at one sample from the integrals.
enum Variance<'a> {
    Finite(Box<PositionVariance>),
    /// a covariance with non-finite entries: the general form, NaN where 0·∞ makes it so
    General(&'a [f64]),
}

impl Variance<'_> {
    #[inline]
    fn at(&self, tau: f64, first: &[f64; N_INTEGRANDS], second: &[f64; N_INTEGRANDS]) -> [f64; 3] {
        match self {
            Variance::Finite(pv) => std::array::from_fn(|r| {
                let g = [
                    second[r],
                    second[3 + r],
                    second[6 + r],
                    -second[9 + r],
                    -second[12 + r],
                    -second[15 + r],
                    1.0,
                    tau,
                ];
                pv.at(r, &g)
            }),
            Variance::General(c) => {
                let rw = rows(tau, first, second);
                std::array::from_fn(|r| quadratic_form(&rw.position[r], c))
            }
        }
    }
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

/// The white-noise variance at sample times visited in increasing order (0 without `noise`).
struct WhiteNoise<'a, 'b> {
    noise: Option<&'a Noise<'b>>,
    /// fix times ≤ the last time asked for
    k: usize,
}

impl WhiteNoise<'_, '_> {
    #[inline]
    fn at(&mut self, ti: f64) -> f64 {
        match self.noise {
            Some(nz) if !nz.fix_times.is_empty() => {
                while self.k < nz.fix_times.len() && nz.fix_times[self.k] <= ti {
                    self.k += 1;
                }
                let k = self.k;
                let before = if k > 0 { ti - nz.fix_times[k - 1] } else { f64::INFINITY };
                let after = if k < nz.fix_times.len() { nz.fix_times[k] - ti } else { f64::INFINITY };
                let tau = before.min(after);
                nz.density * nz.density * tau * tau * tau / 3.0
            }
            _ => 0.0,
        }
    }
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
        Some(q) => {
            path_with(inputs.t, &Free { accel: inputs.accel, attitude: q }, x, covariance, gravity, stride, noise)
        }
        None => path_with(inputs.t, &Parallel(inputs.accel), x, covariance, gravity, stride, noise),
    })
}

fn path_with<const L: usize>(
    t: &[f64],
    src: &impl Source<L>,
    x: &[f64; N_PARAMS],
    covariance: Option<&[f64]>,
    gravity: [f64; 3],
    stride: usize,
    noise: Option<&Noise<'_>>,
) -> Path {
    let n = t.len();
    let t0 = t[0];
    // with a covariance, every σ is written below (zeroed pages cost no pass of their own)
    let sigma_fill = if covariance.is_some() { 0.0 } else { f64::NAN };
    let mut out =
        Path { position: vec![0.0; 3 * n], velocity: vec![0.0; 3 * n], position_sigma: vec![sigma_fill; 3 * n] };
    let variance = covariance.map(|c| {
        if c.iter().all(|v| v.is_finite()) {
            Variance::Finite(Box::new(PositionVariance::new(c)))
        } else {
            Variance::General(c)
        }
    });
    let mut white = WhiteNoise { noise, k: 0 };
    let mut integ = Integrator::<L>::new();
    // Block by block (see [`BLOCK`]): at block start p the compensated integrals F_p, S_p; inside,
    // the local ones df, ds from t_p, so that at sample i F = F_p + df, S = S_p + F_p·(t_i − t_p) + ds.
    let (mut fp, mut sp) = integ.values();
    let (mut df, mut ds) = ([0.0; L], [0.0; L]);
    let mut block_start = 0;
    let mut y0 = src.at(0);
    let mut last_var: Option<(usize, [f64; 3])> = None;
    for i in 0..n {
        let tau = t[i] - t0;
        let local = t[i] - t[block_start];
        let mut f = [0.0; L];
        let mut s = [0.0; L];
        for k in 0..L {
            f[k] = fp[k] + df[k];
            s[k] = sp[k] + fp[k] * local + ds[k];
        }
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
        if let Some(variance) = &variance {
            if i % stride == 0 || i + 1 == n {
                let var = variance.at(tau, &first, &second);
                // σ = √(variance + white-noise term), the variance interpolated linearly at the
                // samples since the previous evaluation
                if let Some((k, prev)) = last_var {
                    for (m, &tm) in t.iter().enumerate().take(i).skip(k + 1) {
                        let w = (m - k) as f64 / (i - k) as f64;
                        let extra = white.at(tm);
                        for a in 0..3 {
                            out.position_sigma[a * n + m] =
                                ((prev[a] + w * (var[a] - prev[a])).max(0.0) + extra).sqrt();
                        }
                    }
                }
                let extra = white.at(t[i]);
                for (a, v) in var.iter().enumerate() {
                    out.position_sigma[a * n + i] = (v.max(0.0) + extra).sqrt();
                }
                last_var = Some((i, var));
            }
        }
        if i + 1 < n {
            let h = t[i + 1] - t[i];
            let h2 = h * h / 6.0;
            let hh = h / 2.0;
            let y1 = src.at(i + 1);
            for k in 0..L {
                ds[k] += df[k] * h + h2 * (2.0 * y0[k] + y1[k]);
                df[k] += hh * (y0[k] + y1[k]);
            }
            y0 = y1;
            if i + 1 - block_start == BLOCK {
                integ.add_block(&df, &ds, t[i + 1] - t[block_start]);
                (fp, sp) = integ.values();
                (df, ds) = ([0.0; L], [0.0; L]);
                block_start = i + 1;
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
        // past the vectorised fast path, the exact checks still name the first bad sample
        let t: Vec<f64> = (0..20).map(|i| i as f64).collect();
        let accel = vec![0.0; 60];
        let mut q: Vec<f64> = (0..20).flat_map(|_| [1.0, 0.0, 0.0, 0.0]).collect();
        q[4 * 13 + 2] = f64::INFINITY;
        let e = rows_at(&Inputs { t: &t, accel: &accel, attitude: Some(&q) }, &[0.5]).unwrap_err();
        assert_eq!(e, ModelError::Samples(SampleError::NotFinite { what: "attitude", index: 13 }));
        let mut t2 = t.clone();
        t2[17] = f64::NAN;
        let e = rows_at(&Inputs { t: &t2, accel: &accel, attitude: None }, &[0.5]).unwrap_err();
        assert_eq!(e, ModelError::Samples(SampleError::NotFinite { what: "time", index: 17 }));
    }

    /// The integration as it was before the block sums: every interval added to the running
    /// integrals with compensated sums, the rotation from the normalised quaternion.
    fn reference_rows(t: &[f64], accel: &[f64], q: &[f64], eval: &[f64]) -> Vec<Rows> {
        let y = |i: usize| -> [f64; N_INTEGRANDS] {
            let n = (q[4 * i..4 * i + 4].iter().map(|v| v * v).sum::<f64>()).sqrt();
            let (w, x, yy, z) = (q[4 * i] / n, q[4 * i + 1] / n, q[4 * i + 2] / n, q[4 * i + 3] / n);
            let m = [
                [1.0 - 2.0 * (yy * yy + z * z), 2.0 * (x * yy - w * z), 2.0 * (x * z + w * yy)],
                [2.0 * (x * yy + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (yy * z - w * x)],
                [2.0 * (x * z - w * yy), 2.0 * (yy * z + w * x), 1.0 - 2.0 * (x * x + yy * yy)],
            ];
            let mut out = [0.0; N_INTEGRANDS];
            for j in 0..3 {
                for r in 0..3 {
                    out[3 * j + r] = m[r][j] * accel[3 * i + j];
                    out[9 + 3 * j + r] = m[r][j];
                }
            }
            out
        };
        let mut integ = Integrator::<N_INTEGRANDS>::new();
        let mut out = Vec::new();
        let mut k = 0;
        for i in 0..t.len() - 1 {
            let (h, y0, y1) = (t[i + 1] - t[i], y(i), y(i + 1));
            while k < eval.len() && eval[k] < t[i + 1] {
                let (f, s) = integ.partial(&y0, &y1, h, eval[k] - t[i]);
                out.push(rows(eval[k] - t[0], &f, &s));
                k += 1;
            }
            let mut ds = [0.0; N_INTEGRANDS];
            let mut df = [0.0; N_INTEGRANDS];
            for c in 0..N_INTEGRANDS {
                ds[c] = h * h / 6.0 * (2.0 * y0[c] + y1[c]);
                df[c] = h / 2.0 * (y0[c] + y1[c]);
            }
            integ.add_block(&df, &ds, h);
        }
        while k < eval.len() {
            let (f, s) = integ.values();
            out.push(rows(eval[k] - t[0], &f, &s));
            k += 1;
        }
        out
    }

    #[test]
    fn block_sums_agree_with_compensating_every_interval() {
        // irregular times far from 0, a tumbling non-unit quaternion, evaluation times on and
        // between samples, on block boundaries, repeated, at both ends
        let n = 1000;
        let t: Vec<f64> = (0..n).map(|i| 5000.0 + i as f64 * 0.013 + (i as f64 * 0.7).sin() * 2e-3).collect();
        let accel: Vec<f64> = (0..3 * n).map(|k| (k as f64 * 0.37).sin() * 0.2 + [0.01, -0.02, 0.03][k % 3]).collect();
        let q: Vec<f64> = (0..n)
            .flat_map(|i| {
                let a = i as f64 * 0.01;
                let s = 1.0 + 0.05 * (i as f64 * 0.1).cos();
                [s * a.cos(), s * a.sin() * 0.6, s * a.sin() * 0.0, s * a.sin() * 0.8]
            })
            .collect();
        let mut eval = vec![t[0], t[0], t[1], 0.5 * (t[2] + t[3]), t[63], t[64], t[64], t[65] - 1e-9, t[128]];
        eval.extend((0..40).map(|k| t[130] + k as f64 * 0.21));
        eval.extend([t[n - 2], 0.5 * (t[n - 2] + t[n - 1]), t[n - 1], t[n - 1]]);
        let inputs = Inputs { t: &t, accel: &accel, attitude: Some(&q) };
        let (got, want) = (rows_at(&inputs, &eval).unwrap(), reference_rows(&t, &accel, &q, &eval));
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(g.tau, w.tau);
            for r in 0..3 {
                for c in 0..N_PARAMS {
                    let scale = 1.0 + w.tau * w.tau;
                    assert!((g.position[r][c] - w.position[r][c]).abs() < 1e-14 * scale, "{} {r} {c}", w.tau);
                    assert!((g.velocity[r][c] - w.velocity[r][c]).abs() < 1e-14 * (1.0 + w.tau), "{} {r} {c}", w.tau);
                }
            }
        }
        // the path at every sample agrees with the same reference rows
        let x = [1.01, 0.98, 1.0, 0.01, -0.02, 0.03, 1.0, 2.0, 3.0, 0.1, 0.2, 0.3];
        let g = [0.0, 0.0, -9.8];
        let path = path(&inputs, &x, None, g, 1, None).unwrap();
        for (i, w) in reference_rows(&t, &accel, &q, &t).iter().enumerate() {
            let p = apply(w, &x, g);
            for (a, pa) in p.iter().enumerate() {
                assert!((path.position[a * n + i] - pa).abs() < 1e-12 * (1.0 + pa.abs()), "{i} {a}");
            }
        }
    }

    #[test]
    fn position_variance_equals_the_general_quadratic_form() {
        // not symmetric on purpose: the same products in the same order give the same value
        let c: Vec<f64> = (0..N_PARAMS * N_PARAMS).map(|k| ((k * 7919) % 101) as f64 / 101.0 - 0.3).collect();
        let (general, finite) = (Variance::General(&c), Variance::Finite(Box::new(PositionVariance::new(&c))));
        for trial in 0..50 {
            let v = |k: usize| ((trial * 31 + k * 17) as f64 * 0.77).sin() * (1.0 + trial as f64);
            let mut first: [f64; N_INTEGRANDS] = std::array::from_fn(v);
            let mut second: [f64; N_INTEGRANDS] = std::array::from_fn(|k| v(k + 40));
            if trial % 3 == 0 {
                // exact zeros, as a parallel board's or an identity attitude's rows have
                for k in [1, 2, 4, 9, 13, 17] {
                    first[k] = 0.0;
                    second[k] = 0.0;
                }
            }
            let tau = trial as f64 * 3.7;
            assert_eq!(finite.at(tau, &first, &second), general.at(tau, &first, &second), "{trial}");
        }
        // an infinite entry (0·∞ = NaN in the full row products): the path takes the general form
        let mut c: Vec<f64> = (0..N_PARAMS * N_PARAMS).map(|k| if k % 13 == 0 { 1e-2 } else { 0.0 }).collect();
        c[6 * N_PARAMS + 7] = f64::INFINITY;
        let t: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let accel: Vec<f64> = (0..30).map(|k| (k as f64).sin()).collect();
        let inputs = Inputs { t: &t, accel: &accel, attitude: None };
        let p = path(&inputs, &[1.0; N_PARAMS], Some(&c), [0.0; 3], 1, None).unwrap();
        for (i, r) in rows_at(&inputs, &t).unwrap().iter().enumerate() {
            for a in 0..3 {
                assert_eq!(p.position_sigma[a * 10 + i], quadratic_form(&r.position[a], &c).max(0.0).sqrt(), "{i} {a}");
            }
        }
    }
}
