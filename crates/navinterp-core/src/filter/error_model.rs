//! The error states and how they grow between epochs.
//!
//! δx = (δp, δv, φ, δb_a, δb_g): position (m) and velocity (m/s) errors in ENU, the attitude error
//! φ (rad, a small rotation in ENU: R_true = exp([φ×])·R̂), and the accelerometer (m/s²) and gyro
//! (rad/s) bias errors in the body frame (true minus estimated). Their dynamics, from the
//! mechanization's kinematics linearised about the nominal state:
//!
//!   δṗ = δv,   δv̇ = −[f_n×]·φ − R̂·δb_a,   φ̇ = −R̂·δb_g,   δḃ_a = −δb_a/τ_a + w_a,   δḃ_g = −δb_g/τ_g + w_g
//!
//! (τ = ∞, the default: the biases are random walks; a finite τ makes them first-order
//! Gauss–Markov processes, whose bias blocks of Φ over Δt are exp(−Δt/τ)·I).
//!
//! Optionally E more blocks of 3 follow, the sensor-error constants of [`super::calibration`]
//! (scale factors, temperature coefficients, the gyro's misalignment), each of the accelerometer or
//! of the gyro ([`super::calibration::Extras::gyro_blocks`]). A
//! block c enters through the body-frame sensitivity d_c (per axis) of the corrected specific force
//! or rate to it: δv̇ += R̂·diag(d_c)·δc (accelerometer blocks) or φ̇ += R̂·diag(d_c)·δc (gyro
//! blocks); the constants themselves do not change. The state size S = 15 + 3·E is a const generic,
//! so that the 15-state pass is compiled exactly as before (no extra columns, no branches). One more
//! state may follow (S = 15 + 3·E + 1): the clock offset's error, which no dynamics touch (its
//! row and column of Φ are the identity's; only the fixes' rows see it).
//!
//! (the Earth-rate and Coriolis terms of the error dynamics, ~10⁻⁴ of these, are left out). The
//! transition over an epoch is the product of the per-sample transitions I + F·dt; its sparse
//! blocks are accumulated in place ([`Transition`]) instead of multiplying 15 × 15 matrices at
//! every sample. Process noise: white noise on δv̇ (velocity random walk) and φ̇ (angle random
//! walk), isotropic, and random walks of the biases.

use nalgebra::{Matrix3, SMatrix, SVector};

use super::linalg::Rows;
use super::mechanization::Interval;

/// Number of error states without the optional blocks.
pub const N: usize = 15;
/// The covariance and the error state of S states (15 by default).
pub type Matrix<const S: usize = N> = SMatrix<f64, S, S>;
pub type Vector<const S: usize = N> = SVector<f64, S>;

/// Indices of the blocks of the error state.
pub const POS: usize = 0;
pub const VEL: usize = 3;
pub const ATT: usize = 6;
pub const ACC_BIAS: usize = 9;
pub const GYRO_BIAS: usize = 12;

/// Noise spectral densities (one-sided, per axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// Accelerometer white noise, velocity random walk (m/s/√s = m/s²/√Hz).
    pub accel_noise: f64,
    /// Gyro white noise, angle random walk (rad/√s = rad/s/√Hz).
    pub gyro_noise: f64,
    /// Accelerometer bias random walk (m/s²/√s).
    pub accel_bias_walk: f64,
    /// Gyro bias random walk (rad/s/√s).
    pub gyro_bias_walk: f64,
    /// Correlation times (s) of the accelerometer and gyro biases: ∞ for random walks, else
    /// first-order Gauss–Markov processes driven by the walk densities above (steady-state
    /// σ = walk·√(τ/2)).
    pub accel_bias_time: f64,
    pub gyro_bias_time: f64,
}

impl NoiseModel {
    /// Continuous process noise per state (variance per second).
    fn densities(&self) -> [f64; 5] {
        [
            0.0,
            self.accel_noise.powi(2),
            self.gyro_noise.powi(2),
            self.accel_bias_walk.powi(2),
            self.gyro_bias_walk.powi(2),
        ]
    }

