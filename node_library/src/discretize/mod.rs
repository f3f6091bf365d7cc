//! Action discretisation: per-axis labels −1/0/1 from end-effector trajectories.
//!
//! [`hysteresis`] is the thesis's approach (Alg 1); [`baselines`] are the two comparisons
//! reported next to it: one threshold on the smoothed velocity, and unsupervised clustering of
//! velocity features with a Gaussian mixture fitted by EM (standing in for TSC's DPGMM).

pub mod baselines;
pub mod hysteresis;

pub use baselines::{GmmBaseline, threshold_labels};
pub use hysteresis::{AxisAnalysis, HysteresisParams, analyze_axis, box_filter, discretize, gradient, label_axis};
