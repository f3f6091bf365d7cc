//! The pick-and-place trees of thesis Fig 2.4 and Fig 2.5 (in `assets/`, as JSON and BT.CPP
//! XML) ticked against a scripted conveyor knowledge base.

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use umbra_engine::Limits;
use umbra_engine::exec::script::Script;
use umbra_engine::exec::{BehaviorRegistry, Executor};
use umbra_engine::format::btcpp::{NoIncludes, import_xml};
use umbra_engine::format::json::{from_json, to_json};
use umbra_engine::kb::KnowledgeBaseFile;
use umbra_engine::{KnowledgeBase, TreeDocument};

fn asset(path: &str) -> String {
    let full: PathBuf = [env!("CARGO_MANIFEST_DIR"), "..", "assets", path].iter().collect();
    std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("{}: {e}", full.display()))
}

fn tree(name: &str) -> (TreeDocument, TreeDocument) {
    let json_text = asset(&format!("trees/{name}.json"));
    let json = from_json(&json_text).unwrap();
    assert_eq!(to_json(&json), json_text, "assets/trees/{name}.json is in canonical form");
    let xml = import_xml(&asset(&format!("trees/{name}.xml")), None, &mut NoIncludes, &Limits::default()).unwrap();
    assert!(xml.warnings.is_empty(), "{:?}", xml.warnings.iter().map(ToString::to_string).collect::<Vec<_>>());
    (json, xml.document)
}

fn kb(name: &str) -> KnowledgeBase {
    let file: KnowledgeBaseFile = serde_json::from_str(&asset(&format!("kb/{name}.json"))).unwrap();
    KnowledgeBase::from_file(&file).unwrap()
}

/// Root statuses of `ticks` ticks, as letters, and the final KB.
fn run(document: &TreeDocument, kb_name: &str, ticks: u64) -> (String, KnowledgeBase) {
    let script = Script::from_json(&asset("scripts/conveyor.json")).unwrap();
    let mut registry = BehaviorRegistry::new();
    script.install(&mut registry);
    let mut kb = kb(kb_name);
    let mut executor = Executor::new(document, &registry, &mut kb).unwrap();
    let statuses = (1..=ticks)
        .map(|tick| {
            script.apply_events(tick, &mut kb).unwrap();
            executor.tick_kb(&mut kb).letter()
        })
        .collect();
    (statuses, kb)
}

fn placed(kb: &KnowledgeBase) -> Vec<&'static str> {
    ["red", "green", "blue"].into_iter().filter(|cube| kb.holds("placed", &[cube])).collect()
}

#[test]
fn json_and_xml_assets_are_the_same_trees() {
    for name in ["pick_and_place_simple", "pick_and_place_reactive"] {
        let (json, xml) = tree(name);
        assert_eq!(json, xml, "{name}: JSON and XML differ");
    }
}

#[test]
fn simple_tree_places_all_cubes_when_every_cube_is_there() {
    for document in <[TreeDocument; 2]>::from(tree("pick_and_place_simple")) {
        // pick and place each take one RUNNING tick; the 7th tick completes the sequence; the
        // 8th restarts it and pick(red) fails: no red cube is left.
        let (statuses, kb) = run(&document, "conveyor_all_cubes", 8);
        assert_eq!(statuses, "RRRRRRSF");
        assert_eq!(placed(&kb), ["red", "green", "blue"]);
    }
}

#[test]
fn simple_tree_fails_on_the_missing_cube_and_never_places_blue() {
    for document in <[TreeDocument; 2]>::from(tree("pick_and_place_simple")) {
        let (statuses, kb) = run(&document, "conveyor_missing_green", 16);
        // pick(green) fails at tick 3; from then on the restarted sequence fails at pick(red) —
        // even after the green cube arrives at tick 12.
        assert_eq!(statuses, "RRFFFFFFFFFFFFFF");
        assert_eq!(placed(&kb), ["red"]);
        assert!(kb.holds("has", &["blue"]), "blue is still on the belt");
    }
}

#[test]
fn reactive_tree_skips_the_missing_cube_and_handles_it_when_it_arrives() {
    for document in <[TreeDocument; 2]>::from(tree("pick_and_place_reactive")) {
        let (statuses, kb) = run(&document, "conveyor_missing_green", 16);
        // Red (ticks 1–3), green skipped by the inverted has(green), blue (3–5); nothing to do
        // (6–11); the late green cube (12–14); nothing to do again.
        assert_eq!(statuses, "RRRRSSSSSSSRRSSS");
        assert_eq!(placed(&kb), ["red", "green", "blue"]);
        assert!(kb.holds("free", &[]));
    }
}
