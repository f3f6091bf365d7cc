//! Property tests of the guard-satisfiability machinery against brute-force enumeration of all
//! states, on random small domains (≤ 12 ground atoms):
//! 1. the SAT path (Tseitin + CDCL under assumptions) answers exactly like enumerating every
//!    assignment, for random constraint sets (1000 cases);
//! 2. every h² invariant holds in every state reachable by breadth-first search (1000 cases);
//! 3. every unsatisfiable-guard, tautology and dead-branch verdict of the analysis is confirmed
//!    by executing the tree over the exact set of reachable states (1000 cases).

#![allow(clippy::unwrap_used)]

use std::collections::{BTreeMap, BTreeSet};

use proptest::prelude::*;
use umbra_engine::analysis::invariants::{StripsAction, StripsTask, infer_invariants};
use umbra_engine::analysis::prop::Prop;
use umbra_engine::analysis::sat::{Answer, BruteForce, Group, SatSolver};
use umbra_engine::analysis::{AnalysisInput, Code, analyze};
use umbra_engine::model::{ActionModel, Literal, ModelAtom};
use umbra_engine::tree::build::{NodeSpec, action, condition, fallback, inverter, sequence};
use umbra_engine::{NodeKind, Tree, TreeDocument};

/// A tiny deterministic generator so each case is a function of one seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }

    fn chance(&mut self, percent: u64) -> bool {
        self.below(100) < percent
    }
}

