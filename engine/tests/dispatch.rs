//! The HRC dispatcher (thesis §6.3, eq 6.8): rules from Table 6.2's PDDL effects, trees paused
//! at a HAN and resumed there when — and only when — the rule fires, the robot working on other
//! trees meanwhile, human-first fallbacks timing out, and the incremental matcher agreeing with
//! naive re-evaluation.

#![allow(clippy::unwrap_used)]

use std::sync::Arc;

use proptest::prelude::*;
use umbra_engine::analysis::ActionCatalog;
use umbra_engine::analysis::domain::DomainCatalog;
use umbra_engine::dispatch::rules::{NaiveMatcher, RuleLiteral, RuleMatcher, rule_literals};
use umbra_engine::dispatch::{
    DISPATCH_KEY, DURATION_KEY, DispatchEvent, DispatchListError, Dispatcher, Policy, TreeList, dispatch_list, dispatch_value,
};
use umbra_engine::exec::{BehaviorRegistry, Executor, LeafContext};
use umbra_engine::kb::ATOM_LOG_CAPACITY;
use umbra_engine::pddl::{TypedObjects, parse_domain, parse_problem};
use umbra_engine::tree::LeafCall;
use umbra_engine::tree::build::{NodeSpec, action, fallback, human_action, sequence};
use umbra_engine::{ActionModel, KnowledgeBase, Status, TreeDocument};

const DOMAIN: &str = include_str!("../../assets/domains/screwing.pddl");
const PROBLEM: &str = include_str!("../../assets/domains/screwing_problem.pddl");

fn catalog() -> DomainCatalog {
    let domain = parse_domain(DOMAIN).unwrap();
    let problem = parse_problem(PROBLEM).unwrap();
    let objects = TypedObjects::new(&domain, Some(&problem)).unwrap();
    DomainCatalog::new(Arc::new(domain), objects)
}

fn domain_model(call: &LeafCall) -> Option<ActionModel> {
    catalog().model(call).ok().flatten().map(|model| model.model)
}

fn texts(literals: &[RuleLiteral]) -> Vec<&str> {
    literals.iter().map(|literal| literal.text.as_str()).collect()
}

#[test]
fn eq_6_8_rules_come_from_the_effects_of_table_6_2() {
    let mut kb = KnowledgeBase::new();
    let place = domain_model(&LeafCall::new("place-screws", &["s1", "s2", "s3"])).unwrap();
    assert_eq!(texts(&rule_literals(&place, &mut kb)), ["(in-place s1)", "(in-place s2)", "(in-place s3)"]);
    let remove = domain_model(&LeafCall::new("remove-lamp", &[])).unwrap();
    assert_eq!(texts(&rule_literals(&remove, &mut kb)), ["(not (in-place s1))", "(not (in-place s2))", "(not (in-place s3))"]);
    // The robot's fasten has a precondition; its rule would use only the effect (fastened ?s).
    let fasten = domain_model(&LeafCall::new("fasten", &["s1"])).unwrap();
    assert_eq!(texts(&rule_literals(&fasten, &mut kb)), ["(fastened s1)"]);
}

/// The human's `place-screws(s1, s2, s3)` with its model from the domain: PAUSED until its
/// effects are perceived.
fn placing_screws() -> NodeSpec {
    let call = LeafCall::new("place-screws", &["s1", "s2", "s3"]);
    human_action("place-screws", &["s1", "s2", "s3"]).model(domain_model(&call).unwrap())
}

/// Actions that take `ticks` ticks and count how often they started.
fn registry(started: std::rc::Rc<std::cell::Cell<u32>>) -> BehaviorRegistry<()> {
    let mut registry = BehaviorRegistry::new();
    let mut left = 0;
    registry.register_action_fn("prepare", move |_: &mut LeafContext<'_, ()>| {
        started.set(started.get() + 1);
        Status::Success
    });
    registry.register_action_fn("work", move |_: &mut LeafContext<'_, ()>| {
        if left == 0 {
            left = 3;
        }
        left -= 1;
        if left == 0 { Status::Success } else { Status::Running }
    });
    registry.register_action_fn("fasten", |ctx: &mut LeafContext<'_, ()>| {
        let screw = ctx.call.args[0].clone();
        if !ctx.kb.holds("in-place", &[&screw]) {
            return Status::Failure;
        }
        ctx.kb.assert_atom("fastened", &[&screw]);
        Status::Success
    });
    registry
}

