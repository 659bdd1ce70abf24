//! `fig_local_exponents`: the local exponents d ln q / d ln v of V, d and Y between adjacent
//! speeds ([`crate::fit::local_exponents`]) against the window's speed, one series per regime,
//! with the paper's exponents as dashed levels. A power law is a flat line here; the paper's
//! exponents are lines "to guide the eye" over 5–200 m/s [P Figs. 5, 6, 9].

use super::{COLORS, DrawPanel, PlotError, SideBySide, Series, draw_legend, register_fonts, render_figure, span, tick};
use crate::fit::{LOCAL_QUANTITIES, Run, local_exponents};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// A panel with a log speed axis and a linear exponent axis.
struct SlopePanel {
    title: String,
    series: Vec<Series>,
    /// Dashed levels (label, exponent): the paper's.
    levels: Vec<(String, f64)>,
}

impl DrawPanel for SlopePanel {
    fn draw_on<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw_slopes(area, self)
    }
}

fn draw_slopes<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &SlopePanel) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let xs: Vec<f64> = p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)).collect();
    if xs.is_empty() {
        area.draw(&Text::new(format!("{}: no data", p.title), (30, 30), ("sans-serif", 16).into_font())).map_err(e)?;
        return Ok(());
    }
    let (x0, x1) = span(&xs);
    let ys = p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1).chain(s.errors.iter().flat_map(|b| [b.1, b.2])));
    let (lo, hi) = ys.chain(p.levels.iter().map(|l| l.1)).fold((0.0f64, 0.0f64), |(lo, hi), y| (lo.min(y), hi.max(y)));
    let pad = 0.08 * (hi - lo).max(0.5);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(52)
        .build_cartesian_2d((x0..x1).log_scale(), (lo - pad)..(hi + pad))
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("v (m/s), geometric mean of the window")
        .y_desc("d ln q / d ln v")
        .x_labels(6)
        .y_labels(8)
        .x_label_formatter(&tick)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(e)?;
    for (k, (label, y)) in p.levels.iter().enumerate() {
        let style = if k == 0 { BLACK.stroke_width(1) } else { COLORS[3].stroke_width(1) };
        chart
            .draw_series(DashedLineSeries::new(vec![(x0, *y), (x1, *y)], 6, 4, style))
            .map_err(e)?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], style));
    }
    for s in &p.series {
        let color = s.color;
        chart.draw_series(s.points.iter().map(|&q| Circle::new(q, 3, color.filled()))).map_err(e)?;
        chart
            .draw_series(s.errors.iter().map(|&(x, lo, hi)| ErrorBar::new_vertical(x, lo, 0.5 * (lo + hi), hi, color.stroke_width(1), 6)))
            .map_err(e)?;
        chart
            .draw_series(LineSeries::new(s.points.iter().copied(), color.stroke_width(2)))
            .map_err(e)?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2)));
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
}

/// The figure of the local exponents of `runs` (the fits' runs), with ±1 standard error over
/// the projectile sizes of a regime; nothing when fewer than two speeds have finished.
pub fn plot_local_exponents(dir: &Path, runs: &[Run], np_split: u32) -> Result<Vec<PathBuf>, PlotError> {
    let windows = local_exponents(runs, np_split);
    if windows.is_empty() {
        return Ok(Vec::new());
    }
    let regimes = [format!("N_p < {np_split}"), format!("N_p ≥ {np_split}")];
    let panels = LOCAL_QUANTITIES
        .iter()
        .enumerate()
        .map(|(q, (_, symbol, paper))| {
            let series = regimes
                .iter()
                .enumerate()
                .map(|(regime, label)| {
                    // The regime's first colour is black's partner in the levels: blue, then red.
                    let mut s = Series::new(label.clone(), COLORS[regime * 3]);
                    for w in &windows {
                        let slopes = &w.slopes[q][regime];
                        if slopes.is_empty() {
                            continue;
                        }
                        let x = (w.lo_m_s * w.hi_m_s).sqrt();
                        let n = slopes.len() as f64;
                        let mean = slopes.iter().sum::<f64>() / n;
                        s.points.push((x, mean));
                        if slopes.len() > 1 {
                            let se = (slopes.iter().map(|k| (k - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
                            s.errors.push((x, mean - se, mean + se));
                        }
                    }
                    s
                })
                .collect();
            // One level where both regimes share the paper's exponent (ε = 1).
            let levels = if paper[1] == paper[0] {
                vec![(format!("paper: {}", paper[0]), fraction(paper[0]))]
            } else {
                (0..2).map(|k| (format!("paper, {}: {}", regimes[k], paper[k]), fraction(paper[k]))).collect()
            };
            SlopePanel { title: format!("({}) {symbol} between adjacent speeds", ['a', 'b', 'c'][q]), series, levels }
        })
        .collect();
    register_fonts();
    std::fs::create_dir_all(dir).map_err(|e| PlotError::Io(dir.display().to_string(), e))?;
    render_figure(dir, "fig_local_exponents", &SideBySide(panels))
}

/// "4/3" → 1.333…, "1" → 1.
fn fraction(text: &str) -> f64 {
    match text.split_once('/') {
        Some((a, b)) => a.parse::<f64>().unwrap_or(f64::NAN) / b.parse::<f64>().unwrap_or(f64::NAN),
        None => text.parse().unwrap_or(f64::NAN),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(np: u32, v: f64) -> Run {
        let n = f64::from(np);
        Run {
            np,
            v_m_s: v,
            energy_j: 0.5 * n * 3.68e-15 * v * v,
            volume_m3: 1e-17 * v * n,
            depth_m: 2e-6 * v.cbrt() * n.cbrt(),
            radius_m: 5e-6,
            aspect_ratio: 1.0,
            ejecta_yield: v * n.cbrt(),
            spectrum: false,
            energies_j: vec![],
            mean_origin_depth_m: None,
            box_limited: false,
        }
    }

    /// Drawn with its three panels, both regimes and the paper's levels (one where the regimes
    /// share it) from two speeds; nothing from one.
    #[test]
    fn local_exponent_figure_has_the_papers_levels() {
        let dir = tempfile::tempdir().unwrap();
        assert!(plot_local_exponents(dir.path(), &[run(10, 25.0), run(200, 25.0)], 100).unwrap().is_empty());
        let runs: Vec<Run> = [10, 50, 200, 500].iter().flat_map(|&np| [25.0, 50.0, 100.0].map(|v| run(np, v))).collect();
        let files = plot_local_exponents(dir.path(), &runs, 100).unwrap();
        assert_eq!(files.len(), 2);
        let svg = std::fs::read_to_string(dir.path().join("fig_local_exponents.svg")).unwrap();
        for text in ["(a) α of V between adjacent speeds", "(c) ε of Y", "paper, N_p ≥ 100: 4/3", "paper, N_p &lt; 100: 1/3", "N_p ≥ 100"] {
            assert!(svg.contains(text), "{text}");
        }
        assert!(svg.contains("paper: 1") && !svg.contains("paper, N_p ≥ 100: 1"), "Y's regimes share the paper's ε = 1: one level");
        assert_eq!((fraction("4/9"), fraction("1")), (4.0 / 9.0, 1.0));
    }
}
