//! Thin PyO3 binding of navinterp-core. Arrays cross as NumPy arrays; every hot loop runs in the
//! core with the GIL released. Input checks that the core expresses as asserts are made here first,
//! so that bad input raises `ValueError` instead of a panic.

mod arrays;
mod attitude;
mod corrections;
mod estimate;
mod filter;
mod readers;
mod strapdown;

use navinterp_core::readers::board_log;
use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("BoardLogError", m.py().get_type::<readers::BoardLogError>())?;
    m.add("BOARD_LOG_COLUMNS", board_log::COLUMNS)?;
    m.add("ADC_MAX", board_log::ADC_MAX)?;
    m.add_function(wrap_pyfunction!(readers::parse_board_log, m)?)?;
    m.add_function(wrap_pyfunction!(corrections::ad22103_celsius, m)?)?;
    m.add_function(wrap_pyfunction!(corrections::compensate_linear, m)?)?;
    m.add_function(wrap_pyfunction!(corrections::block_average, m)?)?;
    m.add_function(wrap_pyfunction!(corrections::convert_triad, m)?)?;
    m.add_function(wrap_pyfunction!(strapdown::strapdown, m)?)?;
    m.add_function(wrap_pyfunction!(estimate::double_integration_rows, m)?)?;
    m.add_function(wrap_pyfunction!(estimate::attitude_error_columns, m)?)?;
    m.add_function(wrap_pyfunction!(strapdown::strapdown_attitude, m)?)?;
    m.add_function(wrap_pyfunction!(strapdown::midpoint_values, m)?)?;
    m.add_function(wrap_pyfunction!(strapdown::gyro_rate_corrected, m)?)?;
    m.add_function(wrap_pyfunction!(strapdown::rotate_vectors, m)?)?;
    m.add_function(wrap_pyfunction!(estimate::double_integration_path, m)?)?;
    m.add_function(wrap_pyfunction!(attitude::attitude_filter, m)?)?;
    m.add_function(wrap_pyfunction!(attitude::attitude_realtime, m)?)?;
    m.add_function(wrap_pyfunction!(attitude::magnetic_disturbance, m)?)?;
    m.add_function(wrap_pyfunction!(attitude::rest_at_start, m)?)?;
    m.add_function(wrap_pyfunction!(attitude::still_offsets, m)?)?;
    m.add_function(wrap_pyfunction!(attitude::static_offset, m)?)?;
    m.add_function(wrap_pyfunction!(attitude::still_masks, m)?)?;
    m.add_function(wrap_pyfunction!(attitude::attitude_smoother, m)?)?;
    m.add_function(wrap_pyfunction!(filter::navigation_filter, m)?)?;
    Ok(())
}
