//! Interaction tests through AccessKit queries, as a user would work: add a node from the
//! palette, undo, redo, reorder (keyboard and drag and drop), type a condition with a syntax
//! error and see the diagnostic, save and load (JSON and BT.CPP XML) through the file dialog,
//! step the run against scripted leaves and against a simulated cell.

#![allow(clippy::unwrap_used)]

mod common;

use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable as _;
use umbra_engine::analysis::Code;
use umbra_engine::{NodeId, NodeKind};
use umbra_studio::StudioApp;

fn root_children(app: &StudioApp) -> Vec<String> {
    let tree = app.editor.current_tree();
    tree.children(tree.root().unwrap()).iter().map(|&id| tree.get(id).unwrap().display_name()).collect()
}

fn node_named(app: &StudioApp, name: &str) -> NodeId {
    let tree = app.editor.current_tree();
    tree.iter().find(|(_, node)| node.display_name() == name).map(|(id, _)| id).unwrap()
}

#[test]
fn add_from_palette_then_undo_and_redo() {
    let mut harness = common::harness(StudioApp::new());
    let before = harness.state().editor.current_tree().len();
    harness.get_by_label("handle red (Fallback)").click();
    harness.run_ok();
    let red = node_named(harness.state(), "handle red");
    assert_eq!(harness.state().editor.primary(), Some(red));
    harness.get_by_label("Inverter").click();
    harness.run_ok();
    let app = harness.state();
    assert_eq!(app.editor.current_tree().len(), before + 1);
    let added = app.editor.primary().unwrap();
    assert_eq!(app.editor.current_tree().parent(added), Some(red), "added under the selected fallback");
    assert!(matches!(app.editor.current_tree().get(added).unwrap().kind, NodeKind::Inverter));
    // The new node is on the canvas.
    assert!(harness.query_all_by_label("Inverter node").count() >= 4);

    harness.get_by_label("↶ Undo").click();
    harness.run_ok();
    assert_eq!(harness.state().editor.current_tree().len(), before);
    harness.get_by_label("↷ Redo").click();
    harness.run_ok();
    assert_eq!(harness.state().editor.current_tree().len(), before + 1);
    // Keyboard undo as well.
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run_ok();
    assert_eq!(harness.state().editor.current_tree().len(), before);
    assert!(!harness.state().editor.is_dirty(), "undone back to the loaded state");
}

#[test]
fn reorder_with_the_keyboard_and_by_dragging() {
    let mut harness = common::harness(StudioApp::new());
    assert_eq!(root_children(harness.state()), ["handle red", "handle green", "handle blue"]);
    harness.get_by_label("handle green (Fallback)").click();
    harness.run_ok();
    harness.key_press_modifiers(Modifiers::ALT, Key::ArrowLeft);
    harness.run_ok();
    assert_eq!(root_children(harness.state()), ["handle green", "handle red", "handle blue"]);

    // Drag "handle blue" onto the left edge of "handle green": it goes first.
    let from = harness.get_by_label("handle blue (Fallback)").rect().center();
    let target = harness.get_by_label("handle green (Fallback)").rect();
    let to = egui::pos2(target.left() + target.width() * 0.1, target.center().y);
    harness.hover_at(from);
    harness.run_ok();
    harness.drag_at(from);
    harness.run_ok();
    for step in 1..=8 {
        harness.hover_at(from + (to - from) * (step as f32 / 8.0));
        harness.run_ok();
    }
    harness.drop_at(to);
    harness.run_ok();
    assert_eq!(root_children(harness.state()), ["handle blue", "handle green", "handle red"]);
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run_ok();
    assert_eq!(root_children(harness.state()), ["handle green", "handle red", "handle blue"]);
}

