//! The editing model without a GUI: every operation undoes and redoes exactly, over thousands of
//! steps; the dirty marker; merging of typing; clipboard text across documents; autosave.

#![allow(clippy::unwrap_used)]

use std::fmt::Write as _;

use umbra_engine::format::TreeFormat;
use umbra_engine::tree::build::{action, condition, fallback, sequence};
use umbra_engine::tree::{FallbackMode, SequenceMode};
use umbra_engine::{Node, NodeId, NodeKind, Tree, TreeDocument};
use umbra_studio::editor::ops::{self, Placement};
use umbra_studio::editor::{Editor, History, clipboard};
use umbra_studio::persist::Autosave;

/// The document's structure and node data, independent of node ids.
fn shape(document: &TreeDocument) -> String {
    fn node(tree: &Tree, id: NodeId, depth: usize, out: &mut String) {
        let n = tree.get(id).unwrap();
        let _ = writeln!(out, "{}{:?} {:?} {:?}", "  ".repeat(depth), n.kind, n.label, n.model);
        for &child in n.children() {
            node(tree, child, depth + 1, out);
        }
    }
    let mut out = format!("main={:?}\n", document.main_tree);
    for (name, tree) in &document.trees {
        let _ = writeln!(out, "tree {name}");
        if let Some(root) = tree.root() {
            node(tree, root, 1, &mut out);
        }
    }
    out
}

fn example() -> Editor {
    let tree = sequence([
        fallback([condition("(has red)"), sequence([action("pick", &["red"]), action("place", &[])])]),
        action("report", &[]),
        action("rest", &[]),
    ])
    .build();
    Editor::new(TreeDocument::single("Main", tree))
}

fn child(editor: &Editor, path: &[usize]) -> NodeId {
    let tree = editor.current_tree();
    let mut id = tree.root().unwrap();
    for &index in path {
        id = tree.children(id)[index];
    }
    id
}

#[test]
fn every_operation_undoes_and_redoes_exactly() {
    let mut editor = example();
    let original = shape(editor.document());
    let mut states = vec![original.clone()];
    let mut step = |editor: &mut Editor, run: &dyn Fn(&mut Editor)| {
        run(editor);
        states.push(shape(editor.document()));
    };
    step(&mut editor, &|e| ops::insert(e, ops::single_node(NodeKind::Inverter), Placement::Before(child(e, &[1])), "add").unwrap());
    step(&mut editor, &|e| {
        let id = child(e, &[2]);
        e.select(id);
        ops::delete_selection(e).unwrap();
    });
    step(&mut editor, &|e| ops::move_node(e, child(e, &[2]), Placement::Before(child(e, &[0]))).unwrap());
    step(&mut editor, &|e| {
        e.set_selection([child(e, &[1]), child(e, &[2])]);
        ops::wrap_selection(e, NodeKind::Fallback { mode: FallbackMode::Reactive }).unwrap();
    });
    step(&mut editor, &|e| {
        e.select(child(e, &[1]));
        ops::unwrap_selected(e).unwrap();
    });
    step(&mut editor, &|e| {
        let id = child(e, &[1, 1]);
        let mut data = Node::new(NodeKind::Sequence { mode: SequenceMode::Reactive });
        data.label = Some("renamed".to_owned());
        ops::set_node(e, id, data, "kind").unwrap();
    });
    step(&mut editor, &|e| {
        e.set_selection([child(e, &[1, 1, 0]), child(e, &[1, 1, 1])]);
        ops::extract_selection_as_subtree(e, "PickPlace").unwrap();
    });
    step(&mut editor, &|e| {
        e.select(child(e, &[0]));
        ops::duplicate_selection(e).unwrap();
    });
    step(&mut editor, &|e| {
        e.select(child(e, &[3]));
        ops::shift_selected(e, -2).unwrap();
    });
    assert_eq!(editor.document().trees.len(), 2, "extract added a tree");
    let count = states.len() - 1;
    for index in (0..count).rev() {
        editor.undo().unwrap().unwrap();
        assert_eq!(shape(editor.document()), states[index], "undo to state {index}");
    }
    assert!(editor.undo().unwrap().is_none());
    for (index, state) in states.iter().enumerate().skip(1) {
        editor.redo().unwrap().unwrap();
        assert_eq!(shape(editor.document()), *state, "redo to state {index}");
    }
}

