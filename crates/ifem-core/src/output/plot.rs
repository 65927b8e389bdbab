//! PNG plots (plotters, bitmap backend): [`line_plot`] for one series, [`figure`] for several
//! (our result beside a reference or a fit, error bars, a caption naming the parameter set and
//! notes under the chart). The font (DejaVu Sans, in `assets/`) is compiled in, so plotting
//! needs no system font. Tick labels are plain numbers with as many decimals as the tick spacing
//! needs ([`TickFormat`]: `9.5`, `0.0012`, not `9.5000e0`).
//!
//! ```no_run
//! ifem_core::output::plot::line_plot(
//!     std::path::Path::new("mu.png"), "µ_eff", "t (s)", "µ_eff (Pa·s)", &[(0.0, 1e-3), (1.0, 2e-3)],
//! ).unwrap();
//! ```

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::CoreError;
use crate::output::{io_error, write_atomic};

const FONT: &[u8] = include_bytes!("../../../../assets/DejaVuSans.ttf");
const FAMILY: &str = "ifem-sans";
/// Plot size in pixels (a [`figure`] with a legend or notes grows downwards by their lines).
pub const SIZE: (u32, u32) = (900, 560);
/// Tick labels per axis, at most.
pub const TICKS: usize = 8;
/// Height of one legend or note line under the chart (pixels).
const LINE_H: u32 = 19;
/// Characters per note line before it wraps (DejaVu Sans 14 px on 900 px).
const NOTE_WIDTH: usize = 128;

fn register_font() -> Result<(), CoreError> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        result = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
            .map_err(|_| CoreError::invalid("plot.font", "the embedded DejaVu Sans font could not be read"));
    });
    result
}

/// How the tick labels of one axis print: plain decimals, as many as the tick spacing needs
/// (spacing 0.5 → one decimal, 0.0002 → four); scientific with one exponent for the whole axis
/// only when the numbers are at least 1e6 or the spacing is below 1e-5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickFormat {
    step: f64,
    decimals: usize,
    exponent: Option<i32>,
}

/// log10 rounded down, robust to 0.1 being a hair below a power of ten.
fn decade(v: f64) -> i32 {
    (v.abs().log10() + 1e-9).floor() as i32
}

/// The tick spacing plotters chooses for `[lo, hi]`: the finest of 1, 2, 5 × 10^k with at most
/// `ticks` multiples inside the range.
fn tick_step(lo: f64, hi: f64, ticks: usize) -> f64 {
    let span = hi - lo;
    let count = |s: f64| ((hi / s + 1e-9).floor() - (lo / s - 1e-9).ceil()) as i64 + 1;
    let mut step = 10f64.powi(decade(span) + 1);
    for k in 0..60 {
        let next = step / [2.0, 2.5, 2.0][k % 3];
        if count(next) > ticks.max(1) as i64 {
            break;
        }
        step = next;
    }
    step
}

impl TickFormat {
    /// The format for an axis over `[lo, hi]` with at most [`TICKS`] labels.
    pub fn for_range(lo: f64, hi: f64) -> Self {
        Self::with_ticks(lo, hi, TICKS)
    }

    /// The format for an axis over `[lo, hi]` with at most `ticks` labels.
    pub fn with_ticks(lo: f64, hi: f64, ticks: usize) -> Self {
        let (lo, hi) = (lo.min(hi), lo.max(hi));
        let magnitude = lo.abs().max(hi.abs());
        let step = if !(lo.is_finite() && hi.is_finite()) || magnitude == 0.0 {
            1.0
        } else if hi - lo <= 1e-12 * magnitude {
            // one value: four significant digits of it
            10f64.powi(decade(magnitude) - 3)
        } else {
            tick_step(lo, hi, ticks)
        };
        let step_decade = decade(step);
        if magnitude >= 1e6 || step < 1e-5 {
            let e = decade(magnitude);
            Self { step, decimals: (e - step_decade).max(0) as usize, exponent: Some(e) }
        } else {
            Self { step, decimals: (-step_decade).max(0) as usize, exponent: None }
        }
    }

