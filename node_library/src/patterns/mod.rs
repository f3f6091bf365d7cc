//! Common action patterns (thesis §5.3.1): tandem-repeat tokens, pairwise multi-alignment,
//! occurrence counting, sub-pattern references and MSTs.
//!
//! 1. Each demonstration's action sequence is compressed into **tokens**: a run of ≥ 2
//!    repetitions of a unit of ≤ `max_unit_len` actions becomes one repeat token (Fig 5.10's
//!    `(a5, a5, a5)` → Repeat), everything else stays a single action. Two tokens are equal for
//!    alignment if they have the same unit and are both repeats or both single — so a pass of
//!    40 strokes aligns with a pass of 35.
//! 2. Every pair of demonstrations is aligned with [`crate::align::multi_align`] (Alg 2); the
//!    tokens on matching `Pair` steps of each alignment form a candidate pattern, and so does
//!    every window of it of `min_items..=max_items` tokens (short frequent patterns are
//!    sub-windows of long alignments).
//! 3. Each candidate's **occurrences** are counted in all demonstrations (non-overlapping,
//!    leftmost first); **pair support** is the number of demonstration pairs whose alignments
//!    contained it. Reliability is the occurrence count (thesis: more frequent patterns are less
//!    likely to contain noise).
//! 4. Candidates with fewer than `min_occurrences` are dropped, and so are non-closed ones (a
//!    pattern inside a longer candidate with the same occurrence count adds nothing). The rest
//!    are ranked by coverage (occurrences × tokens), then occurrences, and the best
//!    `max_patterns` are kept.
//! 5. [`mst`] turns them into Maximally Specific Trees with sub-pattern references.

pub mod mst;

use std::collections::{BTreeMap, BTreeSet, HashMap};

use serde::{Deserialize, Serialize};

use crate::align::{AlignParams, AlignStep, multi_align, simple_similarity};

/// Pattern-mining parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PatternParams {
    /// Gap penalty and minimum local-maximum score of the alignment.
    pub align: AlignParams,
    /// s(a, b) for equal tokens.
    pub match_score: i32,
    /// s(a, b) for different tokens.
    pub mismatch_score: i32,
    /// Longest unit of a repeat token.
    pub max_unit_len: usize,
    /// Fewest tokens in a pattern (a single repeat token is also a pattern).
    pub min_items: usize,
    /// Most tokens in a pattern window.
    pub max_items: usize,
    /// Fewest occurrences in all demonstrations.
    pub min_occurrences: usize,
    /// Patterns kept.
    pub max_patterns: usize,
}

impl Default for PatternParams {
    fn default() -> Self {
        Self {
            align: AlignParams { gap_penalty: 2, min_score: 4 },
            match_score: 2,
            mismatch_score: -2,
            max_unit_len: 3,
            min_items: 2,
            max_items: 8,
            min_occurrences: 3,
            max_patterns: 24,
        }
    }
}

/// One token of a demonstration: `unit` repeated `times` times.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Token {
    /// The repeated actions (ids into the action alphabet).
    pub unit: Vec<u32>,
    /// Repetitions (1 for a single action).
    pub times: u32,
    /// Index of the token's first action in the action sequence.
    pub first_action: usize,
}

impl Token {
    /// The alignment key: unit and whether it repeats.
    pub fn item(&self) -> PatternItem {
        PatternItem { unit: self.unit.clone(), repeated: self.times > 1 }
    }
}

/// An element of a pattern: an action (unit of one, not repeated), or a repeated unit.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct PatternItem {
    /// The actions.
    pub unit: Vec<u32>,
    /// `true` for a repeat token (Repeat decorator in the MST).
    pub repeated: bool,
}

/// Where a pattern occurs.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Occurrence {
    /// Demonstration index.
    pub demo: usize,
    /// First token.
    pub token: usize,
    /// Repetitions of each item at this occurrence.
    pub times: Vec<u32>,
}

/// A mined pattern.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Pattern {
    /// Its tokens.
    pub items: Vec<PatternItem>,
    /// Non-overlapping occurrences in all demonstrations.
    pub occurrences: Vec<Occurrence>,
    /// Demonstration pairs whose alignments contained it.
    pub pair_support: usize,
}

impl Pattern {
    /// Number of distinct demonstrations it occurs in.
    pub fn demonstrations(&self) -> usize {
        self.occurrences.iter().map(|o| o.demo).collect::<BTreeSet<_>>().len()
    }

