//! Attitude estimation for a free-moving board: the recursive per-sample filter that fuses rate
//! gyros (integrated once), gravity (accelerometer) and the magnetic field (magnetometer) into the
//! attitude **body → ENU** and estimates the gyro offsets. Non-recursive steps (tilt from gravity,
//! TRIAD, disturbance detection) are vectorised in the Python package (`navinterp.attitude`).

pub mod filter;
pub mod smoother;
