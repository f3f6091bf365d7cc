//! Dynamic Sequence Nodes (thesis §6.2.4): the corrected Alg 7 on the lamp example, run-time
//! reordering from the KB, the STRIPS check over candidate orders and the failure reason.

#![allow(clippy::unwrap_used)]

use nalgebra::{Isometry3, Translation3};
use umbra_engine::analysis::NodeModel;
use umbra_engine::analysis::models::ModelOrigin;
use umbra_engine::dsn::search::OrderMethod;
use umbra_engine::dsn::{CostNode, DsnModel, UnitSpec};
use umbra_engine::exec::{BehaviorRegistry, Executor, LeafContext};
use umbra_engine::tree::NodeKind;
use umbra_engine::tree::build::{NodeSpec, action, sequence};
use umbra_engine::{ActionModel, KnowledgeBase, Status, TreeDocument};

fn pick(part: &str, location: &str) -> ActionModel {
    ActionModel::parse(
        &["(free)", &format!("(at {part} {location})")],
        &[&format!("(holding {part})")],
        &[&format!("(at {part} {location})"), "(free)"],
    )
    .unwrap()
}

fn place(part: &str, location: &str) -> ActionModel {
    ActionModel::parse(&[&format!("(holding {part})")], &["(free)", &format!("(at {part} {location})")], &[&format!("(holding {part})")])
        .unwrap()
}

fn unit(name: &str, model: ActionModel) -> UnitSpec {
    UnitSpec { children: 0..1, model: NodeModel::from_action_model(model, ModelOrigin::Given), cost: CostNode::Free, name: name.to_owned() }
}

#[test]
fn alg7_corrected_makes_pick_after_pick_infeasible_and_place_after_pick_feasible() {
    let mut kb = KnowledgeBase::new();
    let units = vec![unit("pick p1", pick("p1", "l1")), unit("pick p2", pick("p2", "l2")), unit("place p1", place("p1", "fixture"))];
    let model = DsnModel::new(units, &[], &[], 1.0, &mut kb);
    assert!(!model.may_follow(0, 1), "pick deletes (free), which the next pick needs");
    assert!(!model.may_follow(1, 0));
    assert!(model.may_follow(0, 2), "pick p1 → place p1");
    assert!(model.may_follow(2, 1), "place frees the gripper for the next pick");
    // The graph: the end-effector reaches every unit; of the 6 unit edges only the two
    // between the picks are infeasible.
    assert_eq!(model.graph().node_count(), 4);
    assert_eq!(model.graph().edge_count(), 3 + 4);
    // The printed lines 3/7 test del(v1) ∩ pre(v1): non-empty for every pick, so every edge
    // touching a pick would be removed — and a pick must come first.
    for model in [pick("p1", "l1"), pick("p2", "l2")] {
        let pre: Vec<_> = model.pre.iter().map(|literal| literal.atom.clone()).collect();
        assert!(model.del.iter().any(|atom| pre.contains(atom)));
    }
}

/// A world-less lamp: actions apply their model to the KB and move `(pose ee)` to their target.
fn lamp_registry() -> BehaviorRegistry<()> {
    let mut registry = BehaviorRegistry::new();
    for name in ["pick", "place"] {
        registry.register_action_fn(name, |ctx: &mut LeafContext<'_, ()>| {
            if apply_model(ctx) == Status::Failure {
                return Status::Failure;
            }
            let target = ctx.call.args[1].clone();
            if let Some(pose) = ctx.kb.pose("pose", &[&target]) {
                ctx.kb.set_pose("pose", &["ee"], pose);
            }
            Status::Success
        });
    }
    registry
}

fn at(x: f64, y: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(x, y, 0.0), nalgebra::UnitQuaternion::identity())
}

fn bring(part: &str, location: &str) -> NodeSpec {
    sequence([
        action("pick", &[part, location]).model(pick(part, location)),
        action("place", &[part, "fixture"]).model(place(part, "fixture")),
    ])
    .label(format!("bring {part}"))
}

fn lamp_kb(locations: &[(f64, f64)]) -> KnowledgeBase {
    let mut kb = KnowledgeBase::new();
    kb.assert_atom("free", &[]);
    for (i, &(x, y)) in locations.iter().enumerate() {
        let (part, location) = (format!("p{}", i + 1), format!("l{}", i + 1));
        kb.assert_atom("at", &[&part, &location]);
        kb.set_pose("pose", &[&location], at(x, y));
    }
    kb.set_pose("pose", &["fixture"], at(0.0, 0.0));
    kb.set_pose("pose", &["ee"], at(0.0, 0.0));
    kb
}

