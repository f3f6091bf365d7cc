//! # Umbra fuzz targets
//!
//! One function per input format Umbra reads from strangers, each checking the format's
//! properties on whatever bytes it is given: the reader never panics, and what it accepts
//! survives the round trip through the format's writer (import → export → import is the
//! identity, parse ∘ print = id). The same functions run three ways:
//!
//! - coverage-guided, under libFuzzer (`fuzz/libfuzzer`, `scripts/fuzz.sh`);
//! - as ordinary tests replaying every committed corpus file and every crash found
//!   (`fuzz/tests/replay.rs`), with the shared test data and `assets/` as seeds;
//! - on a named regression input (`fuzz/tests/regressions.rs`).
//!
//! Inputs are bounded as Umbra bounds them (the default [`Limits`]), with tighter grounding and
//! analysis budgets so one input stays fast.

// Every target panics when a property fails: that is what the fuzzer looks for.
#![allow(clippy::missing_panics_doc)]

mod seeds;

pub use seeds::{corpus_inputs, seed_inputs};
use umbra_engine::analysis::{AnalysisInput, analyze};
use umbra_engine::exec::script::Script;
use umbra_engine::exec::{BehaviorRegistry, Executor};
use umbra_engine::format::btcpp::{NoIncludes, export_xml, import_xml};
use umbra_engine::format::json::{from_json_with_limits, to_json};
use umbra_engine::kb::KnowledgeBase;
use umbra_engine::logic::parse_formula;
use umbra_engine::pddl::{self, GroundTask};
use umbra_engine::{Limits, TreeDocument};
use umbra_library::demo::{AnyDemonstration, parse_any, write_demonstration_csv, write_state_action_csv};
use umbra_library::library::LibraryFile;

/// A fuzz target: checks its properties on one input (panics on a violation).
pub type Target = fn(&[u8]);

/// Every target by name (the names of `fuzz/libfuzzer/fuzz_targets/*.rs` and of the corpus
/// directories `fuzz/corpus/NAME/`).
pub const TARGETS: [(&str, Target); 9] = [
    ("btcpp_xml", btcpp_xml),
    ("tree_json", tree_json),
    ("fol_formula", fol_formula),
    ("pddl_domain", pddl_domain),
    ("pddl_problem", pddl_problem),
    ("pddl_plan", pddl_plan),
    ("kb_file", kb_file),
    ("demo_csv", demo_csv),
    ("library_json", library_json),
];

/// The limits the targets read with: the defaults, with small grounding, SAT and loop budgets so
/// the analysis and the ticks of one input stay within milliseconds.
pub fn limits() -> Limits {
    Limits {
        max_ground_atoms: 2_000,
        max_sat_clauses: 20_000,
        max_ground_actions: 2_000,
        max_ground_candidates: 200_000,
        max_ground_formula_nodes: 2_000,
        max_subtree_instances: 20_000,
        max_repeats_per_tick: 1_000,
        ..Limits::default()
    }
}

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// BehaviorTree.CPP XML: import never panics; an imported document exports, imports back
/// equal, and exports byte-identically again; it also compiles, ticks and is analysed without
/// panicking.
pub fn btcpp_xml(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let limits = limits();
    let Ok(imported) = import_xml(text, Some("fuzz.xml"), &mut NoIncludes, &limits) else { return };
    let exported = export_xml(&imported.document, &limits).unwrap_or_else(|error| panic!("an imported document does not export: {error}"));
    let again = import_xml(&exported, Some("fuzz.xml"), &mut NoIncludes, &limits)
        .unwrap_or_else(|error| panic!("the export does not import: {error}\n{exported}"));
    assert_eq!(again.document, imported.document, "import → export → import changed the document:\n{exported}");
    let second = export_xml(&again.document, &limits).unwrap_or_else(|error| panic!("{error}"));
    assert_eq!(second, exported, "the second export differs from the first");
    exercise(&imported.document, &limits);
}

/// Umbra's tree JSON: reading never panics; a document read writes and reads back equal, the
/// writer is a fixed point, and it compiles, ticks and is analysed without panicking.
pub fn tree_json(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let limits = limits();
    let Ok(document) = from_json_with_limits(text, &limits) else { return };
    let written = to_json(&document);
    let again =
        from_json_with_limits(&written, &limits).unwrap_or_else(|error| panic!("the written JSON does not read: {error}\n{written}"));
    assert_eq!(again, document, "read → write → read changed the document");
    assert_eq!(to_json(&again), written, "the writer is not a fixed point");
    exercise(&document, &limits);
}

