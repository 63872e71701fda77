//! Line charts as PNG and SVG, drawn with plotters and the bundled DejaVu
//! Sans font.

use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// Font family name under which the bundled font is registered.
pub(crate) const FONT: &str = "sans-serif";

static REGISTER_FONT: Once = Once::new();

pub(crate) fn register_font() {
    REGISTER_FONT.call_once(|| {
        // The bundled font is a valid TTF, so registration cannot fail; if
        // it somehow did, text would be missing but drawing would go on.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

/// One axis of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Label, with the unit (e.g. `"time (s)"`).
    pub label: String,
    /// Logarithmic scale.
    pub log: bool,
}

impl Axis {
    /// A linear axis.
    pub fn linear(label: &str) -> Self {
        Self {
            label: label.into(),
            log: false,
        }
    }

    /// A logarithmic axis.
    pub fn log(label: &str) -> Self {
        Self {
            label: label.into(),
            log: true,
        }
    }
}

/// One line of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
    /// Draw a marker at each point.
    pub markers: bool,
}

impl Series {
    /// A line through `points`.
    pub fn line(name: &str, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            markers: false,
        }
    }

    /// A line with a marker at each point.
    pub fn with_markers(mut self) -> Self {
        self.markers = true;
        self
    }
}

/// A chart of one or more lines.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    /// Title above the plot.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// The lines.
    pub series: Vec<Series>,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(80, 80, 80),
];

impl LineChart {
    /// Writes the chart as a PNG of `size` pixels.
    pub fn write_png(&self, path: &Path, size: (u32, u32)) -> Result<()> {
        register_font();
        let root = BitMapBackend::new(path, size).into_drawing_area();
        self.draw(&root, path)?;
        root.present().map_err(|e| draw_error(path, e))
    }

    /// Writes the chart as an SVG of `size` pixels.
    pub fn write_svg(&self, path: &Path, size: (u32, u32)) -> Result<()> {
        register_font();
        let root = SVGBackend::new(path, size).into_drawing_area();
        self.draw(&root, path)?;
        root.present().map_err(|e| draw_error(path, e))
    }

    fn range(&self, pick: impl Fn(&(f64, f64)) -> f64, log: bool) -> Option<(f64, f64)> {
        let vals = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(&pick))
            .filter(|v| v.is_finite() && (!log || *v > 0.0));
        let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        if !lo.is_finite() {
            return None;
        }
        Some(if log {
            (lo / 1.3, hi * 1.3)
        } else if hi > lo {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        } else {
            (lo - 1.0, hi + 1.0)
        })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, path: &Path) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let err = |e: &dyn std::fmt::Display| draw_error(path, e);
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (x0, x1) = self
            .range(|p| p.0, self.x.log)
            .ok_or_else(|| Error::Drawing {
                path: path.display().to_string(),
                message: "no finite point to draw".into(),
            })?;
        let (y0, y1) = self
            .range(|p| p.1, self.y.log)
            .ok_or_else(|| Error::Drawing {
                path: path.display().to_string(),
                message: "no finite point to draw".into(),
            })?;
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(&self.title, (FONT, 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70);
        macro_rules! plot {
            ($chart:expr) => {{
                let mut chart = $chart.map_err(|e| err(&e))?;
                chart
                    .configure_mesh()
                    .x_desc(self.x.label.as_str())
                    .y_desc(self.y.label.as_str())
                    .label_style((FONT, 14))
                    .axis_desc_style((FONT, 16))
                    .draw()
                    .map_err(|e| err(&e))?;
                for (k, s) in self.series.iter().enumerate() {
                    let color = PALETTE[k % PALETTE.len()];
                    let pts: Vec<(f64, f64)> = s
                        .points
                        .iter()
                        .copied()
                        .filter(|(x, y)| {
                            x.is_finite()
                                && y.is_finite()
                                && (!self.x.log || *x > 0.0)
                                && (!self.y.log || *y > 0.0)
                        })
                        .collect();
                    chart
                        .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                        .map_err(|e| err(&e))?
                        .label(s.name.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                        });
                    if s.markers {
                        chart
                            .draw_series(pts.iter().map(|p| Circle::new(*p, 4, color.filled())))
                            .map_err(|e| err(&e))?;
                    }
                }
                chart
                    .configure_series_labels()
                    .label_font((FONT, 14))
                    .background_style(WHITE.mix(0.9))
                    .border_style(BLACK)
                    .draw()
                    .map_err(|e| err(&e))?;
            }};
        }
        match (self.x.log, self.y.log) {
            (false, false) => plot!(builder.build_cartesian_2d(x0..x1, y0..y1)),
            (true, true) => {
                plot!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale()))
            }
            (false, true) => plot!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())),
            (true, false) => plot!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)),
        }
        Ok(())
    }
}

pub(crate) fn draw_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Drawing {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_png_and_svg_with_text() {
        let dir = std::env::temp_dir().join(format!("sph_chart_test_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let chart = LineChart {
            title: "tip".into(),
            x: Axis::linear("time (s)"),
            y: Axis::linear("y (m)"),
            series: vec![Series::line(
                "a",
                (0..50)
                    .map(|k| (k as f64, (k as f64 * 0.2).sin()))
                    .collect(),
            )],
        };
        chart.write_png(&dir.join("c.png"), (640, 400)).unwrap();
        chart.write_svg(&dir.join("c.svg"), (640, 400)).unwrap();
        let png = std::fs::read(dir.join("c.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(dir.join("c.svg")).unwrap();
        assert!(svg.contains("time (s)"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
