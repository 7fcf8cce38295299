//! Attitude estimation for a free-moving board: the recursive per-sample filter that fuses rate
//! gyros (integrated once), gravity (accelerometer) and the magnetic field (magnetometer) into the
//! attitude **body → ENU** and estimates the gyro offsets; the offline magnetic-disturbance
//! detection over whole arrays. Tilt from gravity and TRIAD are vectorised in the Python package
//! (`navinterp.attitude`).

pub mod disturbance;
pub mod filter;
mod quat_ops;
pub mod realtime;
pub mod rest;
pub mod smoother;

/// Test helper shared by the filter's and smoother's tests: the angle (degrees) between the
/// vertical axes of two attitudes (body → ENU), i.e. the tilt error.
#[cfg(test)]
pub(crate) fn tilt_deg(a: crate::nav::quaternion::Quaternion, b: crate::nav::quaternion::Quaternion) -> f64 {
    let ua = a.conj().rotate([0.0, 0.0, 1.0]);
    let ub = b.conj().rotate([0.0, 0.0, 1.0]);
    let c = (ua[0] * ub[0] + ua[1] * ub[1] + ua[2] * ub[2]).clamp(-1.0, 1.0);
    c.acos().to_degrees()
}
