//! Model metrics: balanced accuracy of precondition classifiers (eq 5.13–5.15) and R² of
//! effect models (eq 5.16–5.18).

use serde::{Deserialize, Serialize};

/// Balanced accuracy with its parts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BalancedAccuracy {
    /// Ā = (TPR + TNR) / 2 (eq 5.13); the defined rate alone if one class is absent.
    pub value: f64,
    /// TPR = true positives / positives (eq 5.14); `None` without positives.
    pub true_positive_rate: Option<f64>,
    /// TNR = true negatives / negatives (eq 5.15); `None` without negatives.
    pub true_negative_rate: Option<f64>,
    /// Number of positives.
    pub positives: u64,
    /// Number of negatives.
    pub negatives: u64,
}

/// Balanced accuracy of `predicted` against `truth`.
pub fn balanced_accuracy(truth: &[bool], predicted: &[bool]) -> BalancedAccuracy {
    let (mut tp, mut tn, mut positives, mut negatives) = (0u64, 0u64, 0u64, 0u64);
    for (&t, &p) in truth.iter().zip(predicted) {
        if t {
            positives += 1;
            tp += u64::from(p);
        } else {
            negatives += 1;
            tn += u64::from(!p);
        }
    }
    let tpr = (positives > 0).then(|| tp as f64 / positives as f64);
    let tnr = (negatives > 0).then(|| tn as f64 / negatives as f64);
    let value = match (tpr, tnr) {
        (Some(a), Some(b)) => f64::midpoint(a, b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => 0.0,
    };
    BalancedAccuracy { value, true_positive_rate: tpr, true_negative_rate: tnr, positives, negatives }
}

/// R² = 1 − SS_res / SS_tot (eq 5.16) with SS_res = Σ(yᵢ − fᵢ)² (eq 5.17) and
/// SS_tot = Σ(yᵢ − ȳ)² (eq 5.18). ȳ is the mean of the *observed* values y (the text says "of
/// the predicted values", which would not make R² compare against the constant-mean model it
/// describes, and is not what scikit-learn, used in §5.3.4, computes). `None` if y is constant
/// or empty.
pub fn r_squared(observed: &[f64], predicted: &[f64]) -> Option<f64> {
    let n = observed.len().min(predicted.len());
    if n == 0 {
        return None;
    }
    let mean = observed[..n].iter().sum::<f64>() / n as f64;
    let total: f64 = observed[..n].iter().map(|y| (y - mean).powi(2)).sum();
    let residual: f64 = observed[..n].iter().zip(&predicted[..n]).map(|(y, f)| (y - f).powi(2)).sum();
    let scale = observed[..n].iter().fold(0.0f64, |m, y| m.max(y.abs())).max(1.0);
    (total > 1e-12 * scale * scale * n as f64).then(|| 1.0 - residual / total)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn balanced_accuracy_by_hand() {
        // 4 positives, 3 found; 6 negatives, 3 rejected: (0.75 + 0.5) / 2.
        let truth = [true, true, true, true, false, false, false, false, false, false];
        let predicted = [true, true, true, false, true, true, true, false, false, false];
        let ba = balanced_accuracy(&truth, &predicted);
        assert!((ba.value - 0.625).abs() < 1e-12);
        assert_eq!((ba.positives, ba.negatives), (4, 6));
        assert!((balanced_accuracy(&[true, true], &[true, false]).value - 0.5).abs() < 1e-12);
    }

    #[test]
    fn r_squared_by_hand_uses_the_mean_of_the_observations() {
        // y = 1, 2, 3; f = 1, 1, 1: SS_res = 0 + 1 + 4 = 5, SS_tot = 2 → R² = −1.5.
        // (With ȳ the mean of the predictions, as printed, SS_tot would be 5 and R² = 0.)
        assert!((r_squared(&[1.0, 2.0, 3.0], &[1.0, 1.0, 1.0]).unwrap() + 1.5).abs() < 1e-12);
        // Perfect and mean-only predictions.
        assert_eq!(r_squared(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]), Some(1.0));
        assert_eq!(r_squared(&[1.0, 2.0, 3.0], &[2.0, 2.0, 2.0]), Some(0.0));
        assert_eq!(r_squared(&[4.0, 4.0], &[4.0, 3.0]), None);
    }
}