fn random_prop(rng: &mut Rng, variables: u32, depth: u32) -> Prop {
    if depth == 0 || rng.chance(35) {
        let var = Prop::Var(rng.below(u64::from(variables)) as u32);
        return if rng.chance(50) { var } else { var.negate() };
    }
    let arity = 1 + rng.below(3) as usize;
    let items: Vec<Prop> = (0..arity).map(|_| random_prop(rng, variables, depth - 1)).collect();
    match rng.below(3) {
        0 => Prop::And(items),
        1 => Prop::Or(items),
        _ => Prop::Not(Box::new(Prop::And(items))),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn sat_agrees_with_brute_force(seed in 1_u64..u64::MAX) {
        let mut rng = Rng(seed);
        let variables = 1 + rng.below(12) as u32;
        let mut sat = SatSolver::new();
        let mut brute = BruteForce::default();
        let groups: Vec<(Group, Group)> = (0..=rng.below(8))
            .map(|_| {
                let prop = random_prop(&mut rng, variables, 3);
                (sat.add_group(&prop), brute.add_group(&prop))
            })
            .collect();
        for _ in 0..4 {
            let active: Vec<usize> = (0..groups.len()).filter(|_| rng.chance(60)).collect();
            let sat_groups: Vec<Group> = active.iter().map(|&i| groups[i].0).collect();
            let brute_groups: Vec<Group> = active.iter().map(|&i| groups[i].1).collect();
            let expected = brute.solve(&brute_groups).unwrap();
            let answer = sat.solve(&sat_groups);
            prop_assert_eq!(answer.is_sat(), expected);
            if let Answer::Unsatisfiable(core) = answer {
                // The core alone is unsatisfiable too.
                let core_brute: Vec<Group> = core.iter().map(|g| groups[sat_groups.iter().position(|s| s == g).map_or(0, |p| active[p])].1).collect();
                prop_assert_eq!(brute.solve(&core_brute), Some(false));
            }
        }
    }
}

/// A random task over atoms `(a0)` … `(aN)`.
fn random_task(rng: &mut Rng) -> (usize, StripsTask, Vec<ActionModel>) {
    let atoms = 2 + rng.below(11) as usize;
    let name = |i: usize| ModelAtom::new(&format!("a{i}"), &[]);
    let pick = |rng: &mut Rng, percent: u64| -> Vec<usize> { (0..atoms).filter(|_| rng.chance(percent)).collect() };
    let init: BTreeSet<ModelAtom> = pick(rng, 40).into_iter().map(name).collect();
    let mut actions = Vec::new();
    let mut models = Vec::new();
    for index in 0..=rng.below(6) {
        let pre = pick(rng, 20);
        let add = pick(rng, 20);
        let del: Vec<usize> = pick(rng, 20).into_iter().filter(|d| !add.contains(d)).collect();
        actions.push(StripsAction {
            name: format!("act{index}"),
            pre: pre.iter().map(|&i| name(i)).collect(),
            add: add.iter().map(|&i| name(i)).collect(),
            del: del.iter().map(|&i| name(i)).collect(),
            may_del: Vec::new(),
        });
        models.push(ActionModel {
            pre: pre.iter().map(|&i| Literal::pos(name(i))).collect(),
            add: add.iter().map(|&i| name(i)).collect(),
            del: del.iter().map(|&i| name(i)).collect(),
        });
    }
    (atoms, StripsTask { init, actions, vocabulary: BTreeSet::new() }, models)
}

type State = u32;

fn apply(state: State, action: &StripsAction) -> Option<State> {
    let index = |atom: &ModelAtom| atom.predicate[1..].parse::<u32>().unwrap();
    if !action.pre.iter().all(|atom| state >> index(atom) & 1 == 1) {
        return None;
    }
    let mut next = state;
    for atom in &action.del {
        next &= !(1 << index(atom));
    }
    for atom in &action.add {
        next |= 1 << index(atom);
    }
    Some(next)
}

fn reachable(task: &StripsTask) -> BTreeSet<State> {
    let start: State = task.init.iter().map(|atom| 1 << atom.predicate[1..].parse::<u32>().unwrap()).sum();
    let mut seen = BTreeSet::from([start]);
    let mut frontier = vec![start];
    while let Some(state) = frontier.pop() {
        for action in &task.actions {
            if let Some(next) = apply(state, action)
                && seen.insert(next)
            {
                frontier.push(next);
            }
        }
    }
    seen
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn h2_invariants_hold_in_every_reachable_state(seed in 1_u64..u64::MAX) {
        let mut rng = Rng(seed);
        let (_, task, _) = random_task(&mut rng);
        let invariants = infer_invariants(&task);
        let holds = |state: State, atom: &ModelAtom| state >> atom.predicate[1..].parse::<u32>().unwrap() & 1 == 1;
        for state in reachable(&task) {
            for (a, b) in &invariants.mutexes {
                prop_assert!(!(holds(state, a) && holds(state, b)), "mutex {} {} violated in {:b}", a, b, state);
            }
            for atom in &invariants.unreachable {
                prop_assert!(!holds(state, atom));
            }
            for atom in &invariants.always_true {
                prop_assert!(holds(state, atom));
            }
        }
    }
}

/// A random tree of conditions (random literal conjunctions) and the task's actions.
fn random_tree(rng: &mut Rng, atoms: usize, models: &[ActionModel], depth: u32) -> NodeSpec {
    let literal = |rng: &mut Rng| {
        let atom = format!("(a{})", rng.below(atoms as u64));
        if rng.chance(50) { atom } else { format!("(not {atom})") }
    };
    if depth == 0 || rng.chance(30) {
        if !models.is_empty() && rng.chance(30) {
            let index = rng.below(models.len() as u64) as usize;
            return action(&format!("act{index}"), &[]).model(models[index].clone());
        }
        let parts: Vec<String> = (0..=rng.below(2)).map(|_| literal(rng)).collect();
        return condition(&format!("(and {})", parts.join(" ")));
    }
    let children: Vec<NodeSpec> = (0..=rng.below(3)).map(|_| random_tree(rng, atoms, models, depth - 1)).collect();
    match rng.below(5) {
        0 | 1 => sequence(children),
        2 | 3 => fallback(children),
        _ => inverter(children.into_iter().next().unwrap()),
    }
}

/// Exact execution over sets of concrete states: which states reach each condition, and with
/// the condition true / false. Failed actions may or may not have taken effect.
struct Exact<'a> {
    tree: &'a Tree,
    actions: &'a [StripsAction],
    seen: BTreeMap<umbra_engine::NodeId, (bool, bool, bool)>,
}

