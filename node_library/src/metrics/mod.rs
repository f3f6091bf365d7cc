//! Evaluation metrics: multi-label accuracy of action labels (thesis eq 5.2–5.5), TSC-style
//! segmentation and frame accuracy (§5.2.3), balanced accuracy (eq 5.13–5.15) and R²
//! (eq 5.16–5.18).

mod labels;
mod models;

pub use labels::{LabelMetrics, LabelTally, segments};
pub use models::{BalancedAccuracy, balanced_accuracy, r_squared};
