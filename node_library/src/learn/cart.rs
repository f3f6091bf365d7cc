//! CART decision trees for preconditions (thesis §5.3.2, Fig 5.11a, Fig 5.16).
//!
//! Binary classification of state vectors with Gini impurity and class-balanced sample
//! weights (every class weighs half: the positives of an action are rare). Splits are
//! `x_f < t` (left) / `x_f ≥ t` (right) at midpoints between observed values — decision
//! boundaries perpendicular to the axes, like the thresholds of real preconditions.
//! [`DecisionTree::to_fol`] turns the paths to positive leaves into an FOL condition.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use super::features::{FeatureInfo, format_number};

/// Growth limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TreeParams {
    /// Deepest split level (the root is depth 0).
    pub max_depth: usize,
    /// Fewest samples in a leaf.
    pub min_samples_leaf: usize,
    /// Smallest weighted impurity decrease (relative to the root's total weight) of a split.
    pub min_impurity_decrease: f64,
}

impl Default for TreeParams {
    fn default() -> Self {
        Self { max_depth: 4, min_samples_leaf: 5, min_impurity_decrease: 0.005 }
    }
}

/// A node of a fitted tree.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum TreeNode {
    /// A leaf predicting `positive`.
    Leaf {
        /// The prediction (weighted majority).
        positive: bool,
        /// Gini impurity (weighted).
        gini: f64,
        /// Positive and negative samples (unweighted counts).
        samples: [usize; 2],
    },
    /// A split on `feature < threshold`.
    Split {
        /// Feature index.
        feature: usize,
        /// Threshold t.
        threshold: f64,
        /// Gini impurity (weighted).
        gini: f64,
        /// Positive and negative samples.
        samples: [usize; 2],
        /// Subtree for `x_f < t`.
        below: Box<TreeNode>,
        /// Subtree for `x_f ≥ t`.
        at_or_above: Box<TreeNode>,
    },
}

/// A fitted decision tree.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DecisionTree {
    /// The root.
    pub root: TreeNode,
}

struct Fit<'a> {
    rows: &'a [Vec<f64>],
    labels: &'a [bool],
    weights: [f64; 2],
    params: TreeParams,
    total_weight: f64,
}

impl DecisionTree {
    /// Fits a tree to `rows[i]` (state vectors) with `labels[i]`.
    pub fn fit(rows: &[Vec<f64>], labels: &[bool], params: &TreeParams) -> Self {
        let positives = labels.iter().filter(|&&l| l).count();
        let negatives = labels.len() - positives;
        let n = labels.len() as f64;
        let weight = |count: usize| if count == 0 { 0.0 } else { n / (2.0 * count as f64) };
        let fit = Fit { rows, labels, weights: [weight(positives), weight(negatives)], params: *params, total_weight: n.max(1.0) };
        let features = rows.first().map_or(0, Vec::len);
        let sorted: Vec<Vec<usize>> = (0..features.max(1))
            .map(|feature| {
                let mut order: Vec<usize> = (0..labels.len()).collect();
                if feature < features {
                    order.sort_by(|&a, &b| rows[a][feature].total_cmp(&rows[b][feature]));
                }
                order
            })
            .collect();
        Self { root: fit.grow(sorted, 0) }
    }

    /// Predicts one state vector.
    pub fn predict(&self, row: &[f64]) -> bool {
        let mut node = &self.root;
        loop {
            match node {
                TreeNode::Leaf { positive, .. } => return *positive,
                TreeNode::Split { feature, threshold, below, at_or_above, .. } => {
                    node = if row.get(*feature).copied().unwrap_or(f64::NAN) < *threshold { below } else { at_or_above };
                }
            }
        }
    }

