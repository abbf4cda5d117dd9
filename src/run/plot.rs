//! The learning curve of a run (`curve.svg`): episode score, dense return and — for runs
//! with a discriminator — mean D on agent and expert data against env steps, one panel each.

use anyhow::Context;
use plotters::prelude::*;
use std::path::Path;

/// One point of the curve. D values are NaN where the run has no discriminator (yet).
#[derive(Debug, Clone, Copy)]
pub struct CurvePoint {
    /// Env steps consumed when the point was taken.
    pub env_steps: u64,
    /// Mean episode score over the window.
    pub score: f64,
    /// Mean dense return over the window.
    pub ret: f64,
    /// Mean D on the agent rows of the discriminator's latest training steps.
    pub d_agent: f64,
    /// Mean D on the expert rows of those steps.
    pub d_expert: f64,
    /// Mean D on the learner's fresh batch (what the reward is computed from).
    pub d_batch: f64,
}

/// One line of a panel: its legend, colour and value per point (NaN values are skipped).
type Series<'a> = (&'a str, RGBColor, &'a dyn Fn(&CurvePoint) -> f64);

/// Writes `points` to `path` as an SVG of stacked panels: score, dense return and, when any
/// point has a D value, the discriminator's mean D (agent, expert, learner batch).
pub fn write_curve(path: &Path, title: &str, points: &[CurvePoint]) -> anyhow::Result<()> {
    let has_d = points.iter().any(|p| p.d_agent.is_finite() || p.d_batch.is_finite());
    let height = if has_d { 960 } else { 640 };
    let root = SVGBackend::new(path, (900, height)).into_drawing_area();
    root.fill(&WHITE).context("draw")?;
    let areas = root.split_evenly((if has_d { 3 } else { 2 }, 1));
    let x_max = points.iter().map(|p| p.env_steps).max().unwrap_or(1).max(1) as f64;
    let score: Series = ("score", BLUE, &|p| p.score);
    panel(&areas[0], &format!("{title}: episode score"), x_max, points, &[score], (0.0, 100.0))?;
    let (lo, hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.ret), hi.max(p.ret)));
    let (lo, hi) = if lo.is_finite() && hi > lo { (lo, hi) } else { (-1.0, 0.0) };
    let ret: Series = ("dense return", RED, &|p| p.ret);
    panel(&areas[1], "dense return", x_max, points, &[ret], (lo, hi + (hi - lo) * 0.05))?;
    if has_d {
        let lines: [Series; 3] = [
            ("D on expert rows", GREEN, &|p| p.d_expert),
            ("D on agent rows (D's training)", RED, &|p| p.d_agent),
            ("D on the learner's batch", BLUE, &|p| p.d_batch),
        ];
        panel(&areas[2], "discriminator: mean D", x_max, points, &lines, (0.0, 1.0))?;
    }
    root.present().with_context(|| format!("write {}", path.display()))
}

fn panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    caption: &str,
    x_max: f64,
    points: &[CurvePoint],
    lines: &[Series],
    (y_lo, y_hi): (f64, f64),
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
    for &(label, color, y) in lines {
        let xy = points.iter().map(|p| (p.env_steps as f64, y(p))).filter(|(_, v)| v.is_finite());
        chart
            .draw_series(LineSeries::new(xy, color))
            .context("series")?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
    }
    if lines.len() > 1 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .context("legend")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(env_steps: u64, d: f64) -> CurvePoint {
        CurvePoint { env_steps, score: 10.0, ret: -5.0, d_agent: d, d_expert: 1.0 - d, d_batch: d }
    }

    #[test]
    fn the_d_panel_appears_only_with_a_discriminator() {
        let dir = std::env::temp_dir().join(format!("trgail-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let with = dir.join("with.svg");
        write_curve(&with, "t", &[point(0, f64::NAN), point(100, 0.3), point(200, 0.2)]).unwrap();
        let svg = std::fs::read_to_string(&with).unwrap();
        assert!(svg.contains("discriminator: mean D") && svg.contains("D on expert rows"), "no D panel");
        let without = dir.join("without.svg");
        write_curve(&without, "t", &[point(0, f64::NAN), point(100, f64::NAN)]).unwrap();
        assert!(!std::fs::read_to_string(&without).unwrap().contains("mean D"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
