//! The Koyna dam under sinusoidal base shaking (the seed paper's §5.1), the
//! Niwa & Clough shaking-table test: 0.1 g horizontal, period 0.3 s (near
//! the dam's first mode), 10 s, dam and foundation.
//!
//! Run: `cargo run --release --example niwa_sinusoidal` (`--help`).

#[path = "common/mod.rs"]
mod common;

#[path = "common/dam.rs"]
mod dam;

#[path = "common/dam_report.rs"]
mod dam_report;

#[path = "common/run_folder.rs"]
mod run_folder;

fn main() {
    common::main_with(|cli: dam::NiwaCli| dam::run(cli.config()?));
}
