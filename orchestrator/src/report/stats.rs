//! Small statistics and number formatting for the report: mean ± standard error with Student-t
//! 95 % intervals, and deterministic significant-digit formatting.

/// Two-sided 95 % quantile t_{0.975, df} of Student's t distribution (df ≥ 1; 1.96 beyond 30).
pub fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::INFINITY,
        1..=30 => T[df - 1],
        _ => 1.960,
    }
}

/// Mean, standard error and count of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Sample mean.
    pub mean: f64,
    /// Standard error s/√n (sample standard deviation); `None` for a single value.
    pub se: Option<f64>,
    /// Number of values.
    pub n: usize,
    /// Degrees of freedom of `se`: n − 1 for the sample's own, more for a pooled scatter
    /// ([`Estimate::with_pooled_scatter`]).
    pub dof: usize,
}

impl Estimate {
    /// The estimate of `xs` (finite values only); `None` if there is none.
    pub fn of(xs: &[f64]) -> Option<Estimate> {
        let v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n as f64;
        let se = (n >= 2).then(|| {
            let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
            (var / n as f64).sqrt()
        });
        Some(Estimate { mean, se, n, dof: n - 1 })
    }

    /// The same mean with the standard error of a relative scatter `rel_sd` estimated with `dof`
    /// degrees of freedom (pooled over several samples): |mean|·rel_sd/√n, if that estimate has
    /// more degrees of freedom than the sample's own; otherwise `self`.
    pub fn with_pooled_scatter(self, rel_sd: f64, dof: usize) -> Estimate {
        if self.n < 2 || dof <= self.dof {
            return self;
        }
        Estimate { se: Some(self.mean.abs() * rel_sd / (self.n as f64).sqrt()), dof, ..self }
    }

    /// Student-t 95 % interval of the mean (n ≥ 2), with the standard error's degrees of freedom.
    pub fn ci95(&self) -> Option<(f64, f64)> {
        self.se.map(|se| {
            let h = t975(self.dof) * se;
            (self.mean - h, self.mean + h)
        })
    }

    /// Relative sample standard deviation s/|mean| (n ≥ 2).
    pub fn rel_sd(&self) -> Option<f64> {
        self.se.map(|se| se * (self.n as f64).sqrt() / self.mean.abs())
    }
}

/// `x` with `digits` significant digits, in fixed notation for 1e-3 ≤ |x| < 1e5 and in exponent
/// notation otherwise (`2.07e-9`).
pub fn sig(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let e = x.abs().log10().floor() as i32;
    if (-3..5).contains(&e) {
        let decimals = (digits as i32 - 1 - e).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.prec$e}", prec = digits.saturating_sub(1))
    }
}

/// `x` with at most `digits` significant digits, trailing zeros dropped (`50`, `0.005`, `2.5e-9`).
pub fn short(x: f64, digits: usize) -> String {
    let t = sig(x, digits);
    match t.split_once('e') {
        Some((m, e)) if m.contains('.') => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
        None if t.contains('.') => t.trim_end_matches('0').trim_end_matches('.').to_string(),
        _ => t,
    }
}

/// Decimals that show `err` with two significant digits (at least 0).
fn decimals_for(err: f64) -> usize {
    if err > 0.0 && err.is_finite() { (1 - err.log10().floor() as i32).max(0) as usize } else { 2 }
}

/// `mean ± se` in fixed notation, both to the decimal place of the error's second significant
/// digit, or the value alone with 3 significant digits.
pub fn pm(mean: f64, se: Option<f64>) -> String {
    match se {
        Some(e) if e > 0.0 => {
            let d = decimals_for(e);
            format!("{mean:.d$} ± {e:.d$}")
        }
        Some(_) => format!("{} ± 0", sig(mean, 3)),
        None if mean.fract() == 0.0 && mean.abs() < 1e7 => format!("{mean:.0}"),
        None => sig(mean, 3),
    }
}

/// An interval `[lo, hi]` with `digits` decimals.
pub fn interval(lo: f64, hi: f64, decimals: usize) -> String {
    format!("[{lo:.decimals$}, {hi:.decimals$}]")
}

/// Whether two closed intervals overlap.
pub fn overlap(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0 <= b.1 && b.0 <= a.1
}

/// A UTC date and time `YYYY-MM-DD HH:MM` from milliseconds since the Unix epoch (proleptic
/// Gregorian calendar; Howard Hinnant's days-to-civil algorithm).
pub fn utc(ms: i64) -> String {
    let secs = ms.div_euclid(1000);
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = if m <= 2 { y + 1 } else { y };
    format!("{y:04}-{m:02}-{d:02} {:02}:{:02} UTC", rem / 3600, (rem % 3600) / 60)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_and_formats() {
        let e = Estimate::of(&[1.0, 2.0, 3.0]).unwrap();
        assert_eq!(e.mean, 2.0);
        assert!((e.se.unwrap() - 1.0 / 3f64.sqrt()).abs() < 1e-12);
        let (lo, hi) = e.ci95().unwrap();
        assert!((hi - 2.0 - 4.303 / 3f64.sqrt()).abs() < 1e-9 && lo < 2.0);
        assert_eq!(Estimate::of(&[5.0]).unwrap().se, None);
        // A pooled 10 % scatter with 12 degrees of freedom: SE = 2 · 0.1/√3, t with 12 dof;
        // one with no more degrees of freedom than the sample's own, or a single value, changes nothing.
        let p = e.with_pooled_scatter(0.1, 12);
        assert!((p.se.unwrap() - 0.2 / 3f64.sqrt()).abs() < 1e-12 && p.dof == 12 && p.mean == 2.0);
        assert!((p.ci95().unwrap().1 - 2.0 - 2.179 * 0.2 / 3f64.sqrt()).abs() < 1e-9);
        assert_eq!(e.with_pooled_scatter(0.1, 2), e);
        let one = Estimate::of(&[5.0]).unwrap();
        assert_eq!(one.with_pooled_scatter(0.1, 12), one);
        assert_eq!(sig(291.0, 3), "291");
        assert_eq!(sig(1.6234, 3), "1.62");
        assert_eq!(sig(2.07e-9, 3), "2.07e-9");
        assert_eq!(pm(291.33, Some(4.93)), "291.3 ± 4.9");
        assert_eq!(pm(1.62, None), "1.62");
        assert_eq!(pm(90.0, None), "90");
        assert_eq!(short(50.0, 3), "50");
        assert_eq!(short(0.005, 3), "0.005");
        assert_eq!(short(2.50e-9, 3), "2.5e-9");
        assert_eq!(utc(0), "1970-01-01 00:00 UTC");
        assert_eq!(utc(1_797_196_822_464), "2026-12-13 21:20 UTC");
    }
}
