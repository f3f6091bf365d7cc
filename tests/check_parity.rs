//! One document check for every front end: `umbra check` and the studio report the same
//! diagnostics — byte for byte in the report's JSON — for the same file in the same world (the
//! document's domain and problem, a knowledge base, a simulated cell's behaviours, a BT.CPP
//! import's warnings).

#![allow(clippy::unwrap_used)]

use std::path::Path;

use umbra_studio::StudioApp;
use umbra_studio::actions::Action;
use umbra_tests::{both, shared_testdata, stdout, umbra, workspace};

/// What the document is checked against.
enum World<'a> {
    /// The domain and problem the document names.
    Referenced,
    /// A knowledge base: the studio's default run scenario, given to the CLI as `--problem`.
    DefaultKnowledgeBase,
    /// A simulated cell.
    Cell(&'a str),
}

fn cli_report(path: &str, world: &World<'_>) -> String {
    let mut args = vec!["check", path, "--format", "json"];
    match world {
        World::Referenced => {}
        World::DefaultKnowledgeBase => args.extend(["--problem", "assets/kb/conveyor_missing_green.json"]),
        World::Cell(cell) => args.extend(["--cell", cell]),
    }
    let output = umbra(&args);
    assert!(matches!(output.status.code(), Some(0 | 1)), "{}", both(&output));
    stdout(&output)
}

fn studio_report(path: &str, world: &World<'_>) -> String {
    let ctx = egui::Context::default();
    let mut app = StudioApp::new();
    assert_eq!(app.run.scenario().kb_name, "conveyor_missing_green.json", "the default run world");
    if let World::Cell(cell) = world {
        app.perform(Action::PickCell { name: (*cell).to_owned(), seed: 1 }, &ctx);
    }
    let text = std::fs::read_to_string(path).unwrap();
    app.perform(Action::OpenText { name: path.to_owned(), text }, &ctx);
    assert_eq!(app.editor.file_name.as_deref(), Some(path), "{:?}", app.log);
    app.refresh_diagnostics();
    app.diagnostics.report.to_json() + "\n"
}

fn assert_same(path: &Path, world: &World<'_>) {
    let path = path.canonicalize().unwrap().display().to_string();
    let cli = cli_report(&path, world);
    let studio = studio_report(&path, world);
    assert!(cli.contains("\"diagnostics\""), "{cli}");
    assert_eq!(studio, cli, "{path}: the studio and `umbra check` disagree");
}

#[test]
fn trees_with_a_domain_and_problem() {
    for tree in ["lamp_mistakes.json", "screwing_mistakes.json", "lamp_assembly.json"] {
        assert_same(&workspace().join("assets/trees").join(tree), &World::Referenced);
    }
}

#[test]
fn trees_in_a_simulated_cell() {
    let reference = workspace().join("assets/trees/cells/nut_bolt_naive.json");
    assert_same(&reference, &World::Cell("nut_bolt"));
    // Leaves the cell does not provide, or with the wrong arguments.
    let dir = tempfile::tempdir().unwrap();
    let original = std::fs::read_to_string(workspace().join("assets/trees/pick_and_place_reactive.json")).unwrap();
    let broken = original.replace("\"name\": \"place\"", "\"name\": \"place_gently\"").replacen(
        "\"args\": [\n              \"red\"\n            ]",
        "\"args\": [\"red\", \"fast\"]",
        1,
    );
    assert_ne!(broken, original);
    let file = dir.path().join("unknown_leaves.json");
    std::fs::write(&file, broken).unwrap();
    let report = cli_report(&file.canonicalize().unwrap().display().to_string(), &World::Cell("conveyor"));
    assert!(report.contains("unknown-behaviour"), "{report}");
    assert_same(&file, &World::Cell("conveyor"));
}

#[test]
fn a_bt_cpp_file_with_import_warnings() {
    let Some(dir) = shared_testdata("btcpp/BehaviorTree+BehaviorTree.CPP/examples") else { return };
    let file = dir.join("t09_scripting.cpp.xml");
    let report = cli_report(&file.canonicalize().unwrap().display().to_string(), &World::DefaultKnowledgeBase);
    assert!(report.contains("import-warning"), "{report}");
    assert_same(&file, &World::DefaultKnowledgeBase);
    assert_same(&workspace().join("assets/trees/pick_and_place_reactive.xml"), &World::DefaultKnowledgeBase);
}