/// A small deterministic generator (no external RNG needed for a test).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self, bound: usize) -> usize {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 33) as usize) % bound.max(1)
    }
}

#[test]
fn two_thousand_random_edits_undo_and_redo() {
    let mut editor = example();
    let mut random = Lcg(7);
    let mut states = vec![shape(editor.document())];
    while states.len() <= 2_000 {
        let ids = editor.current_tree().depth_first_from_root();
        let id = ids[random.next(ids.len())];
        let result = match random.next(5) {
            0 => ops::insert(
                &mut editor,
                ops::single_node(NodeKind::Action(umbra_engine::tree::LeafCall::new("a", &[]))),
                Placement::AppendTo(id),
                "add",
            ),
            1 if ids.len() > 30 && id != ids[0] => {
                editor.select(id);
                ops::delete_selection(&mut editor)
            }
            2 => {
                let target = ids[random.next(ids.len())];
                ops::move_node(&mut editor, id, Placement::After(target))
            }
            3 => {
                editor.select(id);
                ops::wrap_selection(&mut editor, NodeKind::Sequence { mode: SequenceMode::Memory })
            }
            _ => {
                let mut data = umbra_studio::editor::command::node_data(editor.current_tree().get(id).unwrap());
                data.label = Some(format!("step {}", states.len()));
                ops::set_node(&mut editor, id, data, &format!("label{}", states.len()))
            }
        };
        // Every recorded step is one state (some steps, like swapping two identical leaves, do
        // not change the shape).
        if result.is_ok() && editor.history().undo_len() == states.len() {
            states.push(shape(editor.document()));
        }
    }
    assert!(editor.history().undo_len() >= 2_000);
    let last = states.len() - 1;
    for index in (0..last).rev() {
        let label = editor.history().undo_label().unwrap_or_default().to_owned();
        editor.undo().unwrap().unwrap();
        assert_eq!(shape(editor.document()), states[index], "undo of `{label}` to state {index}");
    }
    assert_eq!(shape(editor.document()), states[0]);
    while editor.redo().unwrap().is_some() {}
    assert_eq!(shape(editor.document()), states[last]);
}

#[test]
fn the_history_keeps_at_least_a_thousand_steps() {
    assert!(History::default().undo_len() == 0);
    let mut editor = example();
    let id = child(&editor, &[1]);
    for step in 0..1_200 {
        let mut data = umbra_studio::editor::command::node_data(editor.current_tree().get(id).unwrap());
        data.label = Some(format!("label {step}"));
        ops::set_node(&mut editor, id, data, &format!("label {step}")).unwrap();
    }
    assert_eq!(editor.history().undo_len(), 1_200);
}

#[test]
fn dirty_marker_follows_undo_and_save() {
    let mut editor = example();
    assert!(!editor.is_dirty());
    let root = child(&editor, &[]);
    ops::insert(&mut editor, ops::single_node(NodeKind::ForceSuccess), Placement::AppendTo(root), "add").unwrap();
    assert!(editor.is_dirty());
    editor.undo().unwrap();
    assert!(!editor.is_dirty(), "back at the saved state");
    editor.redo().unwrap();
    editor.mark_saved(Some("x.json".to_owned()), TreeFormat::Json);
    assert!(!editor.is_dirty());
    editor.undo().unwrap();
    assert!(editor.is_dirty(), "the saved state was the redone one");
}

#[test]
fn typing_in_one_field_is_one_undo_step() {
    let mut editor = example();
    let id = child(&editor, &[0, 0]);
    let before = shape(editor.document());
    for formula in ["(", "(h", "(has", "(has blue)"] {
        let mut data = umbra_studio::editor::command::node_data(editor.current_tree().get(id).unwrap());
        data.kind = NodeKind::Condition { formula: formula.to_owned() };
        ops::set_node(&mut editor, id, data, "formula").unwrap();
    }
    assert_eq!(editor.history().undo_len(), 1);
    editor.undo().unwrap();
    assert_eq!(shape(editor.document()), before);
}

