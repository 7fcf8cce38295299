//! Sensor corrections of the thesis's chapter 4: temperature and block averaging.

pub mod block_average;
pub mod counts;
pub mod temperature;
