//! Validated editing operations and the canonical JSON document.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;

use umbra_engine::format::json::{JsonError, from_json, to_json};
use umbra_engine::model::ActionModel;
use umbra_engine::tree::build::{action, condition, fallback, inverter, sequence};
use umbra_engine::tree::{EditError, FallbackMode, LeafCall, Node, NodeId, NodeKind, Position, SequenceMode};
use umbra_engine::{Tree, TreeDocument};

fn names(tree: &Tree, parent: NodeId) -> Vec<String> {
    tree.children(parent).iter().map(|&child| tree.get(child).unwrap().display_name()).collect()
}

fn pick_place() -> Tree {
    sequence([action("pick", &["red"]), action("place", &[]), action("pick", &["green"])]).build()
}

#[test]
fn insert_respects_arity() {
    let mut tree = pick_place();
    let root = tree.root().unwrap();
    let leaf = tree.children(root)[0];
    assert!(matches!(tree.insert_kind(Position::append(leaf), NodeKind::Inverter), Err(EditError::NoRoomForChild { .. })));
    let inverter = tree.insert_kind(Position::at(root, 0), NodeKind::Inverter).unwrap();
    tree.insert_kind(Position::append(inverter), NodeKind::Condition { formula: "(free)".into() }).unwrap();
    let second = tree.insert_kind(Position::append(inverter), NodeKind::Condition { formula: "(busy)".into() });
    assert!(matches!(second, Err(EditError::NoRoomForChild { reason: "a decorator holds one child", .. })));
    assert!(matches!(tree.insert_kind(Position::at(root, 9), NodeKind::Inverter), Err(EditError::IndexOutOfRange { len: 4, .. })));
    assert_eq!(names(&tree, root), ["Inverter", "pick(red)", "place", "pick(green)"]);
    assert!(tree.structure_problems().is_empty());
}

#[test]
fn remove_returns_the_subtree_and_insert_tree_restores_it() {
    let mut tree = sequence([fallback([inverter(condition("(has red)")), action("pick", &["red"])]), action("place", &[])]).build();
    let root = tree.root().unwrap();
    let fallback_id = tree.children(root)[0];
    let before = tree.len();
    let removed = tree.remove(fallback_id).unwrap();
    assert_eq!(removed.len(), 4);
    assert_eq!(tree.len(), before - 4);
    assert!(!tree.contains(fallback_id), "ids are not reused");
    let restored = tree.insert_tree(Some(Position::at(root, 0)), &removed).unwrap().unwrap();
    assert_eq!(tree.len(), before);
    assert_eq!(tree.extract(restored).depth_first_from_root().len(), 4);
    assert_eq!(names(&tree, root), ["Fallback", "place"]);
    assert_eq!(names(&tree, restored), ["Inverter", "pick(red)"]);
}

#[test]
fn move_reorders_siblings_and_reparents_but_never_under_a_descendant() {
    let mut tree = pick_place();
    let root = tree.root().unwrap();
    let [pick_red, place, pick_green] = tree.children(root).try_into().unwrap();
    tree.move_node(pick_green, Position::at(root, 0)).unwrap();
    assert_eq!(names(&tree, root), ["pick(green)", "pick(red)", "place"]);
    tree.move_node(pick_green, Position::append(root)).unwrap();
    assert_eq!(names(&tree, root), ["pick(red)", "place", "pick(green)"]);
    tree.move_node(place, Position::at(root, 0)).unwrap();
    assert_eq!(names(&tree, root), ["place", "pick(red)", "pick(green)"]);
    let group = tree.wrap(&[pick_red, pick_green], NodeKind::Fallback { mode: FallbackMode::Memory }).unwrap();
    assert!(matches!(tree.move_node(group, Position::append(pick_red)), Err(EditError::WouldCreateCycle { .. })));
    assert!(matches!(tree.move_node(root, Position::append(group)), Err(EditError::WouldCreateCycle { .. })));
    tree.move_node(place, Position::append(group)).unwrap();
    assert_eq!(tree.parent(place), Some(group));
    assert_eq!(names(&tree, group), ["pick(red)", "pick(green)", "place"]);
}

#[test]
fn wrap_needs_adjacent_siblings_and_unwrap_inverts_it() {
    let mut tree = pick_place();
    let root = tree.root().unwrap();
    let [pick_red, place, pick_green] = tree.children(root).try_into().unwrap();
    assert!(matches!(tree.wrap(&[pick_red, pick_green], NodeKind::Inverter), Err(EditError::BadWrapper { count: 2, .. })));
    assert!(matches!(
        tree.wrap(&[pick_red, pick_green], NodeKind::Sequence { mode: SequenceMode::Memory }),
        Err(EditError::NotAdjacentSiblings(_))
    ));
    let wrapper = tree.wrap(&[place, pick_red], NodeKind::Sequence { mode: SequenceMode::Reactive }).unwrap();
    assert_eq!(names(&tree, root), ["ReactiveSequence", "pick(green)"]);
    assert_eq!(names(&tree, wrapper), ["pick(red)", "place"], "wrapped in sibling order");
    let root_wrapper = tree.wrap(&[root], NodeKind::Repeat { times: Some(2) }).unwrap();
    assert_eq!(tree.root(), Some(root_wrapper));
    tree.unwrap_node(root_wrapper).unwrap();
    assert_eq!(tree.root(), Some(root));
    tree.unwrap_node(wrapper).unwrap();
    assert_eq!(names(&tree, root), ["pick(red)", "place", "pick(green)"]);
}