    /// The median repetitions of item `index` over the occurrences (1 for single actions).
    pub fn median_times(&self, index: usize) -> u32 {
        let mut times: Vec<u32> = self.occurrences.iter().filter_map(|o| o.times.get(index).copied()).collect();
        times.sort_unstable();
        times.get(times.len() / 2).copied().unwrap_or(1)
    }
}

/// Compresses an action sequence into tokens (module docs, step 1). Greedy from the left: at
/// each position the unit length (≤ `max_unit_len`) whose repetition covers the most actions
/// wins, shorter units on ties; a unit that does not repeat gives a single-action token.
pub fn tokenize(actions: &[u32], max_unit_len: usize) -> Vec<Token> {
    let mut tokens = Vec::new();
    let mut position = 0;
    while position < actions.len() {
        let mut best = (1usize, 1u32);
        for unit_len in 1..=max_unit_len.max(1) {
            if position + 2 * unit_len > actions.len() {
                break;
            }
            let unit = &actions[position..position + unit_len];
            let mut times = 1u32;
            while position + (times as usize + 1) * unit_len <= actions.len()
                && &actions[position + times as usize * unit_len..position + (times as usize + 1) * unit_len] == unit
            {
                times += 1;
            }
            if times >= 2 && unit_len * times as usize > best.0 * best.1 as usize {
                best = (unit_len, times);
            }
        }
        let (unit_len, times) = best;
        tokens.push(Token { unit: actions[position..position + unit_len].to_vec(), times, first_action: position });
        position += unit_len * times as usize;
    }
    tokens
}

fn is_pattern(items: &[PatternItem], min_items: usize) -> bool {
    items.len() >= min_items.max(1) || (items.len() == 1 && items[0].repeated)
}

/// Mines patterns from the token sequences of several demonstrations (module docs).
pub fn mine_patterns(demos: &[Vec<Token>], params: &PatternParams) -> Vec<Pattern> {
    let keys: Vec<Vec<PatternItem>> = demos.iter().map(|tokens| tokens.iter().map(Token::item).collect()).collect();
    let similarity = simple_similarity::<PatternItem>(params.match_score, params.mismatch_score);
    let mut support: BTreeMap<Vec<PatternItem>, usize> = BTreeMap::new();
    for i in 0..keys.len() {
        for j in i + 1..keys.len() {
            let mut in_pair: BTreeSet<Vec<PatternItem>> = BTreeSet::new();
            for alignment in multi_align(&keys[i], &keys[j], &similarity, &params.align) {
                let matched: Vec<PatternItem> =
                    alignment.pairs().into_iter().filter(|&(a, b)| keys[i][a] == keys[j][b]).map(|(a, _)| keys[i][a].clone()).collect();
                debug_assert!(alignment.steps.iter().filter(|s| **s == AlignStep::Pair).count() >= matched.len());
                for start in 0..matched.len() {
                    for end in start + 1..=(start + params.max_items).min(matched.len()) {
                        if is_pattern(&matched[start..end], params.min_items) {
                            in_pair.insert(matched[start..end].to_vec());
                        }
                    }
                }
            }
            for pattern in in_pair {
                *support.entry(pattern).or_default() += 1;
            }
        }
    }
    let counts = count_occurrences(&keys, support.keys().map(Vec::len).max().unwrap_or(0));
    let mut candidates: Vec<(Vec<PatternItem>, usize, usize)> = support
        .into_iter()
        .filter_map(|(items, pairs)| {
            let occurrences = counts.get(&items).copied().unwrap_or(0);
            (occurrences >= params.min_occurrences).then_some((items, occurrences, pairs))
        })
        .collect();
    // Closed patterns only: drop p' if a longer candidate containing it occurs as often.
    let by_items: HashMap<&[PatternItem], usize> = candidates.iter().map(|(items, occ, _)| (items.as_slice(), *occ)).collect();
    let not_closed: BTreeSet<Vec<PatternItem>> = candidates
        .iter()
        .flat_map(|(items, occurrences, _)| {
            let mut inner = Vec::new();
            for start in 0..items.len() {
                for end in start + 1..=items.len() {
                    if end - start < items.len() && by_items.get(&items[start..end]) == Some(occurrences) {
                        inner.push(items[start..end].to_vec());
                    }
                }
            }
            inner
        })
        .collect();
    candidates.retain(|(items, _, _)| !not_closed.contains(items));
    candidates.sort_by(|a, b| (b.1 * b.0.len()).cmp(&(a.1 * a.0.len())).then(b.1.cmp(&a.1)).then(a.0.cmp(&b.0)));
    candidates.truncate(params.max_patterns);
    candidates
        .into_iter()
        .map(|(items, _, pair_support)| {
            let occurrences = find_occurrences(&items, &keys, demos);
            Pattern { items, occurrences, pair_support }
        })
        .collect()
}