    /// Add the discrete process noise of an epoch of `dt` s to `p`: Q·dt for the white noises and
    /// walks, and the velocity noise integrated into position (q_v·dt³/3, cross terms q_v·dt²/2).
    /// The couplings through the attitude (−[f×]·φ) are of order dt² and left out: epochs are
    /// 0.05–0.4 s, and a full Φ·Q·Φᵀ would double the cost of an epoch.
    /// A Gauss–Markov bias of correlation time τ gets its exact discrete noise q·τ/2·(1 − e^(−2Δt/τ))
    /// instead of q·Δt.
    pub fn add_discrete<const S: usize>(&self, p: &mut Matrix<S>, dt: f64) {
        let d = self.densities();
        let times = [f64::INFINITY, f64::INFINITY, f64::INFINITY, self.accel_bias_time, self.gyro_bias_time];
        for (block, (&density, &tau)) in d.iter().zip(&times).enumerate().skip(1) {
            let q = if tau.is_finite() { density * 0.5 * tau * -(-2.0 * dt / tau).exp_m1() } else { density * dt };
            for i in 0..3 {
                p[(3 * block + i, 3 * block + i)] += q;
            }
        }
        let qv = d[1];
        for i in 0..3 {
            p[(POS + i, POS + i)] += qv * dt * dt * dt / 3.0;
            p[(POS + i, VEL + i)] += qv * dt * dt / 2.0;
            p[(VEL + i, POS + i)] += qv * dt * dt / 2.0;
        }
    }
}

/// A row times a bias block's decay (nothing to do for a random walk's 1).
#[inline(always)]
fn scale_row<const S: usize>(row: &mut [f64; S], decay: f64) {
    if decay != 1.0 {
        for x in row.iter_mut() {
            *x *= decay;
        }
    }
}

pub(crate) fn skew(v: [f64; 3]) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

pub(crate) fn matrix3(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::new(r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2])
}

/// The columns of one optional block in the position, velocity and attitude rows (the attitude
/// column stays zero for an accelerometer block).
#[derive(Debug, Clone, Copy)]
struct ExtraColumns {
    p: Matrix3<f64>,
    v: Matrix3<f64>,
    theta: Matrix3<f64>,
}

/// The transition of the error state since the last epoch, block by block. Its structure (the
/// optional blocks c_j to the right, here c₀ accelerometer-like and c₁ gyro-like):
///
/// ```text
/// | I  T·I  Φpθ  Φpa  Φpg  Φpc₀ Φpc₁ … |
/// | 0   I   Φvθ  Φva  Φvg  Φvc₀ Φvc₁ … |
/// | 0   0    I    0   Φθg   0   Φθc₁ … |
/// | 0   0    0   Da    0    0    0     |
/// | 0   0    0    0   Dg    0    0     |
/// | 0   0    0    0    0    I    0     |   (the constants)
/// ```
///
/// Da = exp(−Δt/τ_a)·I and Dg = exp(−Δt/τ_g)·I for Gauss–Markov biases, I for random walks (then
/// every product below is the one without decays, bit for bit).
#[derive(Debug, Clone, Copy)]
pub struct Transition<const S: usize = N, const E: usize = 0> {
    pub elapsed: f64,
    p_theta: Matrix3<f64>,
    p_acc: Matrix3<f64>,
    p_gyro: Matrix3<f64>,
    v_theta: Matrix3<f64>,
    v_acc: Matrix3<f64>,
    v_gyro: Matrix3<f64>,
    theta_gyro: Matrix3<f64>,
    extra: [ExtraColumns; E],
    /// Per optional block: a gyro block (enters the attitude row), else an accelerometer block.
    gyro: [bool; E],
    /// The bias blocks' diagonals over the epoch so far (1: random walks).
    pub acc_decay: f64,
    pub gyro_decay: f64,
    /// 1/τ of the accelerometer and gyro biases (0: random walks).
    acc_rate: f64,
    gyro_rate: f64,
}

impl<const S: usize> Default for Transition<S, 0> {
    fn default() -> Self {
        Self::new([])
    }
}

impl<const S: usize, const E: usize> Transition<S, E> {
    /// The identity, with the optional blocks' kinds (`gyro[j]`: block j is the gyro's).
    pub fn new(gyro: [bool; E]) -> Self {
        // one more state may follow the blocks, the clock offset: it enters no dynamics (its row and
        // column of Φ are those of I), so that every product below leaves it as it is
        const {
            assert!(
                S == N + 3 * E || S == N + 3 * E + 1,
                "the state size must be 15 + 3 per optional block (+ 1: the clock offset)"
            )
        };
        let z = Matrix3::zeros();
        Transition {
            elapsed: 0.0,
            p_theta: z,
            p_acc: z,
            p_gyro: z,
            v_theta: z,
            v_acc: z,
            v_gyro: z,
            theta_gyro: z,
            extra: [ExtraColumns { p: z, v: z, theta: z }; E],
            gyro,
            acc_decay: 1.0,
            gyro_decay: 1.0,
            acc_rate: 0.0,
            gyro_rate: 0.0,
        }
    }

