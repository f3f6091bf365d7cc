//! Multi-alignment Smith–Waterman (thesis Alg 2) against `bio`'s local aligner on the same
//! sequences: symbolic action sequences of synthetic forging demonstrations, and random
//! sequences over 8 symbols. Before measuring, every case asserts that our best local score
//! equals bio's (linear gap penalty G: bio scores a gap of length k as gap_open + (k − 1)·gap_extend, so
//! gap_open = gap_extend = −G).
//!
//! `cargo bench -p umbra_library --bench alignment`; the throughput ratio is bio's time over
//! ours for the same case, read from criterion's report of one run.

#![allow(missing_docs, clippy::unwrap_used)]

use bio::alignment::pairwise::Aligner;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use umbra_library::align::{AlignParams, best_local_score, multi_align, multi_align_linear, simple_similarity};
use umbra_library::discretize::{HysteresisParams, discretize};
use umbra_library::symbols::symbol_runs;
use umbra_library::synthetic::forging::{ForgingParams, generate_forging_demonstrations};

const MATCH: i32 = 2;
const MISMATCH: i32 = -2;
const GAP: i32 = 2;

fn forging_sequences() -> (Vec<u8>, Vec<u8>) {
    let demos = generate_forging_demonstrations(2, 1, &ForgingParams::default());
    let mut alphabet: Vec<String> = Vec::new();
    let mut sequences = demos.iter().map(|demo| {
        symbol_runs(&discretize(demo, &HysteresisParams::default()), 3)
            .into_iter()
            .map(|run| {
                if !alphabet.contains(&run.symbol) {
                    alphabet.push(run.symbol.clone());
                }
                alphabet.iter().position(|a| *a == run.symbol).unwrap() as u8
            })
            .collect::<Vec<u8>>()
    });
    let a = sequences.next().unwrap();
    let b = sequences.next().unwrap();
    (a, b)
}

fn random_sequence(rng: &mut ChaCha8Rng, length: usize) -> Vec<u8> {
    (0..length).map(|_| rng.random_range(0..8u8)).collect()
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let (fa, fb) = forging_sequences();
    let cases = vec![
        (format!("forging {}x{}", fa.len(), fb.len()), fa, fb),
        ("random 1000x1000".to_owned(), random_sequence(&mut rng, 1000), random_sequence(&mut rng, 1000)),
        ("random 3000x3000".to_owned(), random_sequence(&mut rng, 3000), random_sequence(&mut rng, 3000)),
    ];
    let similarity = simple_similarity::<u8>(MATCH, MISMATCH);
    let params = AlignParams { gap_penalty: GAP, min_score: 8 };
    let mut group = c.benchmark_group("smith_waterman");
    group.sample_size(10);
    for (name, a, b) in &cases {
        let mut aligner = Aligner::new(-GAP, -GAP, |x: u8, y: u8| if x == y { MATCH } else { MISMATCH });
        let theirs = aligner.local(a, b).score;
        let ours = best_local_score(a, b, &similarity, GAP);
        assert_eq!(ours, theirs, "{name}: best local score differs from bio's");
        assert_eq!(multi_align(a, b, &similarity, &params).first().map(|al| al.score), Some(ours), "{name}");
        group.bench_with_input(BenchmarkId::new("bio Aligner::local", name), &(a, b), |bench, (a, b)| {
            bench.iter(|| aligner.local(a, b).score)
        });
        group.bench_with_input(BenchmarkId::new("umbra best_local_score", name), &(a, b), |bench, (a, b)| {
            bench.iter(|| best_local_score(a, b, &similarity, GAP));
        });
        group.bench_with_input(BenchmarkId::new("umbra multi_align (all maxima)", name), &(a, b), |bench, (a, b)| {
            bench.iter(|| multi_align(a, b, &similarity, &params).len());
        });
        group.bench_with_input(BenchmarkId::new("umbra multi_align_linear (all maxima)", name), &(a, b), |bench, (a, b)| {
            bench.iter(|| multi_align_linear(a, b, &similarity, &params).len());
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
