//! The Koyna dam under sinusoidal base shaking (the seed paper's §5.1), the
//! Niwa & Clough shaking-table test: 0.1 g horizontal, period 0.3 s (near
//! the dam's first mode), 10 s, dam and foundation.
//!
//! Run: `cargo run --release --example niwa_sinusoidal` (`--help`).

#[path = "common/mod.rs"]
mod common;

#[path = "common/dam.rs"]
mod dam;

fn main() {
    common::exit_on_error(dam::config(dam::Study::Niwa).and_then(|c| c.map_or(Ok(()), dam::run)));
}
