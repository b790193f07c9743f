//! Run reports: line and scatter plots written as PNG, and JSON figures; and
//! the figures quoted in the docs, kept current by [`figures`].
//!
//! Every experiment in the workspace returns its results as data; this crate
//! turns that data into the files a report directory holds. Plots are drawn by
//! `plotters` into a bitmap with a font compiled into the binary
//! (`epaint_default_fonts`), so writing a report needs no system library and
//! no installed font.
//!
//! ```no_run
//! report::Plot::new("Step response")
//!     .x_label("t [s]")
//!     .y_label("x [mm]")
//!     .line("filtered", vec![(0.0, 0.0), (1.0, 0.9)])
//!     .save_png("step.png")
//!     .unwrap();
//! ```

pub mod figures;
pub mod quoted;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::path::Path;
use std::sync::Once;

/// Why a report file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("plot `{title}` has no finite data to draw")]
    NoData { title: String },
    #[error("plot `{title}`: a logarithmic axis needs positive values, found {value}")]
    NonPositiveLog { title: String, value: f64 },
    #[error("cannot draw plot `{title}` into {path}: {message}")]
    Draw {
        title: String,
        path: String,
        message: String,
    },
    #[error("cannot write {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("cannot serialise {path}: {source}")]
    Json {
        path: String,
        source: serde_json::Error,
    },
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    Line,
    Points,
    /// A dashed line (for references and bounds).
    Dashed,
}

/// One named series of `(x, y)` points.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
}

/// A 2D plot: a title, axis labels, optional log axes, and series.
#[derive(Clone, Debug, PartialEq)]
pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub size: (u32, u32),
    pub series: Vec<Series>,
}

const FONT: &str = "sans-serif";

/// An axis range `(low, high)`.
type Range = (f64, f64);

fn register_embedded_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is valid TrueType shipped by the crate; a failure here only
        // means text is not drawn, which `draw` reports.
        let _ = register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
    });
}

impl Plot {
    pub fn new(title: impl Into<String>) -> Self {
        Plot {
            title: title.into(),
            x_label: String::new(),
            y_label: String::new(),
            log_x: false,
            log_y: false,
            size: (900, 600),
            series: Vec::new(),
        }
    }

    pub fn x_label(mut self, label: impl Into<String>) -> Self {
        self.x_label = label.into();
        self
    }

    pub fn y_label(mut self, label: impl Into<String>) -> Self {
        self.y_label = label.into();
        self
    }

    /// A logarithmic x axis (all x must be positive).
    pub fn log_x(mut self) -> Self {
        self.log_x = true;
        self
    }

