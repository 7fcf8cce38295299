//! Aiding measurements: what is known of the state at an instant, as rows h·δx = ν of the error
//! state with their variances.
//!
//! - a position fix (m, ENU; any axis may be unknown) of an antenna at `lever_arm` (m, body) from
//!   the IMU, at a time `dt` (s) from the sample it is applied at: p + v·dt + R̂·l;
//! - a velocity fix (m/s, ENU);
//! - zero velocity (a stance or a rest) and, at rest, zero angular rate (the gyro then reads its bias);
//! - the magnetometer's heading (the horizontal direction of the field in ENU);
//! - the non-holonomic constraint of a wheeled vehicle: no velocity across or normal to the
//!   vehicle's forward axis, the vehicle's axes given in the body frame;
//! - a speed along a body-frame axis (a walker's speed from the steps, along the walker's forward
//!   axis in the body frame).

use super::error_model::{matrix3, skew, Vector, ATT, GYRO_BIAS, POS, VEL};
use super::mechanization::{mat_vec, NominalState};

/// One scalar measurement row: h·δx = `residual` (measured − predicted) with noise `variance`.
#[derive(Debug, Clone, Copy)]
pub struct Row<const S: usize = 15> {
    pub h: Vector<S>,
    pub residual: f64,
    pub variance: f64,
}

/// A position fix: time (s, the fixes' clock), position (m, ENU; NaN = that axis unknown) and
/// its standard deviation per axis (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionFix {
    pub t: f64,
    pub position: [f64; 3],
    pub sigma: [f64; 3],
}

/// A velocity fix (m/s, ENU; NaN = unknown axis) with its standard deviation per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityFix {
    pub t: f64,
    pub velocity: [f64; 3],
    pub sigma: [f64; 3],
}

/// Rows of a position fix applied `dt` s after the sample of state `s`.
pub fn position_rows<const S: usize>(
    s: &NominalState,
    fix: &PositionFix,
    dt: f64,
    lever_arm: [f64; 3],
    out: &mut Vec<Row<S>>,
) {
    let r = s.q.to_matrix();
    let arm_n = mat_vec(&r, lever_arm);
    // R_true·l = exp([φ×])·R̂·l ≈ R̂·l − [R̂l×]·φ
    let arm_jac = -skew(arm_n);
    for axis in 0..3 {
        if !fix.position[axis].is_finite() {
            continue;
        }
        let mut h = Vector::<S>::zeros();
        h[POS + axis] = 1.0;
        h[VEL + axis] = dt;
        for j in 0..3 {
            h[ATT + j] = arm_jac[(axis, j)];
        }
        let predicted = s.p[axis] + s.v[axis] * dt + arm_n[axis];
        out.push(Row { h, residual: fix.position[axis] - predicted, variance: fix.sigma[axis].powi(2) });
    }
}

/// The antenna's velocity (m/s, ENU): v + R̂·(ω × l), `omega` the body rate (rad/s, bias removed),
/// `lever_arm` the antenna from the IMU (m, body). A fix taken δτ s later than the filter believes
/// (the clock offset's error) sees the antenna −δτ·this further back: its rows' column of the clock
/// offset's state is −this.
pub fn antenna_velocity(s: &NominalState, omega: [f64; 3], lever_arm: [f64; 3]) -> [f64; 3] {
    let w = omega;
    let l = lever_arm;
    let cross = [w[1] * l[2] - w[2] * l[1], w[2] * l[0] - w[0] * l[2], w[0] * l[1] - w[1] * l[0]];
    let r = mat_vec(&s.q.to_matrix(), cross);
    std::array::from_fn(|i| s.v[i] + r[i])
}

/// Rows of a velocity fix.
pub fn velocity_rows<const S: usize>(s: &NominalState, fix: &VelocityFix, out: &mut Vec<Row<S>>) {
    for axis in 0..3 {
        if !fix.velocity[axis].is_finite() {
            continue;
        }
        let mut h = Vector::<S>::zeros();
        h[VEL + axis] = 1.0;
        out.push(Row { h, residual: fix.velocity[axis] - s.v[axis], variance: fix.sigma[axis].powi(2) });
    }
}

/// Zero velocity: v = 0 with standard deviation `sigma` (m/s).
pub fn zero_velocity_rows<const S: usize>(s: &NominalState, sigma: f64, out: &mut Vec<Row<S>>) {
    for axis in 0..3 {
        let mut h = Vector::<S>::zeros();
        h[VEL + axis] = 1.0;
        out.push(Row { h, residual: -s.v[axis], variance: sigma * sigma });
    }
}

