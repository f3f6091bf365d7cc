#![allow(clippy::unwrap_used)]

use proptest::prelude::*;

use super::*;

fn sim() -> impl Fn(&u8, &u8) -> i32 + Copy {
    simple_similarity(3, -3)
}

#[test]
fn matrix_by_hand() {
    // Classic example: a = TGTTACGG, b = GGTTGACTA, match 3, mismatch −3, gap 2: max H = 13.
    let (a, b) = (b"TGTTACGG", b"GGTTGACTA");
    let matrix = ScoreMatrix::fill(a, b, &sim(), 2);
    assert_eq!(matrix.max(), 13);
    assert_eq!(best_local_score(a, b, &sim(), 2), 13);
    let best = &multi_align(a, b, &sim(), &AlignParams { gap_penalty: 2, min_score: 13 })[0];
    // GTT-AC aligned with GTTGAC.
    assert_eq!(best.score, 13);
    assert_eq!(&a[best.a_range.clone()], b"GTTAC");
    assert_eq!(&b[best.b_range.clone()], b"GTTGAC");
    assert_eq!(best.steps, [AlignStep::Pair, AlignStep::Pair, AlignStep::Pair, AlignStep::GapInA, AlignStep::Pair, AlignStep::Pair]);
}

#[test]
fn first_row_and_column_are_zero_and_cells_follow_eq_5_9() {
    let matrix = ScoreMatrix::fill(b"AB", b"AB", &sim(), 2);
    assert_eq!((matrix.rows(), matrix.cols()), (3, 3));
    assert!((0..3).all(|k| matrix.get(0, k) == 0 && matrix.get(k, 0) == 0));
    // H(1,1) = 3 (A=A); H(1,2) = max(0 − 3, 0 − 2, 3 − 2, 0) = 1; H(2,2) = 3 + 3 = 6.
    assert_eq!((matrix.get(1, 1), matrix.get(1, 2), matrix.get(2, 1), matrix.get(2, 2)), (3, 1, 1, 6));
}

#[test]
fn finds_every_repeat_not_only_the_global_maximum() {
    // b contains the motif of a twice, separated by noise: two local maxima, two alignments.
    let a = b"XYZW";
    let b = b"XYZWqqqqqqXYZW";
    let alignments = multi_align(a, b, &sim(), &AlignParams { gap_penalty: 4, min_score: 6 });
    assert_eq!(alignments.len(), 2, "{alignments:?}");
    assert!(alignments.iter().all(|al| al.score == 12 && al.a_range == (0..4)));
    let mut starts: Vec<usize> = alignments.iter().map(|al| al.b_range.start).collect();
    starts.sort_unstable();
    assert_eq!(starts, [0, 10]);
}

#[test]
fn a_prefix_of_a_better_alignment_is_not_reported_again() {
    // ABCD?EFGH vs ABCDxEFGH: H rises to 12 at D, drops by the mismatch, rises to 21. The cell
    // at D is a local maximum, but its traceback is part of the best alignment: dropped.
    let alignments = multi_align(b"ABCDzEFGH", b"ABCDxEFGH", &sim(), &AlignParams { gap_penalty: 4, min_score: 6 });
    assert_eq!(alignments.len(), 1, "{alignments:?}");
    assert_eq!(alignments[0].score, 21);
    // With the printed Alg 2 (every local maximum traced back, no overlap rule) there would be
    // two alignments; the local maximum at D exists:
    let matrix = ScoreMatrix::fill(b"ABCDzEFGH", b"ABCDxEFGH", &sim(), 4);
    assert!(matrix.local_maxima(6).iter().any(|&(score, i, j)| (score, i, j) == (12, 4, 4)));
}

#[test]
fn plateaus_yield_one_maximum() {
    // Gap penalty 0 makes long plateaus; each plateau must give a single maximum.
    let matrix = ScoreMatrix::fill(b"AAB", b"AB", &simple_similarity(1, -1), 0);
    let maxima = matrix.local_maxima(1);
    let mut positions: Vec<(usize, usize)> = maxima.iter().map(|&(_, i, j)| (i, j)).collect();
    positions.dedup();
    assert_eq!(positions.len(), maxima.len());
    assert_eq!(maxima.iter().filter(|m| m.0 == matrix.max()).count(), 1);
}

#[test]
fn empty_inputs() {
    assert!(multi_align::<u8>(&[], b"abc", &sim(), &AlignParams::default()).is_empty());
    assert!(multi_align_linear::<u8>(b"abc", &[], &sim(), &AlignParams::default()).is_empty());
    assert_eq!(best_local_score::<u8>(&[], &[], &sim(), 1), 0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn linear_memory_variant_equals_the_full_matrix(
        a in proptest::collection::vec(0u8..4, 0..40),
        b in proptest::collection::vec(0u8..4, 0..40),
        gap in 0i32..4,
        min_score in 1i32..8,
    ) {
        let params = AlignParams { gap_penalty: gap, min_score };
        let similarity = simple_similarity(2, -1);
        let full = multi_align(&a, &b, &similarity, &params);
        let linear = multi_align_linear(&a, &b, &similarity, &params);
        prop_assert_eq!(&full, &linear);
        let matrix = ScoreMatrix::fill(&a, &b, &similarity, gap);
        prop_assert_eq!(best_local_score(&a, &b, &similarity, gap), matrix.max());
        // Every alignment's score is recomputed from its path.
        for alignment in &full {
            let mut score = 0;
            let (mut i, mut j) = (alignment.a_range.start, alignment.b_range.start);
            for step in &alignment.steps {
                match step {
                    AlignStep::Pair => { score += similarity(&a[i], &b[j]); i += 1; j += 1; }
                    AlignStep::GapInB => { score -= gap; i += 1; }
                    AlignStep::GapInA => { score -= gap; j += 1; }
                }
            }
            prop_assert_eq!(score, alignment.score);
            prop_assert_eq!((i, j), (alignment.a_range.end, alignment.b_range.end));
        }
    }
}
