//! VTK XML unstructured grids (`.vtu`) of particles, and `.pvd` series,
//! readable by ParaView.

use crate::error::{io_error, Result};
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

/// Writes particles as VTK vertices with the given fields (ASCII XML).
pub fn write_vtu(path: &Path, positions: &[DVec2], fields: &[PointField]) -> Result<()> {
    let file = std::fs::File::create(path).map_err(|e| io_error(path, e))?;
    let mut w = std::io::BufWriter::new(file);
    let io = |e: std::io::Error| io_error(path, e);
    let n = positions.len();
    writeln!(w, r#"<?xml version="1.0"?>"#).map_err(io)?;
    writeln!(
        w,
        r#"<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">"#
    )
    .map_err(io)?;
    writeln!(w, "<UnstructuredGrid>").map_err(io)?;
    writeln!(w, r#"<Piece NumberOfPoints="{n}" NumberOfCells="{n}">"#).map_err(io)?;
    writeln!(w, "<PointData>").map_err(io)?;
    for f in fields {
        match f {
            PointField::Scalar(name, v) => {
                writeln!(
                    w,
                    r#"<DataArray type="Float64" Name="{name}" format="ascii">"#
                )
                .map_err(io)?;
                for x in v.iter() {
                    writeln!(w, "{x:e}").map_err(io)?;
                }
            }
            PointField::Vector(name, v) => {
                writeln!(
                    w,
                    r#"<DataArray type="Float64" Name="{name}" NumberOfComponents="3" format="ascii">"#
                )
                .map_err(io)?;
                for x in v.iter() {
                    writeln!(w, "{:e} {:e} 0", x.x, x.y).map_err(io)?;
                }
            }
        }
        writeln!(w, "</DataArray>").map_err(io)?;
    }
    writeln!(w, "</PointData>").map_err(io)?;
    writeln!(w, "<Points>").map_err(io)?;
    writeln!(
        w,
        r#"<DataArray type="Float64" NumberOfComponents="3" format="ascii">"#
    )
    .map_err(io)?;
    for p in positions {
        writeln!(w, "{:e} {:e} 0", p.x, p.y).map_err(io)?;
    }
    writeln!(w, "</DataArray>\n</Points>\n<Cells>").map_err(io)?;
    writeln!(
        w,
        r#"<DataArray type="Int64" Name="connectivity" format="ascii">"#
    )
    .map_err(io)?;
    for i in 0..n {
        writeln!(w, "{i}").map_err(io)?;
    }
    writeln!(w, "</DataArray>").map_err(io)?;
    writeln!(
        w,
        r#"<DataArray type="Int64" Name="offsets" format="ascii">"#
    )
    .map_err(io)?;
    for i in 0..n {
        writeln!(w, "{}", i + 1).map_err(io)?;
    }
    writeln!(w, "</DataArray>").map_err(io)?;
    writeln!(w, r#"<DataArray type="UInt8" Name="types" format="ascii">"#).map_err(io)?;
    for _ in 0..n {
        writeln!(w, "1").map_err(io)?;
    }
    writeln!(
        w,
        "</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>"
    )
    .map_err(io)?;
    w.flush().map_err(io)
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

    /// Writes the next frame at time `t` (s) and rewrites the `.pvd` index,
    /// so that the series is readable even if the run stops early.
    pub fn write_frame(
        &mut self,
        t: f64,
        positions: &[DVec2],
        fields: &[PointField],
    ) -> Result<PathBuf> {
        let name = format!("{}_{:05}.vtu", self.stem, self.entries.len());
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

    #[test]
    fn vtu_and_pvd_are_well_formed() {
        let dir = std::env::temp_dir().join(format!("sph_vtk_test_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pts = vec![DVec2::new(0.0, 1.0), DVec2::new(2.0, 3.0)];
        let s = [1.0, 2.0];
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
        let vtu = std::fs::read_to_string(dir.join("state_00000.vtu")).unwrap();
        assert!(vtu.contains(r#"NumberOfPoints="2""#) && vtu.contains(r#"Name="damage""#));
        assert_eq!(
            vtu.matches("<DataArray").count(),
            vtu.matches("</DataArray>").count()
        );
        let pvd = std::fs::read_to_string(dir.join("state.pvd")).unwrap();
        assert!(pvd.contains("state_00000.vtu") && pvd.contains("timestep=\"5e-1\""));
        std::fs::remove_dir_all(&dir).ok();
    }
}
