//! Tick and load benchmarks on the reference tree:
//! a full 4-ary tree of depth 5 (341 controls, 1024 condition leaves), Sequence at even depths
//! and Fallback at odd depths; "all-success" leaves all succeed, "mixed" leaf i succeeds iff
//! i % 3 ≠ 0. BehaviorTree.CPP 4.10 measured ≈ 17.8 µs per all-success tick and 65 ms to load
//! the depth-7 shape (21,845 nodes) from XML.
//!
//! Run with `cargo bench -p umbra_engine --bench tick`. Each tick group reports time per root
//! tick and, as throughput, visited nodes per second (so ns per visited node = 1e9 / rate).

// A benchmark reports its fixture sizes on the terminal.
#![allow(clippy::unwrap_used, clippy::print_stderr, missing_docs)]

use std::fmt::Write as _;
use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use umbra_engine::Limits;
use umbra_engine::exec::{BehaviorRegistry, Executor};
use umbra_engine::format::btcpp::{NoIncludes, import_xml};
use umbra_engine::format::json::{from_json, to_json};
use umbra_engine::tree::build::{NodeSpec, alternating_full_tree, condition, named_condition};
use umbra_engine::{KnowledgeBase, TreeDocument};

fn leaf_succeeds(mixed: bool, index: usize) -> bool {
    !mixed || !index.is_multiple_of(3)
}

fn reference_document(depth: usize, mixed: bool, leaf: fn(bool) -> NodeSpec) -> TreeDocument {
    let tree = alternating_full_tree(4, depth, &mut |index| leaf(leaf_succeeds(mixed, index))).build();
    TreeDocument::single("Reference", tree)
}

fn named_leaf(succeeds: bool) -> NodeSpec {
    named_condition(if succeeds { "CondS" } else { "CondF" }, &[])
}

fn formula_leaf(succeeds: bool) -> NodeSpec {
    condition(if succeeds { "(ok)" } else { "(not (ok))" })
}

fn registry() -> BehaviorRegistry<()> {
    let mut registry = BehaviorRegistry::new();
    registry.register_condition_fn("CondS", |_| true);
    registry.register_condition_fn("CondF", |_| false);
    registry.register_action_fn("CondS", |_| umbra_engine::Status::Success);
    registry.register_action_fn("CondF", |_| umbra_engine::Status::Failure);
    registry
}

fn bench_ticks(c: &mut Criterion) {
    let registry = registry();
    for (leaf_kind, leaf) in [("named", named_leaf as fn(bool) -> NodeSpec), ("fol", formula_leaf)] {
        for (variant, mixed) in [("all_success", false), ("mixed", true)] {
            let document = reference_document(5, mixed, leaf);
            let mut kb = KnowledgeBase::new();
            kb.assert_atom("ok", &[]);
            let mut executor = Executor::new(&document, &registry, &mut kb).unwrap();
            executor.tick_kb(&mut kb);
            let visited = executor.visited_last_tick();
            eprintln!(
                "reference tree {variant} ({leaf_kind} leaves): {} instances, {visited} nodes visited per tick",
                executor.instance_count()
            );
            let mut group = c.benchmark_group(format!("tick/{leaf_kind}"));
            group.throughput(Throughput::Elements(visited));
            group.bench_function(variant, |b| b.iter(|| black_box(executor.tick_kb(&mut kb))));
            group.finish();
        }
    }
}

/// The depth-7 reference shape as BT.CPP XML with `<CondS/>` / `<CondF/>` leaves.
fn reference_xml(depth: usize) -> String {
    fn grow(out: &mut String, level: usize, depth: usize, next_leaf: &mut usize) {
        let indent = "  ".repeat(level + 2);
        if level == depth {
            let tag = if leaf_succeeds(true, *next_leaf) { "CondS" } else { "CondF" };
            *next_leaf += 1;
            let _ = writeln!(out, "{indent}<{tag}/>");
            return;
        }
        let tag = if level.is_multiple_of(2) { "Sequence" } else { "Fallback" };
        let _ = writeln!(out, "{indent}<{tag}>");
        for _ in 0..4 {
            grow(out, level + 1, depth, next_leaf);
        }
        let _ = writeln!(out, "{indent}</{tag}>");
    }
    let mut out = String::from("<root BTCPP_format=\"4\" main_tree_to_execute=\"Reference\">\n  <BehaviorTree ID=\"Reference\">\n");
    grow(&mut out, 0, depth, &mut 0);
    out.push_str("  </BehaviorTree>\n</root>\n");
    out
}

fn bench_loads(c: &mut Criterion) {
    let xml = reference_xml(7);
    let imported = import_xml(&xml, None, &mut NoIncludes, &Limits::default()).unwrap().document;
    assert_eq!(imported.node_count(), 21_845);
    let json = to_json(&imported);
    eprintln!("depth-7 reference: {} nodes, XML {} bytes, JSON {} bytes", imported.node_count(), xml.len(), json.len());
    let registry = registry();
    let mut group = c.benchmark_group("load_depth7");
    group.sample_size(20);
    group.bench_function("btcpp_xml", |b| b.iter(|| black_box(import_xml(&xml, None, &mut NoIncludes, &Limits::default()).unwrap())));
    group.bench_function("json", |b| b.iter(|| black_box(from_json(&json).unwrap())));
    group.bench_function("btcpp_xml_and_compile", |b| {
        b.iter(|| {
            let document = import_xml(&xml, None, &mut NoIncludes, &Limits::default()).unwrap().document;
            let mut kb = KnowledgeBase::new();
            black_box(Executor::new(&document, &registry, &mut kb).unwrap().instance_count())
        });
    });
    group.finish();
}

criterion_group!(benches, bench_ticks, bench_loads);
criterion_main!(benches);