#[test]
fn copied_nodes_paste_into_another_document() {
    let source = example();
    let ids = [child(&source, &[0]), child(&source, &[2])];
    let text = clipboard::to_text(source.current_tree(), &ids);
    let mut target = Editor::default();
    assert_eq!(ops::paste(&mut target, &text).unwrap(), 2, "the first becomes the root, the second goes under it");
    let tree = target.current_tree();
    let root = tree.get(tree.root().unwrap()).unwrap();
    assert!(matches!(root.kind, NodeKind::Fallback { .. }));
    assert_eq!(tree.len(), 6);
    // BT.CPP XML pastes too.
    let xml = r#"<root BTCPP_format="4"><BehaviorTree ID="T"><Sequence><AlwaysSuccess/></Sequence></BehaviorTree></root>"#;
    target.select(tree.root().unwrap());
    assert_eq!(ops::paste(&mut target, xml).unwrap(), 1);
    assert!(ops::paste(&mut target, "hello").unwrap_err().to_string().contains("no tree"));
}

#[test]
fn invalid_edits_are_refused_and_change_nothing() {
    let mut editor = example();
    let before = shape(editor.document());
    let leaf = child(&editor, &[1]);
    assert!(ops::insert(&mut editor, ops::single_node(NodeKind::Inverter), Placement::AppendTo(leaf), "add").is_err());
    let root = child(&editor, &[]);
    let first = child(&editor, &[0]);
    assert!(ops::move_node(&mut editor, root, Placement::AppendTo(first)).is_err());
    let (a, b) = (child(&editor, &[0]), child(&editor, &[2]));
    editor.set_selection([a, b]);
    assert!(ops::wrap_selection(&mut editor, NodeKind::Sequence { mode: SequenceMode::Memory }).is_err(), "not adjacent");
    assert_eq!(shape(editor.document()), before);
    assert_eq!(editor.history().undo_len(), 0);
}

#[test]
fn autosave_round_trips_the_document_and_the_dirty_flag() {
    let mut editor = example();
    let root = child(&editor, &[]);
    ops::insert(&mut editor, ops::single_node(NodeKind::Inverter), Placement::AppendTo(root), "add").unwrap();
    let text =
        Autosave::new(editor.document(), Some("cell.json".to_owned()), TreeFormat::Json, editor.is_dirty(), "Main".to_owned(), false)
            .to_text();
    let (autosave, document) = Autosave::from_text(&text).unwrap();
    assert!(autosave.dirty);
    assert_eq!(shape(&document), shape(editor.document()));
    assert!(Autosave::from_text("{").is_err());
}

#[test]
fn autosave_keeps_the_run_world_cell_seed_and_tick_rate() {
    use umbra_studio::StudioApp;
    let mut app = StudioApp::new();
    app.run.set_cell("screwing", 42).unwrap();
    app.run.tick_rate_hz = 12.5;
    let text = app.autosave_text();

    let mut restored = StudioApp::new();
    assert!(restored.restore_autosave(&text));
    let cell = restored.run.cell().expect("the cell is picked again");
    assert_eq!((cell.name(), cell.seed()), ("screwing", 42));
    assert!((restored.run.tick_rate_hz - 12.5).abs() < f32::EPSILON);

    // A scripted scenario (no cell) comes back as it was.
    let mut scripted = StudioApp::new();
    let scenario = umbra_studio::examples::scenario(&umbra_studio::examples::KNOWLEDGE_BASES[1], &umbra_studio::examples::SCRIPTS[0]);
    scripted.run.set_scenario(scenario.clone());
    let mut restored = StudioApp::new();
    assert!(restored.restore_autosave(&scripted.autosave_text()));
    assert!(restored.run.cell().is_none());
    assert_eq!(restored.run.scenario(), &scenario);

    // A cell this build does not know: the document is still recovered and the problem logged.
    let unknown = text.replace("\"screwing\"", "\"welding\"");
    let mut restored = StudioApp::new();
    assert!(restored.restore_autosave(&unknown));
    assert!(restored.run.cell().is_none());
    assert!(
        restored.log.iter().any(|line| line.text.contains("`welding`")),
        "{:?}",
        restored.log.iter().map(|l| &l.text).collect::<Vec<_>>()
    );

    // Damaged run settings are dropped; the document is still recovered.
    let mut damaged: serde_json::Value = serde_json::from_str(&text).unwrap();
    damaged["run"]["tick_rate_hz"] = serde_json::Value::from("fast");
    let mut restored = StudioApp::new();
    assert!(restored.restore_autosave(&damaged.to_string()));
    assert!(restored.run.cell().is_none());

    // An autosave of an earlier studio, without run settings, still restores.
    let mut old: serde_json::Value = serde_json::from_str(&text).unwrap();
    old.as_object_mut().unwrap().remove("run");
    let mut restored = StudioApp::new();
    assert!(restored.restore_autosave(&old.to_string()));
    assert!(restored.run.cell().is_none());
}

