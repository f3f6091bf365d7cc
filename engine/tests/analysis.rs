//! Static analysis on hand-made trees with known dead branches and conflicts: each yields
//! exactly the expected diagnostics.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeSet;

use umbra_engine::analysis::invariants::{StripsAction, StripsTask, infer_invariants};
use umbra_engine::analysis::{AnalysisInput, Code, ExplanationSource, Report, Severity, analyze};
use umbra_engine::model::{ActionModel, ModelAtom};
use umbra_engine::tree::build::{NodeSpec, action, condition, decorate, fallback, inverter, parallel, sequence};
use umbra_engine::tree::{NodeKind, SequenceMode};
use umbra_engine::{KnowledgeBase, TreeDocument};

fn atom(text: &str) -> ModelAtom {
    ModelAtom::parse(text).unwrap()
}

fn model(pre: &[&str], add: &[&str], del: &[&str]) -> ActionModel {
    ActionModel::parse(pre, add, del).unwrap()
}

/// Table 6.1: pick(o, l) and place(o, l), ground for parts p1, p2 at l1, l2.
fn pick(part: &str, location: &str) -> NodeSpec {
    action("pick", &[part, location]).model(model(
        &["(free)", &format!("(at {part} {location})")],
        &[&format!("(holding {part})")],
        &[&format!("(at {part} {location})"), "(free)"],
    ))
}

fn place(part: &str, location: &str) -> NodeSpec {
    action("place", &[part, location]).model(model(
        &[&format!("(holding {part})")],
        &["(free)", &format!("(at {part} {location})")],
        &[&format!("(holding {part})")],
    ))
}

fn lamp_task() -> StripsTask {
    let parts = ["p1", "p2"];
    let locations = ["l1", "l2"];
    let mut actions = Vec::new();
    for part in parts {
        for location in locations {
            actions.push(StripsAction {
                name: format!("pick({part}, {location})"),
                pre: vec![atom("(free)"), atom(&format!("(at {part} {location})"))],
                add: vec![atom(&format!("(holding {part})"))],
                del: vec![atom(&format!("(at {part} {location})")), atom("(free)")],
                may_del: Vec::new(),
            });
            actions.push(StripsAction {
                name: format!("place({part}, {location})"),
                pre: vec![atom(&format!("(holding {part})"))],
                add: vec![atom("(free)"), atom(&format!("(at {part} {location})"))],
                del: vec![atom(&format!("(holding {part})"))],
                may_del: Vec::new(),
            });
        }
    }
    StripsTask {
        init: [atom("(free)"), atom("(at p1 l1)"), atom("(at p2 l2)")].into_iter().collect(),
        actions,
        vocabulary: BTreeSet::new(),
    }
}

fn lamp_kb() -> KnowledgeBase {
    let mut kb = KnowledgeBase::new();
    kb.add_type("part", None).unwrap();
    kb.add_type("location", None).unwrap();
    for part in ["p1", "p2"] {
        kb.add_object(part, Some("part")).unwrap();
    }
    for location in ["l1", "l2"] {
        kb.add_object(location, Some("location")).unwrap();
    }
    for fact in ["(free)", "(at p1 l1)", "(at p2 l2)"] {
        kb.apply_fact(fact).unwrap();
    }
    kb
}

fn codes(report: &Report) -> Vec<(Severity, Code)> {
    report.diagnostics.iter().map(|d| (d.severity, d.code)).collect()
}

fn analyze_tree(spec: NodeSpec, with_domain: bool) -> (TreeDocument, Report) {
    let document = TreeDocument::single("Main", spec.build());
    let invariants = infer_invariants(&lamp_task());
    let kb = lamp_kb();
    let mut input = AnalysisInput::new(&document);
    if with_domain {
        input.inferred_invariants = Some(&invariants);
        input.initial_state = Some(&kb);
    }
    let report = analyze(&input);
    (document, report)
}