/// Non-overlapping occurrence counts of every window of up to `max_len` tokens.
fn count_occurrences(keys: &[Vec<PatternItem>], max_len: usize) -> HashMap<Vec<PatternItem>, usize> {
    let mut counts: HashMap<Vec<PatternItem>, (usize, usize, usize)> = HashMap::new();
    for (demo, items) in keys.iter().enumerate() {
        for start in 0..items.len() {
            for len in 1..=max_len.min(items.len() - start) {
                let entry = counts.entry(items[start..start + len].to_vec()).or_insert((0, usize::MAX, 0));
                // (count, demo of the last counted occurrence, its end).
                if entry.1 != demo || start >= entry.2 {
                    *entry = (entry.0 + 1, demo, start + len);
                }
            }
        }
    }
    counts.into_iter().map(|(key, (count, _, _))| (key, count)).collect()
}

fn find_occurrences(items: &[PatternItem], keys: &[Vec<PatternItem>], demos: &[Vec<Token>]) -> Vec<Occurrence> {
    let mut occurrences = Vec::new();
    for (demo, sequence) in keys.iter().enumerate() {
        let mut start = 0;
        while start + items.len() <= sequence.len() {
            if sequence[start..start + items.len()] == *items {
                let times = demos[demo][start..start + items.len()].iter().map(|t| t.times).collect();
                occurrences.push(Occurrence { demo, token: start, times });
                start += items.len();
            } else {
                start += 1;
            }
        }
    }
    occurrences
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn tokenize_finds_tandem_repeats() {
        // a b a b a b c c c d → (ab)×3, c×3, d.
        let tokens = tokenize(&[0, 1, 0, 1, 0, 1, 2, 2, 2, 3], 3);
        let summary: Vec<(Vec<u32>, u32, usize)> = tokens.iter().map(|t| (t.unit.clone(), t.times, t.first_action)).collect();
        assert_eq!(summary, [(vec![0, 1], 3, 0), (vec![2], 3, 6), (vec![3], 1, 9)]);
        // a a a a: unit (a) ×4, not (a a) ×2.
        assert_eq!(tokenize(&[5, 5, 5, 5], 3)[0].unit, [5]);
    }

    #[test]
    fn mines_the_shared_pattern_with_its_occurrences() {
        // Three demonstrations share (x y z) with repeat-agnostic (w)×n before it.
        let demos: Vec<Vec<Token>> = [vec![9, 7, 7, 7, 1, 2, 3, 8], vec![6, 7, 7, 1, 2, 3, 6, 6, 1, 2, 3], vec![7, 7, 7, 7, 7, 1, 2, 3, 4]]
            .iter()
            .map(|actions| tokenize(actions, 2))
            .collect();
        let params = PatternParams { min_occurrences: 2, ..PatternParams::default() };
        let patterns = mine_patterns(&demos, &params);
        let best = patterns.iter().find(|p| p.items.len() == 4).unwrap();
        let repeat7 = PatternItem { unit: vec![7], repeated: true };
        let single = |a| PatternItem { unit: vec![a], repeated: false };
        assert_eq!(best.items, [repeat7, single(1), single(2), single(3)]);
        assert_eq!(best.occurrences.len(), 3);
        assert_eq!(best.pair_support, 3);
        assert_eq!(best.median_times(0), 3);
        // (1 2 3) occurs 4 times (twice in the second demo), more than the longer pattern: kept.
        let short = patterns.iter().find(|p| p.items == [single(1), single(2), single(3)]).unwrap();
        assert_eq!(short.occurrences.len(), 4);
        assert_eq!(short.demonstrations(), 3);
        // (1 2) occurs exactly as often as (1 2 3): not closed, dropped.
        assert!(!patterns.iter().any(|p| p.items == [single(1), single(2)]));
    }

    #[test]
    fn occurrences_do_not_overlap() {
        let keys = vec![tokenize(&[1, 2, 1, 2, 1], 1).iter().map(Token::item).collect::<Vec<_>>()];
        let counts = count_occurrences(&keys, 3);
        let single = |a| PatternItem { unit: vec![a], repeated: false };
        assert_eq!(counts[&vec![single(1), single(2), single(1)]], 1);
        assert_eq!(counts[&vec![single(1), single(2)]], 2);
    }
}
