//! Sensor corrections: the thesis's chapter 4 (temperature, block averaging, counts to SI) and a
//! rate gyro's calibration (offset, scale, cross-axis terms).

pub mod block_average;
pub mod counts;
pub mod gyro_rate;
pub mod temperature;
