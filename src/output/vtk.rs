//! VTK XML unstructured grids (`.vtu`) of particles, and `.pvd` series,
//! readable by ParaView.

use crate::error::{io_error, Error, Result};
use glam::DVec2;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One field attached to the particles of a `.vtu` file.
#[derive(Debug, Clone, Copy)]
pub enum PointField<'a> {
    /// A scalar per particle.
    Scalar(&'a str, &'a [f64]),
    /// An in-plane vector per particle (written with `z = 0`).
    Vector(&'a str, &'a [DVec2]),
}

/// Writes particles as VTK vertices with the given fields: an XML header
/// and the arrays as raw little-endian binary appended to it (VTK XML
/// format 1.0 with 64-bit block sizes, which ParaView reads), so that the
/// values are exact and a frame costs little more than its bytes.
pub fn write_vtu(path: &Path, positions: &[DVec2], fields: &[PointField]) -> Result<()> {
    let n = positions.len();
    if let Some(bad) = fields.iter().find(|f| f.len() != n) {
        return Err(Error::invalid(
            "fields",
            bad.name(),
            format!("has {} values for {n} particles", bad.len()),
        ));
    }
    let mut blocks = AppendedBlocks::default();
    let mut xml = String::new();
    xml += "<?xml version=\"1.0\"?>\n";
    xml += "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
    xml += "<UnstructuredGrid>\n";
    xml += &format!("<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n<PointData>\n");
    for f in fields {
        let (name, components, offset) = match f {
            PointField::Scalar(name, v) => {
                (name, "", blocks.push(v.iter().map(|x| x.to_le_bytes())))
            }
            PointField::Vector(name, v) => {
                (name, " NumberOfComponents=\"3\"", blocks.push(in_space(v)))
            }
        };
        xml += &format!(
            "<DataArray type=\"Float64\" Name=\"{name}\"{components} format=\"appended\" offset=\"{offset}\"/>\n"
        );
    }
    xml += "</PointData>\n<Points>\n";
    let offset = blocks.push(in_space(positions));
    xml += &format!(
        "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{offset}\"/>\n"
    );
    xml += "</Points>\n<Cells>\n";
    // One vertex cell (VTK type 1) per particle.
    let connectivity = blocks.push((0..n as i64).map(i64::to_le_bytes));
    let offsets = blocks.push((1..=n as i64).map(i64::to_le_bytes));
    let types = blocks.push(std::iter::repeat_n([1u8], n));
    for (name, kind, offset) in [
        ("connectivity", "Int64", connectivity),
        ("offsets", "Int64", offsets),
        ("types", "UInt8", types),
    ] {
        xml += &format!(
            "<DataArray type=\"{kind}\" Name=\"{name}\" format=\"appended\" offset=\"{offset}\"/>\n"
        );
    }
    xml += "</Cells>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_";
    let io = |e: std::io::Error| io_error(path, e);
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    w.write_all(xml.as_bytes()).map_err(io)?;
    w.write_all(&blocks.bytes).map_err(io)?;
    w.write_all(b"\n</AppendedData>\n</VTKFile>\n")
        .map_err(io)?;
    w.flush().map_err(io)
}

impl PointField<'_> {
    /// The field's name.
    pub fn name(&self) -> &str {
        match self {
            PointField::Scalar(name, _) | PointField::Vector(name, _) => name,
        }
    }

    /// Number of values (one per particle).
    pub fn len(&self) -> usize {
        match self {
            PointField::Scalar(_, v) => v.len(),
            PointField::Vector(_, v) => v.len(),
        }
    }

    /// True if the field has no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The components of in-plane vectors as points in space, `x, y, 0`,
/// each as its little-endian bytes.
fn in_space(v: &[DVec2]) -> impl Iterator<Item = [u8; 8]> + '_ {
    v.iter().flat_map(|p| [p.x, p.y, 0.0]).map(f64::to_le_bytes)
}

/// The appended data of a `.vtu` file: blocks of raw little-endian values,
/// each after its size in bytes as a `u64`.
#[derive(Default)]
struct AppendedBlocks {
    bytes: Vec<u8>,
}

impl AppendedBlocks {
    /// Appends a block of values, each as its little-endian bytes;
    /// returns its offset.
    fn push<const W: usize>(&mut self, values: impl Iterator<Item = [u8; W]>) -> usize {
        // Room for the size, written once the block is in.
        let at = self.bytes.len();
        self.bytes.extend_from_slice(&[0; 8]);
        for x in values {
            self.bytes.extend_from_slice(&x);
        }
        let len = (self.bytes.len() - at - 8) as u64;
        self.bytes[at..at + 8].copy_from_slice(&len.to_le_bytes());
        at
    }
}

/// A time series of `.vtu` files indexed by a `.pvd` collection.
#[derive(Debug, Clone)]
pub struct PvdSeries {
    dir: PathBuf,
    stem: String,
    entries: Vec<(f64, String)>,
}

impl PvdSeries {
    /// A series of files `dir/stem_NNNNN.vtu` indexed by `dir/stem.pvd`.
    pub fn new(dir: &Path, stem: &str) -> Self {
        Self {
            dir: dir.to_path_buf(),
            stem: stem.to_string(),
            entries: Vec::new(),
        }
    }