#[test]
fn h2_infers_the_lamp_domain_mutexes() {
    let invariants = infer_invariants(&lamp_task());
    assert!(invariants.are_mutex(&atom("(free)"), &atom("(holding p1)")), "free vs holding");
    assert!(invariants.are_mutex(&atom("(holding p1)"), &atom("(holding p2)")), "one part in the gripper");
    assert!(invariants.are_mutex(&atom("(at p1 l1)"), &atom("(at p1 l2)")), "at most one location per object");
    assert!(invariants.are_mutex(&atom("(at p1 l1)"), &atom("(holding p1)")));
    assert!(!invariants.are_mutex(&atom("(at p1 l1)"), &atom("(at p2 l2)")));
    assert!(!invariants.are_mutex(&atom("(at p1 l2)"), &atom("(at p2 l1)")), "both parts can swap places");
    assert!(invariants.unreachable.is_empty());
}

#[test]
fn holding_then_free_is_dead_only_with_the_inferred_mutex() {
    let tree = || sequence([condition("(holding p1)"), condition("(free)"), place("p1", "l2")]);
    let (_, without) = analyze_tree(tree(), false);
    assert_eq!(codes(&without), [], "without invariants the guards are compatible");

    let (_, report) = analyze_tree(tree(), true);
    assert_eq!(codes(&report), [(Severity::Error, Code::UnsatisfiableGuard)], "{report:#?}");
    let diagnostic = &report.diagnostics[0];
    assert_eq!(diagnostic.node.as_ref().unwrap().node.0, 2, "the second condition");
    assert!(
        diagnostic.message.contains("condition (free) can never succeed here; so `place(p1, l2)` #3 can never be ticked"),
        "{}",
        diagnostic.message
    );
    let sources: BTreeSet<(String, ExplanationSource)> = diagnostic.explanation.iter().map(|e| (e.text.clone(), e.source)).collect();
    assert!(
        sources.contains(&("not both (free) and (holding p1) (inferred mutex, h²)".to_owned(), ExplanationSource::InferredInvariant)),
        "{sources:?}"
    );
    assert!(
        sources.iter().any(|(text, source)| text.contains("(holding p1)") && *source == ExplanationSource::GuardSucceeded),
        "{sources:?}"
    );
    assert_eq!(diagnostic.dead.iter().map(|n| n.node.0).collect::<Vec<_>>(), [3]);
    assert_eq!(diagnostic.path.iter().map(|n| n.node.0).collect::<Vec<_>>(), [0, 2]);
}

#[test]
fn a_tautological_first_fallback_child_makes_the_rest_dead() {
    let tree = fallback([condition("(or (free) (not (free)))"), pick("p1", "l1"), place("p1", "l1")]);
    let (_, report) = analyze_tree(tree, false);
    assert_eq!(codes(&report), [(Severity::Warning, Code::TautologicalGuard)], "{report:#?}");
    assert!(
        report.diagnostics[0].message.ends_with("so `pick(p1, l1)` #2, `place(p1, l1)` #3 can never be ticked"),
        "{}",
        report.diagnostics[0].message
    );
}

#[test]
fn failed_fallback_guards_constrain_later_children() {
    // The second child is only ticked when (free) failed; testing (free) again there is dead.
    let tree = fallback([condition("(free)"), sequence([condition("(free)"), pick("p1", "l1")]), place("p1", "l1")]);
    let (_, report) = analyze_tree(tree, false);
    assert_eq!(codes(&report), [(Severity::Error, Code::UnsatisfiableGuard), (Severity::Warning, Code::NeverSucceeds)], "{report:#?}");
    assert!(report.diagnostics[0].explanation.iter().any(|e| e.source == ExplanationSource::GuardFailed));
}

#[test]
fn inverted_guards_and_quantifiers_over_the_kb() {
    // Fig 2.5 shape: Fallback(¬has(x), pick) — pick only runs when (at p1 l1) holds.
    let ok = fallback([inverter(condition("(at p1 l1)")), sequence([pick("p1", "l1"), place("p1", "l2")])]);
    let (_, report) = analyze_tree(ok, true);
    assert_eq!(codes(&report), [], "{report:#?}");
    // Quantified: once some part is held, no part can be at l1 … for p1 only (mutex per object).
    let dead = sequence([condition("(exists (?p - part) (holding ?p))"), condition("(forall (?p - part) (not (holding ?p)))")]);
    let (_, report) = analyze_tree(dead, true);
    assert_eq!(codes(&report), [(Severity::Error, Code::UnsatisfiableGuard)], "{report:#?}");
}

