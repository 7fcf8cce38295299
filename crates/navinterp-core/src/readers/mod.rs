//! File formats whose parsing is hot enough to live in Rust.

pub mod board_log;
