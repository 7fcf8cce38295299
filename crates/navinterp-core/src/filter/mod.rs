//! The navigation filter: an error-state Kalman filter run forward over the IMU samples with
//! sensor-error states, and a fixed-interval smoother run backward (the Rauch–Tung–Striebel
//! estimate, in the modified Bryson–Frazier form), so that every aiding
//! measurement (position and velocity fixes, zero velocity at rest or in a stance, the
//! non-holonomic constraint of a wheeled vehicle) informs the whole path and the calibration.
//!
//! Frames: body = the IMU's axes; navigation = a local-level ENU frame (x east, y north, z up, m)
//! fixed to the Earth at the origin of the fixes (Earth rate and normal gravity by latitude where the
//! latitude is known; no transport rate: paths of kilometres, not continents).
//!
//! Modules, in the order data flows through them:
//! - [`mechanization`]: the nominal strapdown state advanced sample by sample from increments
//!   (coning and sculling corrected);
//! - [`calibration`]: the optional sensor-error states (scale factors, temperature coefficients of
//!   the biases) and the corrections they make to the samples;
//! - [`error_model`]: the 15 error states (position, velocity, attitude, accelerometer and gyro
//!   bias) and the optional blocks, their transition over an epoch and the process noise;
//! - [`aiding`]: the measurements and their Jacobians;
//! - [`smoother`]: the forward filter, the backward smoother and the per-sample output
//!   ([`linalg`]: the dense algebra of its backward pass; [`buffers`]: its large buffers).

pub mod aiding;
pub mod buffers;
pub mod calibration;
pub mod error_model;
pub mod linalg;
pub mod mechanization;
pub mod smoother;
