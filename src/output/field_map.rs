//! Maps of a per-particle field (damage, principal stress) as PNG or SVG.

use super::chart::{draw_error, register_font, FONT};
use crate::error::{Error, Result};
use glam::DVec2;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Colour scale of a field map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColourScale {
    /// Light grey (low, so an intact body stays visible) through yellow and
    /// red to black (high): damage.
    Heat,
    /// Blue (negative) through white (zero) to red (positive), symmetric
    /// about zero: stresses.
    Diverging,
}

/// A map of one value per particle, each drawn as a `dx × dx` square at
/// its position, with a colour bar.
#[derive(Debug, Clone)]
pub struct FieldMap<'a> {
    /// Title above the map.
    pub title: String,
    /// Colour-bar label with unit (e.g. `"damage (-)"`, `"σ1 (MPa)"`).
    pub label: String,
    /// Particle positions (m).
    pub positions: &'a [DVec2],
    /// One value per particle.
    pub values: &'a [f64],
    /// Side of each square (m), the particle spacing.
    pub dx: f64,
    /// Colour scale.
    pub scale: ColourScale,
    /// Value range `(lo, hi)`; `None` takes the data's.
    pub range: Option<(f64, f64)>,
}

fn lerp(a: (f64, f64, f64), b: (f64, f64, f64), t: f64) -> RGBColor {
    let c = |x: f64, y: f64| (x + (y - x) * t).round().clamp(0.0, 255.0) as u8;
    RGBColor(c(a.0, b.0), c(a.1, b.1), c(a.2, b.2))
}

fn colour(scale: ColourScale, t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    match scale {
        ColourScale::Heat => {
            let stops = [
                (225.0, 225.0, 225.0),
                (255.0, 220.0, 60.0),
                (220.0, 40.0, 20.0),
                (40.0, 0.0, 0.0),
            ];
            let x = t * 3.0;
            let k = (x.floor() as usize).min(2);
            lerp(stops[k], stops[k + 1], x - k as f64)
        }
        ColourScale::Diverging => {
            if t < 0.5 {
                lerp((30.0, 60.0, 200.0), (255.0, 255.0, 255.0), t / 0.5)
            } else {
                lerp((255.0, 255.0, 255.0), (200.0, 30.0, 30.0), (t - 0.5) / 0.5)
            }
        }
    }
}

impl FieldMap<'_> {
    /// Writes the map as a PNG `width` pixels wide (the height follows the
    /// aspect ratio of the particles' extent).
    pub fn write_png(&self, path: &Path, width: u32) -> Result<()> {
        register_font();
        let size = self.size(width);
        let root = BitMapBackend::new(path, size).into_drawing_area();
        self.draw(&root, path)?;
        root.present().map_err(|e| draw_error(path, e))
    }

    /// Writes the map as an SVG `width` pixels wide.
    pub fn write_svg(&self, path: &Path, width: u32) -> Result<()> {
        register_font();
        let size = self.size(width);
        let root = SVGBackend::new(path, size).into_drawing_area();
        self.draw(&root, path)?;
        root.present().map_err(|e| draw_error(path, e))
    }

    fn extent(&self) -> (DVec2, DVec2) {
        let pad = DVec2::splat(self.dx);
        let (lo, hi) = self.positions.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(a, b), p| (a.min(*p), b.max(*p)),
        );
        (lo - pad, hi + pad)
    }

    fn size(&self, width: u32) -> (u32, u32) {
        let (lo, hi) = self.extent();
        let span = hi - lo;
        let plot_w = (width as f64 - 190.0).max(100.0);
        let h = (plot_w * span.y / span.x.max(1e-30) + 110.0).clamp(200.0, 4000.0);
        (width, h as u32)
    }

    fn value_range(&self) -> (f64, f64) {
        if let Some(r) = self.range {
            return r;
        }
        let (lo, hi) = self
            .values
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        match self.scale {
            ColourScale::Diverging => {
                let m = lo.abs().max(hi.abs()).max(1e-300);
                (-m, m)
            }
            ColourScale::Heat => {
                if hi > lo {
                    (lo, hi)
                } else {
                    (lo, lo + 1.0)
                }
            }
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, path: &Path) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        if self.positions.len() != self.values.len() || self.positions.is_empty() {
            return Err(Error::Drawing {
                path: path.display().to_string(),
                message: format!(
                    "{} positions and {} values: need one value per particle",
                    self.positions.len(),
                    self.values.len()
                ),
            });
        }
        let err = |e: &dyn std::fmt::Display| draw_error(path, e);
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (w, _) = root.dim_in_pixel();
        let (map_area, bar_area) = root.split_horizontally(w as i32 - 110);
        let (lo, hi) = self.extent();
        let (v0, v1) = self.value_range();
        let mut chart = ChartBuilder::on(&map_area)
            .caption(&self.title, (FONT, 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(lo.x..hi.x, lo.y..hi.y)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style((FONT, 13))
            .draw()
            .map_err(|e| err(&e))?;
        let half = 0.5 * self.dx;
        chart
            .draw_series(self.positions.iter().zip(self.values).map(|(p, v)| {
                let c = colour(self.scale, (v - v0) / (v1 - v0));
                Rectangle::new(
                    [(p.x - half, p.y - half), (p.x + half, p.y + half)],
                    c.filled(),
                )
            }))
            .map_err(|e| err(&e))?;
        // Colour bar.
        let mut bar = ChartBuilder::on(&bar_area)
            .margin_top(40)
            .margin_bottom(45)
            .margin_right(55)
            .y_label_area_size(0)
            .right_y_label_area_size(50)
            .build_cartesian_2d(0.0..1.0, v0..v1)
            .map_err(|e| err(&e))?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(self.label.as_str())
            .label_style((FONT, 12))
            .draw()
            .map_err(|e| err(&e))?;
        let n = 100;
        bar.draw_series((0..n).map(|k| {
            let a = v0 + (v1 - v0) * k as f64 / n as f64;
            let b = v0 + (v1 - v0) * (k + 1) as f64 / n as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                colour(self.scale, (k as f64 + 0.5) / n as f64).filled(),
            )
        }))
        .map_err(|e| err(&e))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_a_map_and_refuses_mismatched_input() {
        let dir = std::env::temp_dir().join(format!("sph_map_test_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pos: Vec<DVec2> = (0..200)
            .map(|k| DVec2::new((k % 20) as f64, (k / 20) as f64))
            .collect();
        let val: Vec<f64> = pos.iter().map(|p| p.x / 19.0).collect();
        let map = FieldMap {
            title: "damage".into(),
            label: "D (-)".into(),
            positions: &pos,
            values: &val,
            dx: 1.0,
            scale: ColourScale::Heat,
            range: Some((0.0, 1.0)),
        };
        map.write_png(&dir.join("m.png"), 600).unwrap();
        assert_eq!(&std::fs::read(dir.join("m.png")).unwrap()[1..4], b"PNG");
        let bad = FieldMap {
            values: &val[..10],
            ..map.clone()
        };
        assert!(bad.write_png(&dir.join("b.png"), 600).is_err());
        assert_eq!(colour(ColourScale::Heat, 0.0), RGBColor(225, 225, 225));
        assert_eq!(colour(ColourScale::Diverging, 0.5), RGBColor(255, 255, 255));
        std::fs::remove_dir_all(&dir).ok();
    }
}
