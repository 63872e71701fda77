//! A sheet of pictures: several PNG images, each under its title, side by
//! side in a grid, written as one PNG, so that a study's maps are seen at a
//! glance.

use super::chart::{draw_error, register_font, FONT};
use crate::error::{io_error, Error, Result};
use image::{imageops, RgbImage};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The largest image a panel may be read from, and the largest sheet, in
/// pixels a side: the size a file states is checked against it before any
/// memory is taken for its pixels.
pub const MAX_SHEET_SIDE_PX: u32 = 16_000;

/// Height (px) of the band above each panel that holds its title.
const PANEL_TITLE_PX: u32 = 44;
/// Height (px) of the band above the grid that holds the sheet's title.
const SHEET_TITLE_PX: u32 = 60;

/// One panel of an [`ImageSheet`]: a PNG file and the title above it (one
/// line, or two separated by `\n`).
#[derive(Debug, Clone, PartialEq)]
pub struct SheetPanel {
    /// Title above the panel.
    pub title: String,
    /// The PNG file shown in the panel.
    pub image: PathBuf,
}

/// A grid of PNG images, each scaled to `panel_width` pixels wide (its
/// aspect ratio kept) under its title, `columns` to a row, with the
/// sheet's title on top.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageSheet {
    /// Title of the whole sheet (one line, or two separated by `\n`).
    pub title: String,
    /// The panels, row by row.
    pub panels: Vec<SheetPanel>,
    /// Panels in a row (at least 1).
    pub columns: usize,
    /// Width (px) of each panel, 50 to 4000.
    pub panel_width: u32,
}

fn read_png(path: &Path) -> Result<RgbImage> {
    let mut reader = image::io::Reader::open(path)
        .map_err(|e| io_error(path, e))?
        .with_guessed_format()
        .map_err(|e| io_error(path, e))?;
    let mut limits = image::io::Limits::default();
    limits.max_image_width = Some(MAX_SHEET_SIDE_PX);
    limits.max_image_height = Some(MAX_SHEET_SIDE_PX);
    reader.limits(limits);
    let picture = reader.decode().map_err(|e| io_error(path, e))?;
    Ok(picture.to_rgb8())
}

