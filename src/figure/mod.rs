//! Publication figures as files: a [`Figure`] is plain data (panels of series over axes, a
//! caption); [`Figure::to_svg`] draws it with `plotters`, [`Figure::to_png`] rasterises that SVG
//! with `resvg`, and [`Figure::write`] writes either atomically. [`paper`] builds rubscope's
//! figures (the paper's Figs. 2–5) from borrowed slices of computed data; nothing here computes
//! dynamics.
//!
//! Text is measured and rendered with one embedded font (DejaVu Sans, from the `dejavu` crate;
//! Bitstream Vera licence with public-domain DejaVu changes), so a PNG looks the same on a machine
//! without any system font or fontconfig, and the SVG's layout (legend boxes, label margins) fits
//! its text.
//!
//! Coordinates in the SVG are whole canvas units (plotters' backend is integer), and a unit is
//! 0.1 mm of the SVG's physical size (a 1800-unit figure is 180 mm wide, with 8–10 pt text), so
//! the quantisation is below what print shows. The PNG is the canvas at one pixel a unit
//! (254 dpi at that size).

pub mod basins;
pub mod cascade;
mod draw;
pub mod paper;
mod raster;
pub mod scale;
mod thin;
pub mod time_series;

use std::path::Path;

pub use thin::{thin_path, thin_scatter};

/// An sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

/// Okabe–Ito colours (distinguishable with the common colour-vision deficiencies).
pub mod colour {
    use super::Rgb;
    pub const BLACK: Rgb = Rgb(0, 0, 0);
    pub const BLUE: Rgb = Rgb(0, 114, 178);
    pub const VERMILION: Rgb = Rgb(213, 94, 0);
    pub const GREEN: Rgb = Rgb(0, 158, 115);
    pub const ORANGE: Rgb = Rgb(230, 159, 0);
    pub const GREY: Rgb = Rgb(128, 128, 128);
}

/// How an axis maps values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    Linear,
    /// Decades: values are drawn at log10(v); ticks at powers of ten, minor ticks at 2–9.
    Log10,
}

/// One axis: its label (with units where there are any) and its range.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub label: String,
    /// (low, high) in data units (for [`Scale::Log10`] both must be > 0).
    pub range: (f64, f64),
    pub scale: Scale,
}

impl Axis {
    pub fn linear(label: impl Into<String>, lo: f64, hi: f64) -> Self {
        Axis {
            label: label.into(),
            range: (lo, hi),
            scale: Scale::Linear,
        }
    }

    pub fn log10(label: impl Into<String>, lo: f64, hi: f64) -> Self {
        Axis {
            label: label.into(),
            range: (lo, hi),
            scale: Scale::Log10,
        }
    }

    /// A value in drawing coordinates (log10 for a log axis); None where it cannot be drawn.
    fn to_draw(&self, v: f64) -> Option<f64> {
        let d = match self.scale {
            Scale::Linear => v,
            Scale::Log10 if v > 0.0 => v.log10(),
            Scale::Log10 => return None,
        };
        d.is_finite().then_some(d)
    }

    /// The range in drawing coordinates, widened if empty or invalid.
    fn draw_range(&self) -> (f64, f64) {
        let (lo, hi) = match self.scale {
            Scale::Linear => self.range,
            Scale::Log10 => (
                self.range.0.max(f64::MIN_POSITIVE).log10(),
                self.range.1.max(f64::MIN_POSITIVE).log10(),
            ),
        };
        if lo.is_finite() && hi.is_finite() && hi > lo {
            (lo, hi)
        } else if lo.is_finite() {
            (lo - 0.5, lo + 0.5)
        } else {
            (0.0, 1.0)
        }
    }
}