    /// The condition under which the tree predicts positive, as FOL over the fluents
    /// `(feature)`: an `or` of the paths to positive leaves, each an `and` of its tests with
    /// bounds on the same feature merged. `(and)` is "always", `(or)` "never".
    pub fn to_fol(&self, features: &[FeatureInfo]) -> String {
        let mut paths = Vec::new();
        collect_positive_paths(&self.root, &mut Vec::new(), &mut paths);
        let paths = merge_sibling_paths(paths);
        let rendered: Vec<String> = paths.iter().map(|tests| render_path(tests, features)).collect();
        match rendered.as_slice() {
            [] => "(or)".to_owned(),
            [single] => single.clone(),
            many => format!("(or {})", many.join(" ")),
        }
    }

    /// An indented text rendering like Fig 5.16: test, Gini, positive/negative samples.
    pub fn describe(&self, features: &[FeatureInfo]) -> String {
        let mut text = String::new();
        describe_node(&self.root, features, 0, "", &mut text);
        text
    }

    /// The tests on each path to a positive leaf: `(feature, at_or_above, threshold)`, where
    /// `at_or_above` means `x ≥ t` and otherwise `x < t`.
    pub fn positive_paths(&self) -> Vec<Vec<(usize, bool, f64)>> {
        let mut paths = Vec::new();
        collect_positive_paths(&self.root, &mut Vec::new(), &mut paths);
        paths
    }

    /// Indices of the features the tree tests.
    pub fn used_features(&self) -> Vec<usize> {
        let mut used = Vec::new();
        let mut stack = vec![&self.root];
        while let Some(node) = stack.pop() {
            if let TreeNode::Split { feature, below, at_or_above, .. } = node {
                if !used.contains(feature) {
                    used.push(*feature);
                }
                stack.push(below);
                stack.push(at_or_above);
            }
        }
        used.sort_unstable();
        used
    }
}

impl Fit<'_> {
    fn weighted(&self, indices: &[usize]) -> ([f64; 2], [usize; 2]) {
        let mut weights = [0.0; 2];
        let mut counts = [0; 2];
        for &i in indices {
            let class = usize::from(!self.labels[i]);
            weights[class] += self.weights[class];
            counts[class] += 1;
        }
        (weights, counts)
    }

    /// Grows a node from `sorted[f]`: the node's samples ordered by feature f (presorted once
    /// at the root and split stably, so each level costs O(features · samples)).
    fn grow(&self, sorted: Vec<Vec<usize>>, depth: usize) -> TreeNode {
        let indices = sorted.first().cloned().unwrap_or_default();
        let (weights, samples) = self.weighted(&indices);
        let gini = gini(weights);
        let leaf = TreeNode::Leaf { positive: weights[0] > weights[1], gini, samples };
        if depth >= self.params.max_depth || gini <= 0.0 || indices.len() < 2 * self.params.min_samples_leaf.max(1) {
            return leaf;
        }
        let Some((feature, threshold, decrease)) = self.best_split(&sorted, weights) else { return leaf };
        if decrease / self.total_weight < self.params.min_impurity_decrease {
            return leaf;
        }
        let (below, at_or_above): (Vec<Vec<usize>>, Vec<Vec<usize>>) =
            sorted.into_iter().map(|order| order.into_iter().partition(|&i| self.rows[i][feature] < threshold)).unzip();
        TreeNode::Split {
            feature,
            threshold,
            gini,
            samples,
            below: Box::new(self.grow(below, depth + 1)),
            at_or_above: Box::new(self.grow(at_or_above, depth + 1)),
        }
    }

    /// The split with the largest weighted impurity decrease: (feature, threshold, decrease).
    fn best_split(&self, sorted: &[Vec<usize>], total: [f64; 2]) -> Option<(usize, f64, f64)> {
        let parent = (total[0] + total[1]) * gini(total);
        let min_leaf = self.params.min_samples_leaf.max(1);
        let mut best: Option<(usize, f64, f64)> = None;
        let width = self.rows.first().map_or(0, Vec::len);
        for (feature, order) in sorted.iter().enumerate().take(width) {
            let (Some(&first), Some(&last)) = (order.first(), order.last()) else { continue };
            if self.rows[first][feature].total_cmp(&self.rows[last][feature]).is_eq() {
                continue;
            }
            let mut left = [0.0; 2];
            for k in 0..order.len() - 1 {
                let class = usize::from(!self.labels[order[k]]);
                left[class] += self.weights[class];
                let (value, next) = (self.rows[order[k]][feature], self.rows[order[k + 1]][feature]);
                if value.total_cmp(&next).is_eq() || k + 1 < min_leaf || order.len() - (k + 1) < min_leaf {
                    continue;
                }
                let right = [total[0] - left[0], total[1] - left[1]];
                let children = (left[0] + left[1]) * gini(left) + (right[0] + right[1]) * gini(right);
                let decrease = parent - children;
                if best.is_none_or(|(_, _, d)| decrease > d + 1e-12) {
                    best = Some((feature, shortest_between(value, next), decrease));
                }
            }
        }
        best.filter(|&(_, _, decrease)| decrease > 0.0)
    }
}

