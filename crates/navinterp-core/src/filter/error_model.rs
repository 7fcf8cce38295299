//! The 15 error states and how they grow between epochs.
//!
//! δx = (δp, δv, φ, δb_a, δb_g): position (m) and velocity (m/s) errors in ENU, the attitude error
//! φ (rad, a small rotation in ENU: R_true = exp([φ×])·R̂), and the accelerometer (m/s²) and gyro
//! (rad/s) bias errors in the body frame (true minus estimated). Their dynamics, from the
//! mechanization's kinematics linearised about the nominal state:
//!
//!   δṗ = δv,   δv̇ = −[f_n×]·φ − R̂·δb_a,   φ̇ = −R̂·δb_g,   δḃ_a = w_a,   δḃ_g = w_g
//!
//! (the Earth-rate and Coriolis terms of the error dynamics, ~10⁻⁴ of these, are left out). The
//! transition over an epoch is the product of the per-sample transitions I + F·dt; its sparse
//! blocks are accumulated in place ([`Transition`]) instead of multiplying 15 × 15 matrices at
//! every sample. Process noise: white noise on δv̇ (velocity random walk) and φ̇ (angle random
//! walk), isotropic, and random walks of the biases.

use nalgebra::{Matrix3, SMatrix, SVector};

use super::mechanization::Interval;

/// Number of error states.
pub const N: usize = 15;
pub type Matrix = SMatrix<f64, N, N>;
pub type Vector = SVector<f64, N>;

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
    pub fn add_discrete(&self, p: &mut Matrix, dt: f64) {
        let d = self.densities();
        for (block, &density) in d.iter().enumerate().skip(1) {
            for i in 0..3 {
                p[(3 * block + i, 3 * block + i)] += density * dt;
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

pub(crate) fn skew(v: [f64; 3]) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

pub(crate) fn matrix3(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::new(r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2])
}

/// The transition of the error state since the last epoch, block by block. Its structure:
///
/// ```text
/// | I  T·I  Φpθ  Φpa  Φpg |
/// | 0   I   Φvθ  Φva  Φvg |
/// | 0   0    I    0   Φθg |
/// | 0   0    0    I    0  |
/// | 0   0    0    0    I  |
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Transition {
    pub elapsed: f64,
    p_theta: Matrix3<f64>,
    p_acc: Matrix3<f64>,
    p_gyro: Matrix3<f64>,
    v_theta: Matrix3<f64>,
    v_acc: Matrix3<f64>,
    v_gyro: Matrix3<f64>,
    theta_gyro: Matrix3<f64>,
}

impl Default for Transition {
    fn default() -> Self {
        let z = Matrix3::zeros();
        Transition { elapsed: 0.0, p_theta: z, p_acc: z, p_gyro: z, v_theta: z, v_acc: z, v_gyro: z, theta_gyro: z }
    }
}

impl Transition {
    /// Compose with one interval's I + F·dt (from the left).
    pub fn step(&mut self, interval: &Interval) {
        let dt = interval.dt;
        let s = -skew(interval.specific_force_n) * dt; // −[f_n×]·dt
        let b = -matrix3(&interval.rotation) * dt; // −R̂·dt
                                                   // the position row takes the old velocity row, the velocity row the old attitude row
        self.p_theta += self.v_theta * dt;
        self.p_acc += self.v_acc * dt;
        self.p_gyro += self.v_gyro * dt;
        self.elapsed += dt;
        self.v_gyro += s * self.theta_gyro;
        self.v_theta += s;
        self.v_acc += b;
        self.theta_gyro += b;
    }

    /// Φ·M without forming Φ: only the position, velocity and attitude rows change, each by a
    /// few 3 × 3 blocks times rows of M (a third of the work of a dense product).
    pub fn apply_left(&self, m: &Matrix) -> Matrix {
        let rows = |i: usize| m.fixed_rows::<3>(i).into_owned();
        let (mp, mv, ma, mb, mg) = (rows(POS), rows(VEL), rows(ATT), rows(ACC_BIAS), rows(GYRO_BIAS));
        let mut out = *m;
        out.fixed_rows_mut::<3>(POS)
            .copy_from(&(mp + mv * self.elapsed + self.p_theta * ma + self.p_acc * mb + self.p_gyro * mg));
        out.fixed_rows_mut::<3>(VEL).copy_from(&(mv + self.v_theta * ma + self.v_acc * mb + self.v_gyro * mg));
        out.fixed_rows_mut::<3>(ATT).copy_from(&(ma + self.theta_gyro * mg));
        out
    }

    /// Φ·P·Φᵀ for a symmetric P, from two `apply_left` (Φ·(Φ·P)ᵀ).
    pub fn propagate(&self, p: &Matrix) -> (Matrix, Matrix) {
        let phi_p = self.apply_left(p);
        (self.apply_left(&phi_p.transpose()), phi_p)
    }

    /// The 15 × 15 transition matrix.
    pub fn matrix(&self) -> Matrix {
        let mut phi = Matrix::identity();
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
        phi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense_f(interval: &Interval) -> Matrix {
        let mut f = Matrix::zeros();
        for i in 0..3 {
            f[(POS + i, VEL + i)] = 1.0;
        }
        f.fixed_view_mut::<3, 3>(VEL, ATT).copy_from(&-skew(interval.specific_force_n));
        f.fixed_view_mut::<3, 3>(VEL, ACC_BIAS).copy_from(&-matrix3(&interval.rotation));
        f.fixed_view_mut::<3, 3>(ATT, GYRO_BIAS).copy_from(&-matrix3(&interval.rotation));
        f
    }

    #[test]
    fn block_accumulation_equals_the_product_of_dense_transitions() {
        let mut acc = Transition::default();
        let mut dense = Matrix::identity();
        for k in 0..50 {
            let a = 0.1 * k as f64;
            let (c, s) = (a.cos(), a.sin());
            let interval = Interval {
                dt: 0.01 + 0.001 * (k % 3) as f64,
                rotation: [[c, -s, 0.0], [s * 0.9, c, 0.1], [0.0, 0.2, 1.0]],
                specific_force_n: [0.3 * c, -1.2 * s, 9.8 + 0.1 * a],
            };
            acc.step(&interval);
            dense = (Matrix::identity() + dense_f(&interval) * interval.dt) * dense;
        }
        let diff = (acc.matrix() - dense).abs().max();
        assert!(diff < 1e-12, "max difference {diff}");
        // the structured products equal the dense ones
        let m = Matrix::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
        let p = m * m.transpose();
        assert!((acc.apply_left(&m) - dense * m).abs().max() < 1e-9);
        let (pm, phi_p) = acc.propagate(&p);
        assert!((pm - dense * p * dense.transpose()).abs().max() < 1e-8);
        assert!((phi_p - dense * p).abs().max() < 1e-9);
    }
}
