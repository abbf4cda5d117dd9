//! The learning curve of a run (`curve.svg`): episode score and return
//! against env steps, one panel each.

use anyhow::Context;
use plotters::prelude::*;
use std::path::Path;

/// One point of the curve.
#[derive(Debug, Clone, Copy)]
pub struct CurvePoint {
    /// Env steps consumed when the point was taken.
    pub env_steps: u64,
    /// Mean episode score over the window.
    pub score: f64,
    /// Mean dense return over the window.
    pub ret: f64,
}

/// Writes `points` to `path` as an SVG with two stacked panels.
pub fn write_curve(path: &Path, title: &str, points: &[CurvePoint]) -> anyhow::Result<()> {
    let root = SVGBackend::new(path, (900, 640)).into_drawing_area();
    root.fill(&WHITE).context("draw")?;
    let (top, bottom) = root.split_vertically(320);
    let x_max = points.iter().map(|p| p.env_steps).max().unwrap_or(1).max(1) as f64;
    panel(&top, &format!("{title}: episode score"), x_max, points, |p| p.score, (0.0, 100.0), &BLUE)?;
    let (lo, hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.ret), hi.max(p.ret)));
    let (lo, hi) = if lo.is_finite() && hi > lo { (lo, hi) } else { (-1.0, 0.0) };
    panel(&bottom, "dense return", x_max, points, |p| p.ret, (lo, hi + (hi - lo) * 0.05), &RED)?;
    root.present().with_context(|| format!("write {}", path.display()))
}

fn panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    caption: &str,
    x_max: f64,
    points: &[CurvePoint],
    y: impl Fn(&CurvePoint) -> f64,
    (y_lo, y_hi): (f64, f64),
    color: &RGBColor,
) -> anyhow::Result<()> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(32)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..x_max, y_lo..y_hi)
        .context("chart")?;
    chart
        .configure_mesh()
        .x_desc("env steps")
        .x_label_formatter(&|x| format!("{:.0}k", x / 1000.0))
        .draw()
        .context("mesh")?;
    chart
        .draw_series(LineSeries::new(points.iter().map(|p| (p.env_steps as f64, y(p))), color))
        .context("series")?;
    Ok(())
}