    /// The label of `v`: its ticks' decimals, more (up to three) when `v` is not a multiple of
    /// the spacing.
    pub fn label(&self, v: f64) -> String {
        if !v.is_finite() {
            return format!("{v}");
        }
        // no "-0.0" for a tick that rounding put a hair below zero
        let v = if v.abs() < 1e-9 * self.step { 0.0 } else { v };
        let scaled = self.exponent.map_or(v, |e| v / 10f64.powi(e));
        let mut d = self.decimals;
        for extra in 0..=3 {
            let s = scaled * 10f64.powi((self.decimals + extra) as i32);
            d = self.decimals + extra;
            if (s - s.round()).abs() <= 1e-6 * s.abs().max(1.0) {
                break;
            }
        }
        match self.exponent {
            Some(_) if v == 0.0 => "0".into(),
            Some(e) => format!("{scaled:.d$}e{e}"),
            None => format!("{scaled:.d$}"),
        }
    }
}

/// The tick label of `v` on an axis over `[lo, hi]` ([`TickFormat::for_range`]).
pub fn tick_label(v: f64, lo: f64, hi: f64) -> String {
    TickFormat::for_range(lo, hi).label(v)
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// A solid line with markers (markers left out above 200 points).
    #[default]
    Line,
    /// A dashed line without markers: a fit, a trend or a reference value.
    Dashed,
    /// Markers only (larger): a reference point.
    Markers,
    /// Small dots only: a cloud of points.
    Dots,
    /// Thin line segments between points `2k` and `2k + 1` (a wireframe).
    Segments,
}

/// One series of a [`figure`].
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Legend text (empty: no legend entry).
    pub label: String,
    /// The points; non-finite ones are left out.
    pub points: Vec<(f64, f64)>,
    /// Empty, or one half-width per point: drawn as a bar `y ± e`.
    pub y_err: Vec<f64>,
    /// Empty, or one short text per point, drawn beside it.
    pub point_labels: Vec<String>,
    /// Line, dashed or markers.
    pub style: Style,
}

impl Series {
    /// A series of `points` drawn as `style`.
    pub fn new(label: impl Into<String>, points: &[(f64, f64)], style: Style) -> Self {
        Self { label: label.into(), points: points.to_vec(), style, ..Self::default() }
    }

    /// With error bars `y ± e` (one `e` per point).
    pub fn with_errors(mut self, y_err: Vec<f64>) -> Self {
        self.y_err = y_err;
        self
    }

    /// With a text beside every point.
    pub fn with_point_labels(mut self, labels: Vec<String>) -> Self {
        self.point_labels = labels;
        self
    }
}

/// A plot of several series: title, caption (the parameter set), axis titles with units,
/// series, and notes (where a value comes from, what is not drawn and why) under the chart.
#[derive(Debug, Clone, Default)]
pub struct Figure {
    /// Top line.
    pub title: String,
    /// Second line, smaller: the parameter set of the data.
    pub caption: String,
    /// Abscissa title, with units.
    pub x_label: String,
    /// Ordinate title, with units.
    pub y_label: String,
    /// Drawn in order, colours from a fixed palette.
    pub series: Vec<Series>,
    /// Lines of text under the legend (wrapped).
    pub notes: Vec<String>,
}

const PALETTE: [RGBColor; 5] = [
    RGBColor(31, 90, 180),
    RGBColor(200, 50, 40),
    RGBColor(40, 140, 70),
    RGBColor(130, 70, 170),
    RGBColor(90, 90, 90),
];

/// Draws `points` as a line with markers and writes the PNG atomically to `path`.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64)],
) -> Result<(), CoreError> {
    figure(
        path,
        &Figure {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: vec![Series::new("", points, Style::Line)],
            ..Figure::default()
        },
    )
}

