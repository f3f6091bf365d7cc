//! Hysteresis thresholding (thesis §5.2.2, Alg 1), per Cartesian axis.
//!
//! With stride t̂, box radius k and thresholds h (high) and l (low):
//! - gradient θ̂_t = θ_t − θ_{t−t̂} (Alg 1 line 3; 0 for t < t̂),
//! - smoothed gradient θ̄ = box(2k+1) ⊛ θ̂ (line 4; at the ends the mean of the samples that
//!   exist),
//! - a_t = 0 for t ≤ t̂ (line 5; the data starts idle),
//! - from idle, an action starts when θ̂_t ≥ l and θ̄_t ≥ h (mirrored for −1), and the label is
//!   back-propagated while label·θ̂ > l (`labelAndBacktrack`, lines 20–26),
//! - while moving, the label continues while label·θ̂_t ≥ l, flips when the opposite direction
//!   passes both thresholds, and ends otherwise (`resumeLabeling`, lines 27–34).
//!
//! Thresholds are in metres per stride (the units of θ̂). The printed `repeat … until i' = t̂`
//! would run below index t̂ when an action starts at t̂+1; the backtrack here stops at t̂.

use serde::{Deserialize, Serialize};

use crate::demo::{AxisLabels, Demonstration};

/// The four hyper-parameters of Alg 1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HysteresisParams {
    /// Temporal stride t̂ in samples (≥ 1).
    pub stride: usize,
    /// Box-filter radius k in samples (window 2k+1).
    pub radius: usize,
    /// High threshold h (m per stride): starts an action.
    pub high: f64,
    /// Low threshold l (m per stride): keeps an action going.
    pub low: f64,
}

impl Default for HysteresisParams {
    /// Tuned on the synthetic forging data at 50 Hz (see the sensitivity table of the report).
    fn default() -> Self {
        Self { stride: 2, radius: 6, high: 0.0012, low: 0.0004 }
    }
}

/// The intermediate signals of Alg 1 for one axis (what Fig 5.5 plots).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AxisAnalysis {
    /// θ̂: the strided gradient.
    pub gradient: Vec<f64>,
    /// θ̄: the box-filtered gradient.
    pub smoothed: Vec<f64>,
    /// The labels a_t.
    pub labels: Vec<i8>,
}

/// θ̂_t = θ_t − θ_{t−stride} (0 for t < stride).
pub fn gradient(signal: &[f64], stride: usize) -> Vec<f64> {
    let stride = stride.max(1);
    (0..signal.len()).map(|t| if t >= stride { signal[t] - signal[t - stride] } else { 0.0 }).collect()
}

/// The unweighted mean over `[t − radius, t + radius]`, clipped to the signal.
pub fn box_filter(values: &[f64], radius: usize) -> Vec<f64> {
    let mut prefix = Vec::with_capacity(values.len() + 1);
    prefix.push(0.0);
    for value in values {
        prefix.push(prefix.last().copied().unwrap_or(0.0) + value);
    }
    (0..values.len())
        .map(|t| {
            let start = t.saturating_sub(radius);
            let end = (t + radius + 1).min(values.len());
            (prefix[end] - prefix[start]) / (end - start) as f64
        })
        .collect()
}

/// Runs Alg 1 on one axis and returns its signals and labels.
pub fn analyze_axis(signal: &[f64], params: &HysteresisParams) -> AxisAnalysis {
    let stride = params.stride.max(1);
    let gradient = gradient(signal, stride);
    let smoothed = box_filter(&gradient, params.radius);
    let labels = label_from_signals(&gradient, &smoothed, stride, params.high, params.low);
    AxisAnalysis { gradient, smoothed, labels }
}

/// Alg 1 labels of one axis.
pub fn label_axis(signal: &[f64], params: &HysteresisParams) -> Vec<i8> {
    analyze_axis(signal, params).labels
}

/// Alg 1 on the three axes of a demonstration's end-effector positions.
pub fn discretize(demo: &Demonstration, params: &HysteresisParams) -> Vec<AxisLabels> {
    let mut labels = vec![[0i8; 3]; demo.len()];
    for axis in 0..3 {
        let signal: Vec<f64> = demo.position_m.iter().map(|p| p[axis]).collect();
        for (t, label) in label_axis(&signal, params).into_iter().enumerate() {
            labels[t][axis] = label;
        }
    }
    labels
}

