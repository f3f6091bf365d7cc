//! Label metrics over per-axis labels −1/0/1 (thesis eq 5.2–5.5 and §5.2.3).
//!
//! Each sample's three axis labels are one-hot encoded into k = 9 binary labels (3 axes × 3
//! classes, as for the per-axis softmax of §5.2.3). With T the true and P the predicted labels:
//! - any match 𝒜 (eq 5.2): the fraction of the n·k one-hot bits that agree;
//! - exact match ℰ (eq 5.3): the fraction of samples whose three axis labels all agree;
//! - partial match 𝒫 (eq 5.4): the fraction of (sample, axis) labels that agree — "the number of
//!   correctly predicted labels for each dimension independently". This reading reproduces
//!   Table 5.2: both of its rows satisfy 𝒜 = 1 − ⅔(1 − 𝒫), which holds exactly for one-hot
//!   per-axis labels (a wrong axis flips 2 of its 3 bits). The printed set ratio |T∩P|/|T∪P| over
//!   label sets does not (0.914 instead of 0.955 for the hysteresis row);
//! - Hamming loss ℒ (eq 5.5): the fraction of one-hot bits that are wrong (false positive or
//!   missing), which equals 1 − 𝒜.
//!
//! Segmentation accuracy (TSC, [Wu et al. 2015]): per axis, the segments are the maximal runs of
//! one label; a ground-truth segment counts as detected when a not yet used predicted segment
//! with the same label overlaps it by more than 40 % (intersection over union); the accuracy is
//! detected / ground-truth segments. Frame accuracy is the fraction of (sample, axis) labels
//! that are correct (the same number as 𝒫, reported under TSC's name).

use serde::{Deserialize, Serialize};

use crate::demo::AxisLabels;

/// Running counts for the label metrics, so several demonstrations can be pooled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LabelTally {
    /// Samples n.
    pub samples: u64,
    /// One-hot bits that agree (of 9 per sample).
    pub bits_agreeing: u64,
    /// Samples with all three axes right.
    pub exact: u64,
    /// (Sample, axis) labels that agree.
    pub axes_agreeing: u64,
    /// Ground-truth segments.
    pub truth_segments: u64,
    /// Ground-truth segments detected with > 40 % overlap.
    pub detected_segments: u64,
}

/// The metrics of a [`LabelTally`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LabelMetrics {
    /// 𝒜, eq 5.2.
    pub any_match: f64,
    /// ℰ, eq 5.3.
    pub exact_match: f64,
    /// 𝒫, eq 5.4.
    pub partial_match: f64,
    /// ℒ, eq 5.5.
    pub hamming_loss: f64,
    /// TSC segmentation accuracy (40 % overlap).
    pub segmentation_accuracy: f64,
    /// TSC frame accuracy.
    pub frame_accuracy: f64,
    /// Samples evaluated.
    pub samples: u64,
}

/// The minimum intersection over union for a detected segment.
pub const SEGMENT_OVERLAP: f64 = 0.4;

impl LabelTally {
    /// Tallies one demonstration. `truth` and `predicted` must have equal lengths (the shorter
    /// length is used otherwise).
    pub fn add(&mut self, truth: &[AxisLabels], predicted: &[AxisLabels]) {
        let n = truth.len().min(predicted.len());
        let (truth, predicted) = (&truth[..n], &predicted[..n]);
        for (t, p) in truth.iter().zip(predicted) {
            let agreeing_axes = (0..3).filter(|&axis| t[axis] == p[axis]).count() as u64;
            self.samples += 1;
            self.axes_agreeing += agreeing_axes;
            // A wrong axis flips two of its three one-hot bits.
            self.bits_agreeing += 9 - 2 * (3 - agreeing_axes);
            if agreeing_axes == 3 {
                self.exact += 1;
            }
        }
        for axis in 0..3 {
            let truth_axis: Vec<i8> = truth.iter().map(|l| l[axis]).collect();
            let predicted_axis: Vec<i8> = predicted.iter().map(|l| l[axis]).collect();
            let (total, detected) = segment_matches(&truth_axis, &predicted_axis);
            self.truth_segments += total;
            self.detected_segments += detected;
        }
    }

    /// Adds another tally.
    pub fn merge(&mut self, other: &Self) {
        self.samples += other.samples;
        self.bits_agreeing += other.bits_agreeing;
        self.exact += other.exact;
        self.axes_agreeing += other.axes_agreeing;
        self.truth_segments += other.truth_segments;
        self.detected_segments += other.detected_segments;
    }

    /// The metrics (all 0 for an empty tally).
    pub fn metrics(&self) -> LabelMetrics {
        let ratio = |a: u64, b: u64| if b == 0 { 0.0 } else { a as f64 / b as f64 };
        let any_match = ratio(self.bits_agreeing, 9 * self.samples);
        LabelMetrics {
            any_match,
            exact_match: ratio(self.exact, self.samples),
            partial_match: ratio(self.axes_agreeing, 3 * self.samples),
            hamming_loss: if self.samples == 0 { 0.0 } else { 1.0 - any_match },
            segmentation_accuracy: ratio(self.detected_segments, self.truth_segments),
            frame_accuracy: ratio(self.axes_agreeing, 3 * self.samples),
            samples: self.samples,
        }
    }
}

/// Maximal runs of equal labels: `(label, start, end)` with `end` exclusive.
pub fn segments(labels: &[i8]) -> Vec<(i8, usize, usize)> {
    let mut runs = Vec::new();
    let mut start = 0;
    for t in 1..=labels.len() {
        if t == labels.len() || labels[t] != labels[start] {
            if t > start {
                runs.push((labels[start], start, t));
            }
            start = t;
        }
    }
    runs
}

