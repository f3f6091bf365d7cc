//! Snapshot PNGs of the studio's main states, rendered offscreen with wgpu (lavapipe in CI):
//! empty, example tree loaded (dark and light theme), diagnostics shown, running with statuses
//! (scripted leaves, the simulated conveyor cell, and the lamp cell's Dynamic Sequence Node with
//! its live order), palette search, and a 10,000-node tree. Regenerate with
//! `UPDATE_SNAPSHOTS=1 cargo test -p umbra_studio --test snapshots`, then look at every PNG.

#![allow(clippy::unwrap_used)]

mod common;

use egui::Key;
use egui_kittest::kittest::Queryable as _;
use umbra_engine::analysis::Code;
use umbra_studio::StudioApp;
use umbra_studio::actions::Action;
use umbra_studio::examples::generated_document;

#[test]
fn empty_document() {
    let mut harness = common::harness(StudioApp::empty());
    common::settle(&mut harness);
    let app = harness.state();
    assert!(app.editor.current_tree().is_empty() && app.diagnostics.all().is_empty());
    assert_eq!(app.canvas.layout().nodes.len(), 0);
    common::snapshot(&mut harness, "empty");
}

#[test]
fn example_tree_dark_theme() {
    let mut harness = common::harness(StudioApp::new());
    harness.get_by_label("pick(red) (Action)").click();
    common::settle(&mut harness);
    harness.remove_cursor();
    common::settle(&mut harness);
    let app = harness.state();
    assert!(app.view.dark_mode);
    assert_eq!(app.canvas.layout().nodes.len(), 19, "the whole Fig 2.5 tree is laid out");
    let selected = app.editor.primary().and_then(|id| app.editor.current_tree().get(id)).and_then(|node| node.label.clone());
    assert_eq!(selected.as_deref(), Some("pick(red)"));
    common::snapshot(&mut harness, "example_tree_dark");
}

#[test]
fn example_tree_light_theme() {
    let mut app = StudioApp::new();
    app.view.dark_mode = false;
    let mut harness = common::harness(app);
    harness.get_by_label("handle green (Fallback)").click();
    common::settle(&mut harness);
    harness.remove_cursor();
    common::settle(&mut harness);
    assert!(!harness.state().view.dark_mode);
    assert!(harness.query_all_by_label_contains("Fallback").next().is_some(), "the inspector shows the fallback");
    common::snapshot(&mut harness, "example_tree_light");
}

#[test]
fn diagnostics_shown() {
    let mut harness = common::harness(StudioApp::new());
    // A broken formula and a fallback without children.
    harness.get_by_label("has(green) (Condition)").click();
    harness.run_ok();
    common::text_field(&harness, "(has green)").focus();
    harness.run_ok();
    harness.key_press(Key::End);
    common::text_field(&harness, "(has green)").type_text(" (and (free)");
    harness.run_ok();
    harness.key_press(Key::Escape);
    harness.get_by_label("handle blue (Fallback)").click();
    harness.run_ok();
    harness.get_by_label("Reactive fallback").click();
    common::settle(&mut harness);
    harness.key_press(Key::F);
    harness.run_ok();
    harness.get_by_label("has(green) (Condition)").click();
    common::settle(&mut harness);
    harness.remove_cursor();
    common::settle(&mut harness);
    let codes: Vec<Code> = harness.state().diagnostics.all().iter().map(|d| d.code).collect();
    assert!(codes.contains(&Code::ConditionSyntax) && codes.contains(&Code::Structure), "{codes:?}");
    common::snapshot(&mut harness, "diagnostics");
}

#[test]
fn running_with_statuses() {
    let mut harness = common::harness(StudioApp::new());
    for _ in 0..14 {
        harness.key_press(Key::F10);
        harness.run_ok();
    }
    harness.get_by_label("pick(green) (Action)").click();
    common::settle(&mut harness);
    harness.remove_cursor();
    common::settle(&mut harness);
    let app = harness.state();
    assert_eq!(app.run.history().len(), 14);
    assert!(!app.run.shown_statuses(app.editor.current_tree_name()).is_empty(), "statuses are on the canvas");
    common::snapshot(&mut harness, "running");
}

#[test]
fn running_in_a_simulated_cell() {
    let mut app = StudioApp::empty();
    app.run.set_cell("conveyor", 1).unwrap();
    let mut harness = common::harness(app);
    harness.state_mut().perform(Action::LoadCellTree("conveyor".to_owned()), &egui::Context::default());
    common::settle(&mut harness);
    harness.get_by_label("▶ Run & knowledge base").click();
    harness.run_ok();
    // 20 simulated seconds (0.05 s per tick), the last tick through the keyboard.
    let ctx = egui::Context::default();
    for _ in 0..399 {
        harness.state_mut().perform(Action::Step, &ctx);
    }
    harness.key_press(Key::F10);
    common::settle(&mut harness);
    harness.remove_cursor();
    common::settle(&mut harness);
    assert_eq!(harness.state().run.history().len(), 400);
    common::snapshot(&mut harness, "running_cell");
}

