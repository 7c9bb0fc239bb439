//! Shared plotting for torso's figures: one bundled font (DejaVu Sans, so text renders the same
//! on a Jetson and a laptop without fontconfig), SVG or PNG chosen by the output file's
//! extension, and a small paper style.
//!
//! A figure implements [`Figure`] once, generically over the plotters backend, and [`save`]
//! writes it to `.svg` or `.png`. Output is written to a temporary file beside the target and
//! renamed, so a failed plot never leaves a half-written file over a good one.

#![deny(missing_docs)]

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// The bundled font (DejaVu Sans, Bitstream Vera licence: see `fonts/LICENSE-DejaVu.txt`).
const FONT: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");

/// The font family name figures should use.
pub const FAMILY: &str = "sans-serif";

/// Errors while writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The output path has no `.svg` or `.png` extension.
    #[error("{path}: expected an output file ending in .svg or .png")]
    Extension {
        /// The path given.
        path: PathBuf,
    },
    /// Drawing failed inside plotters.
    #[error("{path}: drawing failed: {message}")]
    Draw {
        /// The output path.
        path: PathBuf,
        /// plotters' message.
        message: String,
    },
    /// The output's folder does not exist.
    #[error("{path}: cannot write: the folder {folder} does not exist")]
    NoFolder {
        /// The output path.
        path: PathBuf,
        /// Its folder.
        folder: PathBuf,
    },
    /// Writing or renaming the file failed.
    #[error("{path}: cannot write: {source}")]
    Io {
        /// The output path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// A drawing error from plotters, type-erased so figures can use `?` on any backend.
pub type DrawResult = Result<(), Box<dyn std::error::Error + Send + Sync>>;

/// A figure that can draw itself on any plotters backend.
pub trait Figure {
    /// Size in pixels (width, height). SVG uses the same units.
    fn size(&self) -> (u32, u32) {
        (1000, 500)
    }

    /// Draws the whole figure on `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static;
}

/// Registers the bundled font with plotters (idempotent).
pub fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bundled font is known to parse; if it ever did not, text would be missing
        // but plotting would still report its own error when drawing text.
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).ok();
        plotters::style::register_font(FAMILY, FontStyle::Bold, FONT).ok();
    });
}

fn draw_err(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Writes `fig` to `path` as SVG or PNG, by the extension (case-insensitive).
pub fn save<F: Figure>(fig: &F, path: &Path) -> Result<(), PlotError> {
    register_fonts();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("svg" | "png")) {
        return Err(PlotError::Extension {
            path: path.to_path_buf(),
        });
    }
    let tmp = tmp_path(path);
    // Open the file here, so a missing folder or a permission problem is reported in words
    // rather than as the backend's wrapped I/O error.
    if let Err(source) = std::fs::File::create(&tmp) {
        return Err(match path.parent() {
            Some(folder) if !folder.as_os_str().is_empty() && !folder.is_dir() => {
                PlotError::NoFolder {
                    path: path.to_path_buf(),
                    folder: folder.to_path_buf(),
                }
            }
            _ => PlotError::Io {
                path: path.to_path_buf(),
                source,
            },
        });
    }
    let (w, h) = fig.size();
    let result = match ext.as_deref() {
        Some("svg") => {
            let root = SVGBackend::new(&tmp, (w, h)).into_drawing_area();
            render(fig, &root, path)
        }
        Some("png") => {
            let root = BitMapBackend::new(&tmp, (w, h)).into_drawing_area();
            render(fig, &root, path)
        }
        _ => Err(PlotError::Extension {
            path: path.to_path_buf(),
        }),
    };
    if let Err(e) = result {
        std::fs::remove_file(&tmp).ok();
        return Err(e);
    }
    std::fs::rename(&tmp, path).map_err(|source| {
        std::fs::remove_file(&tmp).ok();
        PlotError::Io {
            path: path.to_path_buf(),
            source,
        }
    })
}