    /// A logarithmic y axis (all y must be positive).
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }

    /// The image size in pixels (default 900 x 600).
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    pub fn series(
        mut self,
        name: impl Into<String>,
        points: Vec<(f64, f64)>,
        style: Style,
    ) -> Self {
        self.series.push(Series {
            name: name.into(),
            points,
            style,
        });
        self
    }

    pub fn line(self, name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        self.series(name, points, Style::Line)
    }

    pub fn points(self, name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        self.series(name, points, Style::Points)
    }

    pub fn dashed(self, name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        self.series(name, points, Style::Dashed)
    }

    /// The data range `((x0, x1), (y0, y1))` over every finite point, padded.
    fn ranges(&self) -> Result<(Range, Range), PlotError> {
        let finite = self
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
        let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
        for &(x, y) in finite {
            if self.log_x && x <= 0.0 {
                return Err(PlotError::NonPositiveLog {
                    title: self.title.clone(),
                    value: x,
                });
            }
            if self.log_y && y <= 0.0 {
                return Err(PlotError::NonPositiveLog {
                    title: self.title.clone(),
                    value: y,
                });
            }
            xs = (xs.0.min(x), xs.1.max(x));
            ys = (ys.0.min(y), ys.1.max(y));
        }
        if !xs.0.is_finite() {
            return Err(PlotError::NoData {
                title: self.title.clone(),
            });
        }
        Ok((pad(xs, self.log_x, false), pad(ys, self.log_y, true)))
    }

    /// Draw the plot into a PNG file.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), PlotError> {
        register_embedded_font();
        let path = path.as_ref();
        let shown = path.display().to_string();
        // Check the data before creating the file.
        self.ranges()?;
        let mut rgb = rgb_buffer(self.size);
        {
            let root = BitMapBackend::with_buffer(&mut rgb, self.size).into_drawing_area();
            root.fill(&WHITE).map_err(|e| self.draw_error(&shown, &e))?;
            self.draw_on(&root, &shown)?;
            root.present().map_err(|e| self.draw_error(&shown, &e))?;
        }
        write_png(path, &rgb, self.size, &self.title)
    }

    fn draw_error(&self, path: &str, e: &dyn std::fmt::Display) -> PlotError {
        PlotError::Draw {
            title: self.title.clone(),
            path: path.to_string(),
            message: e.to_string(),
        }
    }

    /// Draw the plot into `root` (a whole image or one panel of a grid).
    fn draw_on(
        &self,
        root: &DrawingArea<BitMapBackend<'_>, Shift>,
        shown: &str,
    ) -> Result<(), PlotError> {
        let (xr, yr) = self.ranges()?;
        let draw_err = |e: &dyn std::fmt::Display| self.draw_error(shown, e);
        macro_rules! draw_with {
            ($x:expr, $y:expr) => {{
                let mut chart = ChartBuilder::on(root)
                    .caption(&self.title, (FONT, 24))
                    .margin(12)
                    .x_label_area_size(45)
                    .y_label_area_size(70)
                    .build_cartesian_2d($x, $y)
                    .map_err(|e| draw_err(&e))?;
                chart
                    .configure_mesh()
                    .x_desc(&self.x_label)
                    .y_desc(&self.y_label)
                    .label_style((FONT, 14))
                    .draw()
                    .map_err(|e| draw_err(&e))?;
                for (i, s) in self.series.iter().enumerate() {
                    let color = Palette99::pick(i).to_rgba();
                    let pts: Vec<(f64, f64)> = s
                        .points
                        .iter()
                        .copied()
                        .filter(|(x, y)| x.is_finite() && y.is_finite())
                        .collect();
                    let anno = match s.style {
                        Style::Line => chart
                            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                            .map_err(|e| draw_err(&e))?,
                        Style::Dashed => {
                            chart
                                .draw_series(dashes(&pts).into_iter().map(|seg| {
                                    PathElement::new(seg.to_vec(), color.stroke_width(1))
                                }))
                                .map_err(|e| draw_err(&e))?
                        }
                        Style::Points => chart
                            .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, color.filled())))
                            .map_err(|e| draw_err(&e))?,
                    };
                    anno.label(s.name.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                }
                if self.series.iter().any(|s| !s.name.is_empty()) {
                    chart
                        .configure_series_labels()
                        .background_style(WHITE.mix(0.85))
                        .border_style(BLACK)
                        .label_font((FONT, 14))
                        .draw()
                        .map_err(|e| draw_err(&e))?;
                }
            }};
        }
        match (self.log_x, self.log_y) {
            (false, false) => draw_with!(xr.0..xr.1, yr.0..yr.1),
            (true, false) => draw_with!((xr.0..xr.1).log_scale(), yr.0..yr.1),
            (false, true) => draw_with!(xr.0..xr.1, (yr.0..yr.1).log_scale()),
            (true, true) => draw_with!((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale()),
        }
        Ok(())
    }
}

/// Several plots tiled into one PNG, `columns` panels per row, filled left
/// to right (the thesis's multi-part figures, "(a-f)"). Every panel takes
/// the first plot's `size`; each keeps its own title, labels and axes.
pub fn save_panels_png(
    path: impl AsRef<Path>,
    plots: &[Plot],
    columns: usize,
) -> Result<(), PlotError> {
    register_embedded_font();
    let path = path.as_ref();
    let shown = path.display().to_string();
    let Some(first) = plots.first() else {
        return Err(PlotError::NoData {
            title: format!("panels {shown}"),
        });
    };
    for p in plots {
        p.ranges()?;
    }
    let columns = columns.clamp(1, plots.len());
    let rows = plots.len().div_ceil(columns);
    let (w, h) = first.size;
    let size = (w * columns as u32, h * rows as u32);
    let mut rgb = rgb_buffer(size);
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| first.draw_error(&shown, &e))?;
        let panels = root.split_evenly((rows, columns));
        for (p, area) in plots.iter().zip(panels.iter()) {
            p.draw_on(area, &shown)?;
        }
        root.present().map_err(|e| first.draw_error(&shown, &e))?;
    }
    write_png(path, &rgb, size, &first.title)
}

/// An RGB buffer for an image of `size` pixels, for plotters to draw into.
fn rgb_buffer((w, h): (u32, u32)) -> Vec<u8> {
    vec![0; w as usize * h as usize * 3]
}

/// Encode `rgb` as a PNG file with the workspace's `image` crate (plotters'
/// own encoder would pull in a second version of `image` and `png`).
fn write_png(path: &Path, rgb: &[u8], (w, h): (u32, u32), title: &str) -> Result<(), PlotError> {
    image::save_buffer_with_format(
        path,
        rgb,
        w,
        h,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| match e {
        image::ImageError::IoError(source) => PlotError::Io {
            path: path.display().to_string(),
            source,
        },
        other => PlotError::Draw {
            title: title.to_string(),
            path: path.display().to_string(),
            message: other.to_string(),
        },
    })
}