/// A BT.CPP file keeps how it was written through an autosave: restored (after a reload of the
/// web studio) and saved again, it is the file it was, up to the node the user edited.
#[test]
fn an_autosaved_btcpp_file_is_written_back_as_it_was() {
    use umbra_engine::format::write_document;
    use umbra_studio::StudioApp;
    let file = r#"<?xml version="1.0"?>
<!-- Written by hand: comments, the generic form and attribute order are the team's. -->
<root main_tree_to_execute="Main" BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence name="main">
      <Action ID="Approach" speed="0.5" target="{goal}"/>
      <!-- keep this one -->
      <Condition ID="Arrived"/>
    </Sequence>
  </BehaviorTree>
</root>
"#;
    let mut app = StudioApp::new();
    app.open_text("mission.xml", file);
    let mut restored = StudioApp::new();
    assert!(restored.restore_autosave(&app.autosave_text()));
    let written = write_document(restored.editor.document(), TreeFormat::BtCppXml, &umbra_engine::Limits::default()).unwrap();
    let lines = |text: &str| text.lines().map(str::trim).filter(|line| !line.is_empty()).map(str::to_owned).collect::<Vec<_>>();
    assert_eq!(lines(&written), lines(file), "{written}");

    // An autosave of the document without its source (an earlier studio) still restores.
    let mut old: serde_json::Value = serde_json::from_str(&app.autosave_text()).unwrap();
    old.as_object_mut().unwrap().remove("xml_source");
    let mut restored = StudioApp::new();
    assert!(restored.restore_autosave(&old.to_string()));
    assert_eq!(restored.editor.document(), app.editor.document());
    let written = write_document(restored.editor.document(), TreeFormat::BtCppXml, &umbra_engine::Limits::default()).unwrap();
    assert_ne!(lines(&written), lines(file), "without its source the file is written in Umbra's layout");
}

/// The dispatch list (`umbra:dispatch`) follows its trees: a rename rewrites it, a removal
/// drops the tree from it, undo restores both; a name the list cannot hold is refused.
#[test]
fn the_dispatch_list_follows_renamed_and_removed_trees() {
    use umbra_engine::dispatch::{DISPATCH_KEY, dispatch_list};
    use umbra_studio::editor::Command;
    let mut document = TreeDocument::single("Lamp", sequence([action("fasten", &["s1"])]).build());
    document.trees.insert("Gearbox".to_owned(), sequence([action("fasten", &["g1"])]).build());
    document.metadata.insert(DISPATCH_KEY.to_owned(), "Lamp Gearbox".to_owned());
    let mut editor = Editor::new(document);
    let listed = |editor: &Editor| dispatch_list(editor.document()).unwrap().into_iter().map(str::to_owned).collect::<Vec<_>>();

    editor.execute("rename", Command::RenameTree { from: "Lamp".to_owned(), to: "DeskLamp".to_owned() }).unwrap();
    assert_eq!(listed(&editor), ["DeskLamp", "Gearbox"]);
    editor.undo().unwrap();
    assert_eq!(listed(&editor), ["Lamp", "Gearbox"]);

    let refused = editor.execute("rename", Command::RenameTree { from: "Gearbox".to_owned(), to: "gear box".to_owned() });
    assert!(refused.unwrap_err().to_string().contains("cannot be listed"));
    assert_eq!(listed(&editor), ["Lamp", "Gearbox"], "nothing changed");

    editor.execute("remove", Command::RemoveTree { name: "Gearbox".to_owned() }).unwrap();
    assert_eq!(listed(&editor), ["Lamp"]);
    editor.execute("remove", Command::RemoveTree { name: "Lamp".to_owned() }).unwrap();
    assert!(!editor.document().metadata.contains_key(DISPATCH_KEY), "an empty list is removed");
    editor.undo().unwrap();
    editor.undo().unwrap();
    assert_eq!(listed(&editor), ["Lamp", "Gearbox"]);
    assert!(editor.document().trees.contains_key("Gearbox"));
}
