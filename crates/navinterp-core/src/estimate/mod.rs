//! Estimation: the heavy loops of the interpolation methods (design rows at the fixes, the path at
//! every sample). The small least-squares solves run in the Python package on these rows.

pub mod attitude_errors;
pub mod double_integration;
