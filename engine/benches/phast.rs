//! The bisimulation checker (`phast::bisim::check`) against the number of phases: an SCT of a
//! chain of n phases (each entered from the one before on `(aᵢ)` and kept on `(not (aᵢ₊₁))`,
//! every phase a different function), checked against its own Alg 12 tree: bisimilar, so every
//! reachable (tree phase, SCT phase) pair is compared under every valuation of its atoms.
#![allow(missing_docs, clippy::unwrap_used)]

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use umbra_engine::INITIAL_PHASE;
use umbra_engine::phast::bisim::check;
use umbra_engine::phast::scan::ScanLibrary;
use umbra_engine::phast::sct::{Edge, Phase, Sct};
use umbra_engine::phast::translate::sct_to_tree;
use umbra_engine::tree::LeafCall;

fn chain(phases: usize) -> Sct {
    let name = |index: usize| if index == 0 { INITIAL_PHASE.to_owned() } else { format!("q{index}") };
    let functions = |index: usize| vec![LeafCall::new("scale", &[&format!("{}", index + 1)])];
    let phases_list = (0..=phases).map(|index| Phase { name: name(index), functions: functions(index) }).collect();
    let mut edges = Vec::new();
    for index in 1..=phases {
        edges.push(Edge { from: name(index - 1), label: format!("(a{index})"), to: name(index) });
        edges.push(Edge { from: name(index), label: format!("(not (a{}))", index + 1), to: name(index) });
    }
    Sct { name: "Chain".to_owned(), phases: phases_list, edges }
}

fn checker(c: &mut Criterion) {
    let mut group = c.benchmark_group("bisim/check");
    let library = ScanLibrary::new();
    for phases in [2, 4, 8, 16, 32, 64] {
        let sct = chain(phases);
        let tree = sct_to_tree(&sct);
        let name = tree.main_tree_name().unwrap().to_owned();
        assert!(check(&tree, &name, &sct, &library).unwrap().is_bisimilar());
        group.bench_with_input(BenchmarkId::new("bisimilar", phases), &phases, |b, _| {
            b.iter(|| black_box(check(&tree, &name, &sct, &library).unwrap().pairs));
        });
    }
    group.finish();
}

criterion_group!(benches, checker);
criterion_main!(benches);