/// Every other twentieth of each segment of a polyline, as short pieces.
fn dashes(pts: &[(f64, f64)]) -> Vec<[(f64, f64); 2]> {
    const PIECES: usize = 20;
    let mut out = Vec::new();
    for w in pts.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        let at = |k: usize| {
            let t = k as f64 / PIECES as f64;
            (x0 + t * (x1 - x0), y0 + t * (y1 - y0))
        };
        out.extend((0..PIECES).step_by(2).map(|k| [at(k), at(k + 1)]));
    }
    out
}

/// Widen a range a little (and make a zero-width range drawable).
fn pad((lo, hi): (f64, f64), log: bool, extra: bool) -> (f64, f64) {
    if log {
        let (lo, hi) = if lo == hi {
            (lo / 2.0, hi * 2.0)
        } else {
            (lo, hi)
        };
        return if extra {
            (lo / 1.2, hi * 1.2)
        } else {
            (lo, hi)
        };
    }
    if lo == hi {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - d, hi + d);
    }
    let d = if extra { (hi - lo) * 0.05 } else { 0.0 };
    (lo - d, hi + d)
}

/// Write `value` as pretty JSON to `path`, creating parent directories.
pub fn write_json<T: serde::Serialize>(path: impl AsRef<Path>, value: &T) -> Result<(), PlotError> {
    let path = path.as_ref();
    let shown = path.display().to_string();
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|source| PlotError::Io {
            path: shown.clone(),
            source,
        })?;
    }
    let text = serde_json::to_string_pretty(value).map_err(|source| PlotError::Json {
        path: shown.clone(),
        source,
    })?;
    std::fs::write(path, text + "\n").map_err(|source| PlotError::Io {
        path: shown,
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("report-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn writes_a_png_with_the_requested_size() {
        let path = tmp("line.png");
        let sine: Vec<(f64, f64)> = (0..100)
            .map(|i| (i as f64 * 0.1, (i as f64 * 0.1).sin()))
            .collect();
        Plot::new("sine")
            .x_label("t")
            .y_label("y")
            .line("sin", sine.clone())
            .points("samples", sine.iter().step_by(10).copied().collect())
            .dashed("ref", vec![(0.0, 0.0), (10.0, 0.0)])
            .size(400, 300)
            .save_png(&path)
            .unwrap();
        let img = image::open(&path).unwrap();
        assert_eq!((img.width(), img.height()), (400, 300));
        // Something other than the white background was drawn.
        let gray = img.to_luma8();
        assert!(gray.pixels().filter(|p| p.0[0] < 128).count() > 500);
    }

    #[test]
    fn log_axes_reject_non_positive_values() {
        let err = Plot::new("bode")
            .log_x()
            .line("g", vec![(0.0, 1.0), (10.0, 2.0)])
            .save_png(tmp("bad.png"))
            .unwrap_err();
        assert!(matches!(err, PlotError::NonPositiveLog { .. }), "{err}");
        let ok = Plot::new("bode")
            .log_x()
            .line("g", vec![(0.1, -3.0), (100.0, -40.0)])
            .save_png(tmp("bode.png"));
        assert!(ok.is_ok(), "{ok:?}");
    }

    #[test]
    fn an_empty_plot_is_an_error_not_a_panic() {
        let err = Plot::new("empty")
            .line("nan", vec![(f64::NAN, 1.0)])
            .save_png(tmp("e.png"));
        assert!(matches!(err, Err(PlotError::NoData { .. })));
    }

    #[test]
    fn panels_are_tiled_into_one_image() {
        let path = tmp("panels.png");
        let ramp: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, i as f64)).collect();
        let panel = |t: &str| Plot::new(t).line("ramp", ramp.clone()).size(300, 200);
        save_panels_png(&path, &[panel("(a)"), panel("(b)"), panel("(c)")], 2).unwrap();
        let img = image::open(&path).unwrap().to_luma8();
        assert_eq!((img.width(), img.height()), (600, 400));
        // Each of the three panels has ink; the empty fourth cell has none.
        let ink = |x0: u32, y0: u32| {
            (x0..x0 + 300)
                .flat_map(|x| (y0..y0 + 200).map(move |y| (x, y)))
                .filter(|&(x, y)| img.get_pixel(x, y).0[0] < 128)
                .count()
        };
        assert!(ink(0, 0) > 200 && ink(300, 0) > 200 && ink(0, 200) > 200);
        assert_eq!(ink(300, 200), 0);
        assert!(matches!(
            save_panels_png(tmp("none.png"), &[], 2),
            Err(PlotError::NoData { .. })
        ));
        let bad = Plot::new("nan").line("x", vec![(f64::NAN, 0.0)]);
        assert!(save_panels_png(tmp("bad-panel.png"), &[panel("ok"), bad], 2).is_err());
    }

    #[test]
    fn json_figures_are_written_with_parent_directories() {
        let path = tmp("sub/dir/fig.json");
        write_json(&path, &serde_json::json!({"a": 1})).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\"a\": 1"));
    }
}