fn render<F: Figure, DB: DrawingBackend>(
    fig: &F,
    root: &DrawingArea<DB, Shift>,
    path: &Path,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
    fig.draw(root).map_err(|e| draw_err(path, e))?;
    root.present().map_err(|e| draw_err(path, e))
}

/// A temporary path next to `path` with the same extension (plotters picks the format from
/// the backend, but image encoders look at the extension).
fn tmp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp.{ext}", std::process::id()))
}

/// A chart with `f64` on both axes, the common case.
pub type F64Chart<'a, 'b, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws axes, tick labels ([`tick`]) and a light grid in the paper style, with axis
/// descriptions (include units, e.g. `"time t (s)"`).
pub fn axes<DB: DrawingBackend>(
    chart: &mut F64Chart<'_, '_, DB>,
    x_desc: &str,
    y_desc: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style((FAMILY, style::LABEL))
        .label_style((FAMILY, style::TICK))
        .light_line_style(WHITE)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw()?;
    Ok(())
}

/// Draws the series legend in the paper style at `position`.
pub fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FAMILY, style::TICK))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// How a legend entry drawn by [`legend_strip`] looks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Swatch {
    /// A filled box with an outline of the same colour (a filled region).
    Fill(RGBColor),
    /// A filled box without outline in a translucent colour (a shaded band).
    Shade(RGBAColor),
    /// A solid line of the given width.
    Line(RGBColor, u32),
    /// A dashed line of the given width.
    Dashed(RGBColor, u32),
    /// A filled dot.
    Dot(RGBColor),
    /// An open circle.
    Ring(RGBColor),
}

/// Which way [`legend_strip`] lays out its entries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Side by side, left to right (a strip under a chart).
    Row,
    /// One under the other (a column beside a chart).
    Column,
}

/// Draws a legend of `entries` in its own drawing area (beside or below a chart), so that it
/// can never cover the data. Starts `inset` pixels from the area's left edge.
pub fn legend_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(Swatch, String)],
    flow: Flow,
    inset: i32,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let font = (FAMILY, style::TICK).into_font();
    let text_style = TextStyle::from(font.clone()).pos(plotters::style::text_anchor::Pos::new(
        plotters::style::text_anchor::HPos::Left,
        plotters::style::text_anchor::VPos::Center,
    ));
    let (mut x, mut y) = (inset, 12i32);
    for (swatch, label) in entries {
        match *swatch {
            Swatch::Fill(c) => {
                area.draw(&Rectangle::new(
                    [(x, y - 7), (x + 18, y + 7)],
                    c.mix(0.5).filled(),
                ))?;
                area.draw(&Rectangle::new(
                    [(x, y - 7), (x + 18, y + 7)],
                    c.stroke_width(2),
                ))?;
            }
            Swatch::Shade(c) => {
                area.draw(&Rectangle::new([(x, y - 7), (x + 18, y + 7)], c.filled()))?;
            }
            Swatch::Line(c, w) => {
                area.draw(&PathElement::new([(x, y), (x + 18, y)], c.stroke_width(w)))?;
            }
            Swatch::Dashed(c, w) => {
                for k in 0..3 {
                    area.draw(&PathElement::new(
                        [(x + 7 * k, y), (x + 7 * k + 4, y)],
                        c.stroke_width(w),
                    ))?;
                }
            }
            Swatch::Dot(c) => {
                area.draw(&Circle::new((x + 9, y), 4, c.filled()))?;
            }
            Swatch::Ring(c) => {
                area.draw(&Circle::new((x + 9, y), 5, c.stroke_width(2)))?;
            }
        }
        area.draw(&Text::new(label.clone(), (x + 24, y), text_style.clone()))?;
        match flow {
            Flow::Row => {
                let (w, _) = area.estimate_text_size(label, &text_style)?;
                x += 24 + w as i32 + 28;
            }
            Flow::Column => y += 24,
        }
    }
    Ok(())
}

