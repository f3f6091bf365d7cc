//! Symbolic action sequences from per-axis labels (thesis §5.2 → §5.3): each sample's label
//! triple becomes a symbol (`hold`, `move_x_pos`, `move_x_pos_z_neg`, …), and consecutive equal
//! symbols are merged into runs.

use serde::{Deserialize, Serialize};

use crate::demo::AxisLabels;

/// The symbol of the manipulator holding still on every axis.
pub const HOLD: &str = "hold";

/// A run of one symbol.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SymbolRun {
    /// The symbol.
    pub symbol: String,
    /// First sample.
    pub start: usize,
    /// Number of samples.
    pub len: usize,
}

/// The symbol of a label triple: `hold` for (0,0,0), else `move_` followed by the moving axes,
/// e.g. (1,0,−1) → `move_x_pos_z_neg`.
pub fn symbol_of(labels: AxisLabels) -> String {
    let parts: Vec<String> = ["x", "y", "z"]
        .iter()
        .zip(labels)
        .filter(|(_, label)| *label != 0)
        .map(|(axis, label)| format!("{axis}_{}", if label > 0 { "pos" } else { "neg" }))
        .collect();
    if parts.is_empty() { HOLD.to_owned() } else { format!("move_{}", parts.join("_")) }
}

/// Run-length merged symbols. Runs shorter than `min_run` samples are absorbed by the run
/// before them (the first run by the one after it), then equal neighbours are merged again.
pub fn symbol_runs(labels: &[AxisLabels], min_run: usize) -> Vec<SymbolRun> {
    let mut runs: Vec<SymbolRun> = Vec::new();
    for (t, &label) in labels.iter().enumerate() {
        let symbol = symbol_of(label);
        match runs.last_mut() {
            Some(run) if run.symbol == symbol => run.len += 1,
            _ => runs.push(SymbolRun { symbol, start: t, len: 1 }),
        }
    }
    if min_run <= 1 || runs.len() <= 1 {
        return runs;
    }
    let mut merged: Vec<SymbolRun> = Vec::with_capacity(runs.len());
    for run in runs {
        let only_one = merged.len() == 1;
        match merged.last_mut() {
            Some(last) if run.len < min_run || last.symbol == run.symbol => last.len += run.len,
            Some(last) if last.len < min_run && only_one => {
                // A short first run is absorbed by its successor.
                let start = last.start;
                *last = SymbolRun { symbol: run.symbol, start, len: last.len + run.len };
            }
            _ => merged.push(run),
        }
    }
    merged
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn symbols_name_moving_axes() {
        assert_eq!(symbol_of([0, 0, 0]), "hold");
        assert_eq!(symbol_of([1, 0, -1]), "move_x_pos_z_neg");
        assert_eq!(symbol_of([0, -1, 0]), "move_y_neg");
    }

    #[test]
    fn runs_are_merged_and_short_runs_absorbed() {
        let labels: Vec<AxisLabels> = [0, 0, 0, 1, 1, 1, 1, 0, 1, 1, 0, 0, 0].iter().map(|&x| [x, 0, 0]).collect();
        let runs = symbol_runs(&labels, 1);
        assert_eq!(runs.len(), 5);
        let runs = symbol_runs(&labels, 2);
        // The one-sample hold at t = 7 is absorbed by the move before it, which then merges
        // with the move after it.
        let summary: Vec<(&str, usize, usize)> = runs.iter().map(|r| (r.symbol.as_str(), r.start, r.len)).collect();
        assert_eq!(summary, [("hold", 0, 3), ("move_x_pos", 3, 7), ("hold", 10, 3)]);
        assert_eq!(runs.iter().map(|r| r.len).sum::<usize>(), labels.len());
    }

    #[test]
    fn a_short_first_run_goes_to_its_successor() {
        let labels: Vec<AxisLabels> = [1, 0, 0, 0].iter().map(|&x| [x, 0, 0]).collect();
        let runs = symbol_runs(&labels, 2);
        assert_eq!(runs, [SymbolRun { symbol: "hold".to_owned(), start: 0, len: 4 }]);
    }
}