#[test]
fn a_condition_with_a_syntax_error_shows_a_diagnostic() {
    let mut harness = common::harness(StudioApp::new());
    common::settle(&mut harness);
    assert!(harness.state().diagnostics.all().is_empty(), "{:?}", harness.state().diagnostics.all());
    harness.get_by_label("has(red) (Condition)").click();
    harness.run_ok();
    common::text_field(&harness, "(has red)").focus();
    harness.run_ok();
    harness.key_press(Key::End);
    common::text_field(&harness, "(has red)").type_text(" (and");
    common::settle(&mut harness);
    let app = harness.state();
    let condition = node_named(app, "has(red)");
    let diagnostic = app.diagnostics.all().iter().find(|d| d.node.as_ref().map(|n| n.node) == Some(condition)).unwrap();
    assert_eq!(diagnostic.code, Code::ConditionSyntax);
    assert!(diagnostic.message.starts_with("condition \"(has red) (and\": "), "{}", diagnostic.message);
    assert!(diagnostic.location.is_some(), "the diagnostic has a line:col");
    assert!(harness.query_all_by_label_contains("condition \"(has red) (and\"").next().is_some(), "listed in the diagnostics panel");
    // Fixing it clears the diagnostic.
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    common::settle(&mut harness);
    assert!(harness.state().diagnostics.all().is_empty());
}

/// Replaces the text of the file dialog's "File name" field.
fn type_file_name(harness: &mut egui_kittest::Harness<'static, StudioApp>, text: &str) {
    harness.get_by_label("File name").focus();
    harness.run_ok();
    harness.key_press_modifiers(Modifiers::COMMAND, Key::A);
    harness.get_by_label("File name").type_text(text);
    harness.run_ok();
}

#[test]
fn save_and_load_round_trip_through_the_file_dialog() {
    let scratch = tempfile::tempdir().unwrap();
    let directory = scratch.path();
    let json = directory.join("cell.json").display().to_string();
    let xml = directory.join("cell.xml").display().to_string();
    let mut harness = common::harness(StudioApp::new());
    harness.get_by_label("handle blue (Fallback)").click();
    harness.run_ok();
    harness.key_press(Key::Delete);
    harness.run_ok();
    let edited = umbra_engine::format::json::to_json(harness.state().editor.document());
    assert!(harness.state().editor.is_dirty());

    harness.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::S);
    harness.run_ok();
    assert_eq!(harness.get_by_label("File name").value().as_deref(), Some("pick_and_place_reactive.json"));
    type_file_name(&mut harness, &json);
    harness.get_by_label("Save").click();
    harness.run_ok();
    assert!(!harness.state().editor.is_dirty());
    assert_eq!(std::fs::read_to_string(&json).unwrap(), edited);

    harness.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::E);
    harness.run_ok();
    assert_eq!(harness.get_by_label("File name").value().as_deref(), Some("cell.xml"), "named after the saved file");
    type_file_name(&mut harness, &xml);
    harness.get_by_label("Save").click();
    harness.run_ok();

    for (path, format) in [(&json, "json"), (&xml, "xml")] {
        harness.key_press_modifiers(Modifiers::COMMAND, Key::N);
        harness.run_ok();
        assert_eq!(harness.state().editor.current_tree().len(), 0, "new document");
        harness.key_press_modifiers(Modifiers::COMMAND, Key::O);
        harness.run_ok();
        type_file_name(&mut harness, path);
        harness.get_by_label("Open").click();
        harness.run_ok();
        let app = harness.state();
        assert_eq!(root_children(app), ["handle red", "handle green"], "{format}");
        assert_eq!(app.editor.document().node_count(), 13, "{format}");
    }
}

#[test]
fn stepping_the_run_shows_statuses_and_the_kb() {
    let mut harness = common::harness(StudioApp::new());
    harness.get_by_label("⏭ Step").click();
    harness.run_ok();
    let app = harness.state();
    assert_eq!(app.run.history().len(), 1);
    let statuses = app.run.shown_statuses(app.editor.current_tree_name());
    assert_eq!(statuses.get(&node_named(app, "pick(red)")).map(|s| s.status), Some(umbra_engine::Status::Running));
    for _ in 0..20 {
        harness.key_press(Key::F10);
        harness.run_ok();
    }
    let app = harness.state();
    assert!(app.run.kb().holds("placed", &["red"]));
    assert_eq!(app.run.history().len(), 21);
    assert!(harness.query_all_by_label_contains("tick 21").next().is_some(), "the toolbar shows the tick");
    // Collapsing and expanding is a view change: the run keeps its history.
    harness.get_by_label("handle blue (Fallback)").click();
    harness.run_ok();
    harness.key_press(Key::Space);
    harness.run_ok();
    assert!(harness.state().editor.is_collapsed(node_named(harness.state(), "handle blue")));
    assert_eq!(harness.state().run.history().len(), 21, "collapsing does not reset the run");
    harness.key_press(Key::Space);
    harness.run_ok();
    // Editing invalidates the run.
    harness.key_press(Key::Delete);
    harness.run_ok();
    assert!(!harness.state().run.has_history());
}