#[test]
fn a_sibling_deleting_a_precondition_is_a_conflict() {
    // pick(p1) deletes (free); pick(p2) needs it and nothing re-adds it (Table 6.1).
    let (_, report) = analyze_tree(sequence([pick("p1", "l1"), pick("p2", "l2")]), true);
    assert_eq!(codes(&report), [(Severity::Error, Code::PreconditionUndone)], "{report:#?}");
    let diagnostic = &report.diagnostics[0];
    assert_eq!(diagnostic.literal.as_deref(), Some("(free)"));
    assert_eq!(diagnostic.message, "`pick(p2, l2)` #2 needs (free), which `pick(p1, l1)` #1 deletes before it and nothing restores");
    // With a place in between, the sequence is fine.
    let (_, report) = analyze_tree(sequence([pick("p1", "l1"), place("p1", "l2"), pick("p2", "l2")]), true);
    assert_eq!(codes(&report), [], "{report:#?}");
}

#[test]
fn a_precondition_nothing_establishes_is_reported() {
    // (at p1 l2) is not initially true and nothing before establishes it.
    let (_, report) = analyze_tree(sequence([pick("p1", "l2")]), true);
    assert_eq!(codes(&report), [(Severity::Warning, Code::PreconditionUnestablished)], "{report:#?}");
    assert_eq!(report.diagnostics[0].literal.as_deref(), Some("(at p1 l2)"));
    // A guard on the path establishes it.
    let (_, report) = analyze_tree(sequence([condition("(at p1 l2)"), pick("p1", "l2")]), true);
    assert_eq!(codes(&report), [], "{report:#?}");
    // The h² invariants make it impossible right after picking p1 from l1.
    let (_, report) = analyze_tree(sequence([pick("p1", "l1"), condition("(at p1 l2)")]), true);
    assert_eq!(codes(&report), [(Severity::Error, Code::UnsatisfiableGuard)], "{report:#?}");
}

#[test]
fn interfering_parallel_children_and_missing_models() {
    let tree = sequence([parallel(2, [pick("p1", "l1"), pick("p2", "l2")]), place("p1", "l2")]);
    let (_, report) = analyze_tree(tree, false);
    let found = codes(&report);
    assert_eq!(
        found,
        [
            (Severity::Warning, Code::MissingModel),
            (Severity::Warning, Code::ParallelInterference),
            (Severity::Warning, Code::ParallelInterference)
        ],
        "{report:#?}"
    );
    assert!(report.diagnostics[1].message.contains("deletes (free), which"), "{}", report.diagnostics[0].message);
}

#[test]
fn an_action_undoing_a_promised_effect_is_an_error() {
    let promised = model(&[], &["(at p1 l2)"], &[]);
    let tree = sequence([pick("p1", "l1"), place("p1", "l2"), pick("p1", "l2"), place("p1", "l1")]).model(promised);
    let (_, report) = analyze_tree(tree, false);
    assert_eq!(codes(&report), [(Severity::Error, Code::UndoesPromisedEffect)], "{report:#?}");
    assert_eq!(
        report.diagnostics[0].message,
        "`pick(p1, l2)` #3 deletes (at p1 l2), which `place(p1, l2)` #2 achieved and the sequence's model promises"
    );
}

