//! navinterp-core: the pure-Rust core of navinterp.
//!
//! Data flows one way through the modules: [`readers`] turn files into raw arrays,
//! [`corrections`] turn raw counts into corrected SI values. Nothing here knows about Python.

pub mod attitude;
pub mod corrections;
pub mod estimate;
pub mod filter;
pub mod nav;
pub mod readers;
pub mod samples;
