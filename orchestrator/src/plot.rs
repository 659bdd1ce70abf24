//! Figures like the paper's Figs. 1, 3, 5, 6, 8, 9 and 10, as SVG and PNG.
//!
//! Log-log scatter plots of the runs with the fitted power laws drawn over each series' range,
//! the paper's guide lines (Fig. 8: Y = 0.05 V/Ω and Y·N_p^{1/3} = 0.2 V/Ω; Fig. 9b: Y = N_p),
//! and the pooled ejecta energy spectra of the spectrum cells with the fitted
//! p(E) = 2U·E/(E+U)³ (Eq. 13). Lengths are plotted in µm and volumes in µm³, as in the paper.
//! Beyond the paper: the local exponents d ln q / d ln v between adjacent speeds ([`local`]) and
//! the paper's exponents beside ours ([`exponents`]).
//!
//! Text is rendered with DejaVu Sans from the `dejavu` crate (Bitstream Vera licence), registered
//! with plotters' `ab_glyph` feature, so PNGs need no system fonts. Every file is written under a
//! temporary name and renamed, so a figure is either complete or absent.

use crate::fit::{Run, log_histogram, spectrum_pdf};
use crate::identity::GRAIN_RADIUS_M;
use crate::store::{FitRow, SpectrumFitRow};
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

mod exponents;
mod local;
mod profiles;
pub use exponents::plot_exponents;
pub use local::plot_local_exponents;
pub use profiles::plot_compaction;

/// A figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Drawing failed.
    #[error("plot {0}: {1}")]
    Draw(String, String),
    /// The output directory or a file could not be written.
    #[error("plot output {0}: {1}")]
    Io(String, std::io::Error),
}

const COLORS: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 128),
    RGBColor(128, 0, 0),
];

/// One data series of a panel.
struct Series {
    label: String,
    color: RGBColor,
    points: Vec<(f64, f64)>,
    /// Vertical error bars (x, low, high).
    errors: Vec<(f64, f64, f64)>,
    /// Fitted power law (prefactor, exponent), drawn over the series' x range.
    law: Option<(f64, f64)>,
    /// An explicit curve (e.g. a fitted spectrum).
    curve: Vec<(f64, f64)>,
}

impl Series {
    fn new(label: String, color: RGBColor) -> Series {
        Series { label, color, points: Vec::new(), errors: Vec::new(), law: None, curve: Vec::new() }
    }
}

/// A reference line y = c·x^k over the whole panel.
struct Guide {
    label: String,
    prefactor: f64,
    exponent: f64,
}

struct Panel {
    title: String,
    x_label: String,
    y_label: String,
    series: Vec<Series>,
    guides: Vec<Guide>,
}

fn register_fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold, FontStyle::Italic, FontStyle::Oblique] {
            let bytes = match style {
                FontStyle::Bold => dejavu::sans::bold(),
                FontStyle::Italic | FontStyle::Oblique => dejavu::sans::oblique(),
                FontStyle::Normal => dejavu::sans::regular(),
            };
            // The bytes are a valid TTF shipped by the crate; a failure would only lose text.
            let _ = plotters::style::register_font("sans-serif", style, bytes);
        }
    });
}

fn tick(x: &f64) -> String {
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-2..1e4).contains(&a) {
        let s = format!("{x:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{x:.0e}")
    }
}