#[test]
fn structural_rules() {
    let mut document =
        TreeDocument::single("Main", sequence([parallel(3, [pick("p1", "l1")]), umbra_engine::tree::build::subtree("Nowhere")]).build());
    let dsn = NodeSpec::new(NodeKind::DynamicSequence).with_children([parallel(1, [pick("p1", "l1")]), place("p1", "l1")]);
    document.trees.insert("Dsn".into(), dsn.build());
    let mut phast = fallback([sequence([condition("(free)")]).label("approach")]).build();
    phast.metadata.insert("umbra:phast".into(), "true".into());
    document.trees.insert("Phast".into(), phast);
    document.trees.insert("Bad".into(), sequence([condition("(and (free)")]).build());
    document.main_tree = Some("Main".into());
    let report = analyze(&AnalysisInput::new(&document));
    let found: BTreeSet<(String, Code)> = report.diagnostics.iter().map(|d| (d.node.as_ref().unwrap().tree.clone(), d.code)).collect();
    let expected: BTreeSet<(String, Code)> = [
        ("Main", Code::Structure),
        ("Main", Code::UnresolvedSubtree),
        ("Dsn", Code::DsnNesting),
        ("Phast", Code::PhastStructure),
        ("Bad", Code::ConditionSyntax),
    ]
    .into_iter()
    .map(|(tree, code)| (tree.to_owned(), code))
    .collect();
    assert!(expected.is_subset(&found), "{found:?}");
    let syntax = report.diagnostics.iter().find(|d| d.code == Code::ConditionSyntax).unwrap();
    assert!(syntax.message.contains("1:1: expected `)` to close this `(`"), "{}", syntax.message);
}

#[test]
fn recursion_is_reported_once_per_cycle_entry() {
    let mut document = TreeDocument::single("A", sequence([umbra_engine::tree::build::subtree("B")]).build());
    document.trees.insert("B".into(), sequence([umbra_engine::tree::build::subtree("A")]).build());
    let report = analyze(&AnalysisInput::new(&document));
    let cycles: Vec<&str> = report.diagnostics.iter().filter(|d| d.code == Code::RecursiveSubtree).map(|d| d.message.as_str()).collect();
    assert_eq!(cycles, ["SubTrees reference each other in a cycle: A → B → A", "SubTrees reference each other in a cycle: B → A → B"]);
}

/// The context after a SubTree's success is computed through its tree: a tree outside the
/// cycle whose second child enters it used to recurse through the cycle without end (a stack
/// overflow found by fuzzing BT.CPP XML).
#[test]
fn a_subtree_cycle_entered_after_a_sibling_is_reported_not_recursed_into() {
    use umbra_engine::tree::build::subtree;
    let mut document = TreeDocument::single("Main", sequence([subtree("Loop"), subtree("Loop")]).build());
    document.trees.insert("Loop".into(), sequence([action("pick", &["p1"]), subtree("Loop")]).build());
    let report = analyze(&AnalysisInput::new(&document));
    let cycles: Vec<&str> = report.diagnostics.iter().filter(|d| d.code == Code::RecursiveSubtree).map(|d| d.message.as_str()).collect();
    assert_eq!(cycles, ["SubTrees reference each other in a cycle: Loop → Loop"]);
}

/// Naming the leaf of a composite child that needs an undone literal follows children whose
/// model needs it; through a SubTree cycle it used to loop forever (a hang found by fuzzing).
#[test]
fn the_leaf_needing_an_undone_literal_is_found_without_looping_through_a_cycle() {
    use umbra_engine::tree::build::subtree;
    let mut document =
        TreeDocument::single("Main", sequence([action("drop", &[]).model(model(&[], &[], &["(p)"])), subtree("Loop")]).build());
    document.trees.insert("Loop".into(), subtree("Loop").model(model(&["(p)"], &[], &[])).build());
    let report = analyze(&AnalysisInput::new(&document));
    assert!(report.diagnostics.iter().any(|d| d.code == Code::RecursiveSubtree), "{report:#?}");
}