/// Splits `text` into lines of at most `width` characters at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split_whitespace() {
        let last = lines.last_mut().expect("one line");
        if !last.is_empty() && last.chars().count() + 1 + word.chars().count() > width {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}

/// The series with their non-finite points (and those points' bars and labels) left out.
fn finite_series(series: &[Series]) -> Vec<Series> {
    series
        .iter()
        .map(|s| {
            let keep: Vec<usize> = (0..s.points.len())
                .filter(|&i| {
                    let (x, y) = s.points[i];
                    x.is_finite() && y.is_finite() && s.y_err.get(i).is_none_or(|e| e.is_finite())
                })
                .collect();
            Series {
                label: s.label.clone(),
                points: keep.iter().map(|&i| s.points[i]).collect(),
                y_err: if s.y_err.len() == s.points.len() {
                    keep.iter().map(|&i| s.y_err[i].abs()).collect()
                } else {
                    Vec::new()
                },
                point_labels: if s.point_labels.len() == s.points.len() {
                    keep.iter().map(|&i| s.point_labels[i].clone()).collect()
                } else {
                    Vec::new()
                },
                style: s.style,
            }
        })
        .collect()
}

/// A padded range around the values.
fn padded(v: &mut dyn Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    let pad = if hi > lo { 0.06 * (hi - lo) } else { 0.05 * lo.abs().max(1e-30) };
    (lo - pad, hi + pad)
}

/// Draws a [`Figure`] and writes the PNG atomically to `path`.
pub fn figure(path: &Path, fig: &Figure) -> Result<(), CoreError> {
    register_font()?;
    let title = fig.title.as_str();
    let series = finite_series(&fig.series);
    if series.iter().all(|s| s.points.is_empty()) {
        return Err(CoreError::invalid("plot", format!("{title}: no finite points to plot")));
    }
    let (x0, x1) = padded(&mut series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y0, y1) = padded(&mut series.iter().flat_map(|s| {
        s.points.iter().enumerate().flat_map(|(i, p)| {
            let e = s.y_err.get(i).copied().unwrap_or(0.0);
            [p.1 - e, p.1 + e]
        })
    }));
    let (xf, yf) = (TickFormat::for_range(x0, x1), TickFormat::for_range(y0, y1));
    let legend: Vec<(usize, &Series)> =
        series.iter().enumerate().filter(|(_, s)| !s.label.is_empty()).collect();
    let notes: Vec<String> = fig.notes.iter().flat_map(|n| wrap(n, NOTE_WIDTH)).collect();
    let lines = (legend.len() + notes.len()) as u32;
    let footer = if lines > 0 { 10 + LINE_H * lines } else { 0 };
    let size = (SIZE.0, SIZE.1 + footer);
    // plotters' encoder picks the format from the extension: render to a hidden `.png` next to
    // the target, then rename (an interrupted run never leaves a half-written plot)
    let name = path.file_name().ok_or_else(|| io_error(path, "not a file name"))?.to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.partial.png"));
    let draw = |e: String| io_error(path, format!("{title}: {e}"));
    {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw(e.to_string()))?;
        let (upper, bottom) = root.split_vertically(SIZE.1);
        let mut area = upper.titled(title, (FAMILY, 20)).map_err(|e| draw(e.to_string()))?;
        if !fig.caption.is_empty() {
            area = area
                .titled(&fig.caption, (FAMILY, 15).into_font().color(&RGBColor(60, 60, 60)))
                .map_err(|e| draw(e.to_string()))?;
        }
        let mut chart = ChartBuilder::on(&area)
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| draw(e.to_string()))?;
        let (fx, fy) = (|v: &f64| xf.label(*v), |v: &f64| yf.label(*v));
        chart
            .configure_mesh()
            .x_desc(fig.x_label.as_str())
            .y_desc(fig.y_label.as_str())
            .x_labels(TICKS)
            .y_labels(TICKS)
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 17))
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .draw()
            .map_err(|e| draw(e.to_string()))?;
        let cap = 0.006 * (x1 - x0);
        for (k, s) in series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let pts = s.points.iter().copied();
            match s.style {
                Style::Line => {
                    chart
                        .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                        .map_err(|e| draw(e.to_string()))?;
                    if s.points.len() <= 200 {
                        chart
                            .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                            .map_err(|e| draw(e.to_string()))?;
                    }
                }
                Style::Dashed => {
                    chart
                        .draw_series(DashedLineSeries::new(pts, 10, 6, color.stroke_width(2)))
                        .map_err(|e| draw(e.to_string()))?;
                }
                Style::Segments => {
                    let segments = s
                        .points
                        .chunks_exact(2)
                        .map(|p| PathElement::new(vec![p[0], p[1]], color.stroke_width(1)));
                    chart.draw_series(segments).map_err(|e| draw(e.to_string()))?;
                }
                Style::Markers | Style::Dots => {
                    let r = if s.style == Style::Dots { 1 } else { 6 };
                    chart
                        .draw_series(s.points.iter().map(|&p| Circle::new(p, r, color.filled())))
                        .map_err(|e| draw(e.to_string()))?;
                }
            }
            for (&(x, y), &e) in s.points.iter().zip(&s.y_err) {
                let bars = [
                    vec![(x, y - e), (x, y + e)],
                    vec![(x - cap, y - e), (x + cap, y - e)],
                    vec![(x - cap, y + e), (x + cap, y + e)],
                ];
                chart
                    .draw_series(bars.into_iter().map(|b| PathElement::new(b, color.stroke_width(1))))
                    .map_err(|e| draw(e.to_string()))?;
            }
            for (&p, text) in s.points.iter().zip(&s.point_labels) {
                let label = EmptyElement::at(p)
                    + Text::new(text.clone(), (9, -18), (FAMILY, 13).into_font().color(&color));
                chart.draw_series(std::iter::once(label)).map_err(|e| draw(e.to_string()))?;
            }
        }
        footer_lines(&bottom, &legend, &notes).map_err(|e| draw(e.to_string()))?;
        root.present().map_err(|e| draw(e.to_string()))?;
    }
    let bytes = std::fs::read(&tmp).map_err(|e| io_error(&tmp, e))?;
    let _ = std::fs::remove_file(&tmp);
    write_atomic(path, &bytes)
}