fn positive(p: &(f64, f64)) -> bool {
    p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite()
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for s in &p.series {
        for pt in s.points.iter().filter(|q| positive(q)) {
            xs.push(pt.0);
            ys.push(pt.1);
        }
        for &(x, lo, hi) in &s.errors {
            if x > 0.0 && lo > 0.0 && hi > 0.0 {
                ys.push(lo);
                ys.push(hi);
            }
        }
    }
    if xs.is_empty() {
        area.draw(&Text::new(format!("{}: no data", p.title), (30, 30), ("sans-serif", 16).into_font())).map_err(e)?;
        return Ok(());
    }
    let (x0, x1) = span(&xs);
    let (y0, y1) = span(&ys);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(62)
        // A log axis labels powers of its base: of 2 where the data span less than a decade, so
        // that a narrow axis still carries numbers.
        .build_cartesian_2d((x0..x1).log_scale().base(log_base(x0, x1)), (y0..y1).log_scale().base(log_base(y0, y1)))
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(e)?;
    let inside = |pt: &(f64, f64)| pt.1 >= y0 && pt.1 <= y1 && pt.0 >= x0 && pt.0 <= x1;
    // A power law is a straight line in log-log axes: its two ends, clipped to the panel.
    let law_points = |c: f64, k: f64, a: f64, b: f64| -> Vec<(f64, f64)> {
        let (mut lo, mut hi) = (a.max(x0), b.min(x1));
        if k != 0.0 {
            let (xa, xb) = ((y0 / c).powf(1.0 / k), (y1 / c).powf(1.0 / k));
            lo = lo.max(xa.min(xb));
            hi = hi.min(xa.max(xb));
        } else if !(c >= y0 && c <= y1) {
            return Vec::new();
        }
        if lo < hi { vec![(lo, c * lo.powf(k)), (hi, c * hi.powf(k))] } else { Vec::new() }
    };
    for g in &p.guides {
        let pts = law_points(g.prefactor, g.exponent, x0, x1);
        chart
            .draw_series(DashedLineSeries::new(pts, 6, 4, BLACK.stroke_width(1)))
            .map_err(e)?
            .label(g.label.clone())
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK));
    }
    for s in &p.series {
        let color = s.color;
        let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(positive).collect();
        let drawn = chart.draw_series(pts.iter().map(|&pt| Circle::new(pt, 3, color.filled()))).map_err(e)?;
        // A series with nothing to draw (e.g. N_p = 1 when its only crater is unresolved) keeps
        // its colour but gets no legend entry.
        let drawable = !pts.is_empty() || !s.curve.is_empty();
        if !s.label.is_empty() && drawable {
            drawn.label(s.label.clone()).legend(move |(x, y)| Circle::new((x + 8, y), 3, color.filled()));
        }
        chart
            .draw_series(s.errors.iter().filter(|b| b.0 > 0.0 && b.1 > 0.0 && b.2 > 0.0).map(|&(x, lo, hi)| {
                ErrorBar::new_vertical(x, lo, (lo * hi).sqrt(), hi, color.stroke_width(1), 6)
            }))
            .map_err(e)?;
        if let Some((c, k)) = s.law {
            let (a, b) = span_raw(&pts.iter().map(|q| q.0).collect::<Vec<_>>());
            chart.draw_series(LineSeries::new(law_points(c, k, a, b), color.stroke_width(2))).map_err(e)?;
        }
        if !s.curve.is_empty() {
            let curve: Vec<(f64, f64)> = s.curve.iter().copied().filter(positive).filter(inside).collect();
            chart.draw_series(LineSeries::new(curve, color.stroke_width(2))).map_err(e)?;
        }
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)
}

/// A panel's legend, boxed alike in every figure.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(chart: &mut ChartContext<'a, DB, CT>, position: SeriesLabelPosition) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(|e| e.to_string())
}

fn log_base(lo: f64, hi: f64) -> f64 {
    if hi / lo < 10.0 { 2.0 } else { 10.0 }
}

/// Data range padded for a log axis.
fn span(v: &[f64]) -> (f64, f64) {
    let (lo, hi) = span_raw(v);
    if hi / lo < 1.5 { (lo / 1.5, hi * 1.5) } else { (lo / 1.25, hi * 1.25) }
}

fn span_raw(v: &[f64]) -> (f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(0.0, f64::max);
    (lo, hi)
}

