//! Comma-separated tables.

use crate::error::{io_error, Error, Result};
use std::io::Write;
use std::path::Path;

/// Writes a CSV file with a header row and one row per entry of `rows`;
/// every row must have as many values as the header has names. Values are
/// written with full precision (`{:e}` round-trips an f64).
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> Result<()> {
    let file = std::fs::File::create(path).map_err(|e| io_error(path, e))?;
    let mut w = std::io::BufWriter::new(file);
    let io = |e: std::io::Error| io_error(path, e);
    writeln!(w, "{}", header.join(",")).map_err(io)?;
    for (k, row) in rows.iter().enumerate() {
        if row.len() != header.len() {
            return Err(Error::Io {
                path: path.display().to_string(),
                message: format!(
                    "row {k} has {} values for {} columns",
                    row.len(),
                    header.len()
                ),
            });
        }
        let line: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
        writeln!(w, "{}", line.join(",")).map_err(io)?;
    }
    w.flush().map_err(io)
}
