//! Every cell runs its reference tree to completion, and runs are deterministic: the same
//! seed gives the same tick-trace digest and metrics, another seed a different run.
#![allow(clippy::unwrap_used)]
// Metrics that are counts are integral f64 values: exact comparison is meant.
#![allow(clippy::float_cmp)]

use umbra_cells::{NoObserver, Outcome, RunOptions, SimulationReport, cell_entries, find_cell};

fn run(name: &str, seed: u64) -> SimulationReport {
    let entry = find_cell(name).unwrap();
    let mut simulation = entry.build(None, None, RunOptions { seed, ..RunOptions::default() }).unwrap();
    simulation.run(&mut NoObserver).unwrap()
}

#[test]
fn the_cell_list_has_the_seven_cells() {
    let names: Vec<&str> = cell_entries().iter().map(|entry| entry.info().name).collect();
    assert_eq!(names, ["conveyor", "nut_bolt", "lamp", "screwing", "pouring", "forging", "drawer"]);
    assert!(find_cell("welding").unwrap_err().to_string().contains("the cells are: conveyor, nut_bolt"));
}

#[test]
fn every_reference_tree_runs_to_completion() {
    for entry in cell_entries() {
        let name = entry.info().name;
        let report = run(name, 1);
        assert_eq!(report.outcome, Outcome::TaskComplete, "{name}: {report:#?}");
        assert!(report.ticks > 10, "{name}");
        assert!(report.trace_events >= report.ticks, "{name}");
    }
}

#[test]
fn same_seed_same_trace_other_seed_other_trace() {
    for entry in cell_entries() {
        let name = entry.info().name;
        let (a, b, c) = (run(name, 7), run(name, 7), run(name, 8));
        assert_eq!(a.trace_digest, b.trace_digest, "{name}");
        assert_eq!(a.metrics, b.metrics, "{name}");
        assert_eq!(a.ticks, b.ticks, "{name}");
        assert_ne!(a.trace_digest, c.trace_digest, "{name}: seeds 7 and 8 gave the same trace");
    }
}

#[test]
fn default_configurations_round_trip_and_typos_are_errors() {
    for entry in cell_entries() {
        let text = entry.default_config_json();
        assert!(
            entry.build(Some(&text), None, RunOptions { max_ticks: Some(5), ..RunOptions::default() }).is_ok(),
            "{}",
            entry.info().name
        );
    }
    let error = find_cell("conveyor").unwrap().build(Some("{\"cube_cont\": 3}"), None, RunOptions::default()).err().unwrap();
    let message = error.to_string();
    assert!(message.contains("cube_cont") && message.contains("line 1"), "{message}");
}

#[test]
fn a_tree_with_unknown_behaviours_is_reported_not_run() {
    let tree = umbra_engine::tree::build::sequence([umbra_engine::tree::build::action("weld", &["seam"])]).build();
    let document = umbra_engine::TreeDocument::single("T", tree);
    let error = find_cell("conveyor").unwrap().build(None, Some(document), RunOptions::default()).err().unwrap();
    assert!(error.to_string().contains("no behaviour is registered for action `weld`"), "{error}");
}

#[test]
fn shipped_example_configurations_run_to_completion() {
    for (cell, text) in [
        ("nut_bolt", include_str!("../../assets/cells/nut_bolt_random_slips.json")),
        ("conveyor", include_str!("../../assets/cells/conveyor_rush_hour.json")),
        ("screwing", include_str!("../../assets/cells/screwing_slow_human.json")),
    ] {
        let mut simulation = find_cell(cell).unwrap().build(Some(text), None, RunOptions::default()).unwrap();
        let report = simulation.run(&mut NoObserver).unwrap();
        assert_eq!(report.outcome, Outcome::TaskComplete, "{cell}: {report:#?}");
        assert!(!report.warnings.is_empty() || cell == "screwing", "{cell}: the faults/misses show up as warnings");
    }
}

/// The reference run of every cell with seed 1, pinned: a change to a cell's physics, its
/// behaviours or the executor that alters any tick shows up here. When such a change is meant,
/// update the table with the values this test prints.
const GOLDEN_RUNS: [(&str, u64, u64); 7] = [
    ("conveyor", 2031, 0x6a01_1d80_66ac_edd3),
    ("nut_bolt", 3971, 0x800a_31d6_0aaa_9e4b),
    ("lamp", 1487, 0xeb44_8cb5_e4a9_3882),
    ("screwing", 652, 0xe65f_7c44_1eb7_1480),
    ("pouring", 442, 0xa473_9b75_62e4_21e7),
    ("forging", 29996, 0x0f62_f951_b179_30ad),
    ("drawer", 320, 0x0977_f192_4533_bcf0),
];

#[test]
fn reference_runs_match_their_golden_digests() {
    let actual: Vec<(&str, u64, u64)> = cell_entries()
        .iter()
        .map(|entry| {
            let report = run(entry.info().name, 1);
            (entry.info().name, report.ticks, report.trace_digest)
        })
        .collect();
    let table: Vec<String> = actual.iter().map(|(name, ticks, digest)| format!("    (\"{name}\", {ticks}, {digest:#018x}),")).collect();
    assert_eq!(actual, GOLDEN_RUNS, "the reference runs changed; if that is meant, pin:\n{}", table.join("\n"));
}

/// The analysis checks a tree against a cell's catalogue without building the cell: a leaf the
/// cell does not provide is information (a run there refuses it) and one with the wrong
/// arguments an error, both naming the cell.
#[test]
fn the_analysis_reports_leaves_the_cell_does_not_provide() {
    use umbra_engine::analysis::{AnalysisInput, Code, analyze};
    use umbra_engine::tree::build::{action, sequence};
    let document = umbra_engine::TreeDocument::single("T", sequence([action("weld", &["seam"]), action("pick", &["red", "fast"])]).build());
    let catalogue = find_cell("conveyor").unwrap().behaviours();
    let mut input = AnalysisInput::new(&document);
    input.behaviours = Some(&catalogue);
    let report = analyze(&input);
    let messages: Vec<(Code, &str)> = report.diagnostics.iter().map(|d| (d.code, d.message.as_str())).collect();
    assert!(
        messages.contains(&(
            Code::UnknownBehaviour,
            "`weld` is not an action of the conveyor cell; it has pick(colour), place() (a run there refuses the tree)"
        )),
        "{messages:?}"
    );
    assert!(
        messages.contains(&(Code::BehaviourArity, "`pick` is given 2 argument(s), but it takes 1 argument(s): pick(colour)")),
        "{messages:?}"
    );
}
