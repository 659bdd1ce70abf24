//! Engine integration tests: one binary, one module per topic.

mod common;
mod single_contact;
mod two_grain;
