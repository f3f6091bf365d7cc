//! The linear-memory variants of the alignment (module docs of [`super`]).

use super::{AlignParams, Alignment, Disjoint, is_local_maximum, sort_maxima, traceback_with};

/// The best local alignment score max H(i, j), with two rows of memory (O(n_b)).
pub fn best_local_score<T>(a: &[T], b: &[T], similarity: &impl Fn(&T, &T) -> i32, gap_penalty: i32) -> i32 {
    let cols = b.len() + 1;
    let mut previous = vec![0i32; cols];
    let mut current = vec![0i32; cols];
    let mut best = 0;
    for item in a {
        current[0] = 0;
        for j in 1..cols {
            let value =
                (previous[j - 1] + similarity(item, &b[j - 1])).max(previous[j] - gap_penalty).max(current[j - 1] - gap_penalty).max(0);
            current[j] = value;
            best = best.max(value);
        }
        std::mem::swap(&mut previous, &mut current);
    }
    best
}

/// No origin: the cell scores 0.
const NO_ORIGIN: (usize, usize) = (0, 0);

/// Alg 2 with O(n_b) memory for the score pass: three score rows and the origins of the best
/// paths; each alignment is traced in the box between its origin and its end. Same result as
/// [`super::multi_align`].
pub fn multi_align_linear<T>(a: &[T], b: &[T], similarity: &impl Fn(&T, &T) -> i32, params: &AlignParams) -> Vec<Alignment> {
    let cols = b.len() + 1;
    let gap = params.gap_penalty;
    // Row r of H lives in slot r % 3.
    let mut scores = vec![0i32; 3 * cols];
    let mut origins = vec![NO_ORIGIN; 3 * cols];
    let mut candidates: Vec<(i32, usize, usize, (usize, usize))> = Vec::new();
    let evaluate = |row: usize,
                    below: Option<usize>,
                    scores: &[i32],
                    origins: &[(usize, usize)],
                    out: &mut Vec<(i32, usize, usize, (usize, usize))>| {
        let get = |r: usize, c: usize| scores[(r % 3) * cols + c];
        for j in 1..cols {
            let value = get(row, j);
            if value >= params.min_score && is_local_maximum(value, j, cols, get, row - 1, row, below) {
                out.push((value, row, j, origins[(row % 3) * cols + j]));
            }
        }
    };
    for i in 1..=a.len() {
        let (here, above) = ((i % 3) * cols, ((i - 1) % 3) * cols);
        scores[here] = 0;
        origins[here] = NO_ORIGIN;
        for j in 1..cols {
            let diagonal_base = scores[above + j - 1];
            let diagonal = diagonal_base + similarity(&a[i - 1], &b[j - 1]);
            let up = scores[above + j] - gap;
            let left = scores[here + j - 1] - gap;
            let value = diagonal.max(up).max(left).max(0);
            scores[here + j] = value;
            // The origin follows the traceback's preference: diagonal, vertical, horizontal.
            origins[here + j] = if value == 0 {
                NO_ORIGIN
            } else if value == diagonal {
                if diagonal_base == 0 { (i, j) } else { origins[above + j - 1] }
            } else if value == up {
                origins[above + j]
            } else {
                origins[here + j - 1]
            };
        }
        if i >= 2 {
            evaluate(i - 1, Some(i), &scores, &origins, &mut candidates);
        }
    }
    if !a.is_empty() {
        evaluate(a.len(), None, &scores, &origins, &mut candidates);
    }
    sort_maxima(&mut candidates);
    let mut disjoint = Disjoint::new();
    let mut alignments = Vec::new();
    for (_, i, j, (i0, j0)) in candidates {
        // Its path contains its end and origin cells: if either is taken, so is the path.
        if disjoint.is_used((i, j)) || disjoint.is_used((i0, j0)) {
            continue;
        }
        let alignment = box_traceback(a, b, similarity, gap, (i0, j0), (i, j));
        if disjoint.accept(&alignment) {
            alignments.push(alignment);
        }
    }
    alignments
}

/// Re-fills H over items a[i0−1..i] × b[j0−1..j] with a zero boundary and traces back from its
/// last cell. On the best path into (i, j) the box scores equal the full matrix's and no
/// preferred step leaves the path, so the traceback is the same as in the full matrix.
fn box_traceback<T>(
    a: &[T],
    b: &[T],
    similarity: &impl Fn(&T, &T) -> i32,
    gap: i32,
    origin: (usize, usize),
    end: (usize, usize),
) -> Alignment {
    let offset = (origin.0 - 1, origin.1 - 1);
    let (rows, cols) = (end.0 - offset.0 + 1, end.1 - offset.1 + 1);
    let mut cells = vec![0i32; rows * cols];
    for i in 1..rows {
        for j in 1..cols {
            let diagonal = cells[(i - 1) * cols + j - 1] + similarity(&a[offset.0 + i - 1], &b[offset.1 + j - 1]);
            let up = cells[(i - 1) * cols + j] - gap;
            let left = cells[i * cols + j - 1] - gap;
            cells[i * cols + j] = diagonal.max(up).max(left).max(0);
        }
    }
    traceback_with(|r, c| cells[r * cols + c], a, b, similarity, gap, (rows - 1, cols - 1), offset)
}