/// Zero angular rate at rest: the gyro sample `w` (rad/s, body; scale, temperature and misalignment
/// removed where those states run) is its bias (plus the Earth's rotation `earth_rate_body`), to `sigma`
/// rad/s. `calibration`: the optional gyro blocks as (first column, d), d the sensitivity of the
/// corrected rate to the block at this sample ([`super::calibration`]); the row's h there is −d.
pub fn zero_rate_rows<const S: usize>(
    s: &NominalState,
    w: [f64; 3],
    earth_rate_body: [f64; 3],
    sigma: f64,
    calibration: &[(usize, [f64; 3])],
    out: &mut Vec<Row<S>>,
) {
    for axis in 0..3 {
        let mut h = Vector::<S>::zeros();
        h[GYRO_BIAS + axis] = 1.0;
        for (column, d) in calibration {
            h[column + axis] = -d[axis];
        }
        let measured = w[axis] - earth_rate_body[axis];
        out.push(Row { h, residual: measured - s.gyro_bias[axis], variance: sigma * sigma });
    }
}

/// The magnetometer's heading: the horizontal direction of the field `m` (body, any unit) rotated
/// into ENU must be `reference` (rad, ENU angle from east of magnetic north's horizontal direction:
/// π/2 − declination), to `sigma` rad. ψ = atan2(m_n,y, m_n,x) with m_n = R̂·m; with
/// R_true = exp([φ×])·R̂, ∂ψ/∂φ = (−m_x·m_z, −m_y·m_z, m_x² + m_y²)/(m_x² + m_y²) in ENU.
pub fn magnetic_heading_rows<const S: usize>(
    s: &NominalState,
    m: [f64; 3],
    reference: f64,
    sigma: f64,
    out: &mut Vec<Row<S>>,
) {
    let mn = mat_vec(&s.q.to_matrix(), m);
    let h2 = mn[0] * mn[0] + mn[1] * mn[1];
    if h2.is_nan() || h2 <= 0.0 {
        return;
    }
    let psi = mn[1].atan2(mn[0]);
    let mut d = reference - psi;
    d -= (d / std::f64::consts::TAU).round() * std::f64::consts::TAU;
    let mut h = Vector::<S>::zeros();
    h[ATT] = -mn[0] * mn[2] / h2;
    h[ATT + 1] = -mn[1] * mn[2] / h2;
    h[ATT + 2] = 1.0;
    out.push(Row { h, residual: d, variance: sigma * sigma });
}

/// The non-holonomic constraint: the velocity along the vehicle's lateral and vertical axes (rows 1
/// and 2 of `vehicle_axes`, unit vectors in the body frame) is zero, to `sigma` m/s.
pub fn nonholonomic_rows<const S: usize>(
    s: &NominalState,
    vehicle_axes: &[[f64; 3]; 3],
    sigma: f64,
    out: &mut Vec<Row<S>>,
) {
    let r = matrix3(&s.q.to_matrix());
    let v = nalgebra::Vector3::new(s.v[0], s.v[1], s.v[2]);
    let v_body = r.transpose() * v;
    // v_b,true = R_trueᵀ·v_true ≈ R̂ᵀ·(v + δv) + R̂ᵀ·[v×]·φ
    let att = r.transpose() * skew(s.v);
    for row in &vehicle_axes[1..] {
        let a = nalgebra::RowVector3::new(row[0], row[1], row[2]);
        let hv = a * r.transpose();
        let ha = a * att;
        let mut h = Vector::<S>::zeros();
        for j in 0..3 {
            h[VEL + j] = hv[j];
            h[ATT + j] = ha[j];
        }
        out.push(Row { h, residual: -(a * v_body)[0], variance: sigma * sigma });
    }
}

