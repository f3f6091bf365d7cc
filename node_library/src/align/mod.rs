//! Multi-alignment Smith–Waterman (thesis §5.3.1, eq 5.6–5.9, Alg 2 with the errata's
//! definition of local maxima).
//!
//! The scoring matrix H has a zero first row and column, and
//! H(i,j) = max(H(i−1,j−1) + s(aᵢ,bⱼ), H(i−1,j) − G, H(i,j−1) − G, 0) (eq 5.6–5.9), for a
//! configurable similarity s (positive iff equal, in the thesis) and a linear gap penalty G.
//!
//! **Local maxima** (Alg 2 line 3; the thesis leaves them undefined, so Umbra defines them): a cell
//! (i, j), i, j ≥ 1, with H(i,j) ≥ `min_score` that is ≥ each of its 8 neighbours and strictly
//! greater than the neighbours after it in row-major order ((i,j+1), (i+1,j−1), (i+1,j),
//! (i+1,j+1)), so a plateau yields one maximum, not many. Maxima are visited by descending
//! score (then row, then column); each is traced back (preferring the diagonal, then the
//! vertical, then the horizontal step) to the first cell whose predecessor scores 0. A traceback
//! that shares a cell with an already accepted alignment is dropped, so alignments never
//! overlap — a maximum lying on a better alignment's path (its prefix) yields nothing.
//!
//! Two implementations give identical results: [`multi_align`] keeps the full
//! (n_a+1)·(n_b+1) matrix; [`multi_align_linear`] keeps three rows plus the origin of each
//! cell's best path (O(n_b) memory for the score pass) and re-fills only the box between an
//! alignment's origin and end for its traceback — for long sequences. [`best_local_score`] is
//! the two-row score pass alone.

mod linear;

use std::collections::HashSet;
use std::ops::Range;

use serde::{Deserialize, Serialize};

pub use linear::{best_local_score, multi_align_linear};

/// Gap penalty and the minimum score of a local maximum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlignParams {
    /// G of eq 5.7/5.8 (a positive number is subtracted per gap step).
    pub gap_penalty: i32,
    /// The smallest score a local maximum must have.
    pub min_score: i32,
}

impl Default for AlignParams {
    fn default() -> Self {
        Self { gap_penalty: 2, min_score: 4 }
    }
}

/// The similarity of eq 5.6 for equal / unequal items: `match_score` > 0 > `mismatch_score`.
pub fn simple_similarity<T: PartialEq>(match_score: i32, mismatch_score: i32) -> impl Fn(&T, &T) -> i32 + Copy {
    move |a: &T, b: &T| if a == b { match_score } else { mismatch_score }
}

/// One step of an alignment path.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum AlignStep {
    /// aᵢ aligned with bⱼ (equal or not).
    Pair,
    /// aᵢ against a gap (vertical step, eq 5.7).
    GapInB,
    /// bⱼ against a gap (horizontal step, eq 5.8).
    GapInA,
}

/// A local alignment.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Alignment {
    /// H at the end cell.
    pub score: i32,
    /// The aligned items of `a` (0-based, end exclusive).
    pub a_range: Range<usize>,
    /// The aligned items of `b`.
    pub b_range: Range<usize>,
    /// The path from the first to the last aligned cell.
    pub steps: Vec<AlignStep>,
}

impl Alignment {
    /// Index pairs `(i, j)` (0-based items) of the `Pair` steps.
    pub fn pairs(&self) -> Vec<(usize, usize)> {
        let (mut i, mut j) = (self.a_range.start, self.b_range.start);
        let mut pairs = Vec::new();
        for step in &self.steps {
            match step {
                AlignStep::Pair => {
                    pairs.push((i, j));
                    i += 1;
                    j += 1;
                }
                AlignStep::GapInB => i += 1,
                AlignStep::GapInA => j += 1,
            }
        }
        pairs
    }

    /// The matrix cells (1-based, as in H) the path visits.
    fn cells(&self) -> Vec<(usize, usize)> {
        let (mut i, mut j) = (self.a_range.start, self.b_range.start);
        let mut cells = Vec::with_capacity(self.steps.len());
        for step in &self.steps {
            match step {
                AlignStep::Pair => {
                    i += 1;
                    j += 1;
                }
                AlignStep::GapInB => i += 1,
                AlignStep::GapInA => j += 1,
            }
            cells.push((i, j));
        }
        cells
    }
}

/// The full scoring matrix H (eq 5.9), row-major, (n_a+1) × (n_b+1).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScoreMatrix {
    rows: usize,
    cols: usize,
    cells: Vec<i32>,
}

impl ScoreMatrix {
    /// Fills H for `a` × `b` (Alg 2 line 2).
    pub fn fill<T>(a: &[T], b: &[T], similarity: &impl Fn(&T, &T) -> i32, gap_penalty: i32) -> Self {
        let (rows, cols) = (a.len() + 1, b.len() + 1);
        let mut cells = vec![0i32; rows * cols];
        for i in 1..rows {
            for j in 1..cols {
                let diagonal = cells[(i - 1) * cols + j - 1] + similarity(&a[i - 1], &b[j - 1]);
                let up = cells[(i - 1) * cols + j] - gap_penalty;
                let left = cells[i * cols + j - 1] - gap_penalty;
                cells[i * cols + j] = diagonal.max(up).max(left).max(0);
            }
        }
        Self { rows, cols, cells }
    }