fn draw_figure<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, panels: &[Panel]) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly((1, panels.len()));
    for (a, p) in areas.iter().zip(panels) {
        draw_panel(a, p)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// A figure that draws itself on the whole area of either backend (SVG or PNG).
trait Figure {
    /// Panels side by side (the figure is 520 px wide per panel).
    fn panels(&self) -> usize;
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// A panel that draws itself on its share of a figure.
trait DrawPanel {
    fn draw_on<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Panels side by side on a white figure.
struct SideBySide<P>(Vec<P>);

impl<P: DrawPanel> Figure for SideBySide<P> {
    fn panels(&self) -> usize {
        self.0.len()
    }
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        for (area, p) in root.split_evenly((1, self.0.len())).iter().zip(&self.0) {
            p.draw_on(area)?;
        }
        root.present().map_err(|e| e.to_string())
    }
}

/// Log-log panels side by side.
struct LogPanels<'a>(&'a [Panel]);

impl Figure for LogPanels<'_> {
    fn panels(&self) -> usize {
        self.0.len()
    }
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String> {
        draw_figure(root, self.0)
    }
}

fn render(dir: &Path, name: &str, panels: &[Panel]) -> Result<Vec<PathBuf>, PlotError> {
    render_figure(dir, name, &LogPanels(panels))
}

fn render_figure<F: Figure>(dir: &Path, name: &str, figure: &F) -> Result<Vec<PathBuf>, PlotError> {
    let size = (520 * figure.panels() as u32, 470);
    let mut out = Vec::new();
    for ext in ["svg", "png"] {
        let path = dir.join(format!("{name}.{ext}"));
        // The temporary name keeps the extension: the bitmap backend picks the format from it.
        let tmp = dir.join(format!(".{name}.tmp.{ext}"));
        let drawn = if ext == "svg" {
            figure.draw(SVGBackend::new(&tmp, size).into_drawing_area())
        } else {
            figure.draw(BitMapBackend::new(&tmp, size).into_drawing_area())
        };
        if let Err(msg) = drawn {
            let _ = std::fs::remove_file(&tmp);
            return Err(PlotError::Draw(path.display().to_string(), msg));
        }
        std::fs::rename(&tmp, &path).map_err(|e| PlotError::Io(path.display().to_string(), e))?;
        out.push(path);
    }
    Ok(out)
}

fn find_fit<'a>(fits: &'a [FitRow], q: &str, against: &str, regime: &str) -> Option<&'a FitRow> {
    fits.iter().find(|f| f.quantity == q && f.against == against && f.regime == regime)
}

fn distinct_np(runs: &[Run]) -> Vec<u32> {
    let mut v: Vec<u32> = runs.iter().map(|r| r.np).collect();
    v.sort_unstable();
    v.dedup();
    v
}

fn distinct_v(runs: &[Run]) -> Vec<f64> {
    let mut v: Vec<f64> = runs.iter().map(|r| r.v_m_s).collect();
    v.sort_by(|a, b| a.total_cmp(b));
    v.dedup();
    v
}

/// Grain volume per target grain Ω = (4/3)πR³/φ (m³); 5.11 µm³ for φ = 0.36 [P §4.1].
pub fn omega_m3(filling: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * GRAIN_RADIUS_M.powi(3) / filling
}

/// Quantity y(run) against x(run), one series per N_p, with the per-N_p fitted laws.
fn per_np(runs: &[Run], fits: &[FitRow], q: &str, scale: f64, title: &str, y_label: &str) -> Panel {
    let mut series = Vec::new();
    for (i, np) in distinct_np(runs).into_iter().enumerate() {
        let mut s = Series::new(format!("N_p = {np}"), COLORS[i % COLORS.len()]);
        s.points = runs.iter().filter(|r| r.np == np).map(|r| (r.v_m_s, scale * r.quantity(q))).collect();
        s.law = find_fit(fits, q, "v", &format!("np={np}")).map(|f| (scale * f.prefactor, f.exponent));
        series.push(s);
    }
    Panel { title: title.into(), x_label: "v (m/s)".into(), y_label: y_label.into(), series, guides: vec![] }
}

