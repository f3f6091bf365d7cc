//! Ordering a Dynamic Sequence Node's children (`umbra_engine::order`): exact Held–Karp for 8 to
//! 16 children with its table allocated once (as the executor holds it), the heuristic for 16,
//! and brute force over every permutation for 8 — the baseline, in the same run. It first prints
//! the heuristic's gap to the optimum for 10 to 16 children (20 seeded problems each). Costs are
//! distances between seeded random positions, with every fifth edge infeasible.
#![allow(missing_docs, clippy::unwrap_used, clippy::cast_precision_loss)]

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use umbra_engine::order::{CostMatrix, HeldKarp, MAX_EXACT_CHILDREN, brute_force, heuristic};

/// Positions from a fixed linear congruential stream (deterministic, no RNG crate needed).
fn problem(children: usize) -> CostMatrix {
    problem_seeded(children, 0)
}

fn problem_seeded(children: usize, seed: u64) -> CostMatrix {
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15 ^ (children as u64) ^ seed.wrapping_mul(0x2545_f491_4f6c_dd1d);
    let mut next = || {
        state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        #[allow(clippy::cast_precision_loss)]
        let value = (state >> 11) as f64 / (1_u64 << 53) as f64;
        value
    };
    let points: Vec<(f64, f64)> = (0..=children).map(|_| (next(), next())).collect();
    CostMatrix::from_fn(children, |from, to| {
        let ((ax, ay), (bx, by)) = (points[from], points[to]);
        ((from * 7 + to) % 5 != 0).then(|| (ax - bx).hypot(ay - by))
    })
}

/// The heuristic's cost over the optimum on 20 seeded problems per size (printed once).
fn heuristic_gap() {
    let mut solver = HeldKarp::with_capacity(MAX_EXACT_CHILDREN);
    let mut order = Vec::new();
    for children in 10..=16 {
        let mut gaps: Vec<f64> = (0..20)
            .filter_map(|seed| {
                let matrix = problem_seeded(children, seed);
                let optimum = solver.solve(&matrix, &mut order)?;
                let (found, _) = heuristic(&matrix)?;
                Some(found / optimum - 1.0)
            })
            .collect();
        gaps.sort_by(f64::total_cmp);
        let mean = gaps.iter().sum::<f64>() / gaps.len().max(1) as f64;
        #[allow(clippy::print_stdout)]
        {
            println!(
                "heuristic gap, {children} children: mean {:.2} %, median {:.2} %, max {:.2} %, optimal in {} of {}",
                mean * 100.0,
                gaps.get(gaps.len() / 2).copied().unwrap_or(f64::NAN) * 100.0,
                gaps.last().copied().unwrap_or(f64::NAN) * 100.0,
                gaps.iter().filter(|gap| **gap < 1e-9).count(),
                gaps.len()
            );
        }
    }
}

fn bench_order(c: &mut Criterion) {
    heuristic_gap();
    let mut group = c.benchmark_group("order");
    let mut solver = HeldKarp::with_capacity(MAX_EXACT_CHILDREN);
    let mut order = Vec::with_capacity(MAX_EXACT_CHILDREN);
    for children in [8, 10, 12, 14, 16] {
        let matrix = problem(children);
        assert!(solver.solve(&matrix, &mut order).is_some(), "{children} children: a feasible order exists");
        group.bench_function(BenchmarkId::new("held_karp", children), |b| b.iter(|| black_box(solver.solve(&matrix, &mut order))));
    }
    let matrix = problem(16);
    group.bench_function(BenchmarkId::new("heuristic", 16), |b| b.iter(|| black_box(heuristic(&matrix))));
    let matrix = problem(8);
    group.sample_size(10);
    group.bench_function(BenchmarkId::new("brute_force", 8), |b| b.iter(|| black_box(brute_force(&matrix))));
    group.finish();
}

criterion_group!(benches, bench_order);
criterion_main!(benches);