impl Exact<'_> {
    fn run(&mut self, id: umbra_engine::NodeId, states: &BTreeSet<State>) -> (BTreeSet<State>, BTreeSet<State>) {
        let node = self.tree.get(id).unwrap();
        let entry = self.seen.entry(id).or_insert((false, false, false));
        entry.0 |= !states.is_empty();
        match &node.kind {
            NodeKind::Condition { formula } => {
                let literals =
                    umbra_engine::analysis::models::conjunctive_literals(&umbra_engine::logic::parse_formula(formula).unwrap()).unwrap();
                let holds =
                    |state: State| literals.iter().all(|l| (state >> l.atom.predicate[1..].parse::<u32>().unwrap() & 1 == 1) == l.positive);
                let success: BTreeSet<State> = states.iter().copied().filter(|&s| holds(s)).collect();
                let failure: BTreeSet<State> = states.iter().copied().filter(|&s| !holds(s)).collect();
                let entry = self.seen.get_mut(&id).unwrap();
                entry.1 |= !success.is_empty();
                entry.2 |= !failure.is_empty();
                (success, failure)
            }
            NodeKind::Action(call) => {
                let index: usize = call.name[3..].parse().unwrap();
                let success: BTreeSet<State> = states.iter().filter_map(|&s| apply(s, &self.actions[index])).collect();
                let failure: BTreeSet<State> = states.iter().copied().chain(success.iter().copied()).collect();
                (success, failure)
            }
            NodeKind::Inverter => {
                let (success, failure) = self.run(node.children()[0], states);
                (failure, success)
            }
            NodeKind::Sequence { .. } => {
                let mut current = states.clone();
                let mut failures = BTreeSet::new();
                for &child in node.children() {
                    let (success, failure) = self.run(child, &current);
                    failures.extend(failure);
                    current = success;
                }
                (current, failures)
            }
            NodeKind::Fallback { .. } => {
                let mut current = states.clone();
                let mut successes = BTreeSet::new();
                for &child in node.children() {
                    let (success, failure) = self.run(child, &current);
                    successes.extend(success);
                    current = failure;
                }
                (successes, current)
            }
            other => panic!("unexpected {other:?}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn analysis_verdicts_are_confirmed_by_exact_execution(seed in 1_u64..u64::MAX) {
        let mut rng = Rng(seed);
        let (atoms, task, models) = random_task(&mut rng);
        let spec = random_tree(&mut rng, atoms, &models, 3);
        let document = TreeDocument::single("T", spec.build());
        let tree = &document.trees["T"];
        let invariants = infer_invariants(&task);
        let mut input = AnalysisInput::new(&document);
        input.inferred_invariants = Some(&invariants);
        let report = analyze(&input);
        let mut exact = Exact { tree, actions: &task.actions, seen: BTreeMap::new() };
        exact.run(tree.root().unwrap(), &reachable(&task));
        for diagnostic in &report.diagnostics {
            let (reached, can_succeed, can_fail) = exact.seen.get(&diagnostic.node.as_ref().unwrap().node).copied().unwrap_or((false, false, false));
            match diagnostic.code {
                Code::UnsatisfiableGuard => prop_assert!(!can_succeed, "{} but a reachable state satisfies it", diagnostic.message),
                Code::TautologicalGuard => prop_assert!(!can_fail, "{} but a reachable state falsifies it", diagnostic.message),
                Code::DeadBranch => prop_assert!(!reached, "{} but a reachable state ticks it", diagnostic.message),
                _ => {}
            }
            for dead in &diagnostic.dead {
                let reached = exact.seen.get(&dead.node).is_some_and(|entry| entry.0);
                prop_assert!(!reached, "{} but {} is ticked in some reachable state", diagnostic.message, dead.node);
            }
        }
    }
}

/// The random trees above really produce every kind of verdict (so the property test checks
/// something), and h² finds mutexes in the random tasks.
#[test]
fn random_cases_exercise_every_verdict() {
    let mut counts: BTreeMap<Code, usize> = BTreeMap::new();
    let mut mutexes = 0;
    for seed in 1..2000_u64 {
        let mut rng = Rng(seed * 7919);
        let (atoms, task, models) = random_task(&mut rng);
        let spec = random_tree(&mut rng, atoms, &models, 3);
        let document = TreeDocument::single("T", spec.build());
        let invariants = infer_invariants(&task);
        mutexes += invariants.mutexes.len();
        let mut input = AnalysisInput::new(&document);
        input.inferred_invariants = Some(&invariants);
        for diagnostic in analyze(&input).diagnostics {
            *counts.entry(diagnostic.code).or_default() += 1;
        }
    }
    for code in [Code::UnsatisfiableGuard, Code::TautologicalGuard, Code::DeadBranch, Code::PreconditionUndone] {
        assert!(counts.get(&code).copied().unwrap_or(0) > 10, "{code:?}: {counts:?}");
    }
    assert!(mutexes > 100, "{mutexes}");
}