/// (ground-truth segments, detected ones) for one axis.
fn segment_matches(truth: &[i8], predicted: &[i8]) -> (u64, u64) {
    let truth_runs = segments(truth);
    let predicted_runs = segments(predicted);
    let mut used = vec![false; predicted_runs.len()];
    let mut detected = 0;
    let mut first_candidate = 0;
    for &(label, start, end) in &truth_runs {
        // Predicted runs are sorted; skip those that end before this segment starts.
        while first_candidate < predicted_runs.len() && predicted_runs[first_candidate].2 <= start {
            first_candidate += 1;
        }
        for index in first_candidate..predicted_runs.len() {
            let (p_label, p_start, p_end) = predicted_runs[index];
            if p_start >= end {
                break;
            }
            if used[index] || p_label != label {
                continue;
            }
            let intersection = end.min(p_end) - start.max(p_start);
            let union = end.max(p_end) - start.min(p_start);
            if intersection as f64 / union as f64 > SEGMENT_OVERLAP {
                used[index] = true;
                detected += 1;
                break;
            }
        }
    }
    (truth_runs.len() as u64, detected)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn multi_label_metrics_by_hand() {
        // Sample 1 right; sample 2 wrong on one axis; sample 3 wrong on two axes; sample 4 right.
        let truth = [[1, 0, 0], [0, 0, 0], [0, 1, -1], [0, 0, 0]];
        let predicted = [[1, 0, 0], [0, 0, 1], [0, -1, 0], [0, 0, 0]];
        let mut tally = LabelTally::default();
        tally.add(&truth, &predicted);
        let m = tally.metrics();
        // Bits: 9 + 7 + 5 + 9 = 30 of 36.
        assert!((m.any_match - 30.0 / 36.0).abs() < 1e-12);
        assert!((m.hamming_loss - 6.0 / 36.0).abs() < 1e-12);
        assert!((m.exact_match - 0.5).abs() < 1e-12);
        // Axis labels: 3 + 2 + 1 + 3 = 9 of 12.
        assert!((m.partial_match - 0.75).abs() < 1e-12);
        assert!((m.any_match - (1.0 - 2.0 / 3.0 * (1.0 - m.partial_match))).abs() < 1e-12);
    }

    #[test]
    fn table_5_2_rows_obey_the_one_hot_identity() {
        // 𝒜 = 1 − ⅔(1 − 𝒫) and ℒ = 1 − 𝒜 for both rows of Table 5.2 (to the printed precision).
        for (a, p, l) in [(0.970f64, 0.955f64, 0.029f64), (0.927, 0.890, 0.073)] {
            assert!((a - (1.0 - 2.0 / 3.0 * (1.0 - p))).abs() < 0.002);
            assert!((l - (1.0 - a)).abs() < 0.0015);
            // The printed set ratio |T∩P|/|T∪P| over (sample, axis, label) sets would not match.
            let ratio = 3.0 * p / (6.0 - 3.0 * p);
            assert!((ratio - p).abs() > 0.03);
        }
    }

    #[test]
    fn segmentation_accuracy_uses_forty_percent_overlap() {
        // Ground truth: 0×4, 1×6 (t 4..10), 0×4. Prediction covers t 6..10 with 1: IoU = 4/6 > 0.4.
        let truth: Vec<AxisLabels> = [0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0].iter().map(|&l| [l, 0, 0]).collect();
        let predicted: Vec<AxisLabels> = [0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 0, 0, 0, 0].iter().map(|&l| [l, 0, 0]).collect();
        let mut tally = LabelTally::default();
        tally.add(&truth, &predicted);
        // x: 3 truth segments: [0,4) vs predicted [0,6): IoU 4/6 ✓; [4,10) vs [6,10): 4/6 ✓;
        // [10,14) vs [10,14) ✓. y and z: one segment each, detected.
        assert_eq!((tally.truth_segments, tally.detected_segments), (5, 5));
        // A prediction covering only t 8..10 (IoU 2/6 < 0.4) misses the move.
        let predicted: Vec<AxisLabels> = [0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0].iter().map(|&l| [l, 0, 0]).collect();
        let mut tally = LabelTally::default();
        tally.add(&truth, &predicted);
        // [0,4) vs [0,8): 4/8 ✓; [4,10) vs [8,10): 2/6 ✗; [10,14) ✓; y, z ✓.
        assert_eq!((tally.truth_segments, tally.detected_segments), (5, 4));
        let m = tally.metrics();
        assert!((m.segmentation_accuracy - 0.8).abs() < 1e-12);
        // Frames: x wrong at t 4..8 (4 of 14); y, z right: 38 of 42.
        assert!((m.frame_accuracy - 38.0 / 42.0).abs() < 1e-12);
    }

    #[test]
    fn exactly_forty_percent_is_not_enough() {
        // Truth [0,5) of 1; a prediction [0,2) overlaps it by 2/5 = 0.4, which is not more than
        // 40 %; [0,3) overlaps by 3/5.
        let truth = [1, 1, 1, 1, 1];
        let (_, detected) = segment_matches(&truth, &[1, 1, 0, 0, 0]);
        assert_eq!(detected, 0);
        let (_, detected) = segment_matches(&truth, &[1, 1, 1, 0, 0]);
        assert_eq!(detected, 1);
    }

    #[test]
    fn runs() {
        assert_eq!(segments(&[0, 0, 1, 1, 1, -1]), [(0, 0, 2), (1, 2, 5), (-1, 5, 6)]);
        assert!(segments(&[]).is_empty());
    }
}
