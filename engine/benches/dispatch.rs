//! Matching the dispatcher's activation rules (thesis eq 6.8) against one KB update: the
//! incremental matcher (`RuleMatcher`, an atom → literal index over the KB's change log) against
//! re-evaluating every armed rule (`NaiveMatcher`, the baseline), in the same run, with 10, 100
//! and 1,000 armed rules of three literals over 3 × rules atoms (each like a `place-screws`
//! effect). Each iteration flips one atom and updates; no rule fires, so they stay armed.
#![allow(missing_docs, clippy::unwrap_used)]

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use umbra_engine::KnowledgeBase;
use umbra_engine::dispatch::rules::{NaiveMatcher, RuleLiteral, RuleMatcher};

fn setup(rules: usize) -> (KnowledgeBase, Vec<Vec<RuleLiteral>>) {
    let mut kb = KnowledgeBase::new();
    let predicate = kb.intern("in-place");
    let sets = (0..rules)
        .map(|rule| {
            (0..3)
                .map(|k| {
                    let screw = kb.intern(&format!("s{}", rule * 3 + k));
                    RuleLiteral { key: vec![predicate, screw].into(), positive: true, text: String::new() }
                })
                .collect()
        })
        .collect();
    (kb, sets)
}

fn matching(c: &mut Criterion) {
    let mut group = c.benchmark_group("rules/update");
    for rules in [10, 100, 1_000] {
        let (mut kb, sets) = setup(rules);
        let mut incremental = RuleMatcher::new();
        let mut naive = NaiveMatcher::new();
        for literals in &sets {
            let (a, b) = (incremental.add_rule(literals.clone()), naive.add_rule(literals.clone()));
            incremental.arm(a, &kb);
            naive.arm(b);
        }
        // The flipped atom is the first literal of rule `step % rules`: one of three, never all.
        let mut step = 0_usize;
        group.bench_with_input(BenchmarkId::new("incremental", rules), &rules, |b, &rules| {
            b.iter(|| {
                step += 1;
                let screw = format!("s{}", (step % rules) * 3);
                kb.set_atom("in-place", &[&screw], (step / rules).is_multiple_of(2));
                black_box(incremental.update(&kb).len())
            });
        });
        group.bench_with_input(BenchmarkId::new("naive", rules), &rules, |b, &rules| {
            b.iter(|| {
                step += 1;
                let screw = format!("s{}", (step % rules) * 3);
                kb.set_atom("in-place", &[&screw], (step / rules).is_multiple_of(2));
                black_box(naive.update(&kb).len())
            });
        });
    }
    group.finish();
}

criterion_group!(benches, matching);
criterion_main!(benches);