    /// With Gauss–Markov biases of these correlation times (s; ∞: a random walk).
    pub fn with_bias_times(mut self, accel: f64, gyro: f64) -> Self {
        self.acc_rate = 1.0 / accel;
        self.gyro_rate = 1.0 / gyro;
        self
    }

    /// The identity again, the blocks' kinds and the biases' rates kept (a new epoch).
    #[inline(always)]
    pub fn restart(&mut self) {
        *self = Self::new(self.gyro).with_bias_times(1.0 / self.acc_rate, 1.0 / self.gyro_rate);
    }

    /// Compose with one interval's I + F·dt (from the left). `sensitivity[j]`: the body-frame
    /// sensitivity d of the corrected specific force (even j) or rate (odd j) to block j over the
    /// interval.
    #[inline(always)] // once per sample
    pub fn step(&mut self, interval: &Interval, sensitivity: &[[f64; 3]; E]) {
        let kinds = self.gyro;
        let dt = interval.dt;
        let s = -skew(interval.specific_force_n) * dt; // −[f_n×]·dt
        let r = matrix3(&interval.rotation);
        let b = -r * dt; // −R̂·dt
                         // the position row takes the old velocity row, the velocity row the old attitude row
        self.p_theta += self.v_theta * dt;
        self.p_acc += self.v_acc * dt;
        self.p_gyro += self.v_gyro * dt;
        self.elapsed += dt;
        self.v_gyro += s * self.theta_gyro;
        self.v_theta += s;
        // the bias columns pick up the interval's −R̂·dt times the biases' decay so far
        if self.acc_rate > 0.0 {
            self.v_acc += b * self.acc_decay;
            self.acc_decay *= (-dt * self.acc_rate).exp();
        } else {
            self.v_acc += b;
        }
        if self.gyro_rate > 0.0 {
            self.theta_gyro += b * self.gyro_decay;
            self.gyro_decay *= (-dt * self.gyro_rate).exp();
        } else {
            self.theta_gyro += b;
        }
        for ((x, d), gyro) in self.extra.iter_mut().zip(sensitivity).zip(kinds) {
            // R̂·diag(d)·dt
            let mut col = r * dt;
            for (c, dc) in d.iter().enumerate() {
                col.column_mut(c).scale_mut(*dc);
            }
            x.p += x.v * dt;
            if !gyro {
                x.v += col;
            } else {
                x.v += s * x.theta;
                x.theta += col;
            }
        }
    }

    /// Φ·M without forming Φ: only the position, velocity and attitude rows change, each by a
    /// few 3 × 3 blocks times rows of M (a third of the work of a dense product).
    #[inline(always)] // once per epoch; inlined into the pass's AVX2 instance
    pub fn apply_left(&self, m: &Matrix<S>) -> Matrix<S> {
        let rows = |i: usize| m.fixed_rows::<3>(i).into_owned();
        let (mp, mv, ma, mb, mg) = (rows(POS), rows(VEL), rows(ATT), rows(ACC_BIAS), rows(GYRO_BIAS));
        let mut p = mp + mv * self.elapsed + self.p_theta * ma + self.p_acc * mb + self.p_gyro * mg;
        let mut v = mv + self.v_theta * ma + self.v_acc * mb + self.v_gyro * mg;
        let mut a = ma + self.theta_gyro * mg;
        for (j, x) in self.extra.iter().enumerate() {
            let mc = rows(N + 3 * j);
            p += x.p * mc;
            v += x.v * mc;
            if self.gyro[j] {
                a += x.theta * mc;
            }
        }
        let mut out = *m;
        out.fixed_rows_mut::<3>(POS).copy_from(&p);
        out.fixed_rows_mut::<3>(VEL).copy_from(&v);
        out.fixed_rows_mut::<3>(ATT).copy_from(&a);
        if self.acc_decay != 1.0 {
            out.fixed_rows_mut::<3>(ACC_BIAS).scale_mut(self.acc_decay);
        }
        if self.gyro_decay != 1.0 {
            out.fixed_rows_mut::<3>(GYRO_BIAS).scale_mut(self.gyro_decay);
        }
        out
    }