#[test]
fn running_the_tree_in_a_simulated_cell() {
    let mut harness = common::harness(StudioApp::new());
    // Pick the conveyor cell in the Run panel and open its reference tree.
    harness.get_by_label("▶ Run & knowledge base").click();
    harness.run_ok();
    harness
        .get_by(|node| {
            node.role() == egui::Role::ComboBox && node.value().as_deref() == Some("conveyor_missing_green.json + conveyor.json")
        })
        .click();
    harness.run_ok();
    harness.get_by_label_contains("conveyor — ").click();
    common::settle(&mut harness);
    assert_eq!(harness.state().run.cell().map(umbra_studio::run::cell::CellRun::name), Some("conveyor"));
    harness.get_by_label("📂 Reference tree").click();
    common::settle(&mut harness);
    assert_eq!(harness.state().editor.file_name.as_deref(), Some("conveyor.json"));
    let errors = harness.state().diagnostics.counts().0;
    assert_eq!(errors, 0, "the reference tree fits the cell: {:?}", harness.state().diagnostics.all());

    // Step it: statuses appear on the canvas, the KB is the cell's, the world reports metrics.
    for _ in 0..60 {
        harness.key_press(Key::F10);
        harness.run_ok();
    }
    let app = harness.state();
    assert_eq!(app.run.history().len(), 60);
    assert!(!app.run.shown_statuses(app.editor.current_tree_name()).is_empty());
    assert!(harness.query_all_by_label_contains("cubes_placed = ").next().is_some(), "the cell's metrics are shown");
    // The same seed gives the same run: replaying from a reset reproduces the KB at tick 60.
    let kb_at_60 = app.run.history()[59].kb.clone();
    harness.get_by_label("⟲ Reset").click();
    harness.run_ok();
    for _ in 0..60 {
        harness.key_press(Key::F10);
        harness.run_ok();
    }
    assert_eq!(harness.state().run.history()[59].kb, kb_at_60);

    // A leaf the cell does not know is reported before running.
    harness.get_by_label("Action").click();
    common::settle(&mut harness);
    assert!(
        harness.state().diagnostics.all().iter().any(|d| d.code == Code::UnknownBehaviour && d.message.contains("the conveyor cell")),
        "the cell's behaviours check the tree: {:?}",
        harness.state().diagnostics.all()
    );
}

/// A minimal learned library: one pattern that references a sub-pattern tree, one action.
const LIBRARY: &str = r#"{
  "format": "umbra-library",
  "format_version": 1,
  "provenance": { "tool": "umbra_library", "tool_version": "0.1.0", "sources": [], "parameters": {} },
  "domains": [ { "name": "cell", "features": [], "step_secs": 1.0 } ],
  "actions": [
    { "name": "fasten", "domain": "cell",
      "model": { "precondition": "(and)", "strips": { "pre": ["(aligned)"], "add": ["(fastened)"], "del": [] }, "numeric_effects": [] },
      "reliability": { "occurrences": 12, "demonstrations": 5, "pair_support": 9, "precondition_samples": [12, 30], "effect_samples": 12 } }
  ],
  "entries": [
    { "name": "cell_p01", "title": "align → fasten", "domain": "cell", "kind": "pattern",
      "tree": { "format": "umbra-tree", "format_version": 1, "main_tree": "cell_p01", "trees": {
        "cell_p01": { "root": 0, "nodes": [
          { "id": 0, "kind": { "type": "sequence", "mode": "memory" }, "children": [1, 2] },
          { "id": 1, "kind": { "type": "sub_tree", "tree": "cell_p02" } },
          { "id": 2, "kind": { "type": "action", "name": "fasten" } } ] },
        "cell_p02": { "root": 0, "nodes": [ { "id": 0, "kind": { "type": "action", "name": "align" } } ] } } },
      "model": { "precondition": "(and)", "strips": { "pre": [], "add": ["(fastened)"], "del": [] }, "numeric_effects": [] },
      "reliability": { "occurrences": 7, "demonstrations": 4, "pair_support": 5, "precondition_samples": [7, 20], "effect_samples": 7 },
      "sources": [] }
  ]
}"#;