impl ImageSheet {
    /// Reads every panel's image and writes the sheet to `path` as a PNG.
    /// Errors: no panel, `columns` 0, `panel_width` out of range, a panel
    /// whose file cannot be read as an image, or a sheet larger than
    /// [`MAX_SHEET_SIDE_PX`] a side.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        if self.panels.is_empty() {
            return Err(Error::InvalidParameter {
                name: "panels",
                value: "[]".into(),
                reason: "a sheet needs at least one panel".into(),
            });
        }
        if self.columns == 0 {
            return Err(Error::InvalidParameter {
                name: "columns",
                value: "0".into(),
                reason: "must be at least 1".into(),
            });
        }
        if !(50..=4000).contains(&self.panel_width) {
            return Err(Error::InvalidParameter {
                name: "panel_width",
                value: self.panel_width.to_string(),
                reason: "must be 50 to 4000 pixels".into(),
            });
        }
        let w = self.panel_width;
        let mut pictures = Vec::with_capacity(self.panels.len());
        for panel in &self.panels {
            let picture = read_png(&panel.image)?;
            let h = (f64::from(picture.height()) * f64::from(w) / f64::from(picture.width().max(1)))
                .round()
                .max(1.0) as u32;
            pictures.push(imageops::resize(
                &picture,
                w,
                h.min(MAX_SHEET_SIDE_PX),
                imageops::FilterType::Triangle,
            ));
        }
        let columns = self.columns.min(self.panels.len());
        let rows = self.panels.len().div_ceil(columns);
        let cell_h = pictures.iter().map(|p| p.height()).max().unwrap_or(1) + PANEL_TITLE_PX;
        let sheet_w = u64::from(w) * columns as u64;
        let sheet_h = u64::from(cell_h) * rows as u64 + u64::from(SHEET_TITLE_PX);
        let limit = u64::from(MAX_SHEET_SIDE_PX);
        if sheet_w > limit || sheet_h > limit {
            return Err(Error::InvalidParameter {
                name: "panels",
                value: format!("{} panels", self.panels.len()),
                reason: format!(
                    "the sheet would be {sheet_w} × {sheet_h} px, more than {limit} a side: \
                     use fewer panels, more columns or a smaller panel_width"
                ),
            });
        }
        let (sheet_w, sheet_h) = (sheet_w as u32, sheet_h as u32);
        let mut sheet = RgbImage::from_pixel(sheet_w, sheet_h, image::Rgb([255, 255, 255]));
        let origin = |k: usize| {
            let x = (k % columns) as u32 * w;
            let y = SHEET_TITLE_PX + (k / columns) as u32 * cell_h;
            (x, y)
        };
        for (k, picture) in pictures.iter().enumerate() {
            let (x, y) = origin(k);
            imageops::overlay(&mut sheet, picture, x.into(), (y + PANEL_TITLE_PX).into());
        }
        register_font();
        {
            let root =
                BitMapBackend::with_buffer(sheet.as_mut(), (sheet_w, sheet_h)).into_drawing_area();
            let big = (FONT, 20).into_font().color(&BLACK);
            for (line, text) in self.title.lines().take(2).enumerate() {
                let text = fitted(&root, text, &big, sheet_w.saturating_sub(20));
                root.draw(&Text::new(text, (10, 6 + 26 * line as i32), big.clone()))
                    .map_err(|e| draw_error(path, e))?;
            }
            let small = (FONT, 15).into_font().color(&BLACK);
            for (k, panel) in self.panels.iter().enumerate() {
                let (x, y) = origin(k);
                for (line, text) in panel.title.lines().take(2).enumerate() {
                    let at = (x as i32 + 8, (y + 4) as i32 + 19 * line as i32);
                    let text = fitted(&root, text, &small, w.saturating_sub(16));
                    root.draw(&Text::new(text, at, small.clone()))
                        .map_err(|e| draw_error(path, e))?;
                }
            }
            root.present().map_err(|e| draw_error(path, e))?;
        }
        sheet.save(path).map_err(|e| io_error(path, e))
    }
}