#[test]
fn a_paused_tree_resumes_at_its_han_when_the_rule_fires_and_not_before() {
    let started = std::rc::Rc::new(std::cell::Cell::new(0));
    let lamp = TreeDocument::single("Lamp", sequence([action("prepare", &[]), placing_screws(), action("fasten", &["s1"])]).build());
    let gearbox = TreeDocument::single("Gearbox", sequence([action("work", &[]), action("work", &[])]).build());
    let mut kb = KnowledgeBase::new();
    let registry = registry(started.clone());
    let mut dispatcher = Dispatcher::new(Policy::PriorityThenRoundRobin);
    // The lamp has the higher priority, so the robot starts there.
    let lamp_executor = Executor::new(&lamp, &registry, &mut kb).unwrap();
    dispatcher.add_tree("lamp", &lamp, lamp_executor, 1, &mut kb, &domain_model).unwrap();
    let gearbox_executor = Executor::new(&gearbox, &registry, &mut kb).unwrap();
    dispatcher.add_tree("gearbox", &gearbox, gearbox_executor, 0, &mut kb, &domain_model).unwrap();

    let mut now = 0;
    let mut step = |dispatcher: &mut Dispatcher<()>, kb: &mut KnowledgeBase| {
        now += 100;
        dispatcher.tick(kb, &mut (), now)
    };
    assert_eq!(step(&mut dispatcher, &mut kb), Some((0, Status::Paused)), "the lamp waits for the human");
    assert_eq!(dispatcher.take_events(), [DispatchEvent::Paused { tree: 0 }]);
    let waiting = dispatcher.waiting(0);
    assert_eq!(waiting.len(), 1);
    assert_eq!(waiting[0].unmet.len(), 3, "nothing is in place yet");
    // The robot works on the gearbox meanwhile; the human places two screws.
    assert_eq!(step(&mut dispatcher, &mut kb), Some((1, Status::Running)));
    kb.assert_atom("in-place", &["s1"]);
    kb.assert_atom("in-place", &["s2"]);
    assert_eq!(step(&mut dispatcher, &mut kb), Some((1, Status::Running)));
    assert_eq!(dispatcher.lists().next().unwrap().1, TreeList::Paused, "two of three screws: not before");
    assert_eq!(texts(&dispatcher.waiting(0)[0].unmet.iter().map(|l| (*l).clone()).collect::<Vec<_>>()), ["(in-place s3)"]);
    kb.assert_atom("in-place", &["s3"]);
    // The rule fires; the robot finishes its current gearbox action first (no preemption)…
    assert_eq!(step(&mut dispatcher, &mut kb), Some((1, Status::Running)));
    assert!(dispatcher.take_events().contains(&DispatchEvent::Resumed { tree: 0, han: 2 }));
    assert_eq!(dispatcher.lists().next().unwrap().1, TreeList::Ready);
    // … and the gearbox's next action, then returns to the lamp at the HAN.
    let mut lamp_status = None;
    for _ in 0..10 {
        if let Some((0, status)) = step(&mut dispatcher, &mut kb) {
            lamp_status = Some(status);
            break;
        }
    }
    assert_eq!(lamp_status, Some(Status::Success));
    assert_eq!(started.get(), 1, "the lamp resumed at the HAN: `prepare` did not run again");
    assert!(kb.holds("fastened", &["s1"]));
}