#[test]
fn reports_render_as_text_json_and_sarif() {
    let (document, report) = analyze_tree(sequence([condition("(holding p1)"), condition("(free)")]), true);
    let text = report.to_text(&document, Some("tree.json"), &umbra_engine::analysis::NodeLocations::new());
    assert!(
        text.starts_with(
            "tree.json: error[unsatisfiable-guard]: condition (free) can never succeed here\n  at Main: Sequence #0 › ? (free) #2\n"
        ),
        "{text}"
    );
    assert!(text.contains("  because not both (free) and (holding p1) (inferred mutex, h²)\n"), "{text}");
    let json: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
    assert_eq!(json["diagnostics"][0]["code"], "unsatisfiable-guard");
    let sarif: serde_json::Value =
        serde_json::from_str(&report.to_sarif(&document, Some("tree.json"), &umbra_engine::analysis::NodeLocations::new(), "0.1.0"))
            .unwrap();
    assert_eq!(sarif["version"], "2.1.0");
    assert_eq!(sarif["runs"][0]["results"][0]["ruleId"], "unsatisfiable-guard");
    assert_eq!(sarif["runs"][0]["results"][0]["level"], "error");
    assert_eq!(sarif["runs"][0]["tool"]["driver"]["rules"][0]["id"], "unsatisfiable-guard");
}

#[test]
fn decorators_shape_what_a_subtree_can_return() {
    // ForceFailure never succeeds: what follows it in a sequence is dead.
    let tree = sequence([decorate(NodeKind::ForceFailure, pick("p1", "l1")), place("p1", "l1")]);
    let (_, report) = analyze_tree(tree, false);
    assert_eq!(codes(&report), [(Severity::Warning, Code::DeadBranch)], "{report:#?}");
    // A reactive sequence is analysed like a memory one within a tick.
    let mut spec = sequence([condition("(holding p1)"), condition("(free)")]);
    spec.node.kind = NodeKind::Sequence { mode: SequenceMode::Reactive };
    let (_, report) = analyze_tree(spec, true);
    assert_eq!(codes(&report), [(Severity::Error, Code::UnsatisfiableGuard)]);
}

#[test]
fn declared_invariants_from_document_metadata() {
    let mut document = TreeDocument::single("Main", sequence([condition("(holding p1)"), condition("(holding p2)")]).build());
    document.metadata.insert("invariant:one-part".into(), "(not (and (holding p1) (holding p2)))".into());
    let report = analyze(&AnalysisInput::new(&document));
    assert_eq!(codes(&report), [(Severity::Error, Code::UnsatisfiableGuard)], "{report:#?}");
    assert!(report.diagnostics[0].explanation.iter().any(|e| e.source == ExplanationSource::DeclaredInvariant
        && e.text == "(not (and (holding p1) (holding p2))) (declared invariant `one-part`)"));
    document.metadata.insert("invariant:broken".into(), "(not (holding p1)".into());
    let report = analyze(&AnalysisInput::new(&document));
    assert!(report.diagnostics.iter().any(|d| d.code == Code::ConditionSyntax && d.message.starts_with("declared invariant `broken`")));
}

#[test]
fn runtime_metadata_the_executor_cannot_use_is_a_warning() {
    let mut dsn = NodeSpec::new(NodeKind::DynamicSequence).with_children([pick("p1", "l1")]);
    dsn.node.metadata.insert("umbra:reach_m".to_owned(), "far".to_owned());
    dsn.node.metadata.insert("umbra:wait_for_world".to_owned(), "yes".to_owned());
    let mut han = umbra_engine::tree::build::human_action("place-screws", &["s1"]);
    han.node.metadata.insert("umbra:duration_secs".to_owned(), "-2".to_owned());
    let (_, report) = analyze_tree(sequence([dsn, han]), false);
    let messages: Vec<&str> = report.diagnostics.iter().filter(|d| d.code == Code::Structure).map(|d| d.message.as_str()).collect();
    assert_eq!(messages.len(), 3, "{messages:?}");
    assert!(messages.iter().any(|m| m.contains("`umbra:reach_m` is \"far\"; expected a positive number")), "{messages:?}");
    assert!(messages.iter().any(|m| m.contains("expected `true` or `false`")), "{messages:?}");
    assert!(messages.iter().any(|m| m.contains("`umbra:duration_secs` is \"-2\"; expected a number ≥ 0")), "{messages:?}");
}