    /// Φ·M on rows (`m[i]` row i of M): the same sums in the same order as [`Self::apply_left`]
    /// (so the same numbers), each row a contiguous array the compiler vectorises.
    #[inline(always)] // once per epoch; inlined into the pass's AVX2 instance
    pub fn apply_left_rows(&self, m: &Rows<S>) -> Rows<S> {
        // out[r] += blk·rows(from): each element ((b₀·m₀ + 0) + b₁·m₁) + b₂·m₂, as nalgebra's product
        fn add_product<const S: usize>(out: &mut [f64; S], blk: &Matrix3<f64>, r: usize, m: &Rows<S>, from: usize) {
            let (b0, b1, b2) = (blk[(r, 0)], blk[(r, 1)], blk[(r, 2)]);
            let (m0, m1, m2) = (&m[from], &m[from + 1], &m[from + 2]);
            for c in 0..S {
                out[c] += b2 * m2[c] + (b1 * m1[c] + b0 * m0[c]);
            }
        }
        let mut out = *m;
        for r in 0..3 {
            let p = &mut out[POS + r];
            for c in 0..S {
                p[c] = m[POS + r][c] + m[VEL + r][c] * self.elapsed;
            }
            add_product(p, &self.p_theta, r, m, ATT);
            add_product(p, &self.p_acc, r, m, ACC_BIAS);
            add_product(p, &self.p_gyro, r, m, GYRO_BIAS);
            for (j, x) in self.extra.iter().enumerate() {
                add_product(p, &x.p, r, m, N + 3 * j);
            }
            let v = &mut out[VEL + r];
            add_product(v, &self.v_theta, r, m, ATT);
            add_product(v, &self.v_acc, r, m, ACC_BIAS);
            add_product(v, &self.v_gyro, r, m, GYRO_BIAS);
            for (j, x) in self.extra.iter().enumerate() {
                add_product(v, &x.v, r, m, N + 3 * j);
            }
            let a = &mut out[ATT + r];
            add_product(a, &self.theta_gyro, r, m, GYRO_BIAS);
            for (j, x) in self.extra.iter().enumerate() {
                if self.gyro[j] {
                    add_product(a, &x.theta, r, m, N + 3 * j);
                }
            }
            scale_row(&mut out[ACC_BIAS + r], self.acc_decay);
            scale_row(&mut out[GYRO_BIAS + r], self.gyro_decay);
        }
        out
    }

    /// Φᵀ·M on rows (`m[i]` row i of M): row c of the result is row c of M plus Σ_i Φ(i, c)·row i
    /// of M over the off-diagonal entries of Φ's column c (its rows POS, VEL, ATT), in a fixed
    /// order; the rows of M that Φ reads are those of the input (the same numbers on every CPU).
    #[inline(always)] // once per epoch of the backward pass; inlined into the AVX2 instance
    pub fn apply_left_transpose_rows(&self, m: &Rows<S>) -> Rows<S> {
        // out[c] += Σ_a blk(a, col)·m[from + a]: the transposed block's row `col`
        fn add_product_t<const S: usize>(out: &mut [f64; S], blk: &Matrix3<f64>, col: usize, m: &Rows<S>, from: usize) {
            let (b0, b1, b2) = (blk[(0, col)], blk[(1, col)], blk[(2, col)]);
            let (m0, m1, m2) = (&m[from], &m[from + 1], &m[from + 2]);
            for c in 0..S {
                out[c] += b2 * m2[c] + (b1 * m1[c] + b0 * m0[c]);
            }
        }
        let mut out = *m;
        for r in 0..3 {
            let v = &mut out[VEL + r];
            for c in 0..S {
                v[c] += m[POS + r][c] * self.elapsed;
            }
            let a = &mut out[ATT + r];
            add_product_t(a, &self.p_theta, r, m, POS);
            add_product_t(a, &self.v_theta, r, m, VEL);
            let b = &mut out[ACC_BIAS + r];
            scale_row(b, self.acc_decay);
            add_product_t(b, &self.p_acc, r, m, POS);
            add_product_t(b, &self.v_acc, r, m, VEL);
            let g = &mut out[GYRO_BIAS + r];
            scale_row(g, self.gyro_decay);
            add_product_t(g, &self.p_gyro, r, m, POS);
            add_product_t(g, &self.v_gyro, r, m, VEL);
            add_product_t(g, &self.theta_gyro, r, m, ATT);
            for (j, x) in self.extra.iter().enumerate() {
                let e = &mut out[N + 3 * j + r];
                add_product_t(e, &x.p, r, m, POS);
                add_product_t(e, &x.v, r, m, VEL);
                if self.gyro[j] {
                    add_product_t(e, &x.theta, r, m, ATT);
                }
            }
        }
        out
    }

