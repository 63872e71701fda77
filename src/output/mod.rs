//! Writing results: CSV tables, VTK files for ParaView, PNG and SVG charts
//! and field maps, and sheets of several pictures.
//!
//! Charts draw their text with the DejaVu Sans font compiled into the
//! library, so they look the same on every machine and need no system font.
//! Charts and field maps need the `plotting` feature (on by default).

#[cfg(feature = "plotting")]
mod chart;
mod csv;
#[cfg(feature = "plotting")]
mod field_map;
#[cfg(feature = "plotting")]
mod image_sheet;
mod vtk;

#[cfg(feature = "plotting")]
pub use chart::{Axis, LineChart, Series};
pub use csv::write_csv;
#[cfg(feature = "plotting")]
pub use field_map::{ColourScale, FieldMap};
#[cfg(feature = "plotting")]
pub use image_sheet::{ImageSheet, SheetPanel, MAX_SHEET_SIDE_PX};
pub use vtk::{write_vtu, PointField, PvdSeries};

use crate::error::{io_error, Result};
use std::path::Path;

/// Creates `dir` and its parents if they do not exist.
pub fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))
}

/// Writes `value` as pretty-printed JSON to `path`.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| io_error(path, e))?;
    std::fs::write(path, text + "\n").map_err(|e| io_error(path, e))
}
