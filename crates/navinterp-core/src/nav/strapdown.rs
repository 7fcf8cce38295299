//! Strapdown integration: body-frame angular rate (rad/s, from **rate** gyros: integrated once) and
//! specific force (m/s²) to attitude (body → ENU), velocity (m/s, ENU) and position (m, ENU).
//!
//! The kinematics, in the flat non-rotating ENU frame of [`crate::nav`]:
//! q̇ = ½ q ⊗ (0, ω_b), v̇ = R(q)·f_b + g_n, ṗ = v, with g_n = (0, 0, −9.80665) for a level Earth,
//! so that a level board at rest reads f_b = (0, 0, +9.80665).
//!
//! Scheme: classical Runge–Kutta (RK4) per sample interval. RK4 needs the inputs at the interval's
//! midpoint, which the sensor does not sample; they are interpolated by a Lagrange polynomial through
//! the `window` nearest samples (6 by default: a quintic, whose midpoint error ~ h⁶·f⁽⁶⁾ keeps the
//! interpolation below RK4's own O(h⁴) error for walking motion at 100 Hz). Rotating the specific
//! force into ENU *before* removing gravity is what the thesis's free/double scenario got wrong
//! (DIGEST error 4).

use std::fmt;

use super::quaternion::Quaternion;
use crate::corrections::gyro_rate::GyroRate;
use crate::samples::{self, SampleError};

/// Standard gravity (m/s², CGPM 1901), the default magnitude of g_n.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Attitude (body → ENU), velocity (m/s, ENU) and position (m, ENU) at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavState {
    pub q: Quaternion,
    pub v: [f64; 3],
    pub p: [f64; 3],
}

/// Why inputs cannot be integrated (indices are 0-based sample numbers).
#[derive(Debug, Clone, PartialEq)]
pub enum StrapdownError {
    Samples(SampleError),
    ZeroQuaternion,
    BadWindow { window: usize },
}

impl From<SampleError> for StrapdownError {
    fn from(e: SampleError) -> Self {
        StrapdownError::Samples(e)
    }
}

impl fmt::Display for StrapdownError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StrapdownError::Samples(e) => e.fmt(f),
            StrapdownError::ZeroQuaternion => write!(f, "initial quaternion has zero (or non-finite) norm"),
            StrapdownError::BadWindow { window } => {
                write!(f, "interpolation window must be 2..=8 samples, got {window}")
            }
        }
    }
}

impl std::error::Error for StrapdownError {}

/// Settings of the integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strapdown {
    /// Gravity in ENU (m/s²); default (0, 0, −9.80665).
    pub gravity: [f64; 3],
    /// Samples in the midpoint interpolation (2 = linear … 8); default 6 (see the module text).
    pub window: usize,
}

impl Default for Strapdown {
    fn default() -> Self {
        Strapdown { gravity: [0.0, 0.0, -STANDARD_GRAVITY], window: 6 }
    }
}

fn add_scaled(a: &[f64; 10], k: &[f64; 10], h: f64) -> [f64; 10] {
    let mut out = [0.0; 10];
    for i in 0..10 {
        out[i] = a[i] + h * k[i];
    }
    out
}

impl Strapdown {
    fn check_window(&self) -> Result<(), StrapdownError> {
        if (2..=8).contains(&self.window) {
            Ok(())
        } else {
            Err(StrapdownError::BadWindow { window: self.window })
        }
    }

    /// State derivative of y = (q, v, p) for inputs ω_b, f_b.
    fn derivative(&self, y: &[f64; 10], w: [f64; 3], f: [f64; 3]) -> [f64; 10] {
        let dq = quaternion_rate([y[0], y[1], y[2], y[3]], w);
        let a = Quaternion::new(y[0], y[1], y[2], y[3]).rotate(f);
        let g = self.gravity;
        [dq[0], dq[1], dq[2], dq[3], a[0] + g[0], a[1] + g[1], a[2] + g[2], y[4], y[5], y[6]]
    }