/// Quantity against N_p, one series per v, with the per-v fitted laws.
fn per_v(runs: &[Run], fits: &[FitRow], q: &str, scale: f64, title: &str, y_label: &str) -> Panel {
    let mut series = Vec::new();
    for (i, v) in distinct_v(runs).into_iter().enumerate() {
        let mut s = Series::new(format!("v = {v} m/s"), COLORS[i % COLORS.len()]);
        s.points = runs.iter().filter(|r| r.v_m_s == v).map(|r| (f64::from(r.np), scale * r.quantity(q))).collect();
        s.law = find_fit(fits, q, "np", &format!("v={v}")).map(|f| (scale * f.prefactor, f.exponent));
        series.push(s);
    }
    Panel { title: title.into(), x_label: "N_p".into(), y_label: y_label.into(), series, guides: vec![] }
}

/// Fig. 1 in numbers: the exemplary impact's crater volume, depth and radius over time
/// (snapshot runs, [`crate::report::paper::exemplary_timeline`]) relative to their last state, and
/// the radius of the shell-compaction maximum with its least-squares line from 2 to 20 µs (the
/// compaction wave, [P §3.1], as report row 12 fits it). Nothing is drawn with fewer than two states.
pub fn plot_timeline(dir: &Path, points: &[crate::report::paper::TimelinePoint]) -> Result<Vec<PathBuf>, PlotError> {
    if points.len() < 2 {
        return Ok(Vec::new());
    }
    register_fonts();
    std::fs::create_dir_all(dir).map_err(|e| PlotError::Io(dir.display().to_string(), e))?;
    let last = points.last().expect("two points");
    let mut a = Panel {
        title: format!("(a) crater growth, relative to t = {:.3} µs", last.t_s * 1e6),
        x_label: "t (µs)".into(),
        y_label: "X(t) / X(end)".into(),
        series: vec![],
        guides: vec![Guide { label: "X = X(end)".into(), prefactor: 1.0, exponent: 0.0 }],
    };
    type Get = fn(&crate::report::paper::TimelinePoint) -> Option<f64>;
    let quantities: [(&str, Get); 3] = [("V", |p| p.volume_m3), ("d", |p| p.depth_m), ("r", |p| p.radius_m)];
    for (i, (name, get)) in quantities.into_iter().enumerate() {
        let mut s = Series::new(name.into(), COLORS[i]);
        if let Some(end) = get(last).filter(|x| *x > 0.0) {
            s.points = points.iter().filter_map(|p| Some((p.t_s * 1e6, get(p)? / end))).collect();
            s.curve = s.points.clone();
        }
        a.series.push(s);
    }
    let mut b = Panel {
        title: "(b) radius of the shell-compaction maximum".into(),
        x_label: "t (µs)".into(),
        y_label: "r_peak (µm)".into(),
        series: vec![],
        guides: vec![],
    };
    let mut s = Series::new("maximum of the 5 µm shells".into(), COLORS[3]);
    s.points = points.iter().filter_map(|p| Some((p.t_s * 1e6, p.shell_peak_m? * 1e6))).collect();
    // The fit of report row 12: the located maxima from 2 µs to the paper's 20 µs.
    let end_us = crate::report::paper::PAPER_END_S * 1e6;
    let late: Vec<(f64, f64)> = s.points.iter().copied().filter(|p| p.0 >= 1.96 && p.0 <= end_us).collect();
    if let Some((slope, _)) = crate::report::paper::slope(&late) {
        // Slope in µm/µs = m/s; the line through the points' mean, drawn over their range.
        let (mt, my) = (late.iter().map(|p| p.0).sum::<f64>() / late.len() as f64, late.iter().map(|p| p.1).sum::<f64>() / late.len() as f64);
        let (lo, hi) = span_raw(&late.iter().map(|p| p.0).collect::<Vec<_>>());
        s.label = format!("maximum of the 5 µm shells; from 2 µs: {slope:.2} m/s");
        s.curve = (0..=20).map(|k| lo + (hi - lo) * f64::from(k) / 20.0).map(|t| (t, my + slope * (t - mt))).collect();
    }
    b.series.push(s);
    render(dir, "fig1_timeline", &[a, b])
}