    /// A series that continues one whose first frames, at `frame_times`
    /// (s), were written by an earlier run (a run resumed from a
    /// checkpoint): the next frame gets the next number, and the index
    /// lists the earlier frames first.
    pub fn continuing(dir: &Path, stem: &str, frame_times: &[f64]) -> Self {
        let mut s = Self::new(dir, stem);
        s.entries = frame_times
            .iter()
            .enumerate()
            .map(|(k, &t)| (t, s.frame_name(k)))
            .collect();
        s
    }

    /// The times (s) of the frames in the series.
    pub fn frame_times(&self) -> Vec<f64> {
        self.entries.iter().map(|e| e.0).collect()
    }

    fn frame_name(&self, k: usize) -> String {
        format!("{}_{k:05}.vtu", self.stem)
    }

    /// Writes the next frame at time `t` (s) and rewrites the `.pvd` index,
    /// so that the series is readable even if the run stops early.
    pub fn write_frame(
        &mut self,
        t: f64,
        positions: &[DVec2],
        fields: &[PointField],
    ) -> Result<PathBuf> {
        let name = self.frame_name(self.entries.len());
        let path = self.dir.join(&name);
        write_vtu(&path, positions, fields)?;
        self.entries.push((t, name));
        self.write_index()?;
        Ok(path)
    }

    /// Number of frames written.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True before the first frame.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    fn write_index(&self) -> Result<()> {
        let path = self.dir.join(format!("{}.pvd", self.stem));
        let mut text = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
        );
        for (t, f) in &self.entries {
            text += &format!("<DataSet timestep=\"{t:e}\" part=\"0\" file=\"{f}\"/>\n");
        }
        text += "</Collection>\n</VTKFile>\n";
        std::fs::write(&path, text).map_err(|e| io_error(&path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64;

    /// The appended block at `offset` of the data after `_`, as bytes.
    fn block(data: &[u8], offset: usize) -> &[u8] {
        let len = u64::from_le_bytes(data[offset..offset + 8].try_into().unwrap()) as usize;
        &data[offset + 8..offset + 8 + len]
    }

    fn f64s(b: &[u8]) -> Vec<u64> {
        b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()).to_bits())
            .collect()
    }

    #[test]
    fn vtu_and_pvd_are_well_formed_and_hold_the_exact_values() {
        let dir = std::env::temp_dir().join(format!("sph_vtk_test_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pts = vec![DVec2::new(0.1, 1.0 / 3.0), DVec2::new(-2.0, 3e-300)];
        let s = [f64::consts::PI, -0.0];
        let mut series = PvdSeries::new(&dir, "state");
        series
            .write_frame(
                0.5,
                &pts,
                &[
                    PointField::Scalar("damage", &s),
                    PointField::Vector("v", &pts),
                ],
            )
            .unwrap();
        let bytes = std::fs::read(dir.join("state_00000.vtu")).unwrap();
        let marker = b"<AppendedData encoding=\"raw\">\n_";
        let at = bytes
            .windows(marker.len())
            .position(|w| w == marker)
            .unwrap();
        let xml = std::str::from_utf8(&bytes[..at]).unwrap();
        let data = &bytes[at + marker.len()..];
        assert!(bytes.ends_with(b"\n</AppendedData>\n</VTKFile>\n"));
        assert!(xml.contains(r#"NumberOfPoints="2""#) && xml.contains(r#"header_type="UInt64""#));
        // Every array is appended, at the offset its tag gives.
        let offsets: Vec<usize> = xml
            .split("offset=\"")
            .skip(1)
            .map(|t| t[..t.find('"').unwrap()].parse().unwrap())
            .collect();
        assert_eq!(xml.matches("<DataArray").count(), 6);
        assert_eq!(offsets.len(), 6);
        let want_damage: Vec<u64> = s.iter().map(|x| x.to_bits()).collect();
        let in_space: Vec<u64> = pts
            .iter()
            .flat_map(|p| [p.x, p.y, 0.0])
            .map(f64::to_bits)
            .collect();
        assert_eq!(f64s(block(data, offsets[0])), want_damage);
        assert_eq!(f64s(block(data, offsets[1])), in_space);
        assert_eq!(f64s(block(data, offsets[2])), in_space);
        let ints = |b: &[u8]| -> Vec<i64> {
            b.chunks_exact(8)
                .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
                .collect()
        };
        assert_eq!(ints(block(data, offsets[3])), [0, 1]);
        assert_eq!(ints(block(data, offsets[4])), [1, 2]);
        assert_eq!(block(data, offsets[5]), [1, 1]);
        // The blocks fill the appended data exactly.
        let end = offsets[5] + 8 + 2;
        assert_eq!(data.len(), end + b"\n</AppendedData>\n</VTKFile>\n".len());
        let pvd = std::fs::read_to_string(dir.join("state.pvd")).unwrap();
        assert!(pvd.contains("state_00000.vtu") && pvd.contains("timestep=\"5e-1\""));
        // A field of the wrong length is an error, not a broken file.
        let short = [1.0];
        let err = write_vtu(
            &dir.join("bad.vtu"),
            &pts,
            &[PointField::Scalar("short", &short)],
        );
        assert!(matches!(err, Err(Error::InvalidParameter { .. })));
        std::fs::remove_dir_all(&dir).ok();
    }
}