#[test]
fn a_learned_library_fills_the_palette_and_inserts_with_its_sub_patterns() {
    let mut app = StudioApp::new();
    app.open_text("cell.library.json", LIBRARY);
    assert!(app.log.last().unwrap().text.contains("Loaded the node library"), "{:?}", app.log.last());
    let mut harness = common::harness(app);
    harness.get_by_label("handle red (Fallback)").click();
    harness.run_ok();
    harness.get_by_label("🔍").focus();
    harness.run_ok();
    harness.get_by_label("🔍").type_text("fasten");
    harness.run_ok();
    harness.get_by_label("align → fasten").click();
    harness.run_ok();
    let document = harness.state().editor.document();
    assert!(document.trees.contains_key("cell_p02"), "the referenced sub-pattern came along");
    assert_eq!(document.trees.len(), 2, "the pattern is inserted, its sub-pattern added as a tree");
    common::settle(&mut harness);
    assert!(harness.state().diagnostics.all().iter().all(|d| !d.message.contains("cell_p02")), "{:?}", harness.state().diagnostics.all());
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run_ok();
    assert_eq!(harness.state().editor.document().trees.len(), 1, "one undo step removes both");
}

const DOMAIN: &str = "; a conveyor cell
(define (domain cell)
  (:requirements :strips :typing)
  (:types cube)
  (:predicates (free) (has ?c - cube) (holding ?c - cube))
  (:action pick
    :parameters (?c - cube)
    :precondition (and (free) (has ?c))
    :effect (and (holding ?c) (not (free)) (not (has ?c)))))
";

#[test]
fn a_pddl_domain_fills_the_palette_and_binds_the_analysis() {
    let mut app = StudioApp::new();
    app.open_text("cell.pddl", DOMAIN);
    assert_eq!(app.domain_name(), Some("cell.pddl"), "{:?}", app.log.last());
    let mut harness = common::harness(app);
    common::settle(&mut harness);
    assert!(harness.state().diagnostics.all().is_empty(), "pick binds to the domain: {:?}", harness.state().diagnostics.all());
    // An action the domain does not know (and that has no model of its own) is reported.
    harness.get_by_label("handle red (Fallback)").click();
    harness.run_ok();
    harness.get_by_label("Action").click();
    common::settle(&mut harness);
    let unknown: Vec<_> = harness.state().diagnostics.all().iter().filter(|d| d.code == Code::UnknownAction).collect();
    assert_eq!(unknown.len(), 1, "{:?}", harness.state().diagnostics.all());
    assert!(unknown[0].message.contains("do_task"), "{}", unknown[0].message);
    harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    harness.run_ok();
    harness.get_by_label("handle red (Fallback)").click();
    harness.run_ok();
    harness.get_by_label("🔍").focus();
    harness.run_ok();
    harness.get_by_label("🔍").type_text("pick(?c");
    harness.run_ok();
    harness.get_by_label("pick(?c)").click();
    harness.run_ok();
    let app = harness.state();
    let added = app.editor.current_tree().get(app.editor.primary().unwrap()).unwrap();
    assert_eq!(added.kind.call().unwrap().args, ["?c"]);
    assert_eq!(added.model.as_ref().unwrap().add.iter().map(ToString::to_string).collect::<Vec<_>>(), ["(holding ?c)"]);
    // A domain that does not parse is reported with its line and column.
    let mut app = StudioApp::new();
    app.open_text("broken.pddl", "(define (domain broken)\n  (:action))");
    assert!(app.log.last().unwrap().text.contains("broken.pddl:2:"), "{:?}", app.log.last());
}