/// The number with the fewest decimals in (low, high]: the threshold that separates the two
/// observed values and prints short (149 | 150 → 150; 0.12 | 0.25 → 0.2; 1.57577 | 1.57578 →
/// 1.57578). Splits `x < t` / `x ≥ t` then read like the preconditions a person writes.
pub fn shortest_between(low: f64, high: f64) -> f64 {
    for decimals in 0..=12 {
        let scale = 10f64.powi(decimals);
        let k = (low * scale).floor();
        let mut candidate = (k + 1.0) / scale;
        if candidate <= low {
            // low · scale was an integer that floating point put just below itself.
            candidate = (k + 2.0) / scale;
        }
        if candidate > low && candidate <= high {
            return candidate;
        }
    }
    low + (high - low) / 2.0
}

fn gini(weights: [f64; 2]) -> f64 {
    let total = weights[0] + weights[1];
    if total <= 0.0 {
        return 0.0;
    }
    let p = weights[0] / total;
    1.0 - p * p - (1.0 - p) * (1.0 - p)
}

/// A test on a path: feature, `true` for `≥ t`, threshold.
type Test = (usize, bool, f64);

fn collect_positive_paths(node: &TreeNode, path: &mut Vec<Test>, out: &mut Vec<Vec<Test>>) {
    match node {
        TreeNode::Leaf { positive, .. } => {
            if *positive {
                out.push(path.clone());
            }
        }
        TreeNode::Split { feature, threshold, below, at_or_above, .. } => {
            path.push((*feature, false, *threshold));
            collect_positive_paths(below, path, out);
            path.pop();
            path.push((*feature, true, *threshold));
            collect_positive_paths(at_or_above, path, out);
            path.pop();
        }
    }
}

/// Merges two positive paths that are equal except for one test, `x < t` in one and `x ≥ t` in
/// the other: (A ∧ x < t ∧ B) ∨ (A ∧ x ≥ t ∧ B) = A ∧ B, so the test is dropped. Repeated until
/// nothing merges; the condition is unchanged but reads like a person's.
fn merge_sibling_paths(mut paths: Vec<Vec<Test>>) -> Vec<Vec<Test>> {
    loop {
        let mut merged = false;
        'search: for i in 0..paths.len() {
            for j in i + 1..paths.len() {
                let (a, b) = (&paths[i], &paths[j]);
                if a.len() != b.len() {
                    continue;
                }
                let differing: Vec<usize> = (0..a.len()).filter(|&k| a[k] != b[k]).collect();
                if let [k] = differing.as_slice()
                    && a[*k].0 == b[*k].0
                    && a[*k].2.total_cmp(&b[*k].2).is_eq()
                    && a[*k].1 != b[*k].1
                {
                    let mut shorter = a.clone();
                    shorter.remove(*k);
                    paths[i] = shorter;
                    paths.remove(j);
                    merged = true;
                    break 'search;
                }
            }
        }
        if !merged {
            return paths;
        }
    }
}