fn lamp_dsn(parts: usize) -> TreeDocument {
    let children: Vec<NodeSpec> = (1..=parts).map(|i| bring(&format!("p{i}"), &format!("l{i}"))).collect();
    TreeDocument::single("Lamp", NodeSpec::new(NodeKind::DynamicSequence).with_children(children).build())
}

fn ran_units(executor: &Executor<()>) -> Vec<String> {
    let state = executor.dsn_states().next().unwrap();
    state.done.iter().chain(state.planned).map(|&unit| state.model.units()[unit].name.clone()).collect()
}

#[test]
fn the_dsn_starts_with_the_part_that_saves_most_travel_and_finishes() {
    let document = lamp_dsn(4);
    let mut kb = lamp_kb(&[(0.9, 0.0), (0.1, 0.0), (0.5, 0.3), (0.3, 0.1)]);
    kb.set_pose("pose", &["fixture"], at(1.0, 0.0));
    let mut executor = Executor::new(&document, &lamp_registry(), &mut kb).unwrap();
    // Every unit succeeds in one tick here, so one tick runs the whole DSN.
    assert_eq!(executor.tick(&mut kb, &mut ()), Status::Success);
    // After the first part every "bring" starts and ends at the fixture, so only the first
    // choice changes the travel: the part near the end-effector and far from the fixture.
    assert_eq!(ran_units(&executor)[0], "bring p2");
    let state = executor.dsn_states().next().unwrap();
    assert_eq!(state.done.len(), 4);
    assert!(state.planned.is_empty());
    assert_eq!(state.method, Some(OrderMethod::Exact));
    assert_eq!(state.choices, 4, "ordered on entry and after each of the first three units");
    assert!((1..=4).all(|i| kb.holds("at", &[&format!("p{i}"), "fixture"])));
}

/// An inspection round: `inspect(l)` moves the end-effector to `l`; each takes two ticks.
fn inspection(points: usize) -> (TreeDocument, BehaviorRegistry<()>) {
    let children: Vec<NodeSpec> = (1..=points).map(|i| action("inspect", &[&format!("l{i}")]).label(format!("inspect l{i}"))).collect();
    let document = TreeDocument::single("Round", NodeSpec::new(NodeKind::DynamicSequence).with_children(children).build());
    let mut registry = BehaviorRegistry::new();
    let mut started = false;
    registry.register_action_fn("inspect", move |ctx: &mut LeafContext<'_, ()>| {
        if !std::mem::replace(&mut started, true) {
            return Status::Running;
        }
        started = false;
        let pose = ctx.kb.pose("pose", &[&ctx.call.args[0]]).unwrap();
        ctx.kb.set_pose("pose", &["ee"], pose);
        Status::Success
    });
    (document, registry)
}

#[test]
fn a_point_moved_at_run_time_changes_the_next_child() {
    let (document, registry) = inspection(3);
    let run = |move_point: bool| {
        let mut kb = KnowledgeBase::new();
        kb.set_pose("pose", &["ee"], at(0.0, 0.0));
        for (i, x) in [0.1, 0.4, 0.7].into_iter().enumerate() {
            kb.set_pose("pose", &[&format!("l{}", i + 1)], at(x, 0.0));
        }
        let mut executor = Executor::new(&document, &registry, &mut kb).unwrap();
        assert_eq!(executor.tick(&mut kb, &mut ()), Status::Running, "inspecting l1");
        assert_eq!(executor.dsn_states().next().unwrap().planned, [0, 1, 2], "l1, then l2, then l3");
        if move_point {
            // l3's fixture is moved right behind the end-effector while l1 is being inspected.
            kb.set_pose("pose", &["l3"], at(0.0, 0.05));
        }
        assert_eq!(executor.tick(&mut kb, &mut ()), Status::Running, "l1 done, the next one started");
        ran_units(&executor)
    };
    assert_eq!(run(false), ["inspect l1", "inspect l2", "inspect l3"]);
    assert_eq!(run(true), ["inspect l1", "inspect l3", "inspect l2"], "the move is weighed when l1 is done");
}