    /// Φᵀ·v.
    #[inline(always)]
    pub fn transpose_vec(&self, v: &[f64; S]) -> [f64; S] {
        let col = |blk: &Matrix3<f64>, c: usize, from: usize| {
            blk[(2, c)] * v[from + 2] + (blk[(1, c)] * v[from + 1] + blk[(0, c)] * v[from])
        };
        let mut out = *v;
        for r in 0..3 {
            if self.acc_decay != 1.0 {
                out[ACC_BIAS + r] *= self.acc_decay;
            }
            if self.gyro_decay != 1.0 {
                out[GYRO_BIAS + r] *= self.gyro_decay;
            }
            out[VEL + r] += v[POS + r] * self.elapsed;
            out[ATT + r] += col(&self.p_theta, r, POS) + col(&self.v_theta, r, VEL);
            out[ACC_BIAS + r] += col(&self.p_acc, r, POS) + col(&self.v_acc, r, VEL);
            out[GYRO_BIAS + r] += col(&self.p_gyro, r, POS) + col(&self.v_gyro, r, VEL) + col(&self.theta_gyro, r, ATT);
            for (j, x) in self.extra.iter().enumerate() {
                let theta = if self.gyro[j] { col(&x.theta, r, ATT) } else { 0.0 };
                out[N + 3 * j + r] += col(&x.p, r, POS) + col(&x.v, r, VEL) + theta;
            }
        }
        out
    }

