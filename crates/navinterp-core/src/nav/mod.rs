//! Navigation maths: quaternions (attitude, body → navigation frame) and the strapdown integrator
//! that turns body-frame angular rate and specific force into attitude, velocity and position.
//!
//! Frames: the body frame is the sensor board's (x, y, z of its axes); the navigation frame is a
//! local ENU frame (x east, y north, z up), flat and non-rotating (Earth rotation, 7.3e-5 rad/s, and
//! curvature are neglected: indoor paths of minutes and hundreds of metres).

pub mod quaternion;
pub mod rotation;
pub mod strapdown;
