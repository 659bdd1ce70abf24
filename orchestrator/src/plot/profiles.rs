//! The figure like the paper's Fig. 3: the exemplary impact's relative density in the column
//! below the impact point and in the shells around it, on linear axes [P §3.1, Fig. 3].

use super::{COLORS, DrawPanel, PlotError, SideBySide, Series, draw_legend, register_fonts, render_figure};
use crate::report::paper::ProfileState;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// A panel on linear axes: series of points and curves, and horizontal reference levels.
struct LinearPanel {
    title: String,
    x_label: String,
    y_label: String,
    series: Vec<Series>,
    /// Dashed horizontal lines (label, y).
    levels: Vec<(String, f64)>,
}

impl DrawPanel for LinearPanel {
    fn draw_on<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw_linear(area, self)
    }
}

fn draw_linear<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &LinearPanel) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let all: Vec<(f64, f64)> = p.series.iter().flat_map(|s| s.points.iter().chain(&s.curve)).copied().filter(|q| q.0.is_finite() && q.1.is_finite()).collect();
    if all.is_empty() {
        area.draw(&Text::new(format!("{}: no data", p.title), (30, 30), ("sans-serif", 16).into_font())).map_err(e)?;
        return Ok(());
    }
    let x1 = all.iter().map(|q| q.0).fold(0.0, f64::max);
    let y1 = all.iter().map(|q| q.1).chain(p.levels.iter().map(|l| l.1)).fold(0.0, f64::max) * 1.08;
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(52)
        .build_cartesian_2d(0.0..x1 * 1.02, 0.0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_labels(8)
        .y_labels(8)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(e)?;
    for (label, y) in &p.levels {
        let drawn = chart.draw_series(DashedLineSeries::new(vec![(0.0, *y), (x1 * 1.02, *y)], 6, 4, BLACK.stroke_width(1))).map_err(e)?;
        if !label.is_empty() {
            drawn.label(label.clone()).legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK));
        }
    }
    for s in &p.series {
        let color = s.color;
        chart.draw_series(s.points.iter().map(|&q| Circle::new(q, 2, color.mix(0.55).filled()))).map_err(e)?;
        let line = chart.draw_series(LineSeries::new(s.curve.iter().copied(), color.stroke_width(2))).map_err(e)?;
        if !s.label.is_empty() {
            line.label(s.label.clone()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2)));
        }
    }
    draw_legend(&mut chart, SeriesLabelPosition::LowerRight)
}

/// The times the paper discusses (µs): the column at 2 and 20 µs [P §3.1, Fig. 3a], the shells
/// also at the times of Figs. 1–2 (5, 10 µs), as far as the study has states at them.
const COLUMN_TIMES_US: [f64; 2] = [2.0, 20.0];
const SHELL_TIMES_US: [f64; 4] = [2.0, 5.0, 10.0, 20.0];

/// `fig3_compaction`: (a) the column — φ_after/φ̄ of each 1 µm bin (dots, the paper's quantity)
/// and 1 + the 5 µm running mean of the compaction below the crater floor (line, what report rows
/// 9–10 read), with the paper's ≈ +20 % (2 µs) and ≈ +10 % (20 µs); (b) the 5 µm shells'
/// φ_after/φ̄ (line and dots), with the paper's ≈ +25 % at 2 µs. Nothing is drawn without a
/// state at one of those times.
pub fn plot_compaction(dir: &Path, states: &[ProfileState]) -> Result<Vec<PathBuf>, PlotError> {
    let at = |t_us: f64| states.iter().find(|s| (s.t_s * 1e6 - t_us).abs() <= 0.02 * t_us);
    let mut column = LinearPanel {
        title: "(a) column below the impact point (10 µm square)".into(),
        x_label: "depth below the original surface (µm)".into(),
        y_label: "relative density φ / φ_mean".into(),
        series: vec![],
        levels: vec![("paper: +20 % at 2 µs, +10 % at 20 µs".into(), 1.2), (String::new(), 1.1)],
    };
    for (i, &t) in COLUMN_TIMES_US.iter().enumerate() {
        let Some(s) = at(t) else { continue };
        let mut series = Series::new(format!("{t} µs (line: 5 µm mean below the floor)"), COLORS[i]);
        series.points = s.column.iter().map(|q| (q.0 * 1e6, q.1)).collect();
        series.curve = s.column_mean.iter().map(|q| (q.0 * 1e6, q.1)).collect();
        column.series.push(series);
    }
    let mut shells = LinearPanel {
        title: "(b) 5 µm shells around the impact point".into(),
        x_label: "distance from the impact point (µm)".into(),
        y_label: "relative density φ / φ_mean".into(),
        series: vec![],
        levels: vec![("paper: +25 % at 2 µs".into(), 1.25)],
    };
    for (i, &t) in SHELL_TIMES_US.iter().enumerate() {
        let Some(s) = at(t) else { continue };
        let mut series = Series::new(format!("{t} µs"), COLORS[i]);
        series.points = s.shells.iter().map(|q| (q.0 * 1e6, q.1)).collect();
        series.curve = series.points.clone();
        shells.series.push(series);
    }
    if column.series.is_empty() && shells.series.is_empty() {
        return Ok(Vec::new());
    }
    register_fonts();
    std::fs::create_dir_all(dir).map_err(|e| PlotError::Io(dir.display().to_string(), e))?;
    render_figure(dir, "fig3_compaction", &SideBySide(vec![column, shells]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A state at `t_us` whose column is φ/φ̄ = 1.3 from 20 to 30 µm and 1 below, cavity above.
    fn state(t_us: f64) -> ProfileState {
        let column: Vec<(f64, f64)> = (0..60).map(|k| ((k as f64 + 0.5) * 1e-6, if k < 20 { 0.0 } else if k < 30 { 1.3 } else { 1.0 })).collect();
        let column_mean = column.iter().filter(|q| q.0 > 20e-6).copied().collect();
        let shells = (0..8).map(|k| ((k as f64 + 0.5) * 5e-6, if k < 4 { 0.0 } else { 1.1 })).collect();
        ProfileState { t_s: t_us * 1e-6, column, column_mean, shells }
    }

    /// Drawn from a state at one of the paper's times, with both panels and the paper's levels;
    /// nothing from states at other times only.
    #[test]
    fn compaction_figure_is_drawn_from_the_papers_times() {
        let dir = tempfile::tempdir().unwrap();
        assert!(plot_compaction(dir.path(), &[state(0.5), state(3.0)]).unwrap().is_empty());
        let files = plot_compaction(dir.path(), &[state(2.0), state(20.0)]).unwrap();
        assert_eq!(files.len(), 2);
        let svg = std::fs::read_to_string(dir.path().join("fig3_compaction.svg")).unwrap();
        for text in ["(a) column below the impact point", "(b) 5 µm shells", "paper: +25 % at 2 µs", "20 µs (line: 5 µm mean below the floor)"] {
            assert!(svg.contains(text), "{text}");
        }
        assert_eq!(&std::fs::read(dir.path().join("fig3_compaction.png")).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    }
}
