//! Engine integration tests: one binary, one module per topic.

mod cluster;
mod common;
mod golden;
mod scenes;
mod properties;
mod single_contact;
mod stability;
mod two_grain;
mod analysis;
mod bad_input;
mod fast_mode;
mod large_grain;