fn render_path(tests: &[Test], features: &[FeatureInfo]) -> String {
    // Merge bounds per feature: the largest lower bound and the smallest upper bound.
    let mut bounds: Vec<(usize, Option<f64>, Option<f64>)> = Vec::new();
    for &(feature, at_or_above, threshold) in tests {
        let slot = if let Some(slot) = bounds.iter().position(|b| b.0 == feature) {
            slot
        } else {
            bounds.push((feature, None, None));
            bounds.len() - 1
        };
        let entry = &mut bounds[slot];
        if at_or_above {
            entry.1 = Some(entry.1.map_or(threshold, |t: f64| t.max(threshold)));
        } else {
            entry.2 = Some(entry.2.map_or(threshold, |t: f64| t.min(threshold)));
        }
    }
    bounds.sort_by_key(|b| b.0);
    let mut parts = Vec::new();
    for (feature, lower, upper) in bounds {
        let info = features.get(feature);
        let name = info.map_or_else(|| format!("f{feature}"), |f| f.name.clone());
        let shown = format_number;
        if let Some(t) = lower {
            parts.push(format!("(>= ({name}) {})", shown(t)));
        }
        if let Some(t) = upper {
            parts.push(format!("(< ({name}) {})", shown(t)));
        }
    }
    match parts.as_slice() {
        [] => "(and)".to_owned(),
        [single] => single.clone(),
        many => format!("(and {})", many.join(" ")),
    }
}