fn label_from_signals(gradient: &[f64], smoothed: &[f64], stride: usize, high: f64, low: f64) -> Vec<i8> {
    let n = gradient.len();
    let mut labels = vec![0i8; n];
    for t in stride + 1..n {
        let previous = labels[t - 1];
        if previous == 0 {
            if gradient[t] >= low && smoothed[t] >= high {
                label_and_backtrack(&mut labels, gradient, t, 1, stride, low);
            } else if gradient[t] <= -low && smoothed[t] <= -high {
                label_and_backtrack(&mut labels, gradient, t, -1, stride, low);
            } else {
                labels[t] = 0;
            }
        } else {
            // resumeLabeling (lines 27–34).
            let direction = f64::from(previous);
            labels[t] = if direction * gradient[t] >= low {
                previous
            } else if direction * gradient[t] <= -low && direction * smoothed[t] <= -high {
                -previous
            } else {
                0
            };
        }
    }
    labels
}

/// `labelAndBacktrack` (lines 20–26): label `i`, then walk back labelling while
/// label·θ̂ > l, never below the stride.
fn label_and_backtrack(labels: &mut [i8], gradient: &[f64], i: usize, label: i8, stride: usize, low: f64) {
    labels[i] = label;
    let mut j = i - 1;
    loop {
        labels[j] = label;
        if j <= stride {
            break;
        }
        j -= 1;
        if j == stride || f64::from(label) * gradient[j] <= low {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn gradient_and_box_filter_by_hand() {
        assert_eq!(gradient(&[0.0, 1.0, 3.0, 6.0], 2), [0.0, 0.0, 3.0, 5.0]);
        // Radius 1: means of [0,1], [0,1,3], [1,3,6], [3,6].
        assert_eq!(box_filter(&[0.0, 1.0, 3.0, 6.0], 1), [0.5, 4.0 / 3.0, 10.0 / 3.0, 4.5]);
    }

    #[test]
    fn a_step_move_is_labelled_with_backtracking_and_ends_below_low() {
        // Position: still, then +1 per sample for 6 samples, then still. Stride 1, no smoothing.
        // The backtrack labels the sample the motion starts from (index 3: θ̂_4 = θ_4 − θ_3).
        let signal = [0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 6.0, 6.0];
        let params = HysteresisParams { stride: 1, radius: 0, high: 0.5, low: 0.2 };
        assert_eq!(label_axis(&signal, &params), [0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 0, 0]);
        let negative: Vec<f64> = signal.iter().map(|v| -v).collect();
        assert_eq!(label_axis(&negative, &params), [0, 0, 0, -1, -1, -1, -1, -1, -1, -1, 0, 0]);
    }

    #[test]
    fn hysteresis_keeps_a_slow_tail_that_a_single_high_threshold_would_drop() {
        // Fast start (gradient 1.0) then slow tail (0.3): above l = 0.2 but below h = 0.5.
        let mut signal = vec![0.0; 3];
        let mut x = 0.0;
        for step in [1.0, 1.0, 0.3, 0.3, 0.3, 0.0, 0.0] {
            x += step;
            signal.push(x);
        }
        let params = HysteresisParams { stride: 1, radius: 0, high: 0.5, low: 0.2 };
        assert_eq!(label_axis(&signal, &params), [0, 0, 1, 1, 1, 1, 1, 1, 0, 0]);
    }

    #[test]
    fn small_twitch_below_high_is_not_an_action() {
        let signal = [0.0, 0.0, 0.0, 0.3, 0.6, 0.6, 0.6];
        let params = HysteresisParams { stride: 1, radius: 0, high: 0.5, low: 0.2 };
        assert_eq!(label_axis(&signal, &params), [0; 7]);
    }

    #[test]
    fn backtracking_reaches_the_start_of_a_slow_ramp() {
        // Ramp 0.3, 0.3 (above l, below h) then 1.0 (above h): the ramp is labelled by the
        // backtrack when the high threshold is crossed.
        let signal = [0.0, 0.0, 0.0, 0.3, 0.6, 1.6, 2.6, 2.6, 2.6];
        let params = HysteresisParams { stride: 1, radius: 0, high: 0.5, low: 0.2 };
        assert_eq!(label_axis(&signal, &params), [0, 0, 0, 1, 1, 1, 1, 0, 0]);
    }

    #[test]
    fn direction_change_flips_the_label() {
        let signal = [0.0, 0.0, 0.0, 1.0, 2.0, 1.0, 0.0, 0.0];
        let params = HysteresisParams { stride: 1, radius: 0, high: 0.5, low: 0.2 };
        assert_eq!(label_axis(&signal, &params), [0, 0, 1, 1, 1, -1, -1, 0]);
    }

    #[test]
    fn an_action_starting_right_after_the_stride_does_not_backtrack_below_it() {
        let signal = [0.0, 0.0, 1.0, 2.0, 3.0];
        let params = HysteresisParams { stride: 1, radius: 0, high: 0.5, low: 0.2 };
        assert_eq!(label_axis(&signal, &params), [0, 1, 1, 1, 1]);
    }
}