#[test]
fn replace_kind_keeps_children_when_they_fit() {
    let mut tree = pick_place();
    let root = tree.root().unwrap();
    tree.replace_kind(root, NodeKind::Fallback { mode: FallbackMode::Reactive }).unwrap();
    assert!(matches!(tree.replace_kind(root, NodeKind::Inverter), Err(EditError::KindDoesNotFit { children: 3, .. })));
    assert!(matches!(tree.replace_kind(root, NodeKind::Action(LeafCall::new("x", &[]))), Err(EditError::KindDoesNotFit { .. })));
    assert_eq!(tree.children(root).len(), 3);
}

#[test]
fn structure_problems_report_empty_controls_and_bad_thresholds() {
    let (mut tree, root) = Tree::with_root(NodeKind::Parallel { success_threshold: 2 });
    tree.insert_kind(Position::append(root), NodeKind::Inverter).unwrap();
    let messages: Vec<String> = tree.structure_problems().into_iter().map(|p| p.message).collect();
    assert_eq!(messages, ["parallel threshold m = 2 must satisfy 1 ≤ m ≤ N = 1", "a decorator needs exactly one child"]);
}

fn every_kind_document() -> TreeDocument {
    let call = LeafCall::new("fasten", &["s1"]).with_port("torque", "2.5");
    let kinds = vec![
        NodeKind::Sequence { mode: SequenceMode::MemoryAcrossFailure },
        NodeKind::Fallback { mode: FallbackMode::Reactive },
        NodeKind::Parallel { success_threshold: 1 },
        NodeKind::DynamicSequence,
        NodeKind::CustomControl(LeafCall::new("IfThenElse", &[])),
        NodeKind::Repeat { times: None },
        NodeKind::RetryUntilSuccess { attempts: Some(3) },
        NodeKind::Timeout { ticks: 40 },
        NodeKind::Delta { phase: "p0".into() },
        NodeKind::Condition { formula: "(< (distance hand tcp) 0.3)".into() },
        NodeKind::NamedCondition(LeafCall::new("BatteryOK", &[])),
        NodeKind::Action(call.clone()),
        NodeKind::HumanAction(LeafCall::new("place-screws", &[])),
        NodeKind::SharedControl(LeafCall::new("align-to-cup", &[]).with_port("axis", "z")),
        NodeKind::Cbf(LeafCall::new("separation", &["hand"]).with_port("d_min", "0.3")),
        NodeKind::SubTree { tree: "Other".into(), ports: BTreeMap::from([("goal".into(), "{target}".into())]) },
    ];
    let (mut tree, root) = Tree::with_root(NodeKind::Sequence { mode: SequenceMode::Memory });
    for kind in kinds {
        let node = Node::new(kind)
            .with_label("a label")
            .with_model(ActionModel::parse(&["(free)", "(not (busy))"], &["(holding s1)"], &["(free)"]).unwrap());
        let id = tree.insert(Position::append(root), node).unwrap();
        if tree.get(id).unwrap().kind.max_children() > 0 {
            tree.insert_kind(Position::append(id), NodeKind::Action(LeafCall::new("AlwaysSuccess", &[]))).unwrap();
        }
    }
    tree.get_mut(root).unwrap().metadata.insert("author".into(), "test".into());
    tree.description = Some("every node kind".into());
    let mut document = TreeDocument::single("Main", tree);
    document.trees.insert("Other".into(), sequence([action("AlwaysSuccess", &[])]).build());
    document.domain = Some("lamp.pddl".into());
    document.libraries.push("library.json".into());
    document
}

#[test]
fn json_round_trip_is_lossless_and_stable() {
    let document = every_kind_document();
    let text = to_json(&document);
    let back = from_json(&text).unwrap();
    assert_eq!(back, document);
    assert_eq!(to_json(&back), text, "a second write is byte-identical");
    assert!(text.contains("\"type\": \"retry_until_success\""), "{text}");
    assert!(text.contains("\"pre\": [\n"), "models are written as literal strings");
}

