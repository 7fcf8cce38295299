//! Strapdown mechanization in a local-level ENU frame from the samples of a rate gyro (rad/s) and
//! an accelerometer (specific force, m/s²), body frame.
//!
//! Per sample interval the increments are the trapezoid of the two samples, dθ = ½(ω₀+ω₁)·dt and
//! dv = ½(f₀+f₁)·dt (biases removed), corrected with the two-sample coning term (1/12)·dθ₋ × dθ
//! and the rotation and sculling terms ½·dθ × dv + (1/12)·(dθ₋ × dv + dv₋ × dθ) (Savage,
//! *Strapdown Analytics*, ch. 7), so that attitude and velocity stay exact to second order under
//! vibration (a car's engine, a foot's heel strike). The attitude then turns by the corrected dθ in
//! the body frame and by −ω_ie·dt in the navigation frame (the Earth's rotation); the velocity
//! gains (I − ½[ω_ie×]·dt)·R·dv plus (g − 2 ω_ie × v)·dt; the position the trapezoid of the velocities.

use crate::nav::quaternion::Quaternion;

/// The Earth's rotation rate (rad/s, WGS-84).
pub const EARTH_RATE: f64 = 7.292_115e-5;

/// Normal gravity (m/s²) at geodetic latitude `lat` (rad) and ellipsoidal height `h` (m):
/// Somigliana's formula on WGS-84 with the free-air gradient −3.086·10⁻⁶ s⁻².
pub fn normal_gravity(lat: f64, h: f64) -> f64 {
    let s2 = lat.sin().powi(2);
    9.780_325_335_9 * (1.0 + 0.001_931_852_652_41 * s2) / (1.0 - 0.006_694_379_990_13 * s2).sqrt() - 3.086e-6 * h
}

/// The Earth's rotation in ENU at latitude `lat` (rad): Ω·(0, cos φ, sin φ).
pub fn earth_rate_enu(lat: f64) -> [f64; 3] {
    [0.0, EARTH_RATE * lat.cos(), EARTH_RATE * lat.sin()]
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

pub(crate) fn mat_vec(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

/// The nominal state: attitude body → ENU, velocity (m/s, ENU), position (m, ENU), the bias
/// estimates removed from the samples (accelerometer m/s², gyro rad/s, body frame), and the last
/// interval's increments for the coning and sculling terms. `Copy`, so that the smoother's output
/// pass can restart the integration from any epoch and reproduce the forward pass bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalState {
    pub q: Quaternion,
    pub v: [f64; 3],
    pub p: [f64; 3],
    pub accel_bias: [f64; 3],
    pub gyro_bias: [f64; 3],
    prev_dtheta: [f64; 3],
    prev_dv: [f64; 3],
}

impl NominalState {
    pub fn new(q: Quaternion, v: [f64; 3], p: [f64; 3], accel_bias: [f64; 3], gyro_bias: [f64; 3]) -> Self {
        NominalState { q: q.normalized(), v, p, accel_bias, gyro_bias, prev_dtheta: [0.0; 3], prev_dv: [0.0; 3] }
    }
}

/// What the error model needs of one interval: its length, the attitude at its start and the
/// specific force in ENU over it.
#[derive(Debug, Clone, Copy)]
pub struct Interval {
    pub dt: f64,
    pub rotation: [[f64; 3]; 3],
    pub specific_force_n: [f64; 3],
}

/// Gravity and Earth rate in ENU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mechanization {
    pub gravity_n: [f64; 3],
    pub earth_rate_n: [f64; 3],
}

impl Default for Mechanization {
    /// Standard gravity, no Earth rate (a local frame of unknown latitude).
    fn default() -> Self {
        Mechanization { gravity_n: [0.0, 0.0, -crate::nav::strapdown::STANDARD_GRAVITY], earth_rate_n: [0.0; 3] }
    }
}