    /// H(i, j) (`i` in 0..=n_a, `j` in 0..=n_b).
    pub fn get(&self, i: usize, j: usize) -> i32 {
        self.cells[i * self.cols + j]
    }

    /// n_a + 1.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// n_b + 1.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The largest entry.
    pub fn max(&self) -> i32 {
        self.cells.iter().copied().max().unwrap_or(0)
    }

    /// The local maxima (module docs), best first: `(score, i, j)`.
    pub fn local_maxima(&self, min_score: i32) -> Vec<(i32, usize, usize)> {
        let mut maxima = Vec::new();
        for i in 1..self.rows {
            for j in 1..self.cols {
                let value = self.get(i, j);
                let below = (i + 1 < self.rows).then_some(i + 1);
                if value >= min_score && is_local_maximum(value, j, self.cols, |r, c| self.get(r, c), i - 1, i, below) {
                    maxima.push((value, i, j, ()));
                }
            }
        }
        sort_maxima(&mut maxima);
        maxima.into_iter().map(|(score, i, j, ())| (score, i, j)).collect()
    }

    /// Traces back from (i, j) (module docs).
    pub fn traceback<T>(&self, a: &[T], b: &[T], similarity: &impl Fn(&T, &T) -> i32, gap_penalty: i32, end: (usize, usize)) -> Alignment {
        traceback_with(|r, c| self.get(r, c), a, b, similarity, gap_penalty, end, (0, 0))
    }
}

/// Sorts maxima by descending score, then position.
pub(crate) fn sort_maxima<X>(maxima: &mut [(i32, usize, usize, X)]) {
    maxima.sort_by(|x, y| y.0.cmp(&x.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
}

/// The local-maximum test of cell (`row`, `j`) given accessors for rows `above`, `row` and
/// `below` (absent at the last row).
pub(crate) fn is_local_maximum(
    value: i32,
    j: usize,
    cols: usize,
    get: impl Fn(usize, usize) -> i32,
    above: usize,
    row: usize,
    below: Option<usize>,
) -> bool {
    let right = j + 1 < cols;
    // Earlier neighbours in row-major order: ≥.
    if get(above, j - 1) > value || get(above, j) > value || (right && get(above, j + 1) > value) || get(row, j - 1) > value {
        return false;
    }
    // Later neighbours: >.
    if right && get(row, j + 1) >= value {
        return false;
    }
    if let Some(below) = below
        && (get(below, j - 1) >= value || get(below, j) >= value || (right && get(below, j + 1) >= value))
    {
        return false;
    }
    true
}

/// Traceback over an accessor `get(i, j)` for local coordinates of a box whose (0, 0) cell is
/// global cell `offset` (the zero boundary of the box).
pub(crate) fn traceback_with<T>(
    get: impl Fn(usize, usize) -> i32,
    a: &[T],
    b: &[T],
    similarity: &impl Fn(&T, &T) -> i32,
    gap_penalty: i32,
    end: (usize, usize),
    offset: (usize, usize),
) -> Alignment {
    let (mut i, mut j) = end;
    let score = get(i, j);
    let mut steps = Vec::new();
    while i > 0 && j > 0 && get(i, j) > 0 {
        let value = get(i, j);
        let (ga, gb) = (offset.0 + i - 1, offset.1 + j - 1);
        if value == get(i - 1, j - 1) + similarity(&a[ga], &b[gb]) {
            steps.push(AlignStep::Pair);
            i -= 1;
            j -= 1;
        } else if value == get(i - 1, j) - gap_penalty {
            steps.push(AlignStep::GapInB);
            i -= 1;
        } else {
            steps.push(AlignStep::GapInA);
            j -= 1;
        }
    }
    steps.reverse();
    Alignment { score, a_range: offset.0 + i..offset.0 + end.0, b_range: offset.1 + j..offset.1 + end.1, steps }
}

/// Keeps alignments whose cells no earlier accepted alignment used.
pub(crate) struct Disjoint {
    used: HashSet<(usize, usize)>,
}

impl Disjoint {
    pub(crate) fn new() -> Self {
        Self { used: HashSet::new() }
    }

    /// `true` if an accepted alignment visits `cell`.
    pub(crate) fn is_used(&self, cell: (usize, usize)) -> bool {
        self.used.contains(&cell)
    }

    /// Accepts `alignment` (recording its cells) unless it overlaps an accepted one.
    pub(crate) fn accept(&mut self, alignment: &Alignment) -> bool {
        let cells = alignment.cells();
        if alignment.steps.is_empty() || cells.iter().any(|cell| self.used.contains(cell)) {
            return false;
        }
        self.used.extend(cells);
        true
    }
}

/// Alg 2 with the full matrix: every non-overlapping alignment ending at a local maximum, best
/// first.
pub fn multi_align<T>(a: &[T], b: &[T], similarity: &impl Fn(&T, &T) -> i32, params: &AlignParams) -> Vec<Alignment> {
    let matrix = ScoreMatrix::fill(a, b, similarity, params.gap_penalty);
    let mut disjoint = Disjoint::new();
    let mut alignments = Vec::new();
    for (_, i, j) in matrix.local_maxima(params.min_score) {
        let alignment = matrix.traceback(a, b, similarity, params.gap_penalty, (i, j));
        if disjoint.accept(&alignment) {
            alignments.push(alignment);
        }
    }
    alignments
}

#[cfg(test)]
mod tests;
