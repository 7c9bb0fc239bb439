//! Descriptive statistics used in reports: mean, sample standard deviation, median and
//! quartiles (linear interpolation between order statistics, numpy's default), and the
//! significance stars of the figures.

use serde::Serialize;

/// Mean of `v` (NaN when empty).
pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Sample standard deviation (divisor `n - 1`); `None` for fewer than two values.
pub fn sd(v: &[f64]) -> Option<f64> {
    if v.len() < 2 {
        return None;
    }
    let m = mean(v);
    let ss: f64 = v.iter().map(|x| (x - m).powi(2)).sum();
    Some((ss / (v.len() - 1) as f64).sqrt())
}

/// The `q` quantile (0..=1) of `v` by linear interpolation (numpy's default, type 7).
/// `v` must be non-empty.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let h = (s.len() - 1) as f64 * q;
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    s[lo] + (h - lo as f64) * (s[hi] - s[lo])
}

/// The five numbers of a box plot plus outliers (Tukey: whiskers reach the furthest values
/// within 1.5 IQR of the box).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoxStats {
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Lower whisker end.
    pub lo: f64,
    /// Upper whisker end.
    pub hi: f64,
    /// Values beyond the whiskers.
    pub outliers: Vec<f64>,
}

impl BoxStats {
    /// Box-plot numbers of non-empty `v`.
    pub fn of(v: &[f64]) -> BoxStats {
        let (q1, median, q3) = (quantile(v, 0.25), quantile(v, 0.5), quantile(v, 0.75));
        let iqr = q3 - q1;
        let (fl, fh) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
        let inside = v.iter().copied().filter(|x| *x >= fl && *x <= fh);
        let lo = inside.clone().fold(f64::INFINITY, f64::min);
        let hi = inside.fold(f64::NEG_INFINITY, f64::max);
        let mut outliers: Vec<f64> = v.iter().copied().filter(|x| *x < fl || *x > fh).collect();
        outliers.sort_by(f64::total_cmp);
        BoxStats {
            q1,
            median,
            q3,
            lo,
            hi,
            outliers,
        }
    }
}

/// Significance stars: `***` p < 0.001, `**` p < 0.01, `*` p < 0.05, `n.s.` otherwise.
pub fn stars(p: f64) -> &'static str {
    if p < 0.001 {
        "***"
    } else if p < 0.01 {
        "**"
    } else if p < 0.05 {
        "*"
    } else {
        "n.s."
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        let v = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
        assert_eq!(mean(&v), 5.0);
        // Sum of squares 32, n - 1 = 7.
        assert!((sd(&v).unwrap() - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert_eq!(sd(&[1.0]), None);
        // numpy.quantile([1, 2, 3, 4], 0.25) = 1.75
        assert_eq!(quantile(&[4.0, 1.0, 3.0, 2.0], 0.25), 1.75);
        assert_eq!(quantile(&[4.0, 1.0, 3.0, 2.0], 0.5), 2.5);
    }

    #[test]
    fn box_stats_flag_outliers() {
        let b = BoxStats::of(&[1.0, 2.0, 3.0, 4.0, 100.0]);
        assert_eq!((b.q1, b.median, b.q3), (2.0, 3.0, 4.0));
        assert_eq!((b.lo, b.hi), (1.0, 4.0));
        assert_eq!(b.outliers, vec![100.0]);
    }

    #[test]
    fn star_thresholds() {
        assert_eq!(stars(0.0039), "**");
        assert_eq!(stars(0.0273), "*");
        assert_eq!(stars(0.05), "n.s.");
        assert_eq!(stars(0.0005), "***");
    }
}