    /// Φᵀ·Λ·Φ for a symmetric Λ (rows), exactly symmetric: Φᵀ·(Φᵀ·Λ)ᵀ = (Φᵀ·Λ·Φ)ᵀ, averaged with
    /// its transpose.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // the two triangles' elements by index
    pub fn congruence_transpose_rows(&self, lam: &Rows<S>) -> Rows<S> {
        let y = self.apply_left_transpose_rows(lam);
        let mut t = y;
        for (i, row) in t.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = y[j][i];
            }
        }
        let mut z = self.apply_left_transpose_rows(&t);
        for i in 0..S {
            for j in 0..i {
                let m = 0.5 * (z[i][j] + z[j][i]);
                z[i][j] = m;
                z[j][i] = m;
            }
        }
        z
    }

    /// Φ·P·Φᵀ (before symmetrizing: its transpose, as a matrix) and Φ·P (rows) for a symmetric P,
    /// on rows: Φ·P, then Φ·(Φ·P)ᵀ, the same sums as [`Self::propagate`].
    #[inline(always)]
    pub fn propagate_rows(&self, p: &Matrix<S>) -> (Matrix<S>, Rows<S>) {
        // P is symmetric: its columns (nalgebra's storage) are its rows
        let phi_p = self.apply_left_rows(&p.data.0);
        let mut t = phi_p;
        for (i, row) in t.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = phi_p[j][i];
            }
        }
        // rows of Φ·(Φ·P)ᵀ stored as columns: the transpose, which symmetrizes to the same P⁻
        (Matrix::<S>::from_data(nalgebra::ArrayStorage(self.apply_left_rows(&t))), phi_p)
    }

    /// Φ·P·Φᵀ for a symmetric P, from two `apply_left` (Φ·(Φ·P)ᵀ).
    #[inline(always)]
    pub fn propagate(&self, p: &Matrix<S>) -> (Matrix<S>, Matrix<S>) {
        let phi_p = self.apply_left(p);
        (self.apply_left(&phi_p.transpose()), phi_p)
    }

    /// The S × S transition matrix.
    pub fn matrix(&self) -> Matrix<S> {
        let mut phi = Matrix::<S>::identity();
        for i in 0..3 {
            phi[(POS + i, VEL + i)] = self.elapsed;
        }
        phi.fixed_view_mut::<3, 3>(POS, ATT).copy_from(&self.p_theta);
        phi.fixed_view_mut::<3, 3>(POS, ACC_BIAS).copy_from(&self.p_acc);
        phi.fixed_view_mut::<3, 3>(POS, GYRO_BIAS).copy_from(&self.p_gyro);
        phi.fixed_view_mut::<3, 3>(VEL, ATT).copy_from(&self.v_theta);
        phi.fixed_view_mut::<3, 3>(VEL, ACC_BIAS).copy_from(&self.v_acc);
        phi.fixed_view_mut::<3, 3>(VEL, GYRO_BIAS).copy_from(&self.v_gyro);
        phi.fixed_view_mut::<3, 3>(ATT, GYRO_BIAS).copy_from(&self.theta_gyro);
        for i in 0..3 {
            phi[(ACC_BIAS + i, ACC_BIAS + i)] = self.acc_decay;
            phi[(GYRO_BIAS + i, GYRO_BIAS + i)] = self.gyro_decay;
        }
        for (j, x) in self.extra.iter().enumerate() {
            phi.fixed_view_mut::<3, 3>(POS, N + 3 * j).copy_from(&x.p);
            phi.fixed_view_mut::<3, 3>(VEL, N + 3 * j).copy_from(&x.v);
            phi.fixed_view_mut::<3, 3>(ATT, N + 3 * j).copy_from(&x.theta);
        }
        phi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense_f<const S: usize>(interval: &Interval, d: &[[f64; 3]], gyro: &[bool]) -> Matrix<S> {
        let mut f = Matrix::<S>::zeros();
        for i in 0..3 {
            f[(POS + i, VEL + i)] = 1.0;
        }
        let r = matrix3(&interval.rotation);
        f.fixed_view_mut::<3, 3>(VEL, ATT).copy_from(&-skew(interval.specific_force_n));
        f.fixed_view_mut::<3, 3>(VEL, ACC_BIAS).copy_from(&-r);
        f.fixed_view_mut::<3, 3>(ATT, GYRO_BIAS).copy_from(&-r);
        for (j, dj) in d.iter().enumerate() {
            let col = r * Matrix3::from_diagonal(&nalgebra::Vector3::new(dj[0], dj[1], dj[2]));
            f.fixed_view_mut::<3, 3>(if gyro[j] { ATT } else { VEL }, N + 3 * j).copy_from(&col);
        }
        f
    }

    fn accumulation_equals_dense<const S: usize, const E: usize>(gyro: [bool; E]) {
        accumulation_equals_dense_with::<S, E>(gyro, f64::INFINITY, f64::INFINITY);
        // Gauss–Markov biases: short correlation times, so that the decays are far from 1
        accumulation_equals_dense_with::<S, E>(gyro, 0.3, 0.7);
    }

    fn accumulation_equals_dense_with<const S: usize, const E: usize>(gyro: [bool; E], tau_a: f64, tau_g: f64) {
        let mut acc = Transition::<S, E>::new(gyro).with_bias_times(tau_a, tau_g);
        let mut dense = Matrix::<S>::identity();
        for k in 0..50 {
            let a = 0.1 * k as f64;
            let (c, s) = (a.cos(), a.sin());
            let interval = Interval {
                dt: 0.01 + 0.001 * (k % 3) as f64,
                rotation: [[c, -s, 0.0], [s * 0.9, c, 0.1], [0.0, 0.2, 1.0]],
                specific_force_n: [0.3 * c, -1.2 * s, 9.8 + 0.1 * a],
            };
            let d: [[f64; 3]; E] = std::array::from_fn(|j| [0.5 + j as f64, -c * (j as f64 + 1.0), 9.0 * s]);
            acc.step(&interval, &d);
            // the interval's I + F·dt, its bias blocks the exact exp(−dt/τ)·I
            let mut step = Matrix::<S>::identity() + dense_f::<S>(&interval, &d, &gyro) * interval.dt;
            for i in 0..3 {
                step[(ACC_BIAS + i, ACC_BIAS + i)] = (-interval.dt / tau_a).exp();
                step[(GYRO_BIAS + i, GYRO_BIAS + i)] = (-interval.dt / tau_g).exp();
            }
            dense = step * dense;
        }
        if tau_a.is_finite() {
            // 50 intervals of 10–12 ms: e^(−0.55/0.3) ≈ 0.16
            assert!(dense[(ACC_BIAS, ACC_BIAS)] < 0.2 && (acc.acc_decay - dense[(ACC_BIAS, ACC_BIAS)]).abs() < 1e-14);
        }
        let diff = (acc.matrix() - dense).abs().max();
        assert!(diff < 1e-12, "max difference {diff}");
        // the structured products equal the dense ones
        let m = Matrix::<S>::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
        let p = m * m.transpose();
        assert!((acc.apply_left(&m) - dense * m).abs().max() < 1e-9);
        let (pm, phi_p) = acc.propagate(&p);
        assert!((pm - dense * p * dense.transpose()).abs().max() < 1e-8 * p.abs().max());
        assert!((phi_p - dense * p).abs().max() < 1e-9 * p.abs().max());
        // on rows: the same numbers (the transpose of Φ·P·Φᵀ before symmetrizing)
        let (pm_t, phi_p_rows) = acc.propagate_rows(&p);
        assert_eq!(pm_t, pm.transpose());
        assert_eq!(Matrix::<S>::from_fn(|i, j| phi_p_rows[i][j]), phi_p);
        // the backward products: Φᵀ·M, Φᵀ·v, Φᵀ·P·Φ
        let rows = |m: &Matrix<S>| -> Rows<S> { std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])) };
        let back = |r: &Rows<S>| Matrix::<S>::from_fn(|i, j| r[i][j]);
        let scale = m.abs().max();
        assert!((back(&acc.apply_left_transpose_rows(&rows(&m))) - dense.transpose() * m).abs().max() < 1e-9 * scale);
        let v: [f64; S] = std::array::from_fn(|i| (i as f64 * 0.37).sin());
        let tv = acc.transpose_vec(&v);
        let dv = dense.transpose() * nalgebra::SVector::<f64, S>::from(v);
        assert!((0..S).all(|i| (tv[i] - dv[i]).abs() < 1e-10), "Φᵀ·v");
        let z = back(&acc.congruence_transpose_rows(&rows(&p)));
        assert!((z - dense.transpose() * p * dense).abs().max() < 1e-8 * p.abs().max());
        assert_eq!(z, z.transpose());
    }

    /// A Gauss–Markov bias's discrete noise: from a variance of zero, epochs of 0.1 s (the bias
    /// block's decay e^(−Δt/τ) applied as Φ·P·Φᵀ does) reach walk²·τ/2 after many τ, and after one
    /// epoch the exact σ²·(1 − e^(−2Δt/τ)); a random walk keeps walk²·Δt.
    #[test]
    fn gauss_markov_bias_noise_reaches_its_steady_state() {
        let (walk, tau, dt) = (0.01, 20.0, 0.1);
        let noise = NoiseModel {
            accel_noise: 0.0,
            gyro_noise: 0.0,
            accel_bias_walk: walk,
            gyro_bias_walk: walk,
            accel_bias_time: tau,
            gyro_bias_time: f64::INFINITY,
        };
        let steady = walk * walk * tau / 2.0;
        let mut p = Matrix::<N>::zeros();
        noise.add_discrete(&mut p, dt);
        let first = steady * (1.0 - (-2.0 * dt / tau).exp());
        assert!((p[(ACC_BIAS, ACC_BIAS)] - first).abs() < 1e-15 * steady);
        assert_eq!(p[(GYRO_BIAS, GYRO_BIAS)], walk * walk * dt);
        let d2 = (-2.0 * dt / tau).exp();
        for _ in 0..20_000 {
            p[(ACC_BIAS, ACC_BIAS)] *= d2;
            noise.add_discrete(&mut p, dt);
        }
        assert!((p[(ACC_BIAS, ACC_BIAS)] - steady).abs() < 1e-9 * steady, "{} vs {steady}", p[(ACC_BIAS, ACC_BIAS)]);
    }

    #[test]
    fn block_accumulation_equals_the_product_of_dense_transitions() {
        accumulation_equals_dense::<15, 0>([]);
        accumulation_equals_dense::<21, 2>([false, true]);
        accumulation_equals_dense::<27, 4>([false, true, false, true]);
        // with the misalignment's two gyro blocks after an accelerometer/gyro pair, and alone
        accumulation_equals_dense::<27, 4>([false, true, true, true]);
        accumulation_equals_dense::<21, 2>([true, true]);
        accumulation_equals_dense::<33, 6>([false, true, false, true, true, true]);
        // with the clock offset's state last: Φ's row and column of it stay the identity's
        accumulation_equals_dense::<16, 0>([]);
        accumulation_equals_dense::<22, 2>([true, true]);
        accumulation_equals_dense::<34, 6>([false, true, false, true, true, true]);
    }
}