/// `text` as it fits in `width` px in `style`: whole, or cut and ended
/// with "…", so that a long title does not run into its neighbour.
fn fitted<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    text: &str,
    style: &TextStyle,
    width: u32,
) -> String {
    let fits = |s: &str| {
        area.estimate_text_size(s, style)
            .is_ok_and(|(w, _)| w <= width)
    };
    if fits(text) {
        return text.to_string();
    }
    let chars: Vec<char> = text.chars().collect();
    (0..chars.len())
        .rev()
        .map(|n| chars[..n].iter().collect::<String>() + "…")
        .find(|s| fits(s))
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(dir: &Path, name: &str, size: (u32, u32), colour: [u8; 3]) -> PathBuf {
        let p = dir.join(name);
        RgbImage::from_pixel(size.0, size.1, image::Rgb(colour))
            .save(&p)
            .unwrap();
        p
    }

    #[test]
    fn panels_land_in_their_cells_scaled_to_the_panel_width() {
        let dir = std::env::temp_dir().join(format!("sph_sheet_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let red = png(&dir, "red.png", (200, 100), [255, 0, 0]);
        let blue = png(&dir, "blue.png", (100, 100), [0, 0, 255]);
        let sheet = ImageSheet {
            title: "two panels".into(),
            panels: vec![
                SheetPanel {
                    title: "red\nsecond line".into(),
                    image: red,
                },
                SheetPanel {
                    title: "blue".into(),
                    image: blue.clone(),
                },
                SheetPanel {
                    title: "blue again".into(),
                    image: blue,
                },
            ],
            columns: 2,
            panel_width: 100,
        };
        let out = dir.join("sheet.png");
        sheet.write_png(&out).unwrap();
        let back = image::open(&out).unwrap().to_rgb8();
        // Two columns of 100 px; two rows of the tallest panel (100 px)
        // under a title band.
        let cell = 100 + PANEL_TITLE_PX;
        assert_eq!(back.dimensions(), (200, SHEET_TITLE_PX + 2 * cell));
        let top = SHEET_TITLE_PX + PANEL_TITLE_PX;
        // The red one is 200 × 100 scaled to 100 × 50.
        assert_eq!(back.get_pixel(50, top + 25).0, [255, 0, 0]);
        assert_eq!(back.get_pixel(50, top + 75).0, [255, 255, 255]);
        assert_eq!(back.get_pixel(150, top + 75).0, [0, 0, 255]);
        assert_eq!(back.get_pixel(50, top + cell + 50).0, [0, 0, 255]);
        // The empty fourth cell stays white.
        assert_eq!(back.get_pixel(150, top + cell + 50).0, [255, 255, 255]);
        // Titles are drawn: some dark pixel in the first title band.
        let inked = (0..100)
            .flat_map(|x| (SHEET_TITLE_PX..top).map(move |y| (x, y)))
            .any(|(x, y)| back.get_pixel(x, y).0[0] < 128);
        assert!(inked, "no title drawn");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_long_title_is_cut_to_its_panel() {
        let dir = std::env::temp_dir().join(format!("sph_sheet_long_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let white = png(&dir, "white.png", (100, 100), [255, 255, 255]);
        let panel = |title: &str| SheetPanel {
            title: title.into(),
            image: white.clone(),
        };
        let sheet = ImageSheet {
            title: "a sheet title much longer than the two narrow panels below it".into(),
            panels: vec![panel(&"a long label ".repeat(8)), panel("")],
            columns: 2,
            panel_width: 120,
        };
        let out = dir.join("sheet.png");
        sheet.write_png(&out).unwrap();
        let back = image::open(&out).unwrap().to_rgb8();
        // No ink from the first title in the second panel's title band.
        let band = SHEET_TITLE_PX..SHEET_TITLE_PX + PANEL_TITLE_PX;
        let spilled = (120..240)
            .flat_map(|x| band.clone().map(move |y| (x, y)))
            .any(|(x, y)| back.get_pixel(x, y).0[0] < 200);
        assert!(!spilled, "the first panel's title ran into the second");
        let inked = (0..120)
            .flat_map(|x| band.clone().map(move |y| (x, y)))
            .any(|(x, y)| back.get_pixel(x, y).0[0] < 128);
        assert!(inked, "the cut title was not drawn");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bad_sheets_and_unreadable_panels_are_errors() {
        let dir = std::env::temp_dir().join(format!("sph_sheet_bad_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let not_png = dir.join("notes.png");
        std::fs::write(&not_png, b"not a picture").unwrap();
        let good = png(&dir, "good.png", (10, 10), [0, 0, 0]);
        let sheet = |panels: Vec<PathBuf>, columns, panel_width| ImageSheet {
            title: String::new(),
            panels: panels
                .into_iter()
                .map(|image| SheetPanel {
                    title: "x".into(),
                    image,
                })
                .collect(),
            columns,
            panel_width,
        };
        let out = dir.join("sheet.png");
        assert!(sheet(vec![], 1, 100).write_png(&out).is_err());
        assert!(sheet(vec![good.clone()], 0, 100).write_png(&out).is_err());
        assert!(sheet(vec![good.clone()], 1, 10).write_png(&out).is_err());
        assert!(sheet(vec![not_png], 1, 100).write_png(&out).is_err());
        assert!(sheet(vec![dir.join("missing.png")], 1, 100)
            .write_png(&out)
            .is_err());
        // Tall panels in one column: larger than the limit.
        let tall = png(&dir, "tall.png", (50, 4000), [0, 0, 0]);
        assert!(sheet(vec![tall; 5], 1, 200).write_png(&out).is_err());
        assert!(!out.exists());
        std::fs::remove_dir_all(&dir).ok();
    }
}
