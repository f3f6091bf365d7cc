//! The document check in slices ([`SlicedAnalysis`], what the studio runs in the browser a few
//! milliseconds per frame) gives exactly the report of the check in one go, for the example
//! trees with and without their PDDL domains and for large generated trees; it really pauses
//! (at least one step per [`UNITS_PER_STEP`] nodes); and the cache it hands back serves the next
//! check after an edit.

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;
use std::rc::Rc;
use std::sync::Arc;

use umbra_engine::analysis::{
    AnalysisCache, CheckWorld, Code, Report, SlicedAnalysis, Step, UNITS_PER_STEP, analyze_unless, analyze_with_cache,
};
use umbra_engine::format::json::from_json;
use umbra_engine::pddl::{parse_domain, parse_problem};
use umbra_engine::tree::Position;
use umbra_engine::tree::build::{NodeSpec, action, condition, fallback, inverter, parallel, sequence};
use umbra_engine::{Limits, NodeKind, TreeDocument};

fn asset(path: &str) -> String {
    let full: PathBuf = [env!("CARGO_MANIFEST_DIR"), "..", "assets", path].iter().collect();
    std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("{}: {e}", full.display()))
}

/// The sliced check to its end: the report, the cache and the number of steps.
fn sliced(world: &Rc<CheckWorld>, document: &TreeDocument, cache: AnalysisCache) -> (Report, AnalysisCache, u64) {
    let mut analysis = SlicedAnalysis::new(Rc::clone(world), Rc::new(document.clone()), Vec::new(), cache);
    loop {
        match analysis.step() {
            Step::Running(next) => analysis = next,
            Step::Done { report, cache, steps } => return (report, cache, steps),
        }
    }
}

fn in_one_go(world: &CheckWorld, document: &TreeDocument) -> Report {
    analyze_with_cache(&world.input(document, &[]), &mut AnalysisCache::new())
}

fn worlds() -> Vec<(&'static str, Rc<CheckWorld>)> {
    let lamp = Arc::new(parse_domain(&asset("domains/lamp.pddl")).unwrap());
    let lamp_problem = parse_problem(&asset("domains/lamp_problem.pddl")).unwrap();
    let screwing = Arc::new(parse_domain(&asset("domains/screwing.pddl")).unwrap());
    let screwing_problem = parse_problem(&asset("domains/screwing_problem.pddl")).unwrap();
    vec![
        ("no domain", Rc::new(CheckWorld::new(Limits::default()))),
        ("lamp", Rc::new(CheckWorld::new(Limits::default()).with_problem(lamp, &lamp_problem).unwrap())),
        ("screwing", Rc::new(CheckWorld::new(Limits::default()).with_problem(screwing, &screwing_problem).unwrap())),
    ]
}

#[test]
fn the_example_trees_get_the_same_report_in_slices() {
    let trees =
        ["lamp_assembly", "lamp_mistakes", "pick_and_place_reactive", "pick_and_place_simple", "cells/lamp", "cells/screwing_parallel"];
    let mut findings = 0;
    for (world_name, world) in worlds() {
        for tree in trees {
            let document = from_json(&asset(&format!("trees/{tree}.json"))).unwrap();
            let expected = in_one_go(&world, &document);
            let (report, _, steps) = sliced(&world, &document, AnalysisCache::new());
            assert_eq!(report, expected, "{tree} in {world_name}");
            assert!(steps >= 3, "{tree} in {world_name}: {steps} steps");
            findings += report.diagnostics.len();
        }
    }
    assert!(findings > 10, "the examples give findings to compare: {findings}");
}

#[test]
fn a_check_asked_to_stop_stops_between_steps_and_one_never_asked_gives_the_full_report() {
    let (_, world) = worlds().pop().unwrap();
    let document = from_json(&asset("trees/screwing_mistakes.json")).unwrap();
    let input = world.input(&document, &[]);
    assert_eq!(analyze_unless(&input, || false), Some(in_one_go(&world, &document)));
    let mut asked = 0;
    let stopped = analyze_unless(&input, || {
        asked += 1;
        asked > 2
    });
    assert_eq!((stopped, asked), (None, 3), "stopped at the third question, before the check finished");
}

/// A station: a guard, a fallback between waiting and working, actions with models; `broken`
/// stations hold a guard that contradicts the one before it.
fn station(index: usize, broken: bool) -> NodeSpec {
    let part = format!("part{index}");
    let ready = format!("(ready station{index})");
    let guard = if broken { format!("(not {ready})") } else { format!("(has {part})") };
    sequence([
        condition(&ready),
        fallback([
            sequence([inverter(condition(&guard)), action("wait", &[&part])]),
            sequence([action("pick", &[&part]), action("inspect", &[&part]), action("place", &[&part])]),
        ]),
    ])
}

/// About `stations` × 11 nodes in nested groups of 8, with a parallel group and some broken
/// stations.
fn generated(stations: usize) -> TreeDocument {
    let mut level: Vec<NodeSpec> = (0..stations).map(|index| station(index, index % 97 == 5)).collect();
    let mut depth = 0;
    while level.len() > 8 {
        let mut groups = Vec::new();
        let mut rest = level.into_iter().peekable();
        while rest.peek().is_some() {
            let members: Vec<NodeSpec> = rest.by_ref().take(8).collect();
            groups.push(if depth == 0 && groups.len() == 3 { parallel(2, members) } else { sequence(members) });
        }
        level = groups;
        depth += 1;
    }
    TreeDocument::single("Site", sequence(level).build())
}

#[test]
fn a_large_tree_is_checked_in_many_short_steps_with_the_same_report() {
    let world = Rc::new(CheckWorld::new(Limits::default()));
    let document = generated(400);
    let nodes = document.trees["Site"].len() as u64;
    let expected = in_one_go(&world, &document);
    assert!(expected.diagnostics.iter().any(|d| d.code == Code::UnsatisfiableGuard), "{:?}", expected.diagnostics);
    let (report, _, steps) = sliced(&world, &document, AnalysisCache::new());
    assert_eq!(report, expected);
    // Every node is visited by the walk at least once, and a step does at most UNITS_PER_STEP.
    assert!(steps >= nodes / u64::from(UNITS_PER_STEP), "{steps} steps for {nodes} nodes");
}

#[test]
fn the_cache_a_sliced_check_returns_serves_the_check_after_an_edit() {
    let world = Rc::new(CheckWorld::new(Limits::default()));
    let mut document = generated(120);
    let (_, cache, _) = sliced(&world, &document, AnalysisCache::new());
    let tree = document.trees.get_mut("Site").unwrap();
    let root = tree.root().unwrap();
    let formula = "(and (ready station3) (not (ready station3)))".to_owned();
    tree.insert_kind(Position::append(root), NodeKind::Condition { formula }).unwrap();
    let (report, _, _) = sliced(&world, &document, cache);
    assert_eq!(report, in_one_go(&world, &document));
    assert!(report.diagnostics.iter().any(|d| d.code == Code::UnsatisfiableGuard && d.message.contains("station3")));
}
