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
        let (width, height) = root.dim_in_pixel();
        let plot_px = (
            f64::from(width.saturating_sub(2 * MARGIN + Y_LABEL_AREA)),
            f64::from(height.saturating_sub(2 * MARGIN + X_LABEL_AREA + CAPTION)),
        );
        let (legend, (y0, y1)) = self.legend_place((x0, x1), (y0, y1), plot_px);
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(&self.title, (FONT, 22))
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA);
        macro_rules! plot {
            ($chart:expr) => {{
                let mut chart = $chart.map_err(|e| err(&e))?;
                chart
                    .configure_mesh()
                    .x_desc(self.x.label.as_str())
                    .y_desc(self.y.label.as_str())
                    .label_style((FONT, 14))
                    .axis_desc_style((FONT, 16))
                    .x_label_formatter(&|v| tick_label(*v))
                    .y_label_formatter(&|v| tick_label(*v))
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
                    .position(legend.clone())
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

/// Margin around the chart (px).
const MARGIN: u32 = 15;
/// Height of the x axis's tick labels and title (px).
const X_LABEL_AREA: u32 = 45;
/// Width of the y axis's tick labels and title (px).
const Y_LABEL_AREA: u32 = 70;
/// Height of the caption (px).
const CAPTION: u32 = 35;

impl LineChart {
    /// Where the legend goes, and the y range to draw: the first corner of
    /// the plot (upper right, upper left, lower right, lower left) that no
    /// line passes through, for a legend of the series' names on a plot of
    /// `plot_px` pixels with ranges `x` and `y`; where every corner is
    /// taken, the upper right, with the y range raised so that the legend
    /// sits above all the data.
    fn legend_place(
        &self,
        x: (f64, f64),
        y: (f64, f64),
        plot_px: (f64, f64),
    ) -> (SeriesLabelPosition, (f64, f64)) {
        let longest = self.series.iter().map(|s| s.name.chars().count()).max();
        // Legend box in pixels (about 8 px a character at 14 px, a 20 px
        // row a series, and the sample line and padding), with a margin.
        let box_px = (
            40.0 + 8.0 * longest.unwrap_or(0) as f64 + 10.0,
            20.0 * self.series.len() as f64 + 20.0,
        );
        let (fx, fy) = (
            (box_px.0 / plot_px.0.max(1.0)).min(1.0),
            (box_px.1 / plot_px.1.max(1.0)).min(1.0),
        );
        // Fractions of the plot (0 at the left and bottom, 1 at the right
        // and top) at which a point is drawn.
        let unit = |v: f64, (lo, hi): (f64, f64), log: bool| {
            if log {
                (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
            } else {
                (v - lo) / (hi - lo)
            }
        };
        let drawn: Vec<(f64, f64)> = self
            .series
            .iter()
            .flat_map(|s| {
                let pts: Vec<(f64, f64)> = (s.points.iter())
                    .filter(|(a, b)| {
                        a.is_finite()
                            && b.is_finite()
                            && (!self.x.log || *a > 0.0)
                            && (!self.y.log || *b > 0.0)
                    })
                    .map(|&(a, b)| (unit(a, x, self.x.log), unit(b, y, self.y.log)))
                    .collect();
                // Every point, and twenty along each segment between two.
                let along = pts.windows(2).flat_map(|w| {
                    (1..20).map(move |k| {
                        let t = k as f64 / 20.0;
                        (
                            w[0].0 + t * (w[1].0 - w[0].0),
                            w[0].1 + t * (w[1].1 - w[0].1),
                        )
                    })
                });
                pts.clone().into_iter().chain(along).collect::<Vec<_>>()
            })
            .collect();
        let corners = [
            (
                SeriesLabelPosition::UpperRight,
                1.0 - fx,
                1.0,
                1.0 - fy,
                1.0,
            ),
            (SeriesLabelPosition::UpperLeft, 0.0, fx, 1.0 - fy, 1.0),
            (SeriesLabelPosition::LowerRight, 1.0 - fx, 1.0, 0.0, fy),
            (SeriesLabelPosition::LowerLeft, 0.0, fx, 0.0, fy),
        ];
        for (place, x0, x1, y0, y1) in corners {
            let free = !drawn
                .iter()
                .any(|&(a, b)| a >= x0 && a <= x1 && b >= y0 && b <= y1);
            if free {
                return (place, y);
            }
        }
        // Raise the top so that the data fill the lower `1 - fy` of the
        // plot, and the legend the band above them.
        let keep = (1.0 - fy).max(0.2);
        let top = if self.y.log {
            (y.0.ln() + (y.1.ln() - y.0.ln()) / keep).exp()
        } else {
            y.0 + (y.1 - y.0) / keep
        };
        (SeriesLabelPosition::UpperRight, (y.0, top))
    }
}

/// A tick label: the value to four significant digits in the shortest
/// form that shows them (`0.3`, not `0.30000000000000004`), in
/// scientific notation for magnitudes from 1e5 up or below 1e-3.
pub(crate) fn tick_label(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v.is_finite() {
            "0".into()
        } else {
            v.to_string()
        };
    }
    let rounded: f64 = format!("{v:.3e}").parse().unwrap_or(v);
    let m = rounded.abs();
    if !(1e-3..1e5).contains(&m) {
        let text = format!("{rounded:e}");
        return text;
    }
    format!("{rounded}")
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
    fn tick_labels_show_no_float_noise() {
        assert_eq!(tick_label(0.30000000000000004), "0.3");
        assert_eq!(tick_label(0.1 + 0.2), "0.3");
        assert_eq!(tick_label(2.0), "2");
        assert_eq!(tick_label(-12.5), "-12.5");
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(1234.5678), "1235");
        assert_eq!(tick_label(3e-5), "3e-5");
        assert_eq!(tick_label(2.5e6), "2.5e6");
        assert_eq!(tick_label(0.001), "0.001");
    }

    #[test]
    fn the_legend_goes_where_no_line_passes() {
        let chart = |points: Vec<(f64, f64)>| LineChart {
            title: "t".into(),
            x: Axis::log("x"),
            y: Axis::log("y"),
            series: vec![Series::line("a long legend entry", points).with_markers()],
        };
        let px = (600.0, 400.0);
        // A line falling from the upper left to the lower right leaves the
        // upper right free.
        let falling = chart(vec![(1.0, 100.0), (10.0, 10.0), (100.0, 1.0)]);
        let (x, y) = ((0.5, 200.0), (0.5, 200.0));
        assert_eq!(
            falling.legend_place(x, y, px).0,
            SeriesLabelPosition::UpperRight
        );
        // A point in each corner: the top is raised over all of them.
        let corners = chart(vec![(0.6, 0.6), (0.6, 190.0), (190.0, 190.0), (190.0, 0.6)]);
        let (place, (lo, hi)) = corners.legend_place(x, y, px);
        assert_eq!(place, SeriesLabelPosition::UpperRight);
        assert_eq!(lo, 0.5);
        assert!(hi > 200.0 * 1.5, "{hi}");
    }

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