/// The shape of a scatter marker: shapes differ, so series stay apart in greyscale.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// A filled dot.
    Dot,
    /// An open circle.
    Ring,
    /// A filled square.
    Square,
    /// A filled diamond (a square on its corner).
    Diamond,
    /// A diagonal cross ×.
    Cross,
    /// A filled triangle pointing up, its apex `radius` above the point and its base `radius`
    /// below it.
    Triangle,
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mark {
    /// One marker per point, of this radius (canvas units).
    Points { marker: Marker, radius: u32 },
    /// A polyline through the points in order, this wide; `dashed` for reference lines.
    Line { width: u32, dashed: bool },
    /// A polyline and a marker at every point.
    LinePoints {
        width: u32,
        marker: Marker,
        radius: u32,
    },
}

/// One data series of a panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// The legend entry; None: not in the legend.
    pub label: Option<String>,
    pub points: Vec<(f64, f64)>,
    pub mark: Mark,
    pub colour: Rgb,
}

/// Where a panel's legend goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegendAt {
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
}

/// One plot: axes, series, a title.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Above the plot, e.g. "(a) ω = 3.6".
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    /// Drawn in order (later on top).
    pub series: Vec<Series>,
    pub legend: LegendAt,
    /// x and y to the same scale (a circle is drawn round): both linear ranges are widened
    /// about their centres to the plot's shape.
    pub equal_scale: bool,
}

/// A figure: panels on a grid (row by row) over a caption.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
    /// Canvas size in units: 0.1 mm each in the SVG's physical size, one pixel each in the PNG.
    pub size: (u32, u32),
    /// Lines under the panels (wrapped to the width): what is shown and from which parameters.
    pub caption: Vec<String>,
}

/// What was drawn, series by series (after thinning), for the caller's report and for tests.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Drawn {
    /// Per panel, per series: the number of markers or polyline vertices drawn.
    pub counts: Vec<Vec<usize>>,
}

impl Drawn {
    /// Everything drawn.
    pub fn total(&self) -> usize {
        self.counts.iter().flatten().sum()
    }
}

/// A figure could not be drawn or written; the message is one line.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureError(pub String);

impl std::fmt::Display for FigureError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for FigureError {}

/// The file formats a figure is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileFormat {
    Svg,
    Png,
}

impl FileFormat {
    /// From a file name's extension (`.svg` or `.png`, any case).
    pub fn of_path(path: &Path) -> Option<FileFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "svg" => Some(FileFormat::Svg),
            "png" => Some(FileFormat::Png),
            _ => None,
        }
    }

    pub fn extension(self) -> &'static str {
        match self {
            FileFormat::Svg => "svg",
            FileFormat::Png => "png",
        }
    }
}

impl std::str::FromStr for FileFormat {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "svg" => Ok(FileFormat::Svg),
            "png" => Ok(FileFormat::Png),
            _ => Err(format!("unknown figure format `{s}` (expected svg or png)")),
        }
    }
}

impl Figure {
    /// The figure as an SVG document, and what it holds.
    pub fn to_svg(&self) -> Result<(String, Drawn), FigureError> {
        draw::svg(self)
    }

    /// The figure as a PNG file (the SVG rendered at one pixel a canvas unit), and what it holds.
    pub fn to_png(&self) -> Result<(Vec<u8>, Drawn), FigureError> {
        let (svg, drawn) = self.to_svg()?;
        Ok((raster::png(&svg, self.size)?, drawn))
    }

    /// Write the figure to `path` in `format`: into a temporary file beside it, renamed over
    /// `path` once complete (an existing file is never left half-written).
    pub fn write(&self, path: &Path, format: FileFormat) -> Result<Drawn, FigureError> {
        let (bytes, drawn) = match format {
            FileFormat::Svg => {
                let (s, d) = self.to_svg()?;
                (s.into_bytes(), d)
            }
            FileFormat::Png => self.to_png()?,
        };
        write_atomically(path, &bytes)?;
        Ok(drawn)
    }
}

/// Write `bytes` to `path` with [`crate::io::write`]: a regular file through a temporary file
/// beside it (created exclusively) and a rename; /dev/null or a FIFO directly, never replaced.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), FigureError> {
    crate::io::write(path, bytes)
        .map_err(|e| FigureError(format!("cannot write {}: {e}", path.display())))
}