/// The legend (a sample of each labelled series and its text) and the notes, one per line.
fn footer_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    legend: &[(usize, &Series)],
    notes: &[String],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let row = |j: usize| 4 + (LINE_H as i32) * j as i32;
    for (j, (k, s)) in legend.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let (y, mid) = (row(j), row(j) + 9);
        match s.style {
            Style::Line => {
                area.draw(&PathElement::new(vec![(24, mid), (60, mid)], color.stroke_width(2)))?;
                area.draw(&Circle::new((42, mid), 3, color.filled()))?;
            }
            Style::Dashed => {
                for x in [24, 40, 56] {
                    area.draw(&PathElement::new(vec![(x, mid), (x + 9, mid)], color.stroke_width(2)))?;
                }
            }
            Style::Markers => area.draw(&Circle::new((42, mid), 6, color.filled()))?,
            Style::Dots => area.draw(&Circle::new((42, mid), 3, color.filled()))?,
            Style::Segments => {
                area.draw(&PathElement::new(vec![(24, mid), (60, mid)], color.stroke_width(1)))?
            }
        }
        if !s.y_err.is_empty() {
            area.draw(&PathElement::new(vec![(42, mid - 7), (42, mid + 7)], color.stroke_width(1)))?;
        }
        area.draw(&Text::new(s.label.clone(), (72, y), (FAMILY, 15).into_font()))?;
    }
    for (j, n) in notes.iter().enumerate() {
        let y = row(legend.len() + j) + 1;
        area.draw(&Text::new(n.clone(), (24, y), (FAMILY, 14).into_font().color(&RGBColor(60, 60, 60))))?;
    }
    Ok(())
}
