//! What the learners know about each state feature: its name and whether its values are
//! integers (counts, flags), which makes thresholds printable as integers.

use serde::{Deserialize, Serialize};

/// One state feature.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FeatureInfo {
    /// Name; the fluent `(name)` in FOL conditions.
    pub name: String,
    /// Every observed value is an integer.
    pub integer: bool,
}

impl FeatureInfo {
    /// Infers the features of `rows` (`rows[i][f]`) named `names`.
    pub fn infer(names: &[String], rows: &[Vec<f64>]) -> Vec<Self> {
        names
            .iter()
            .enumerate()
            .map(|(f, name)| Self { name: name.clone(), integer: rows.iter().all(|row| row.get(f).is_some_and(|v| v.fract() == 0.0)) })
            .collect()
    }
}

/// Formats a number for FOL text: integers without a fraction, others with Rust's shortest
/// round-trip representation (so the printed threshold is exactly the learned one).
pub fn format_number(value: f64) -> String {
    if value.fract() == 0.0 && value.abs() < 1e15 { format!("{}", value as i64) } else { format!("{value}") }
}
