//! Multi-alignment Smith–Waterman (thesis Alg 2) against `bio`'s local aligner on the same
//! sequences: the action sequences of two synthetic macro games, random sequences over 8
//! symbols and — when `UMBRA_BENCH_FORGING_DEMOS` names a directory of trajectory CSVs, e.g.
//! written by `umbra sim forging --demos 2 --out DIR` (this crate does not depend on the cells)
//! — the symbolic action sequences of the first two forging demonstrations in it. Before measuring, every case asserts that our best local score
//! equals bio's (linear gap penalty G: bio scores a gap of length k as gap_open + (k − 1)·gap_extend, so
//! gap_open = gap_extend = −G).
//!
//! `cargo bench -p umbra_library --bench alignment`; the throughput ratio is bio's time over
//! ours for the same case, read from criterion's report of one run.

#![allow(missing_docs, clippy::unwrap_used, clippy::print_stderr)]

use bio::alignment::pairwise::Aligner;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use umbra_library::align::{AlignParams, best_local_score, multi_align, multi_align_linear, simple_similarity};
use umbra_library::demo::parse_demonstration_csv;
use umbra_library::discretize::{HysteresisParams, discretize};
use umbra_library::symbols::symbol_runs;
use umbra_library::synthetic::macro_domain::{MacroParams, generate_macro_games};

const MATCH: i32 = 2;
const MISMATCH: i32 = -2;
const GAP: i32 = 2;

/// Numbers symbols in order of first appearance.
fn encode(sequences: &[Vec<String>]) -> Vec<Vec<u8>> {
    let mut alphabet: Vec<&String> = Vec::new();
    sequences
        .iter()
        .map(|sequence| {
            sequence
                .iter()
                .map(|symbol| {
                    if !alphabet.contains(&symbol) {
                        alphabet.push(symbol);
                    }
                    u8::try_from(alphabet.iter().position(|a| *a == symbol).unwrap()).unwrap()
                })
                .collect()
        })
        .collect()
}

fn macro_sequences() -> (Vec<u8>, Vec<u8>) {
    let games = generate_macro_games(2, 1, &MacroParams::default());
    let actions: Vec<Vec<String>> = games.iter().map(|game| game.actions.iter().flatten().cloned().collect()).collect();
    let mut encoded = encode(&actions).into_iter();
    (encoded.next().unwrap(), encoded.next().unwrap())
}

/// The first two `*.csv` of `UMBRA_BENCH_FORGING_DEMOS`, discretised (Alg 1) into symbol runs.
fn forging_sequences() -> Option<(Vec<u8>, Vec<u8>)> {
    let Ok(directory) = std::env::var("UMBRA_BENCH_FORGING_DEMOS") else {
        eprintln!("UMBRA_BENCH_FORGING_DEMOS is not set: benchmarking without forging sequences");
        return None;
    };
    let mut files: Vec<_> = std::fs::read_dir(&directory)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == "csv"))
        .collect();
    files.sort();
    assert!(files.len() >= 2, "{directory}: needs two demonstration CSVs");
    let symbols: Vec<Vec<String>> = files[..2]
        .iter()
        .map(|path| {
            let demo = parse_demonstration_csv("bench", &std::fs::read_to_string(path).unwrap(), &umbra_engine::Limits::default()).unwrap();
            symbol_runs(&discretize(&demo, &HysteresisParams::default()), 3).into_iter().map(|run| run.symbol).collect()
        })
        .collect();
    let mut encoded = encode(&symbols).into_iter();
    Some((encoded.next().unwrap(), encoded.next().unwrap()))
}

fn random_sequence(rng: &mut ChaCha8Rng, length: usize) -> Vec<u8> {
    (0..length).map(|_| rng.random_range(0..8u8)).collect()
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let (ma, mb) = macro_sequences();
    let mut cases = vec![
        (format!("macro {}x{}", ma.len(), mb.len()), ma, mb),
        ("random 1000x1000".to_owned(), random_sequence(&mut rng, 1000), random_sequence(&mut rng, 1000)),
        ("random 3000x3000".to_owned(), random_sequence(&mut rng, 3000), random_sequence(&mut rng, 3000)),
    ];
    if let Some((fa, fb)) = forging_sequences() {
        cases.insert(0, (format!("forging {}x{}", fa.len(), fb.len()), fa, fb));
    }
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
            bench.iter(|| aligner.local(a, b).score);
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