/// Compiles the main tree with permissive behaviours, ticks it a few times, and analyses the
/// document: none of it may panic, whatever the tree.
fn exercise(document: &TreeDocument, limits: &Limits) {
    let mut registry = BehaviorRegistry::new();
    Script::default().install(&mut registry);
    let mut kb = KnowledgeBase::new();
    if let Ok(mut executor) = Executor::with_limits(document, &registry, &mut kb, limits) {
        for _ in 0..4 {
            executor.tick_kb(&mut kb);
        }
    }
    let mut input = AnalysisInput::new(document);
    input.limits = *limits;
    let _ = analyze(&input);
}

/// FOL formulas: parsing never panics, and printing a parsed formula parses back to an equal
/// one (parse ∘ print = id).
pub fn fol_formula(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let Ok(formula) = parse_formula(text) else { return };
    let printed = formula.to_string();
    let again = parse_formula(&printed).unwrap_or_else(|error| panic!("the printed formula does not parse: {error}\n{printed}"));
    assert_eq!(again, formula, "parse ∘ print changed the formula: {printed}");
    assert_eq!(again.to_string(), printed, "printing is not a fixed point");
}

/// PDDL domains: parsing never panics, and printing a parsed domain parses back equal.
pub fn pddl_domain(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let Ok(domain) = pddl::parse_domain(text) else { return };
    let printed = domain.to_string();
    let again = pddl::parse_domain(&printed).unwrap_or_else(|error| panic!("the printed domain does not parse: {error}\n{printed}"));
    assert_eq!(again, domain, "parse ∘ print changed the domain:\n{printed}");
}

/// The domain the problem and plan targets check against (thesis Table 6.1).
const LAMP_DOMAIN: &str = include_str!("../../assets/domains/lamp.pddl");
/// The problem the plan target validates against.
const LAMP_PROBLEM: &str = include_str!("../../assets/domains/lamp_problem.pddl");

/// PDDL problems: parsing never panics, printing round-trips, and checking and grounding one
/// against the lamp domain (within the limits) never panics.
pub fn pddl_problem(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let Ok(problem) = pddl::parse_problem(text) else { return };
    let printed = problem.to_string();
    let again = pddl::parse_problem(&printed).unwrap_or_else(|error| panic!("the printed problem does not parse: {error}\n{printed}"));
    assert_eq!(again, problem, "parse ∘ print changed the problem:\n{printed}");
    if let Ok(domain) = pddl::parse_domain(LAMP_DOMAIN) {
        let _ = GroundTask::with_limits(&domain, &problem, &limits());
    }
}

/// Plans in VAL's format: parsing never panics, and validating one against the lamp problem
/// never panics.
pub fn pddl_plan(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let Ok(plan) = pddl::parse_plan(text) else { return };
    if let (Ok(domain), Ok(problem)) = (pddl::parse_domain(LAMP_DOMAIN), pddl::parse_problem(LAMP_PROBLEM)) {
        let _ = pddl::validate_plan(&domain, &problem, &plan);
    }
}

/// Knowledge-base files: reading never panics, and a KB read writes to a file that reads back
/// to the same file form.
pub fn kb_file(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let limits = limits();
    let Ok(kb) = KnowledgeBase::from_json(text, &limits) else { return };
    let file = kb.to_file();
    let written = serde_json::to_string(&file).unwrap_or_else(|error| panic!("{error}"));
    let again =
        KnowledgeBase::from_json(&written, &limits).unwrap_or_else(|error| panic!("the written KB does not read: {error}\n{written}"));
    assert_eq!(again.to_file(), file, "read → write → read changed the knowledge base");
}

/// Demonstration CSV, both formats: reading never panics, and a demonstration read writes and
/// reads back to the same text.
pub fn demo_csv(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let limits = limits();
    let Ok(demo) = parse_any("fuzz", text, &limits) else { return };
    let written = match &demo {
        AnyDemonstration::Trajectory(trajectory) => write_demonstration_csv(trajectory),
        AnyDemonstration::StateAction(trace) => write_state_action_csv(trace),
    };
    let again = parse_any("fuzz", &written, &limits).unwrap_or_else(|error| panic!("the written CSV does not read: {error}\n{written}"));
    let rewritten = match &again {
        AnyDemonstration::Trajectory(trajectory) => write_demonstration_csv(trajectory),
        AnyDemonstration::StateAction(trace) => write_state_action_csv(trace),
    };
    assert_eq!(rewritten, written, "read → write → read → write is not stable");
}

/// Node-library files: reading never panics, and a library read writes and reads back equal.
pub fn library_json(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let limits = limits();
    let Ok(library) = LibraryFile::from_json(text, &limits) else { return };
    let written = library.to_json();
    let again = LibraryFile::from_json(&written, &limits).unwrap_or_else(|error| panic!("the written library does not read: {error}"));
    assert_eq!(again, library, "read → write → read changed the library");
}