#[test]
fn a_human_first_fallback_hands_over_to_the_robot_after_its_timeout() {
    let mut han = placing_screws();
    han.node.metadata.insert(DURATION_KEY.to_owned(), "2".to_owned());
    let document = TreeDocument::single("Lamp", fallback([han, action("robot-places", &[])]).build());
    let mut registry = BehaviorRegistry::new();
    registry.register_action_fn("robot-places", |_: &mut LeafContext<'_, ()>| Status::Success);
    let mut kb = KnowledgeBase::new();
    let executor = Executor::new(&document, &registry, &mut kb).unwrap();
    let mut dispatcher = Dispatcher::new(Policy::default());
    dispatcher.add_tree("lamp", &document, executor, 0, &mut kb, &domain_model).unwrap();
    assert_eq!(dispatcher.tick(&mut kb, &mut (), 0), Some((0, Status::Paused)));
    assert_eq!(dispatcher.waiting(0)[0].deadline_msec, Some(3_000), "1.5 × the 2 s the human needs");
    assert_eq!(dispatcher.tick(&mut kb, &mut (), 2_999), None, "still waiting: no tree is ready");
    assert_eq!(dispatcher.tick(&mut kb, &mut (), 3_000), Some((0, Status::Success)), "the robot's branch ran");
    let events = dispatcher.take_events();
    assert!(
        events.iter().any(
            |event| matches!(event, DispatchEvent::RobotTakesOver { task, waited_msec: 3_000, .. } if task == "place-screws(s1, s2, s3)")
        ),
        "{events:?}"
    );
}

#[test]
fn a_document_names_its_dispatched_trees_in_priority_order() {
    let mut document = TreeDocument::single("Lamp", sequence([placing_screws()]).build());
    document.trees.insert("Gearbox".to_owned(), sequence([placing_screws()]).build());
    assert_eq!(dispatch_list(&document).unwrap(), Vec::<&str>::new(), "no key: the main tree runs alone");
    for value in ["Lamp Gearbox", " Lamp,Gearbox ", "Lamp, Gearbox"] {
        document.metadata.insert(DISPATCH_KEY.to_owned(), value.to_owned());
        assert_eq!(dispatch_list(&document).unwrap(), ["Lamp", "Gearbox"], "{value:?}");
    }
    document.metadata.insert(DISPATCH_KEY.to_owned(), dispatch_value(["Gearbox", "Lamp"]));
    assert_eq!(dispatch_list(&document).unwrap(), ["Gearbox", "Lamp"]);
    document.metadata.insert(DISPATCH_KEY.to_owned(), "Lamp Drawer".to_owned());
    let error = dispatch_list(&document).unwrap_err();
    assert_eq!(error, DispatchListError::UnknownTree { name: "Drawer".to_owned(), known: "Gearbox, Lamp".to_owned() });
    assert!(error.to_string().contains("`umbra:dispatch` names `Drawer`"), "{error}");
    document.metadata.insert(DISPATCH_KEY.to_owned(), "Lamp Gearbox Lamp".to_owned());
    assert_eq!(dispatch_list(&document).unwrap_err(), DispatchListError::Duplicate("Lamp".to_owned()));

    // The static check reports the unusable list as an error about the document.
    let report = umbra_engine::analysis::analyze(&umbra_engine::analysis::AnalysisInput::new(&document));
    let found: Vec<_> = report.diagnostics.iter().filter(|d| d.message.contains("umbra:dispatch")).collect();
    assert_eq!(found.len(), 1, "{:?}", report.diagnostics);
    assert!(found[0].node.is_none() && found[0].severity == umbra_engine::analysis::Severity::Error);
}

#[test]
fn a_han_without_any_model_is_refused() {
    let document = TreeDocument::single("Main", human_action("wave", &[]).build());
    let mut registry = BehaviorRegistry::new();
    registry.register_human_action("wave", |_| Ok(Box::new(Waits) as Box<dyn umbra_engine::exec::ActionBehavior<()>>));
    let mut kb = KnowledgeBase::new();
    let executor = Executor::new(&document, &registry, &mut kb).unwrap();
    let mut dispatcher = Dispatcher::new(Policy::default());
    let error = dispatcher.add_tree("main", &document, executor, 0, &mut kb, &|_| None).err().unwrap();
    assert!(error.contains("`wave` has no model"), "{error}");
}

struct Waits;

impl umbra_engine::exec::ActionBehavior<()> for Waits {
    fn tick(&mut self, _ctx: &mut LeafContext<'_, ()>) -> Status {
        Status::Paused
    }
}

#[derive(Clone, Debug)]
enum Op {
    Set(usize, bool),
    Arm(usize),
    Disarm(usize),
    Update,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        4 => (0..8_usize, any::<bool>()).prop_map(|(atom, value)| Op::Set(atom, value)),
        2 => (0..12_usize).prop_map(Op::Arm),
        1 => (0..12_usize).prop_map(Op::Disarm),
        2 => Just(Op::Update),
    ]
}

fn rule_set() -> impl Strategy<Value = Vec<Vec<(usize, bool)>>> {
    prop::collection::vec(prop::collection::vec((0..8_usize, any::<bool>()), 0..4), 12)
}

fn literals(rule: &[(usize, bool)], kb: &mut KnowledgeBase) -> Vec<RuleLiteral> {
    rule.iter()
        .map(|&(atom, positive)| RuleLiteral { key: vec![kb.intern(&format!("a{atom}"))].into(), positive, text: format!("a{atom}") })
        .collect()
}

fn sorted(fired: &[u32]) -> Vec<u32> {
    let mut fired = fired.to_vec();
    fired.sort_unstable();
    fired
}

proptest! {
    #[test]
    fn incremental_and_naive_matching_agree(rules in rule_set(), ops in prop::collection::vec(op(), 0..80)) {
        let mut kb = KnowledgeBase::new();
        let (mut incremental, mut naive) = (RuleMatcher::new(), NaiveMatcher::new());
        for rule in &rules {
            let literals = literals(rule, &mut kb);
            incremental.add_rule(literals.clone());
            naive.add_rule(literals);
        }
        for op in ops {
            match op {
                Op::Set(atom, value) => kb.set_atom(&format!("a{atom}"), &[], value),
                Op::Arm(rule) => {
                    incremental.arm(rule as u32, &kb);
                    naive.arm(rule as u32);
                }
                Op::Disarm(rule) => {
                    incremental.disarm(rule as u32);
                    naive.disarm(rule as u32);
                }
                Op::Update => prop_assert_eq!(sorted(incremental.update(&kb)), sorted(naive.update(&kb))),
            }
        }
        prop_assert_eq!(sorted(incremental.update(&kb)), sorted(naive.update(&kb)));
    }
}

#[test]
fn the_matcher_rereads_its_rules_when_the_kb_log_has_moved_on() {
    let mut kb = KnowledgeBase::new();
    let mut matcher = RuleMatcher::new();
    let rule = matcher.add_rule(literals(&[(0, true), (1, false)], &mut kb));
    kb.assert_atom("a1", &[]);
    matcher.arm(rule, &kb);
    assert!(matcher.update(&kb).is_empty());
    kb.assert_atom("a0", &[]);
    kb.retract_atom("a1", &[]);
    // More changes than the log keeps, on an atom no rule watches.
    for i in 0..=ATOM_LOG_CAPACITY {
        kb.set_atom("noise", &[], i.is_multiple_of(2));
    }
    assert!(kb.atom_changes_since(0).is_err());
    assert_eq!(matcher.update(&kb), [rule]);
}
