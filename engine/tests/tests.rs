//! Engine integration tests: one binary, one module per topic.

mod cluster;
mod common;
mod golden;
mod scenes;
mod single_contact;
mod two_grain;
mod analysis;
