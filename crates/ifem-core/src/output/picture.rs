//! A picture of the cells (PNG): each cell's outer-surface triangles projected on the shear
//! plane (x, y) as a wireframe, one colour per cell, on equal scales in x and y.

use std::path::Path;

use crate::CoreError;
use crate::coupling::Simulation;
use crate::output::plot::{Figure, SIZE, Series, Style, figure};

/// Chart area's width over height in pixels (the plot less its title, caption and tick labels).
const ASPECT: f64 = (SIZE.0 as f64 - 130.0) / (SIZE.1 as f64 - 140.0);

/// Writes the picture of `sim`'s cells at its present time to `path`; nothing without cells.
pub fn cells_picture(path: &Path, sim: &Simulation, caption: &str) -> Result<(), CoreError> {
    let Some(cells) = sim.cells() else { return Ok(()) };
    let mut series: Vec<Series> = cells
        .positions
        .iter()
        .enumerate()
        .map(|(c, x)| {
            let s = cells.model.surface_positions(x);
            let pts: Vec<(f64, f64)> = cells
                .model
                .membrane
                .surface
                .triangles
                .iter()
                .flat_map(|t| [t[0], t[1], t[1], t[2], t[2], t[0]])
                .map(|i| (s[i].x, s[i].y))
                .collect();
            Series::new(format!("cell {c}"), &pts, Style::Segments)
        })
        .collect();
    // a window around the cells with the chart's aspect, so that x and y share one scale
    let all = || series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = all().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (y0, y1) = all().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let half_h = (0.5 * (y1 - y0)).max(0.5 * (x1 - x0) / ASPECT) * 1.1 + 0.5;
    let half_w = half_h * ASPECT;
    let frame = [(cx - half_w, cy - half_h), (cx + half_w, cy + half_h)];
    series.push(Series::new("", &frame, Style::Dots));
    let fig = Figure {
        title: format!("cells at t = {:.4} s (projected on the shear plane)", sim.time),
        caption: caption.into(),
        x_label: "x (µm, flow)".into(),
        y_label: "y (µm, shear gradient)".into(),
        series,
        notes: Vec::new(),
    };
    figure(path, &fig)
}
