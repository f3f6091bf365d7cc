//! Every fuzz target replayed as an ordinary test on its seeds (`assets/`, the shared test data)
//! and its committed corpus and crash regressions: a property that once failed under the
//! fuzzer fails here too, in CI, without the fuzzer.

#![allow(clippy::unwrap_used)]

#[path = "../../tests/support/shared_testdata.rs"]
mod shared;

use umbra_fuzz::{TARGETS, corpus_inputs, seed_inputs};

fn replay(name: &str) {
    let target = TARGETS.iter().find(|(target, _)| *target == name).map(|(_, target)| *target).unwrap();
    let shared = shared::shared_testdata("");
    let inputs: Vec<_> = seed_inputs(name, shared.as_deref()).into_iter().chain(corpus_inputs(name)).collect();
    assert!(!inputs.is_empty(), "target {name} has no inputs to replay");
    for (source, bytes) in &inputs {
        let outcome = std::panic::catch_unwind(|| target(bytes));
        assert!(outcome.is_ok(), "fuzz target {name} fails on {source}");
    }
}

#[test]
fn btcpp_xml() {
    replay("btcpp_xml");
}

#[test]
fn tree_json() {
    replay("tree_json");
}

#[test]
fn fol_formula() {
    replay("fol_formula");
}

#[test]
fn pddl_domain() {
    replay("pddl_domain");
}

#[test]
fn pddl_problem() {
    replay("pddl_problem");
}

#[test]
fn pddl_plan() {
    replay("pddl_plan");
}

#[test]
fn kb_file() {
    replay("kb_file");
}

#[test]
fn demo_csv() {
    replay("demo_csv");
}

#[test]
fn library_json() {
    replay("library_json");
}

/// The replay above covers every target the libFuzzer build has.
#[test]
fn every_libfuzzer_binary_is_a_target() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("libfuzzer/fuzz_targets");
    let mut binaries: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|entry| entry.unwrap().path().file_stem().unwrap().to_string_lossy().into_owned()).collect();
    binaries.sort();
    let mut targets: Vec<String> = TARGETS.iter().map(|(name, _)| (*name).to_owned()).collect();
    targets.sort();
    assert_eq!(binaries, targets);
}