fn describe_node(node: &TreeNode, features: &[FeatureInfo], depth: usize, prefix: &str, out: &mut String) {
    let indent = "  ".repeat(depth);
    match node {
        TreeNode::Leaf { positive, gini, samples } => {
            let _ = writeln!(
                out,
                "{indent}{prefix}→ {} (gini {gini:.3}, {} pos / {} neg)",
                if *positive { "feasible" } else { "not feasible" },
                samples[0],
                samples[1]
            );
        }
        TreeNode::Split { feature, threshold, gini, samples, below, at_or_above } => {
            let name = features.get(*feature).map_or_else(|| format!("f{feature}"), |f| f.name.clone());
            let t = format_number(*threshold);
            let _ = writeln!(out, "{indent}{prefix}{name} ≥ {t}? (gini {gini:.3}, {} pos / {} neg)", samples[0], samples[1]);
            describe_node(at_or_above, features, depth + 1, "yes: ", out);
            describe_node(below, features, depth + 1, "no: ", out);
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    // Exact comparisons are the point here: `shortest_between` must return the short decimal
    // itself (the printed FOL threshold), and the Gini values are exactly representable.
    #![allow(clippy::float_cmp)]
    use super::*;

    fn features() -> Vec<FeatureInfo> {
        vec![FeatureInfo { name: "minerals".to_owned(), integer: true }, FeatureInfo { name: "gas".to_owned(), integer: true }]
    }

    #[test]
    fn gini_by_hand() {
        assert_eq!(gini([1.0, 1.0]), 0.5);
        assert_eq!(gini([3.0, 0.0]), 0.0);
        assert!((gini([1.0, 3.0]) - 0.375).abs() < 1e-12);
    }

    #[test]
    fn learns_a_conjunction_of_thresholds() {
        // Positive iff minerals ≥ 150 and gas ≥ 100, on a grid.
        let mut rows = Vec::new();
        let mut labels = Vec::new();
        for minerals in 130..=170 {
            for gas in 80..=120 {
                rows.push(vec![f64::from(minerals), f64::from(gas)]);
                labels.push(minerals >= 150 && gas >= 100);
            }
        }
        let tree = DecisionTree::fit(&rows, &labels, &TreeParams { max_depth: 3, min_samples_leaf: 1, min_impurity_decrease: 0.0 });
        assert!(rows.iter().zip(&labels).all(|(row, &label)| tree.predict(row) == label));
        // Splits between 149 | 150 and 99 | 100 at the shortest numbers, 150 and 100.
        assert_eq!(tree.to_fol(&features()), "(and (>= (minerals) 150) (>= (gas) 100))");
        assert_eq!(tree.used_features(), [0, 1]);
        assert!(tree.describe(&features()).contains("minerals ≥ 150?") || tree.describe(&features()).contains("gas ≥ 100?"));
    }

    #[test]
    fn first_split_by_hand() {
        // x: 1 2 3 4, labels F F T T: the best split is between 2 and 3, at 3.
        let rows: Vec<Vec<f64>> = [1.0, 2.0, 3.0, 4.0].iter().map(|&x| vec![x]).collect();
        let tree = DecisionTree::fit(
            &rows,
            &[false, false, true, true],
            &TreeParams { max_depth: 1, min_samples_leaf: 1, min_impurity_decrease: 0.0 },
        );
        let TreeNode::Split { threshold, .. } = tree.root else { panic!("expected a split") };
        assert_eq!(threshold, 3.0);
        let info = [FeatureInfo { name: "x".to_owned(), integer: false }];
        assert_eq!(tree.to_fol(&info), "(>= (x) 3)");
    }

    #[test]
    fn shortest_thresholds_by_hand() {
        assert_eq!(shortest_between(149.0, 150.0), 150.0);
        assert_eq!(shortest_between(0.12, 0.25), 0.2);
        assert_eq!(shortest_between(0.12, 0.17), 0.13);
        assert_eq!(shortest_between(1.575_77, 1.575_78), 1.575_78);
        assert_eq!(shortest_between(-0.5, -0.25), -0.4);
        assert_eq!(shortest_between(2.0, 2.5), 2.1);
    }

    #[test]
    fn class_weights_keep_rare_positives() {
        // 5 positives among 100: unweighted majority would say "never".
        let rows: Vec<Vec<f64>> = (0..100).map(|x| vec![f64::from(x)]).collect();
        let labels: Vec<bool> = (0..100).map(|x| x >= 95).collect();
        let tree = DecisionTree::fit(&rows, &labels, &TreeParams { max_depth: 2, min_samples_leaf: 1, min_impurity_decrease: 0.0 });
        assert!(tree.predict(&[97.0]));
        assert!(!tree.predict(&[10.0]));
    }

    #[test]
    fn sibling_leaves_that_are_both_positive_merge() {
        // Split on x, both children split on y with a positive ≥ side: x does not matter.
        let leaf = |positive| Box::new(TreeNode::Leaf { positive, gini: 0.0, samples: [1, 1] });
        let on_y = || {
            Box::new(TreeNode::Split {
                feature: 1,
                threshold: 5.0,
                gini: 0.5,
                samples: [1, 1],
                below: leaf(false),
                at_or_above: leaf(true),
            })
        };
        let tree = DecisionTree {
            root: TreeNode::Split { feature: 0, threshold: 3.0, gini: 0.5, samples: [2, 2], below: on_y(), at_or_above: on_y() },
        };
        let info = [FeatureInfo { name: "x".to_owned(), integer: true }, FeatureInfo { name: "y".to_owned(), integer: true }];
        // Paths (x < 3, y ≥ 5) and (x ≥ 3, y ≥ 5) merge into y ≥ 5.
        assert_eq!(tree.to_fol(&info), "(>= (y) 5)");
        assert!(tree.predict(&[0.0, 6.0]) && tree.predict(&[9.0, 6.0]) && !tree.predict(&[9.0, 1.0]));
        let direct = DecisionTree {
            root: TreeNode::Split { feature: 0, threshold: 3.0, gini: 0.5, samples: [2, 2], below: leaf(true), at_or_above: leaf(true) },
        };
        assert_eq!(direct.to_fol(&info), "(and)");
    }

    #[test]
    fn constant_labels_give_always_or_never() {
        let rows = vec![vec![1.0], vec![2.0]];
        let info = [FeatureInfo { name: "x".to_owned(), integer: true }];
        assert_eq!(DecisionTree::fit(&rows, &[true, true], &TreeParams::default()).to_fol(&info), "(and)");
        assert_eq!(DecisionTree::fit(&rows, &[false, false], &TreeParams::default()).to_fol(&info), "(or)");
    }
}
