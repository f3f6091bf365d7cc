//! Summaries of per-seed numbers: mean, standard deviation, median, 95th percentile, extremes.

/// The summary of a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// Sample size.
    pub count: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one value).
    pub std_dev: f64,
    /// Median (mean of the middle two for an even count).
    pub median: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Summary {
    /// The summary of `values` (NaNs are dropped); `None` if nothing is left.
    pub fn of(values: &[f64]) -> Option<Self> {
        let mut sorted: Vec<f64> = values.iter().copied().filter(|v| !v.is_nan()).collect();
        if sorted.is_empty() {
            return None;
        }
        sorted.sort_by(f64::total_cmp);
        let count = sorted.len();
        let mean = sorted.iter().sum::<f64>() / count as f64;
        let variance = if count > 1 { sorted.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (count - 1) as f64 } else { 0.0 };
        let median = if count % 2 == 1 { sorted[count / 2] } else { f64::midpoint(sorted[count / 2 - 1], sorted[count / 2]) };
        // Nearest rank: the smallest value with at least 95 % of the sample at or below it.
        let rank = (count * 95).div_ceil(100).max(1);
        Some(Self {
            count,
            mean,
            std_dev: variance.sqrt(),
            median,
            p95: sorted[rank.min(count) - 1],
            min: sorted[0],
            max: sorted[count - 1],
        })
    }

    /// `mean ± sd (median m, p95 p)` with `digits` decimals.
    pub fn brief(&self, digits: usize) -> String {
        format!("{:.digits$} ± {:.digits$} (median {:.digits$}, p95 {:.digits$})", self.mean, self.std_dev, self.median, self.p95)
    }
}

#[cfg(test)]
mod tests {
    use super::Summary;

    #[test]
    fn summary_of_a_small_sample() {
        let summary = Summary::of(&[4.0, 1.0, 3.0, 2.0, f64::NAN]).unwrap_or_else(|| unreachable!());
        assert_eq!(summary.count, 4);
        assert!((summary.mean - 2.5).abs() < 1e-12);
        assert!((summary.median - 2.5).abs() < 1e-12);
        assert!((summary.p95 - 4.0).abs() < 1e-12);
        assert!((summary.std_dev - (5.0_f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(Summary::of(&[]), None);
    }
}