/// Writes every figure into `dir` (created if missing); returns the files written.
pub fn plot_all(
    dir: &Path,
    runs: &[Run],
    fits: &[FitRow],
    spectra: &[SpectrumFitRow],
    fit_spec: &crate::spec::FitSpec,
    filling: f64,
) -> Result<Vec<PathBuf>, PlotError> {
    let np_split = fit_spec.np_split;
    register_fonts();
    std::fs::create_dir_all(dir).map_err(|e| PlotError::Io(dir.display().to_string(), e))?;
    let um3 = 1e18;
    let um = 1e6;
    let small = format!("np<{np_split}");
    let large = format!("np>={np_split}");
    let mut files = Vec::new();

    // Fig. 5: crater volume against E_tot, v and N_p.
    let mut a = Panel {
        title: "(a) V vs E_tot".into(),
        x_label: "E_tot (J)".into(),
        y_label: "V (µm³)".into(),
        series: vec![],
        guides: vec![],
    };
    for (i, (regime, keep)) in [
        (small.clone(), Box::new(|r: &Run| r.np < np_split) as Box<dyn Fn(&Run) -> bool>),
        (large.clone(), Box::new(|r: &Run| r.np >= np_split)),
    ]
    .into_iter()
    .enumerate()
    {
        let mut s = Series::new(regime.replace("np", "N_p "), COLORS[i * 3]);
        s.points = runs.iter().filter(|r| keep(r)).map(|r| (r.energy_j, um3 * r.quantity("volume"))).collect();
        s.law = find_fit(fits, "volume", "energy", &regime).map(|f| (um3 * f.prefactor, f.exponent));
        a.series.push(s);
    }
    let b = per_np(runs, fits, "volume", um3, "(b) V vs v", "V (µm³)");
    let c = per_v(runs, fits, "volume", um3, "(c) V vs N_p", "V (µm³)");
    files.extend(render(dir, "fig5_volume", &[a, b, c])?);

    // Fig. 6: depth against v and N_p, aspect ratio against v.
    let a = per_np(runs, fits, "depth", um, "(a) d vs v", "d (µm)");
    let b = per_v(runs, fits, "depth", um, "(b) d vs N_p", "d (µm)");
    let mut c = per_np(runs, fits, "aspect_ratio", 1.0, "(c) d/r vs v", "d/r");
    for s in c.series.iter_mut() {
        s.law = None;
    }
    files.extend(render(dir, "fig6_depth", &[a, b, c])?);

    // Fig. 8: yield against the number of grains in the crater volume.
    let omega = omega_m3(filling);
    let mut a = Panel {
        title: "(a) Y vs V/Ω".into(),
        x_label: "V/Ω".into(),
        y_label: "Y".into(),
        series: vec![],
        guides: vec![Guide { label: "Y = 0.05 V/Ω".into(), prefactor: 0.05, exponent: 1.0 }],
    };
    let mut b = Panel {
        title: "(b) Y·N_p^(1/3) vs V/Ω".into(),
        x_label: "V/Ω".into(),
        y_label: "Y·N_p^(1/3)".into(),
        series: vec![],
        guides: vec![Guide { label: "Y·N_p^(1/3) = 0.2 V/Ω".into(), prefactor: 0.2, exponent: 1.0 }],
    };
    for (i, np) in distinct_np(runs).into_iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let mut sa = Series::new(format!("N_p = {np}"), color);
        let mut sb = Series::new(format!("N_p = {np}"), color);
        for r in runs.iter().filter(|r| r.np == np) {
            sa.points.push((r.quantity("volume") / omega, r.ejecta_yield));
            sb.points.push((r.quantity("volume") / omega, r.ejecta_yield * f64::from(np).cbrt()));
        }
        a.series.push(sa);
        b.series.push(sb);
    }
    files.extend(render(dir, "fig8_yield_volume", &[a, b])?);

    // Fig. 9: yield against v and N_p; Y = N_p separates erosion from growth.
    let a = per_np(runs, fits, "yield", 1.0, "(a) Y vs v", "Y");
    let mut b = per_v(runs, fits, "yield", 1.0, "(b) Y vs N_p", "Y");
    b.guides.push(Guide { label: "Y = N_p".into(), prefactor: 1.0, exponent: 1.0 });
    files.extend(render(dir, "fig9_yield", &[a, b])?);

    // Fig. 10: pooled energy spectra with the fitted Eq. 13, and depths of origin.
    let mut a = Panel {
        title: "(a) ejecta energy spectra".into(),
        x_label: "E (J)".into(),
        y_label: "p(E) (1/J)".into(),
        series: vec![],
        guides: vec![],
    };
    let mut b = Panel {
        title: "(b) mean depth of origin".into(),
        x_label: "v (m/s)".into(),
        y_label: "depth of origin (µm)".into(),
        series: vec![],
        guides: vec![],
    };
    for (i, sp) in spectra.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let cell: Vec<&Run> = runs.iter().filter(|r| i64::from(r.np) == sp.np && r.v_m_s == sp.v_m_s).collect();
        let energies: Vec<f64> = cell.iter().flat_map(|r| r.energies_j.iter().copied()).collect();
        let mut s = Series::new(format!("N_p = {}, v = {} m/s, U = {:.2e} J", sp.np, sp.v_m_s, sp.u_j), color);
        s.points = log_histogram(&energies, 10);
        if let (Some(lo), Some(hi)) = (s.points.first().map(|p| p.0), s.points.last().map(|p| p.0)) {
            s.curve = (0..=80)
                .map(|k| {
                    let e = ((lo / 3.0).ln() + ((hi * 3.0).ln() - (lo / 3.0).ln()) * f64::from(k) / 80.0).exp();
                    (e, spectrum_pdf(e, sp.u_j))
                })
                .collect();
        }
        a.series.push(s);
        let depths: Vec<f64> = cell.iter().filter_map(|r| r.mean_origin_depth_m).collect();
        if !depths.is_empty() {
            let n = depths.len() as f64;
            let mean = depths.iter().sum::<f64>() / n;
            let se = if depths.len() > 1 {
                (depths.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt()
            } else {
                0.0
            };
            let mut sd = Series::new(format!("N_p = {}", sp.np), color);
            sd.points.push((sp.v_m_s, um * mean));
            if se > 0.0 && mean > se {
                sd.errors.push((sp.v_m_s, um * (mean - se), um * (mean + se)));
            }
            b.series.push(sd);
        }
    }
    files.extend(render(dir, "fig10_spectra", &[a, b])?);
    files.extend(plot_local_exponents(dir, runs, np_split)?);
    files.extend(plot_exponents(dir, fits, fit_spec)?);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::paper::TimelinePoint;

    /// The timeline figure: both formats with their labels from three states, nothing from one.
    #[test]
    fn timeline_figure_is_drawn_from_two_or_more_states() {
        let dir = tempfile::tempdir().unwrap();
        let at = |t_us: f64, f: f64| TimelinePoint {
            t_s: t_us * 1e-6,
            volume_m3: Some(f * 1e-15),
            depth_m: Some(f.sqrt() * 2e-5),
            radius_m: Some(f.sqrt() * 1.2e-5),
            shell_peak_m: Some((15.0 + t_us) * 1e-6),
        };
        assert!(plot_timeline(dir.path(), &[at(20.0, 1.0)]).unwrap().is_empty());
        let files = plot_timeline(dir.path(), &[at(2.0, 0.4), at(5.0, 0.9), at(20.0, 1.0)]).unwrap();
        assert_eq!(files.len(), 2);
        let svg = std::fs::read_to_string(dir.path().join("fig1_timeline.svg")).unwrap();
        assert!(svg.contains("crater growth") && svg.contains("from 2 µs: 1.00 m/s"), "the slope of 1 µm per µs");
        let png = std::fs::read(dir.path().join("fig1_timeline.png")).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }
}