#[test]
fn palette_search() {
    let mut harness = common::harness(StudioApp::new());
    harness.key_press_modifiers(egui::Modifiers::COMMAND, Key::F);
    harness.run_ok();
    harness.get_by_label("🔍").type_text("human");
    common::settle(&mut harness);
    harness.remove_cursor();
    common::settle(&mut harness);
    assert!(harness.query_all_by_label_contains("Human action").next().is_some(), "the search finds the HAN");
    assert!(harness.query_all_by_label_contains("Reactive sequence").next().is_none(), "and filters the rest");
    common::snapshot(&mut harness, "palette_search");
}

#[test]
fn ten_thousand_nodes() {
    let mut harness = common::harness(StudioApp::with_document(generated_document(10_000)));
    common::settle(&mut harness);
    assert!(harness.state().editor.current_tree().len() > 10_000);
    assert!(harness.state().canvas.layout().nodes.len() < 40, "opens as an overview of the top levels");
    common::snapshot(&mut harness, "large_tree_overview");

    let ctx = egui::Context::default();
    harness.state_mut().perform(Action::ExpandAll, &ctx);
    let tree = harness.state().editor.current_tree().clone();
    let station = tree.iter().find(|(_, node)| node.label.as_deref() == Some("station 455")).map(|(id, _)| id).unwrap();
    harness.state_mut().perform(Action::Focus(String::new(), station), &ctx);
    common::settle(&mut harness);
    let canvas = &harness.state().canvas;
    assert_eq!(canvas.layout().nodes.len(), tree.len(), "everything expanded");
    assert!(canvas.detailed_last_frame);
    assert!((1..200).contains(&canvas.painted_last_frame), "culled to the view: {} painted", canvas.painted_last_frame);
    harness.remove_cursor();
    common::snapshot(&mut harness, "large_tree_zoomed");
}

#[test]
fn a_dynamic_sequence_shows_its_live_order() {
    let document = umbra_engine::format::json::from_json(include_str!("../../assets/trees/cells/lamp_dsn.json")).unwrap();
    let mut app = StudioApp::with_document(document);
    app.run.set_cell("lamp", 1).unwrap();
    let mut harness = common::harness(app);
    common::settle(&mut harness);
    harness.get_by_label("▶ Run & knowledge base").click();
    harness.run_ok();
    // 12 simulated seconds (0.02 s per tick): two parts brought, the third on its way.
    let ctx = egui::Context::default();
    for _ in 0..600 {
        harness.state_mut().perform(Action::Step, &ctx);
    }
    common::settle(&mut harness);
    harness.remove_cursor();
    common::settle(&mut harness);
    let orders = harness.state().run.cell().unwrap().dsn_orders();
    assert_eq!(orders.len(), 1);
    assert_eq!(orders[0].done.len() + orders[0].planned.len(), 4);
    assert!(!orders[0].done.is_empty() && !orders[0].planned.is_empty(), "{orders:?}");
    let positions = harness.state().run.dsn_positions("LampDsn");
    assert_eq!(positions.len(), 4, "each child of the DSN is numbered on the canvas");
    let mut numbers: Vec<usize> = positions.values().copied().collect();
    numbers.sort_unstable();
    assert_eq!(numbers, [1, 2, 3, 4]);
    harness.get_by_label("Dynamic sequence:");
    harness.get_by_label(&format!("1. {}", orders[0].done[0]));
    common::snapshot(&mut harness, "running_dsn");

    // Selected, the DSN shows its chosen order and its cost in the inspector too.
    let dsn = harness.state().editor.current_tree().root().unwrap();
    let ctx = egui::Context::default();
    harness.state_mut().perform(Action::Focus(String::new(), dsn), &ctx);
    common::settle(&mut harness);
    assert_eq!(harness.query_all_by_label("Dynamic sequence:").count(), 2, "in the Run tab and in the inspector");
    assert!(harness.query_all_by_label_contains("· cost ").count() >= 2);
}