impl Mechanization {
    /// Advance `s` over one interval of `dt` s from the samples at its start (`w0`, `f0`) and end
    /// (`w1`, `f1`), as measured (the state's bias estimates are removed here).
    #[inline(always)] // once per sample, from each instance of the pass: keep it fused with the transition
    pub fn step(
        &self,
        s: &mut NominalState,
        w0: [f64; 3],
        w1: [f64; 3],
        f0: [f64; 3],
        f1: [f64; 3],
        dt: f64,
    ) -> Interval {
        let mut dth = [0.0; 3];
        let mut dv = [0.0; 3];
        for i in 0..3 {
            dth[i] = 0.5 * (w0[i] + w1[i] - 2.0 * s.gyro_bias[i]) * dt;
            dv[i] = 0.5 * (f0[i] + f1[i] - 2.0 * s.accel_bias[i]) * dt;
        }
        let coning = cross(s.prev_dtheta, dth);
        let rot = cross(dth, dv);
        let scul = cross(s.prev_dtheta, dv);
        let scul2 = cross(s.prev_dv, dth);
        let mut dth_c = [0.0; 3];
        let mut dv_c = [0.0; 3];
        for i in 0..3 {
            dth_c[i] = dth[i] + coning[i] / 12.0;
            dv_c[i] = dv[i] + 0.5 * rot[i] + (scul[i] + scul2[i]) / 12.0;
        }
        let r = s.q.to_matrix();
        let w_ie = self.earth_rate_n;
        // the navigation frame turns by ζ = ω_ie·dt meanwhile: Δv_n = (I − ½[ζ×])·R̂·Δv_b
        let mut dv_n = mat_vec(&r, dv_c);
        let turn = cross(w_ie, dv_n);
        for i in 0..3 {
            dv_n[i] -= 0.5 * turn[i] * dt;
        }
        let cor = cross(w_ie, s.v);
        let v0 = s.v;
        for i in 0..3 {
            s.v[i] += dv_n[i] + (self.gravity_n[i] - 2.0 * cor[i]) * dt;
            s.p[i] += 0.5 * (v0[i] + s.v[i]) * dt;
        }
        let body = s.q * Quaternion::from_rotation_vector(dth_c);
        s.q = if w_ie == [0.0; 3] {
            body.normalized()
        } else {
            (Quaternion::from_rotation_vector([-w_ie[0] * dt, -w_ie[1] * dt, -w_ie[2] * dt]) * body).normalized()
        };
        s.prev_dtheta = dth;
        s.prev_dv = dv;
        Interval { dt, rotation: r, specific_force_n: [dv_n[0] / dt, dv_n[1] / dt, dv_n[2] / dt] }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_gravity_at_equator_pole_and_height() {
        assert!((normal_gravity(0.0, 0.0) - 9.780_325_3).abs() < 1e-6);
        assert!((normal_gravity(std::f64::consts::FRAC_PI_2, 0.0) - 9.832_184_9).abs() < 1e-5);
        assert!((normal_gravity(0.7, 0.0) - normal_gravity(0.7, 1000.0) - 3.086e-3).abs() < 1e-9);
    }

    #[test]
    fn level_board_at_rest_stays_put() {
        let m = Mechanization::default();
        let mut s = NominalState::new(Quaternion::IDENTITY, [0.0; 3], [1.0, 2.0, 3.0], [0.0; 3], [0.0; 3]);
        let f = [0.0, 0.0, crate::nav::strapdown::STANDARD_GRAVITY];
        for _ in 0..1000 {
            m.step(&mut s, [0.0; 3], [0.0; 3], f, f, 0.01);
        }
        assert!(s.v.iter().all(|v| v.abs() < 1e-12) && (s.p[2] - 3.0).abs() < 1e-10);
    }

    #[test]
    fn constant_turn_with_centripetal_force_keeps_a_circle() {
        // body x forward, turning about z at w; a centripetal specific force w·u toward the centre
        // (body +y) keeps a circle of radius u/w; after a full turn the board is back at the start.
        let (u, w) = (2.0, 0.5);
        let steps = 2500;
        let dt = 2.0 * std::f64::consts::PI / w / steps as f64;
        let m = Mechanization::default();
        let mut s = NominalState::new(Quaternion::IDENTITY, [u, 0.0, 0.0], [0.0; 3], [0.0; 3], [0.0; 3]);
        let f = [0.0, w * u, crate::nav::strapdown::STANDARD_GRAVITY];
        for _ in 0..steps {
            m.step(&mut s, [0.0, 0.0, w], [0.0, 0.0, w], f, f, dt);
        }
        let err = (s.p[0].powi(2) + s.p[1].powi(2)).sqrt();
        assert!(err < 1e-3, "closure error {err} m after a {} m circle", 2.0 * std::f64::consts::PI * u / w);
        assert!((s.v[0] - u).abs() < 1e-4 && s.v[1].abs() < 1e-4);
    }

    #[test]
    fn earth_rate_is_what_a_gyro_at_rest_sees() {
        // a board at rest on the rotating Earth, level and facing north, senses Ω·(0, cos φ, sin φ)
        // in its ENU-aligned body axes; the mechanization then holds it still.
        let lat: f64 = 0.7;
        let m = Mechanization { gravity_n: [0.0, 0.0, -9.8], earth_rate_n: earth_rate_enu(lat) };
        let mut s = NominalState::new(Quaternion::IDENTITY, [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        let w = earth_rate_enu(lat);
        let f = [0.0, 0.0, 9.8];
        for _ in 0..36000 {
            m.step(&mut s, w, w, f, f, 0.01);
        }
        assert!(s.q.angle_to(Quaternion::IDENTITY) < 1e-9, "{:?}", s.q);
        assert!(s.v.iter().all(|v| v.abs() < 1e-9));
    }
}