    /// Integrate from `initial` at t[0]; returns one state per sample (the first is `initial`
    /// with its quaternion normalized).
    pub fn integrate(
        &self,
        t: &[f64],
        gyro: &[[f64; 3]],
        accel: &[[f64; 3]],
        initial: NavState,
    ) -> Result<Vec<NavState>, StrapdownError> {
        let n = t.len();
        samples::check_len("gyro", gyro.len(), n)?;
        samples::check_len("accel", accel.len(), n)?;
        samples::check_time(t)?;
        self.check_window()?;
        samples::check_finite("angular rate", gyro.as_flattened(), 3)?;
        samples::check_finite("specific force", accel.as_flattened(), 3)?;
        let q0 = unit_start(initial.q)?;
        let m = self.window.min(n);
        let mut y = [
            q0.w,
            q0.x,
            q0.y,
            q0.z,
            initial.v[0],
            initial.v[1],
            initial.v[2],
            initial.p[0],
            initial.p[1],
            initial.p[2],
        ];
        let mut out = Vec::with_capacity(n);
        out.push(NavState { q: q0, ..initial });
        for k in 0..n - 1 {
            let h = t[k + 1] - t[k];
            let (start, l) = midpoint_weights(t, k, m);
            let mut wm = [0.0; 3];
            let mut fm = [0.0; 3];
            for (j, lj) in l[..m].iter().enumerate() {
                for c in 0..3 {
                    wm[c] += lj * gyro[start + j][c];
                    fm[c] += lj * accel[start + j][c];
                }
            }
            let k1 = self.derivative(&y, gyro[k], accel[k]);
            let k2 = self.derivative(&add_scaled(&y, &k1, 0.5 * h), wm, fm);
            let k3 = self.derivative(&add_scaled(&y, &k2, 0.5 * h), wm, fm);
            let k4 = self.derivative(&add_scaled(&y, &k3, h), gyro[k + 1], accel[k + 1]);
            for i in 0..10 {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            let q = Quaternion::new(y[0], y[1], y[2], y[3]).normalized();
            y[..4].copy_from_slice(&[q.w, q.x, q.y, q.z]);
            out.push(NavState { q, v: [y[4], y[5], y[6]], p: [y[7], y[8], y[9]] });
        }
        Ok(out)
    }

    /// The attitude alone (body → ENU) from the angular rate, from `q0` at t[0]: the quaternion
    /// part of `integrate`, step for step the same numbers, without the specific force's rotation
    /// that the velocity needs (what an attitude iterated many times over, as free-strapdown's, costs).
    pub fn integrate_attitude(
        &self,
        t: &[f64],
        gyro: &[[f64; 3]],
        q0: Quaternion,
    ) -> Result<Vec<Quaternion>, StrapdownError> {
        let mid = self.midpoints(t, gyro)?;
        self.integrate_attitude_with(t, gyro, &mid, q0)
    }

    /// The values at each interval's midpoint (n − 1 of them) by the Lagrange interpolation RK4 uses.
    pub fn midpoints(&self, t: &[f64], x: &[[f64; 3]]) -> Result<Vec<[f64; 3]>, StrapdownError> {
        let n = t.len();
        samples::check_len("values", x.len(), n)?;
        samples::check_time(t)?;
        self.check_window()?;
        samples::check_finite("values", x.as_flattened(), 3)?;
        let m = self.window.min(n);
        Ok((0..n - 1)
            .map(|k| {
                let (start, l) = midpoint_weights(t, k, m);
                let mut out = [0.0; 3];
                for (j, lj) in l[..m].iter().enumerate() {
                    for c in 0..3 {
                        out[c] += lj * x[start + j][c];
                    }
                }
                out
            })
            .collect())
    }

    /// `integrate_attitude` with the rates at the interval midpoints given (`midpoints`, e.g. of
    /// the raw rates once, corrected as the samples are: the corrections are linear).
    pub fn integrate_attitude_with(
        &self,
        t: &[f64],
        gyro: &[[f64; 3]],
        midpoints: &[[f64; 3]],
        q0: Quaternion,
    ) -> Result<Vec<Quaternion>, StrapdownError> {
        check_rates(t, gyro, midpoints)?;
        attitude_steps(t, |k| gyro[k], |k| midpoints[k], q0)
    }

    /// `integrate_attitude_with` of the raw rates under a gyro calibration, applied at each sample
    /// and midpoint (t_k + t_k+1)/2 as the integration reaches it.
    pub fn integrate_attitude_corrected(
        &self,
        t: &[f64],
        gyro: &[[f64; 3]],
        midpoints: &[[f64; 3]],
        q0: Quaternion,
        calibration: &GyroRate,
    ) -> Result<Vec<Quaternion>, StrapdownError> {
        check_rates(t, gyro, midpoints)?;
        let (mut at_sample, mut at_mid) = (0, 0);
        attitude_steps(
            t,
            |k| calibration.apply(t[k], gyro[k], &mut at_sample),
            |k| calibration.apply(0.5 * (t[k + 1] + t[k]), midpoints[k], &mut at_mid),
            q0,
        )
    }
}

fn check_rates(t: &[f64], gyro: &[[f64; 3]], midpoints: &[[f64; 3]]) -> Result<(), StrapdownError> {
    let n = t.len();
    samples::check_len("gyro", gyro.len(), n)?;
    samples::check_len("midpoints", midpoints.len(), n.saturating_sub(1))?;
    samples::check_time(t)?;
    samples::check_finite("angular rate", gyro.as_flattened(), 3)?;
    samples::check_finite("midpoint angular rate", midpoints.as_flattened(), 3)?;
    Ok(())
}

/// The RK4 attitude steps from `q0` at t[0], with the rate at sample k and at the midpoint of
/// interval k (k to k + 1) from the two closures, asked in increasing k.
fn attitude_steps(
    t: &[f64],
    mut rate: impl FnMut(usize) -> [f64; 3],
    mut midpoint: impl FnMut(usize) -> [f64; 3],
    q0: Quaternion,
) -> Result<Vec<Quaternion>, StrapdownError> {
    let n = t.len();
    let step = |y: [f64; 4], k: [f64; 4], h: f64| std::array::from_fn::<f64, 4, _>(|i| y[i] + h * k[i]);
    let q0 = unit_start(q0)?;
    let mut y = [q0.w, q0.x, q0.y, q0.z];
    let mut out = Vec::with_capacity(n);
    out.push(q0);
    let mut w_now = rate(0);
    for k in 0..n - 1 {
        let h = t[k + 1] - t[k];
        let (wm, w_next) = (midpoint(k), rate(k + 1));
        let k1 = quaternion_rate(y, w_now);
        let k2 = quaternion_rate(step(y, k1, 0.5 * h), wm);
        let k3 = quaternion_rate(step(y, k2, 0.5 * h), wm);
        let k4 = quaternion_rate(step(y, k3, h), w_next);
        for i in 0..4 {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let q = Quaternion::new(y[0], y[1], y[2], y[3]).normalized();
        y = [q.w, q.x, q.y, q.z];
        out.push(q);
        w_now = w_next;
    }
    Ok(out)
}

/// q̇ = ½ q ⊗ (0, ω) (q as w, x, y, z).
fn quaternion_rate(q: [f64; 4], w: [f64; 3]) -> [f64; 4] {
    let dq = Quaternion::new(q[0], q[1], q[2], q[3]) * Quaternion::new(0.0, w[0], w[1], w[2]);
    [0.5 * dq.w, 0.5 * dq.x, 0.5 * dq.y, 0.5 * dq.z]
}

/// The start quaternion normalized, or the error for a zero (or non-finite) one.
fn unit_start(q: Quaternion) -> Result<Quaternion, StrapdownError> {
    let n = q.norm();
    if !n.is_finite() || n == 0.0 {
        return Err(StrapdownError::ZeroQuaternion);
    }
    Ok(q.normalized())
}

/// Lagrange weights at the midpoint of interval k through the m samples around it (shifted inside
/// the record at its ends): (first sample, weights; the first m are used).
fn midpoint_weights(t: &[f64], k: usize, m: usize) -> (usize, [f64; 8]) {
    let n = t.len();
    let tm = t[k] + 0.5 * (t[k + 1] - t[k]);
    let start = (k + 1).saturating_sub(m / 2).min(n - m);
    let nodes = &t[start..start + m];
    let mut out = [0.0; 8];
    for (j, &tj) in nodes.iter().enumerate() {
        let mut l = 1.0;
        for (i, &ti) in nodes.iter().enumerate() {
            if i != j {
                l *= (tm - ti) / (tj - ti);
            }
        }
        out[j] = l;
    }
    (start, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn level_board_at_rest_stays_at_rest() {
        let n = 1000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let out = Strapdown::default()
            .integrate(
                &t,
                &vec![[0.0; 3]; n],
                &vec![[0.0, 0.0, STANDARD_GRAVITY]; n],
                NavState { q: Quaternion::IDENTITY, v: [0.0; 3], p: [1.0, 2.0, 3.0] },
            )
            .unwrap();
        let last = out[n - 1];
        // the interpolation weights sum to 1 only to rounding: far below a nanometre
        for (got, want) in last.p.iter().zip([1.0, 2.0, 3.0]) {
            assert!((got - want).abs() < 1e-12, "{:?}", last.p);
        }
        assert!(last.v.iter().all(|v| v.abs() < 1e-13), "{:?}", last.v);
    }

    /// Body x along the velocity of a circle of radius r at angular speed ω, y left (to the centre),
    /// z up: gyro (0, 0, ω), specific force (0, ω²r, g).
    #[test]
    fn circle_is_reproduced_to_micrometres() {
        let (r, w, rate, secs) = (5.0, 0.4, 100.0, 60.0);
        let n = (secs * rate) as usize + 1;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
        let gyro = vec![[0.0, 0.0, w]; n];
        let acc = vec![[0.0, w * w * r, STANDARD_GRAVITY]; n];
        let q0 = Quaternion::from_rotation_vector([0.0, 0.0, FRAC_PI_2]);
        let out = Strapdown::default()
            .integrate(&t, &gyro, &acc, NavState { q: q0, v: [0.0, r * w, 0.0], p: [r, 0.0, 0.0] })
            .unwrap();
        let mut worst: f64 = 0.0;
        for (i, s) in out.iter().enumerate() {
            let th = w * t[i];
            let e = [s.p[0] - r * th.cos(), s.p[1] - r * th.sin(), s.p[2]];
            worst = worst.max((e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt());
        }
        assert!(worst < 1e-6, "worst position error {worst} m");
        let yaw = Quaternion::from_rotation_vector([0.0, 0.0, FRAC_PI_2 + w * secs]);
        let e = out[n - 1].q.angle_to(yaw);
        assert!(e < 1e-9, "attitude error {e} rad");
    }

    /// A rate gyro is integrated once: 90 °/s for 1 s is a quarter turn, not more.
    #[test]
    fn constant_rate_gives_linear_angle() {
        let n = 101;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let out = Strapdown::default()
            .integrate(
                &t,
                &vec![[FRAC_PI_2, 0.0, 0.0]; n],
                &vec![[0.0; 3]; n],
                NavState { q: Quaternion::IDENTITY, v: [0.0; 3], p: [0.0; 3] },
            )
            .unwrap();
        let want = Quaternion::from_rotation_vector([FRAC_PI_2, 0.0, 0.0]);
        let e = out[n - 1].q.angle_to(want);
        assert!(e < 1e-9, "attitude error {e} rad");
        // free fall with zero specific force: p_z = -g t²/2
        assert!((out[n - 1].p[2] + 0.5 * STANDARD_GRAVITY).abs() < 1e-12);
    }

    /// The attitude-only pass gives the full integrator's quaternions, bit for bit.
    #[test]
    fn attitude_alone_equals_the_full_integration() {
        let n = 3000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01 + 0.002 * ((i * 7) % 5) as f64).collect();
        let gyro: Vec<[f64; 3]> =
            t.iter().map(|&x| [0.3 * (1.1 * x).sin(), 0.2 * (0.7 * x).cos(), 0.5 + 0.4 * (2.3 * x).sin()]).collect();
        let acc: Vec<[f64; 3]> = t.iter().map(|&x| [0.5 * x.sin(), 0.1, STANDARD_GRAVITY]).collect();
        let q0 = Quaternion::new(0.9, 0.1, -0.2, 0.3);
        let s = Strapdown::default();
        let full = s.integrate(&t, &gyro, &acc, NavState { q: q0, v: [0.0; 3], p: [0.0; 3] }).unwrap();
        let alone = s.integrate_attitude(&t, &gyro, q0).unwrap();
        assert_eq!(full.len(), alone.len());
        for (a, b) in full.iter().zip(&alone) {
            assert_eq!((a.q.w, a.q.x, a.q.y, a.q.z), (b.w, b.x, b.y, b.z));
        }
        assert!(s.integrate_attitude(&t, &gyro, Quaternion::new(0.0, 0.0, 0.0, 0.0)).is_err());
        assert!(s.integrate_attitude(&t[..10], &gyro, q0).is_err());
    }

    /// A gyro with a scale error, cross-axis terms and an offset that wanders, integrated under its
    /// own calibration: the true attitude back to second order in M (|M|² ~ 1e-6 of 0.9 rad/s over
    /// 20 s: 2e-5 rad; a wrong sign of M would leave 2·|M|·ω·t ≈ 0.04 rad), where the raw rates miss
    /// it by 0.2 rad.
    #[test]
    fn a_miscalibrated_gyro_under_its_calibration_gives_the_true_attitude() {
        let n = 2001;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let truth: Vec<[f64; 3]> =
            t.iter().map(|&x| [0.3 * (1.1 * x).sin(), 0.2 * (0.7 * x).cos(), 0.5 + 0.4 * (2.3 * x).sin()]).collect();
        let mut m = [[0.0; 3]; 3];
        m[0][0] = 0.001;
        m[2][2] = -0.001;
        m[1][0] = 0.0005;
        let (knots, offsets) =
            (vec![0.0, 8.0, 20.0], vec![[0.01, -0.02, 0.005], [0.012, -0.01, 0.0], [0.0, -0.01, 0.01]]);
        let mut hint = 0;
        let probe = GyroRate::new(knots.clone(), offsets.clone(), [[0.0; 3]; 3]).unwrap();
        // measured: (I + M)·ω + b(t)
        let raw = |k: usize, w: [f64; 3], hint: &mut usize| {
            let b = probe.offset(t[k], hint);
            std::array::from_fn::<f64, 3, _>(|i| w[i] + m[i][0] * w[0] + m[i][1] * w[1] + m[i][2] * w[2] + b[i])
        };
        let gyro: Vec<[f64; 3]> = truth.iter().enumerate().map(|(k, &w)| raw(k, w, &mut hint)).collect();
        let s = Strapdown::default();
        let q0 = Quaternion::new(0.9, 0.1, -0.2, 0.3);
        let want = s.integrate_attitude(&t, &truth, q0).unwrap();
        let mid = s.midpoints(&t, &gyro).unwrap();
        let calibration = GyroRate::new(knots, offsets, m).unwrap();
        let got = s.integrate_attitude_corrected(&t, &gyro, &mid, q0, &calibration).unwrap();
        let raw_only = s.integrate_attitude(&t, &gyro, q0).unwrap();
        let worst = |a: &[Quaternion]| a.iter().zip(&want).map(|(x, y)| x.angle_to(*y)).fold(0.0, f64::max);
        assert!(worst(&got) < 1e-4, "calibrated: {} rad", worst(&got));
        assert!(worst(&raw_only) > 0.05, "uncalibrated: {} rad", worst(&raw_only));
        // no calibration: the plain integration, bit for bit
        let none = GyroRate::new(vec![0.0], vec![[0.0; 3]], [[0.0; 3]; 3]).unwrap();
        let same = s.integrate_attitude_corrected(&t, &gyro, &mid, q0, &none).unwrap();
        assert_eq!(same, s.integrate_attitude_with(&t, &gyro, &mid, q0).unwrap());
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        let s = Strapdown::default();
        let init = NavState { q: Quaternion::IDENTITY, v: [0.0; 3], p: [0.0; 3] };
        let z = vec![[0.0; 3]; 3];
        let e = |x: SampleError| Err(StrapdownError::Samples(x));
        assert_eq!(s.integrate(&[0.0], &z[..1], &z[..1], init), e(SampleError::TooFewSamples { n: 1 }));
        assert_eq!(s.integrate(&[0.0, 1.0, 1.0], &z, &z, init), e(SampleError::TimeNotIncreasing { index: 2 }));
        assert_eq!(
            s.integrate(&[0.0, 1.0], &z, &z[..2], init),
            e(SampleError::LengthMismatch { what: "gyro", len: 3, n: 2 })
        );
        let mut g = z.clone();
        g[1][2] = f64::NAN;
        assert_eq!(
            s.integrate(&[0.0, 1.0, 2.0], &g, &z, init),
            e(SampleError::NotFinite { what: "angular rate", index: 1 })
        );
        let zero = NavState { q: Quaternion::new(0.0, 0.0, 0.0, 0.0), ..init };
        assert_eq!(s.integrate(&[0.0, 1.0, 2.0], &z, &z, zero), Err(StrapdownError::ZeroQuaternion));
        // fewer samples than the window: a lower-degree interpolation, not an out-of-bounds index
        assert!(s.integrate(&[0.0, 1.0], &z[..2], &z[..2], init).is_ok());
    }
}