/// Tick labels: up to four decimals, trailing zeros trimmed, never `-0`.
pub fn tick(x: &f64) -> String {
    let x = if x.abs() < 1e-9 { 0.0 } else { *x };
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// `(lo, hi)` of the finite `values` with 5 % padding; a unit range when there are none, and
/// ±0.5 around a single value.
pub fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
    (lo - pad, hi + pad)
}

/// The paper style: text sizes and a colour cycle that survives greyscale printing.
pub mod style {
    use plotters::prelude::*;

    /// Title font size (px).
    pub const TITLE: u32 = 22;
    /// Axis label font size (px).
    pub const LABEL: u32 = 18;
    /// Tick label font size (px).
    pub const TICK: u32 = 14;

    /// Colour-blind-safe series colours (Okabe–Ito).
    pub const SERIES: [RGBColor; 6] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
    ];

    /// The series colour for index `i` (cycling).
    pub fn series(i: usize) -> RGBColor {
        SERIES[i % SERIES.len()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Line;
    impl Figure for Line {
        fn size(&self) -> (u32, u32) {
            (300, 200)
        }
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
        where
            DB::ErrorType: 'static,
        {
            let mut chart = ChartBuilder::on(root)
                .caption("unit line", (FAMILY, style::TITLE))
                .x_label_area_size(30)
                .y_label_area_size(30)
                .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
            chart.configure_mesh().x_desc("x label").draw()?;
            chart.draw_series(LineSeries::new([(0.0, 0.0), (1.0, 1.0)], &BLACK))?;
            Ok(())
        }
    }

    #[test]
    fn svg_has_text_and_png_has_png_magic() {
        let dir = tempfile::tempdir().unwrap();
        let svg = dir.path().join("a.svg");
        save(&Line, &svg).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("unit line") && text.contains("x label"));
        let png = dir.path().join("a.PNG");
        save(&Line, &png).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        // No temporary files left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    struct Legend(Flow);
    impl Figure for Legend {
        fn size(&self) -> (u32, u32) {
            (400, 80)
        }
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
        where
            DB::ErrorType: 'static,
        {
            let c = style::series(0);
            let entries: Vec<(Swatch, String)> = [
                Swatch::Fill(c),
                Swatch::Shade(c.mix(0.3)),
                Swatch::Line(c, 2),
                Swatch::Dashed(c, 2),
                Swatch::Dot(c),
                Swatch::Ring(c),
            ]
            .into_iter()
            .enumerate()
            .map(|(i, s)| (s, format!("entry {i}")))
            .collect();
            legend_strip(root, &entries, self.0, 5)
        }
    }

    #[test]
    fn legend_strip_writes_every_label() {
        let dir = tempfile::tempdir().unwrap();
        for flow in [Flow::Row, Flow::Column] {
            let svg = dir.path().join("legend.svg");
            save(&Legend(flow), &svg).unwrap();
            let text = std::fs::read_to_string(&svg).unwrap();
            for i in 0..6 {
                assert!(text.contains(&format!("entry {i}")), "{flow:?} {i}");
            }
        }
    }

    #[test]
    fn ticks_and_ranges() {
        assert_eq!(tick(&-0.00000001), "0");
        assert_eq!(tick(&1.5), "1.5");
        assert_eq!(tick(&2.0), "2");
        assert_eq!(tick(&-0.25), "-0.25");
        assert_eq!(padded_range([1.0, 3.0, f64::NAN].into_iter()), (0.9, 3.1));
        assert_eq!(padded_range([2.0].into_iter()), (1.5, 2.5));
        assert_eq!(padded_range(std::iter::empty()), (0.0, 1.0));
    }

    #[test]
    fn a_missing_folder_is_named_in_words() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("no-such-dir").join("a.png");
        let e = save(&Line, &p).unwrap_err().to_string();
        assert!(
            e.contains("a.png: cannot write: the folder ")
                && e.ends_with("no-such-dir does not exist"),
            "{e}"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn unknown_extension_is_refused_and_writes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.pdf");
        assert!(matches!(save(&Line, &p), Err(PlotError::Extension { .. })));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