#[test]
fn dispatched_trees_show_their_lists_and_what_they_wait_for() {
    let document = umbra_engine::format::json::from_json(include_str!("../../assets/trees/cells/screwing_dispatched.json")).unwrap();
    let mut app = StudioApp::with_document(document);
    app.run.set_cell("screwing", 1).unwrap();
    let mut harness = common::harness(app);
    common::settle(&mut harness);
    harness.get_by_label("▶ Run & knowledge base").click();
    harness.run_ok();
    // The document's `umbra:dispatch` names both trees, the lamp first.
    harness.get_by_label("Lamp #1");
    harness.get_by_label("Gearbox #2");
    let ctx = egui::Context::default();
    // Step until the robot works on one tree while the other waits for the human.
    let mut steps = 0;
    let waits_while_working = |app: &StudioApp| {
        let rows = app.run.cell().unwrap().dispatched_trees();
        rows.iter().any(|row| row.current) && rows.iter().any(|row| !row.waiting.is_empty())
    };
    while !waits_while_working(harness.state()) {
        harness.state_mut().perform(Action::Step, &ctx);
        steps += 1;
        assert!(steps < 5_000, "the robot never worked on one tree while the other waited");
    }
    let rows = harness.state().run.cell().unwrap().dispatched_trees().to_vec();
    assert_eq!(rows.iter().map(|row| row.name.as_str()).collect::<Vec<_>>(), ["Lamp", "Gearbox"]);
    let paused = rows.iter().find(|row| !row.waiting.is_empty()).unwrap();
    assert_eq!(paused.list, umbra_engine::dispatch::TreeList::Paused);
    assert!(paused.waiting.iter().all(|(_, unmet)| !unmet.is_empty()), "{paused:?}");
    // Both trees' nodes are coloured on the canvas: each tree's root has a status.
    for tree in ["Lamp", "Gearbox"] {
        assert!(!harness.state().run.shown_statuses(tree).is_empty(), "{tree} has no statuses");
    }
    common::settle(&mut harness);
    harness.remove_cursor();
    common::settle(&mut harness);
    harness.get_by_label("paused");
    harness.get_by_label(&format!("waits for the human: {}", paused.waiting[0].0));
    common::snapshot(&mut harness, "running_dispatched");

    // Unchecking the gearbox runs the lamp alone: an undoable edit of the document, which
    // resets the run.
    harness.get_by_label("Gearbox #2").click();
    harness.run_ok();
    let document = harness.state().editor.document();
    assert_eq!(umbra_engine::dispatch::dispatch_list(document).unwrap(), ["Lamp"]);
    assert!(!harness.state().run.has_history());
    harness.state_mut().perform(Action::Undo, &ctx);
    assert_eq!(umbra_engine::dispatch::dispatch_list(harness.state().editor.document()).unwrap(), ["Lamp", "Gearbox"]);
}

#[test]
fn a_phast_run_shows_its_phase() {
    let document = umbra_engine::format::json::from_json(include_str!("../../assets/trees/cells/pouring_phast.json")).unwrap();
    let mut app = StudioApp::with_document(document);
    app.run.set_cell("pouring", 1).unwrap();
    let mut harness = common::harness(app);
    common::settle(&mut harness);
    // With nothing selected the inspector shows the tree as its SCT (Alg 11): a graph of the
    // phases and numbered edges, then each phase's functions and conditions.
    harness.get_by_label("PourWater as a shared control template (Alg 11)");
    harness.get_by_label("n: rotate_around(neck, pour)");
    harness.get_by_label("approach: identity");
    harness.get_by_label("  1: ← p0 when (>= (distance bottle cup) 0)");
    harness.remove_cursor();
    common::settle(&mut harness);
    common::snapshot(&mut harness, "phast_sct_view");
    harness.get_by_label("▶ Run & knowledge base").click();
    harness.run_ok();
    let ctx = egui::Context::default();
    let mut phases = Vec::new();
    for _ in 0..440 {
        harness.state_mut().perform(Action::Step, &ctx);
        let phase = harness.state().run.cell().unwrap().phase().to_owned();
        if phases.last() != Some(&phase) {
            phases.push(phase);
        }
    }
    // Fig 6.13's phases in order: approach, translate t, rotate about the base b, then the neck n.
    assert_eq!(phases, ["approach", "t", "b", "n"]);
    common::settle(&mut harness);
    harness.get_by_label("PHAST phase: n");
}

#[test]
fn an_sct_opens_as_a_phast_tree_and_the_tree_saves_its_sct() {
    let app = StudioApp::with_document(umbra_studio::examples::default_document());
    let mut harness = common::harness(app);
    common::settle(&mut harness);
    let text = include_str!("../../assets/sct/drawer.json");
    harness.state_mut().open_text("drawer.json", text);
    common::settle(&mut harness);
    let document = harness.state().editor.document().clone();
    let tree = document.main().unwrap();
    assert_eq!(tree.metadata["umbra:phast"], "true");
    assert!(tree.metadata.contains_key(umbra_engine::phast::SCT_METADATA_KEY), "the tree keeps its SCT");
    harness.get_by_label("OpenDrawer as a shared control template (Alg 11)");
    assert!(
        harness.state().diagnostics.all().iter().all(|d| d.code != Code::PhastStructure),
        "the tree implements its SCT: {:?}",
        harness.state().diagnostics.all()
    );
    // Saving the tree's SCT writes Alg 11 of it: the SCT it was opened from.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("drawer.sct.json");
    let ctx = egui::Context::default();
    harness.state_mut().perform(Action::SaveSctTo(path.display().to_string()), &ctx);
    let saved =
        umbra_engine::phast::sct::Sct::from_json(&std::fs::read_to_string(&path).unwrap(), &umbra_engine::Limits::default()).unwrap();
    let original = umbra_engine::phast::sct::Sct::from_json(text, &umbra_engine::Limits::default()).unwrap();
    assert_eq!(saved.phases, original.phases);
    assert_eq!(saved.edges.len(), original.edges.len());
    // A broken SCT file is refused with the reason; the document stays.
    harness.state_mut().open_text("broken.json", r#"{"format": "umbra-sct", "format_version": 1, "phases": []}"#);
    assert_eq!(harness.state().editor.document().main_tree_name(), Some("OpenDrawer"));
    assert!(harness.state().log.last().unwrap().text.contains("initial phase `p0` is missing"));
}
