//! Unit tests of the helpers the examples share (`examples/common/mod.rs`:
//! progress timing, durations, singular values), compiled here because
//! the examples themselves are built as programs for the other tests.

#[path = "../examples/common/mod.rs"]
mod common;