#[test]
fn the_strips_check_rejects_a_pairwise_feasible_but_globally_infeasible_order() {
    // consume-p: deletes (p), adds (q); needs-q: needs (q); needs-p: needs (p). Every pairwise
    // edge but consume-p → needs-p is feasible, so "consume-p, needs-q, needs-p" is a path of
    // the feasibility graph — and the cheapest — but needs-p finds (p) gone.
    // Each leaf's target is the pose of its argument, its own name.
    let leaf = |name: &str, pre: &[&str], add: &[&str], del: &[&str]| {
        action(name, &[name]).model(ActionModel::parse(pre, add, del).unwrap()).label(name.to_owned())
    };
    let tree = NodeSpec::new(NodeKind::DynamicSequence)
        .with_children([
            leaf("needs-p", &["(p)"], &[], &[]),
            leaf("consume-p", &[], &["(q)"], &["(p)"]),
            leaf("needs-q", &["(q)"], &[], &[]),
        ])
        .build();
    let document = TreeDocument::single("Main", tree);
    let mut registry = BehaviorRegistry::new();
    registry.set_default_action(|_| Ok(Box::new(ApplyModel) as Box<dyn umbra_engine::exec::ActionBehavior<()>>));
    let mut kb = KnowledgeBase::new();
    kb.assert_atom("p", &[]);
    kb.set_pose("pose", &["ee"], at(0.0, 0.0));
    for (name, x) in [("needs-p", 0.9), ("consume-p", 0.1), ("needs-q", 0.2)] {
        kb.set_pose("pose", &[name], at(x, 0.0));
    }
    let mut executor = Executor::new(&document, &registry, &mut kb).unwrap();
    assert_eq!(executor.tick(&mut kb, &mut ()), Status::Success);
    let state = executor.dsn_states().next().unwrap();
    let names: Vec<&str> = state.done.iter().map(|&unit| state.model.units()[unit].name.as_str()).collect();
    assert_eq!(names, ["needs-p", "consume-p", "needs-q"]);
    assert_eq!(state.strips_rejections, 1, "the first choice, the cheapest path, failed the simulation");
}

#[test]
fn no_feasible_order_fails_the_dsn_with_a_reason_and_ticks_no_child() {
    let tree = NodeSpec::new(NodeKind::DynamicSequence)
        .with_children([
            action("needs-p", &[]).model(ActionModel::parse(&["(p)"], &[], &[]).unwrap()).label("needs-p"),
            action("needs-q", &[]).model(ActionModel::parse(&["(q)"], &[], &[]).unwrap()).label("needs-q"),
        ])
        .build();
    let document = TreeDocument::single("Main", tree);
    let mut registry = BehaviorRegistry::new();
    registry.set_default_action(|_| Ok(Box::new(ApplyModel) as Box<dyn umbra_engine::exec::ActionBehavior<()>>));
    let mut kb = KnowledgeBase::new();
    kb.assert_atom("p", &[]);
    let mut executor = Executor::new(&document, &registry, &mut kb).unwrap();
    assert_eq!(executor.tick(&mut kb, &mut ()), Status::Failure);
    let state = executor.dsn_states().next().unwrap();
    let reason = state.failure.unwrap();
    assert!(reason.contains("`needs-q` needs (q)"), "{reason}");
    assert!(executor.instances().skip(1).all(|instance| instance.ticked_at == 0), "no child was ticked");
}

/// Checks the node's model and applies it.
struct ApplyModel;

impl umbra_engine::exec::ActionBehavior<()> for ApplyModel {
    fn tick(&mut self, ctx: &mut LeafContext<'_, ()>) -> Status {
        apply_model(ctx)
    }
}

/// FAILURE unless the node's model's preconditions hold; else applies its effects: SUCCESS.
fn apply_model(ctx: &mut LeafContext<'_, ()>) -> Status {
    let model = ctx.model.cloned().unwrap_or_default();
    for literal in &model.pre {
        let args: Vec<&str> = literal.atom.args.iter().map(String::as_str).collect();
        if ctx.kb.holds(&literal.atom.predicate, &args) != literal.positive {
            return Status::Failure;
        }
    }
    for atom in &model.del {
        ctx.kb.retract_atom(&atom.predicate, &atom.args.iter().map(String::as_str).collect::<Vec<_>>());
    }
    for atom in &model.add {
        ctx.kb.assert_atom(&atom.predicate, &atom.args.iter().map(String::as_str).collect::<Vec<_>>());
    }
    Status::Success
}