/// A speed along a body-frame axis: the velocity along `forward` (a unit vector in the body frame)
/// is `speed` (m/s), to `sigma` m/s. Same Jacobian as a non-holonomic row, with a measured value.
pub fn body_speed_rows<const S: usize>(
    s: &NominalState,
    forward: [f64; 3],
    speed: f64,
    sigma: f64,
    out: &mut Vec<Row<S>>,
) {
    let r = matrix3(&s.q.to_matrix());
    let v = nalgebra::Vector3::new(s.v[0], s.v[1], s.v[2]);
    let a = nalgebra::RowVector3::new(forward[0], forward[1], forward[2]);
    // v_b,true ≈ R̂ᵀ·(v + δv) + R̂ᵀ·[v×]·φ, as for the non-holonomic rows
    let hv = a * r.transpose();
    let ha = a * r.transpose() * skew(s.v);
    let mut h = Vector::<S>::zeros();
    for j in 0..3 {
        h[VEL + j] = hv[j];
        h[ATT + j] = ha[j];
    }
    out.push(Row { h, residual: speed - (a * r.transpose() * v)[0], variance: sigma * sigma });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nav::quaternion::Quaternion;

    fn perturbed(s: &NominalState, dx: &Vector) -> NominalState {
        let mut t = *s;
        for i in 0..3 {
            t.p[i] += dx[POS + i];
            t.v[i] += dx[VEL + i];
            t.gyro_bias[i] += dx[GYRO_BIAS + i];
        }
        t.q = Quaternion::from_rotation_vector([dx[ATT], dx[ATT + 1], dx[ATT + 2]]) * t.q;
        t
    }

    /// Each row's h is the derivative of its prediction: predicted(s ⊕ δx) − predicted(s) ≈ h·δx.
    #[test]
    fn jacobians_match_finite_differences() {
        let q = Quaternion::from_rotation_vector([0.3, -0.2, 1.1]);
        let s = NominalState::new(q, [3.0, -1.0, 0.5], [10.0, 20.0, 1.0], [0.0; 3], [0.01, -0.02, 0.003]);
        let fix = PositionFix { t: 0.0, position: [0.0; 3], sigma: [1.0; 3] };
        let axes = [[0.0, 0.6, 0.8], [1.0, 0.0, 0.0], [0.0, 0.8, -0.6]];
        let eps = 1e-6;
        for k in 0..15 {
            let mut dx = Vector::zeros();
            dx[k] = eps;
            let t = perturbed(&s, &dx);
            let (mut a, mut b): (Vec<Row>, Vec<Row>) = (Vec::new(), Vec::new());
            position_rows(&s, &fix, 0.004, [0.2, -0.1, 0.5], &mut a);
            position_rows(&t, &fix, 0.004, [0.2, -0.1, 0.5], &mut b);
            nonholonomic_rows(&s, &axes, 0.1, &mut a);
            nonholonomic_rows(&t, &axes, 0.1, &mut b);
            zero_rate_rows(&s, [0.0; 3], [0.0; 3], 0.1, &[], &mut a);
            zero_rate_rows(&t, [0.0; 3], [0.0; 3], 0.1, &[], &mut b);
            magnetic_heading_rows(&s, [20.0, -5.0, -40.0], 1.0, 0.1, &mut a);
            magnetic_heading_rows(&t, [20.0, -5.0, -40.0], 1.0, 0.1, &mut b);
            body_speed_rows(&s, axes[0], 1.3, 0.2, &mut a);
            body_speed_rows(&t, axes[0], 1.3, 0.2, &mut b);
            for (ra, rb) in a.iter().zip(&b) {
                // residual = measured − predicted, so its change is −h·δx
                let numeric = -(rb.residual - ra.residual) / eps;
                assert!((numeric - ra.h[k]).abs() < 1e-5, "state {k}: numeric {numeric} vs h {}", ra.h[k]);
            }
        }
    }

    /// The antenna's velocity is the derivative of its position p + R̂·l along the motion: the state
    /// moved ε s on (p + v·ε, the attitude turned by R̂·ω·ε) moves the antenna by ε times it.
    #[test]
    fn antenna_velocity_is_the_derivative_of_the_antenna_position() {
        let q = Quaternion::from_rotation_vector([0.3, -0.2, 1.1]);
        let s = NominalState::new(q, [3.0, -1.0, 0.5], [10.0, 20.0, 1.0], [0.0; 3], [0.0; 3]);
        let (omega, arm) = ([0.2, -0.1, 0.6], [1.2, -0.4, 0.8]);
        let eps = 1e-6;
        let mut later = s;
        let wn = mat_vec(&q.to_matrix(), omega);
        later.q = Quaternion::from_rotation_vector(wn.map(|x| x * eps)) * q;
        later.p = std::array::from_fn(|i| s.p[i] + s.v[i] * eps);
        let antenna = |x: &NominalState| {
            let a = mat_vec(&x.q.to_matrix(), arm);
            [x.p[0] + a[0], x.p[1] + a[1], x.p[2] + a[2]]
        };
        let (a0, a1) = (antenna(&s), antenna(&later));
        let v = antenna_velocity(&s, omega, arm);
        for i in 0..3 {
            let numeric = (a1[i] - a0[i]) / eps;
            assert!((numeric - v[i]).abs() < 1e-5, "axis {i}: numeric {numeric} vs {}", v[i]);
        }
        // the rotation's part is |ω × l| ≈ 0.8 m/s here: not negligible against v
        assert!((v[0] - s.v[0]).abs() + (v[1] - s.v[1]).abs() > 0.3);
    }
}
