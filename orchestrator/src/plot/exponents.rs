//! `fig_exponents`: the paper's exponents of Eqs. 7, 8, 10 and 11 beside ours with their 95 %
//! intervals, fitted over every speed and over v ≥ the study's speed floor
//! ([`crate::fit::headline_exponents`], [`crate::fit::speed_floored`]): the comparison of
//! REPORT.md's power-law table at a glance, with β and ζ on each side of the size split
//! ([`crate::fit::size_split_exponents`]) below the headline rows.

use super::{COLORS, DrawPanel, PlotError, SideBySide, draw_legend, register_fonts, render_figure, tick};
use crate::fit::{headline_exponents, paper_exponent, size_split_exponents, speed_floored};
use crate::spec::FitSpec;
use crate::store::FitRow;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// One exponent: its label, the paper's value, ours over every speed and over the faster
/// impacts, each (estimate, 95 % interval where there is one).
struct Row {
    label: String,
    paper: f64,
    every_speed: Option<(f64, Option<(f64, f64)>)>,
    fast: Option<(f64, Option<(f64, f64)>)>,
}

struct ExponentPanel {
    floor_m_s: f64,
    rows: Vec<Row>,
}

impl DrawPanel for ExponentPanel {
    fn draw_on<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let n = self.rows.len();
        let ours = |r: &Row| [r.every_speed, r.fast];
        let xs: Vec<f64> = self
            .rows
            .iter()
            .flat_map(|r| {
                let mut v = vec![r.paper];
                for (x, ci) in ours(r).into_iter().flatten() {
                    v.push(x);
                    v.extend(ci.map(|c| [c.0, c.1]).into_iter().flatten());
                }
                v
            })
            .filter(|x| x.is_finite())
            .collect();
        let (lo, hi) = xs.iter().fold((0.0f64, 1.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        let pad = 0.05 * (hi - lo);
        let labels: Vec<String> = self.rows.iter().map(|r| r.label.clone()).collect();
        let y_of = |i: usize| (n - 1 - i) as f64;
        let label_at = move |y: &f64| {
            let k = y.round();
            if (y - k).abs() > 1e-6 || k < 0.0 || k as usize >= n { String::new() } else { labels[n - 1 - k as usize].clone() }
        };
        let mut chart = ChartBuilder::on(area)
            .caption("Exponents of Eqs. 7, 8, 10, 11: ours with 95 % intervals, and the paper's", ("sans-serif", 17))
            .margin(14)
            .x_label_area_size(42)
            .y_label_area_size(200)
            .build_cartesian_2d((lo - pad)..(hi + pad), -0.6..(n as f64 - 0.4))
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("exponent")
            .x_labels(10)
            .y_labels(4 * n)
            .x_label_formatter(&tick)
            .y_label_formatter(&label_at)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(e)?;
        let paper: Vec<(f64, f64)> = self.rows.iter().enumerate().map(|(i, r)| (r.paper, y_of(i))).collect();
        chart
            .draw_series(paper.iter().map(|&p| Cross::new(p, 7, BLACK.stroke_width(3))))
            .map_err(e)?
            .label("paper")
            .legend(|(x, y)| Cross::new((x + 8, y), 5, BLACK.stroke_width(2)));
        for (k, (label, offset)) in [("ours, every speed".to_string(), 0.18), (format!("ours, v ≥ {} m/s", self.floor_m_s), -0.18)].into_iter().enumerate() {
            let color = COLORS[[0, 1][k]];
            let points: Vec<(f64, f64, Option<(f64, f64)>)> = self
                .rows
                .iter()
                .enumerate()
                .filter_map(|(i, r)| ours(r)[k].map(|(x, ci)| (x, y_of(i) + offset, ci)))
                .collect();
            chart
                .draw_series(points.iter().filter_map(|&(x, y, ci)| ci.map(|(a, b)| ErrorBar::new_horizontal(y, a, x, b, color.stroke_width(2), 8))))
                .map_err(e)?;
            chart
                .draw_series(points.iter().map(|&(x, y, _)| Circle::new((x, y), 4, color.filled())))
                .map_err(e)?
                .label(label)
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.filled()));
        }
        // Upper right: the top rows (ν, α) end left of 1.4.
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

/// The figure from the stored fits; nothing when no headline fit exists yet.
pub fn plot_exponents(dir: &Path, fits: &[FitRow], spec: &FitSpec) -> Result<Vec<PathBuf>, PlotError> {
    let find = |q: &str, against: &str, regime: &str| {
        fits.iter()
            .find(|f| f.quantity == q && f.against == against && f.regime == regime)
            .map(|f| (f.exponent, f.ci_lo.zip(f.ci_hi)))
    };
    // The headline exponents, then β and ζ on each side of the size split (where they exist).
    let split: Vec<_> = size_split_exponents(spec.np_split)
        .into_iter()
        .filter(|(_, q, against, regime)| {
            find(q, against, regime).is_some() || find(q, against, &speed_floored(regime, spec.speed_floor_m_s)).is_some()
        })
        .collect();
    let rows: Vec<Row> = headline_exponents(spec.np_split)
        .into_iter()
        .chain(split)
        .filter_map(|(symbol, q, against, regime)| {
            Some(Row {
                label: symbol.replace("split", &spec.np_split.to_string()),
                paper: paper_exponent(q, against, &regime)?,
                every_speed: find(q, against, &regime),
                fast: find(q, against, &speed_floored(&regime, spec.speed_floor_m_s)),
            })
        })
        .collect();
    if rows.iter().all(|r| r.every_speed.is_none() && r.fast.is_none()) {
        return Ok(Vec::new());
    }
    register_fonts();
    std::fs::create_dir_all(dir).map_err(|e| PlotError::Io(dir.display().to_string(), e))?;
    // Twice a panel's width: the labels take a third of it.
    let panel = ExponentPanel { floor_m_s: spec.speed_floor_m_s, rows };
    render_figure(dir, "fig_exponents", &Wide(SideBySide(vec![panel])))
}

/// A one-panel figure drawn two panels wide.
struct Wide<F>(F);

impl<F: super::Figure> super::Figure for Wide<F> {
    fn panels(&self) -> usize {
        2
    }
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String> {
        self.0.draw(root)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fit(q: &str, against: &str, regime: &str, exponent: f64) -> FitRow {
        FitRow {
            quantity: q.into(),
            against: against.into(),
            regime: regime.into(),
            form: "joint".into(),
            exponent,
            ci_lo: Some(exponent - 0.1),
            ci_hi: Some(exponent + 0.1),
            prefactor: 1.0,
            points: 10,
            cells: 10,
            excluded: 0,
            r2: Some(0.9),
        }
    }

    /// Drawn with every headline exponent's label and the floored fits' legend; nothing without
    /// a headline fit.
    #[test]
    fn exponent_figure_labels_every_headline_exponent() {
        let dir = tempfile::tempdir().unwrap();
        let spec = FitSpec::default();
        assert!(plot_exponents(dir.path(), &[fit("volume", "v", "np=10", 1.0)], &spec).unwrap().is_empty());
        let fits = [fit("depth", "v", "joint np<100", 0.62), fit("depth", "v", "joint v>=25 np<100", 0.40), fit("yield", "v", "joint", 1.47)];
        assert_eq!(plot_exponents(dir.path(), &fits, &spec).unwrap().len(), 2);
        let svg = std::fs::read_to_string(dir.path().join("fig_exponents.svg")).unwrap();
        for text in ["ν (Eq. 7), N_p &lt; 100", "α′ (Eq. 10), N_p ≥ 100", "ζ (Eq. 11)", "ours, v ≥ 25 m/s", "paper"] {
            assert!(svg.contains(text), "{text}");
        }
        // The size-split rows only where their fits exist.
        assert!(!svg.contains("ζ (Eq. 11), N_p ≥ 100"), "no split fit, no split row");
        let mut with_split = fits.to_vec();
        with_split.push(fit("yield", "np", "joint v>=25 np>=100", 0.35));
        plot_exponents(dir.path(), &with_split, &spec).unwrap();
        let svg = std::fs::read_to_string(dir.path().join("fig_exponents.svg")).unwrap();
        assert!(svg.contains("ζ (Eq. 11), N_p ≥ 100") && !svg.contains("β (Eq. 8), N_p &lt; 100"), "the split row whose fit exists");
    }
}
