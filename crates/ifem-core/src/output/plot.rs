//! PNG line plots of time series (plotters, bitmap backend). The font (DejaVu Sans, in
//! `assets/`) is compiled in, so plotting needs no system font.
//!
//! ```no_run
//! ifem_core::output::plot::line_plot(
//!     std::path::Path::new("mu.png"), "µ_eff", "t (s)", "µ_eff (Pa·s)", &[(0.0, 1e-3), (1.0, 2e-3)],
//! ).unwrap();
//! ```

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use crate::CoreError;
use crate::output::{io_error, write_atomic};

const FONT: &[u8] = include_bytes!("../../../../assets/DejaVuSans.ttf");
const FAMILY: &str = "ifem-sans";
/// Plot size in pixels.
pub const SIZE: (u32, u32) = (900, 560);

fn register_font() -> Result<(), CoreError> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        result = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
            .map_err(|_| CoreError::invalid("plot.font", "the embedded DejaVu Sans font could not be read"));
    });
    result
}

/// Draws `points` as a line with markers and writes the PNG atomically to `path`.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64)],
) -> Result<(), CoreError> {
    register_font()?;
    let finite: Vec<(f64, f64)> =
        points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite()).collect();
    if finite.is_empty() {
        return Err(CoreError::invalid("plot", format!("{title}: no finite points to plot")));
    }
    let range = |v: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
        let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.05 * lo.abs().max(1e-30) };
        (lo - pad)..(hi + pad)
    };
    let xr = range(&mut finite.iter().map(|p| p.0));
    let yr = range(&mut finite.iter().map(|p| p.1));
    // plotters' encoder picks the format from the extension: render to a hidden `.png` next to
    // the target, then rename (an interrupted run never leaves a half-written plot)
    let name = path.file_name().ok_or_else(|| io_error(path, "not a file name"))?.to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.partial.png"));
    let draw = |e: String| io_error(path, format!("{title}: {e}"));
    {
        let root = BitMapBackend::new(&tmp, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw(e.to_string()))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FAMILY, 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(90)
            .build_cartesian_2d(xr, yr)
            .map_err(|e| draw(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 17))
            .y_label_formatter(&|v| format!("{v:.4e}"))
            .draw()
            .map_err(|e| draw(e.to_string()))?;
        chart
            .draw_series(LineSeries::new(finite.iter().copied(), BLUE.stroke_width(2)))
            .map_err(|e| draw(e.to_string()))?;
        if finite.len() <= 200 {
            chart
                .draw_series(finite.iter().map(|&p| Circle::new(p, 3, BLUE.filled())))
                .map_err(|e| draw(e.to_string()))?;
        }
        root.present().map_err(|e| draw(e.to_string()))?;
    }
    let bytes = std::fs::read(&tmp).map_err(|e| io_error(&tmp, e))?;
    let _ = std::fs::remove_file(&tmp);
    write_atomic(path, &bytes)
}