#[test]
fn json_errors_are_clear() {
    let bad_syntax = from_json("{\"format\": \"umbra-tree\",\n \"format_version\": 1,\n \"trees\": {\"a\": }}").err().unwrap();
    assert!(matches!(bad_syntax, JsonError::Syntax(_)));
    assert!(bad_syntax.to_string().contains("expected value at line 3 column 17"), "{bad_syntax}");

    let typo = r#"{"format": "umbra-tree", "format_version": 1, "trees": {"T": {"root": 0, "nodes": [
        {"id": 0, "kind": {"type": "action", "name": "x"}, "lable": "oops"}]}}}"#;
    assert!(from_json(typo).err().unwrap().to_string().contains("unknown field `lable`"));

    let two_children = r#"{"format": "umbra-tree", "format_version": 1, "trees": {"T": {"root": 0, "nodes": [
        {"id": 0, "kind": {"type": "inverter"}, "children": [1, 2]},
        {"id": 1, "kind": {"type": "action", "name": "a"}}, {"id": 2, "kind": {"type": "action", "name": "b"}}]}}}"#;
    assert_eq!(
        from_json(two_children).err().unwrap().to_string(),
        "tree `T`, node #0: a inverter node takes at most 1 child(ren), found 2"
    );

    let shared_child = r#"{"format": "umbra-tree", "format_version": 1, "trees": {"T": {"root": 0, "nodes": [
        {"id": 0, "kind": {"type": "sequence"}, "children": [1, 1]}, {"id": 1, "kind": {"type": "action", "name": "a"}}]}}}"#;
    assert!(from_json(shared_child).err().unwrap().to_string().contains("more than one parent"));

    let orphan_cycle = r#"{"format": "umbra-tree", "format_version": 1, "trees": {"T": {"root": 0, "nodes": [
        {"id": 0, "kind": {"type": "action", "name": "a"}},
        {"id": 1, "kind": {"type": "inverter"}, "children": [2]}, {"id": 2, "kind": {"type": "inverter"}, "children": [1]}]}}}"#;
    assert!(from_json(orphan_cycle).err().unwrap().to_string().contains("not reachable from the root"));

    let bad_model = r#"{"format": "umbra-tree", "format_version": 1, "trees": {"T": {"root": 0, "nodes": [
        {"id": 0, "kind": {"type": "action", "name": "a"}, "model": {"pre": ["(free"]}}]}}}"#;
    let error = from_json(bad_model).err().unwrap().to_string();
    assert!(error.contains("model pre[0] \"(free\": 1:1: expected `)` to close this `(`"), "{error}");

    let newer = r#"{"format": "umbra-tree", "format_version": 99}"#;
    assert!(matches!(from_json(newer), Err(JsonError::NewerVersion { found: 99, .. })));
    let not_ours = r#"{"format": "groot", "format_version": 1}"#;
    assert!(matches!(from_json(not_ours), Err(JsonError::NotATreeDocument(_))));
    let huge_id = r#"{"format": "umbra-tree", "format_version": 1, "trees": {"T": {"root": 4000000000, "nodes": [
        {"id": 4000000000, "kind": {"type": "action", "name": "a"}}]}}}"#;
    assert!(from_json(huge_id).err().unwrap().to_string().contains("ids must be compact"));
}

#[test]
fn a_nodes_stamp_changes_with_its_subtree_and_only_then() {
    let (mut tree, root) = Tree::with_root(NodeKind::Sequence { mode: SequenceMode::Memory });
    let left = tree.insert_kind(Position::append(root), NodeKind::Sequence { mode: SequenceMode::Memory }).unwrap();
    let leaf = tree.insert_kind(Position::append(left), NodeKind::Action(LeafCall::new("pick", &[]))).unwrap();
    let right = tree.insert_kind(Position::append(root), NodeKind::Action(LeafCall::new("place", &[]))).unwrap();
    let stamps = |tree: &Tree| [root, left, leaf, right].map(|id| tree.stamp(id).unwrap());
    let before = stamps(&tree);
    assert_eq!(stamps(&tree), before, "reading changes nothing");

    tree.get_mut(leaf).unwrap().label = Some("grab".to_owned());
    let after = stamps(&tree);
    assert!(after[0] != before[0] && after[1] != before[1] && after[2] != before[2], "the leaf and its ancestors");
    assert_eq!(after[3], before[3], "a node outside the edited path keeps its stamp");

    // Stamps are not part of the value, and copies diverge with different stamps.
    let mut copy = tree.clone();
    assert_eq!(copy, tree);
    assert_eq!(stamps(&copy), stamps(&tree));
    copy.get_mut(right).unwrap().label = Some("drop".to_owned());
    tree.get_mut(right).unwrap().label = Some("put".to_owned());
    assert_ne!(copy.stamp(right), tree.stamp(right), "different content, different stamps");
    assert_ne!(copy, tree);

    // A structural edit stamps the old and the new parent's paths; a removed node has none.
    let mid = stamps(&tree);
    tree.move_node(leaf, Position::append(root)).unwrap();
    let moved = stamps(&tree);
    assert!(moved[0] != mid[0] && moved[1] != mid[1] && moved[2] != mid[2]);
    assert_eq!(moved[3], mid[3]);
    tree.remove(leaf).unwrap();
    assert_eq!(tree.stamp(leaf), None);
    let read = from_json(&to_json(&TreeDocument::single("T", tree.clone()))).unwrap();
    assert!(read.main().unwrap().stamp(root).is_some_and(|stamp| Some(stamp) != tree.stamp(root)), "a tree read back gets its own stamps");
}
