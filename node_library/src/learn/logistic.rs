//! Weighted logistic regression for positive–unlabelled preconditions (thesis §5.3.2,
//! Fig 5.11b; Lee & Liu 2003).
//!
//! The rows where the action was taken are positive; all others are *unlabelled*: the action
//! may have been feasible there and simply not chosen. Following Lee & Liu, the two sets are
//! weighted so that each carries half of the total weight (w₊ = n / 2|P|, w₋ = n / 2|U|) and
//! the fitted P(y = 1 | x) is thresholded at 0.5. Fitted by Newton's method (IRLS) with a
//! small L2 penalty on standardised features; coefficients are reported on the raw features.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Fitting parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LogisticParams {
    /// L2 penalty λ on the standardised coefficients (not the intercept).
    pub l2: f64,
    /// Newton iterations at most.
    pub max_iterations: usize,
    /// At most this many rows are used: all positives and an evenly spaced subsample of the
    /// unlabelled rows, re-weighted to keep their total weight.
    pub max_rows: usize,
}

impl Default for LogisticParams {
    fn default() -> Self {
        Self { l2: 1.0, max_iterations: 30, max_rows: 6000 }
    }
}

/// A fitted model: P(y = 1 | x) = σ(intercept + Σ coefficients·x).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogisticRegression {
    /// Intercept on raw features.
    pub intercept: f64,
    /// Coefficients on raw features.
    pub coefficients: Vec<f64>,
    /// Newton iterations run.
    pub iterations: usize,
}

impl LogisticRegression {
    /// Fits the weighted model to `rows` and `labels`.
    pub fn fit(rows: &[Vec<f64>], labels: &[bool], params: &LogisticParams) -> Self {
        let width = rows.first().map_or(0, Vec::len);
        let positives: Vec<usize> = (0..labels.len()).filter(|&i| labels[i]).collect();
        let unlabelled: Vec<usize> = (0..labels.len()).filter(|&i| !labels[i]).collect();
        if positives.is_empty() || unlabelled.is_empty() {
            let all = !positives.is_empty();
            return Self { intercept: if all { 20.0 } else { -20.0 }, coefficients: vec![0.0; width], iterations: 0 };
        }
        let total = labels.len() as f64;
        let keep = params.max_rows.saturating_sub(positives.len()).max(1).min(unlabelled.len());
        let sampled: Vec<usize> = (0..keep).map(|k| unlabelled[k * unlabelled.len() / keep]).collect();
        let weight_positive = total / (2.0 * positives.len() as f64);
        let weight_unlabelled = total / (2.0 * unlabelled.len() as f64) * unlabelled.len() as f64 / sampled.len() as f64;
        let used: Vec<(usize, f64, f64)> =
            positives.iter().map(|&i| (i, 1.0, weight_positive)).chain(sampled.iter().map(|&i| (i, 0.0, weight_unlabelled))).collect();
        // Standardisation.
        let mut mean = vec![0.0; width];
        let mut scale = vec![0.0; width];
        for &(i, _, _) in &used {
            for f in 0..width {
                mean[f] += rows[i][f];
            }
        }
        for value in &mut mean {
            *value /= used.len() as f64;
        }
        for &(i, _, _) in &used {
            for f in 0..width {
                scale[f] += (rows[i][f] - mean[f]).powi(2);
            }
        }
        for value in &mut scale {
            *value = (*value / used.len() as f64).sqrt();
            if *value < 1e-12 {
                *value = 1.0;
            }
        }
        let standardized = |i: usize, f: usize| if f == 0 { 1.0 } else { (rows[i][f - 1] - mean[f - 1]) / scale[f - 1] };
        let dim = width + 1;
        let mut beta = DVector::<f64>::zeros(dim);
        let mut iterations = 0;
        for _ in 0..params.max_iterations {
            iterations += 1;
            let mut gradient = DVector::<f64>::zeros(dim);
            let mut hessian = DMatrix::<f64>::zeros(dim, dim);
            let mut row = vec![0.0; dim];
            for &(i, y, w) in &used {
                for (f, slot) in row.iter_mut().enumerate() {
                    *slot = standardized(i, f);
                }
                let logit: f64 = row.iter().zip(beta.iter()).map(|(a, b)| a * b).sum();
                let probability = 1.0 / (1.0 + (-logit).exp());
                let curvature = (w * probability * (1.0 - probability)).max(1e-12);
                for a in 0..dim {
                    gradient[a] += w * (probability - y) * row[a];
                    let scaled = curvature * row[a];
                    for b in a..dim {
                        hessian[(a, b)] += scaled * row[b];
                    }
                }
            }
            for a in 0..dim {
                for b in 0..a {
                    hessian[(a, b)] = hessian[(b, a)];
                }
                let penalty = if a == 0 { 1e-8 } else { params.l2 };
                hessian[(a, a)] += penalty;
                gradient[a] += penalty * beta[a];
            }
            let Some(cholesky) = hessian.cholesky() else { break };
            let step = cholesky.solve(&gradient);
            beta -= &step;
            if step.norm() < 1e-9 * (1.0 + beta.norm()) {
                break;
            }
        }
        let coefficients: Vec<f64> = (0..width).map(|f| beta[f + 1] / scale[f]).collect();
        let intercept = beta[0] - (0..width).map(|f| beta[f + 1] * mean[f] / scale[f]).sum::<f64>();
        Self { intercept, coefficients, iterations }
    }

    /// P(y = 1 | x).
    pub fn probability(&self, row: &[f64]) -> f64 {
        let z = self.intercept + self.coefficients.iter().zip(row).map(|(w, x)| w * x).sum::<f64>();
        1.0 / (1.0 + (-z).exp())
    }

    /// Thresholded at 0.5 (Lee & Liu).
    pub fn predict(&self, row: &[f64]) -> bool {
        self.probability(row) >= 0.5
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn separates_a_threshold_and_balances_rare_positives() {
        // 10 positives (x ≥ 90) among 100; balanced weights put the boundary near 89.5.
        let rows: Vec<Vec<f64>> = (0..100).map(|x| vec![f64::from(x)]).collect();
        let labels: Vec<bool> = (0..100).map(|x| x >= 90).collect();
        let model = LogisticRegression::fit(&rows, &labels, &LogisticParams { l2: 1e-3, ..LogisticParams::default() });
        assert!(model.predict(&[95.0]) && model.predict(&[91.0]));
        assert!(!model.predict(&[80.0]) && !model.predict(&[10.0]));
        let boundary = -model.intercept / model.coefficients[0];
        assert!((boundary - 89.5).abs() < 2.0, "boundary {boundary}");
    }

    #[test]
    fn symmetric_data_gives_p_one_half_at_the_centre_by_hand() {
        // Labels y = 1 for x = 1 and y = 0 for x = −1, equal weights: by symmetry the intercept
        // is 0 and P(1 | 0) = 0.5.
        let rows = vec![vec![1.0], vec![-1.0], vec![2.0], vec![-2.0]];
        let model = LogisticRegression::fit(&rows, &[true, false, true, false], &LogisticParams::default());
        assert!(model.intercept.abs() < 1e-9);
        assert!((model.probability(&[0.0]) - 0.5).abs() < 1e-9);
        assert!(model.coefficients[0] > 0.0);
    }

    #[test]
    fn one_class_only() {
        let rows = vec![vec![1.0], vec![2.0]];
        assert!(LogisticRegression::fit(&rows, &[true, true], &LogisticParams::default()).predict(&[0.0]));
        assert!(!LogisticRegression::fit(&rows, &[false, false], &LogisticParams::default()).predict(&[0.0]));
    }
}
