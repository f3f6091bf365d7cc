//! Tick semantics: every row of thesis Table 2.1, every branch of the corrected Alg 8–10, the
//! reactive variants, each decorator, halting and observation.

#![allow(clippy::unwrap_used)]

mod common;

use common::{Probe, run};
use umbra_engine::exec::Executor;
use umbra_engine::model::ActionModel;
use umbra_engine::tree::build::{
    action, condition, decorate, fallback, human_action, inverter, parallel, reactive_fallback, reactive_sequence, sequence, subtree,
};
use umbra_engine::tree::{NodeKind, SequenceMode};
use umbra_engine::{KnowledgeBase, Status, TreeDocument};

// ---- Table 2.1 ---------------------------------------------------------------------------

#[test]
fn action_returns_success_failure_or_running_as_its_behaviour_says() {
    let probe = Probe::new(&[("a", "RRSF")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(action("a", &[]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 4), "RRSF");
}

#[test]
fn condition_returns_success_or_failure_from_the_kb_and_never_running() {
    let probe = Probe::new(&[]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(condition("(light-on)"), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 1), "F");
    kb.assert_atom("light-on", &[]);
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
}

#[test]
fn sequence_succeeds_iff_all_succeed_fails_iff_one_fails_runs_otherwise() {
    let probe = Probe::new(&[("a", "S"), ("b", "S")]);
    let mut kb = KnowledgeBase::new();
    let mut all = probe.executor(sequence([action("a", &[]), action("b", &[])]), &mut kb);
    assert_eq!(run(&mut all, &mut kb, 1), "S");

    let probe = Probe::new(&[("a", "S"), ("b", "F"), ("c", "S")]);
    let mut one_fails = probe.executor(sequence([action("a", &[]), action("b", &[]), action("c", &[])]), &mut kb);
    assert_eq!(run(&mut one_fails, &mut kb, 1), "F");
    assert_eq!(probe.take_ticks(), "a b", "a failing child stops the sequence");

    let probe = Probe::new(&[("a", "S"), ("b", "R")]);
    let mut running = probe.executor(sequence([action("a", &[]), action("b", &[])]), &mut kb);
    assert_eq!(run(&mut running, &mut kb, 1), "R");
}

#[test]
fn fallback_succeeds_iff_one_succeeds_fails_iff_all_fail_runs_otherwise() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("a", "F"), ("b", "S"), ("c", "S")]);
    let mut one = probe.executor(fallback([action("a", &[]), action("b", &[]), action("c", &[])]), &mut kb);
    assert_eq!(run(&mut one, &mut kb, 1), "S");
    assert_eq!(probe.take_ticks(), "a b", "the first success stops the fallback");

    let probe = Probe::new(&[("a", "F"), ("b", "F")]);
    let mut none = probe.executor(fallback([action("a", &[]), action("b", &[])]), &mut kb);
    assert_eq!(run(&mut none, &mut kb, 1), "F");

    let probe = Probe::new(&[("a", "F"), ("b", "R")]);
    let mut running = probe.executor(fallback([action("a", &[]), action("b", &[])]), &mut kb);
    assert_eq!(run(&mut running, &mut kb, 1), "R");
}

#[test]
fn parallel_succeeds_at_m_successes_fails_at_n_minus_m_plus_one_failures() {
    let mut kb = KnowledgeBase::new();
    // N = 3, m = 2: S iff ≥ 2 succeed.
    let probe = Probe::new(&[("a", "S"), ("b", "R"), ("c", "S")]);
    let mut two_succeed = probe.executor(parallel(2, [action("a", &[]), action("b", &[]), action("c", &[])]), &mut kb);
    assert_eq!(run(&mut two_succeed, &mut kb, 1), "S");
    assert_eq!(probe.take_halts(), "b", "the still-running child is halted");

    // F iff N − m + 1 = 2 fail.
    let probe = Probe::new(&[("a", "F"), ("b", "R"), ("c", "F")]);
    let mut two_fail = probe.executor(parallel(2, [action("a", &[]), action("b", &[]), action("c", &[])]), &mut kb);
    assert_eq!(run(&mut two_fail, &mut kb, 1), "F");

    // One failure is not yet enough: RUNNING.
    let probe = Probe::new(&[("a", "F"), ("b", "R"), ("c", "S")]);
    let mut undecided = probe.executor(parallel(2, [action("a", &[]), action("b", &[]), action("c", &[])]), &mut kb);
    assert_eq!(run(&mut undecided, &mut kb, 1), "R");
}

#[test]
fn decorator_inverter_swaps_success_and_failure_and_passes_running_and_paused() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("a", "SFRP")]);
    let mut executor = probe.executor(inverter(action("a", &[])), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 4), "FSRP");
}

// ---- Alg 8: sequence with PAUSED --------------------------------------------------------------

#[test]
fn memory_sequence_resumes_at_the_running_child_without_reticking_earlier_children() {
    let probe = Probe::new(&[("a", "S"), ("b", "RRS"), ("c", "S")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(sequence([action("a", &[]), action("b", &[]), action("c", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 3), "RRS");
    assert_eq!(probe.take_ticks(), "a b b b c");
}

#[test]
fn memory_sequence_returns_paused_and_resumes_at_the_paused_child() {
    let probe = Probe::new(&[("a", "S"), ("h", "PPS"), ("c", "S")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(sequence([action("a", &[]), action("h", &[]), action("c", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 3), "PPS");
    assert_eq!(probe.take_ticks(), "a h h h c", "Alg 8 line 7: the loop starts at child_index");
}

#[test]
fn memory_sequence_restarts_from_the_first_child_after_success_and_after_failure() {
    let probe = Probe::new(&[("a", "S"), ("b", "SF")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(sequence([action("a", &[]), action("b", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 3), "SFF");
    assert_eq!(probe.take_ticks(), "a b a b a b", "lines 3–5: a finished sequence restarts at child 1");
}

#[test]
fn sequence_with_memory_across_failure_resumes_at_the_failed_child() {
    let probe = Probe::new(&[("a", "S"), ("b", "FS")]);
    let mut kb = KnowledgeBase::new();
    let spec = sequence([action("a", &[]), action("b", &[])]);
    let mut spec = spec;
    spec.node.kind = NodeKind::Sequence { mode: SequenceMode::MemoryAcrossFailure };
    let mut executor = probe.executor(spec, &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "FS");
    assert_eq!(probe.take_ticks(), "a b b");
}

#[test]
fn reactive_sequence_restarts_every_tick_and_halts_the_running_child_when_a_guard_fails() {
    let probe = Probe::new(&[("move", "R")]);
    let mut kb = KnowledgeBase::new();
    kb.assert_atom("battery-ok", &[]);
    let mut executor = probe.executor(reactive_sequence([condition("(battery-ok)"), action("move", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "RR");
    assert_eq!(probe.take_ticks(), "move move");
    kb.retract_atom("battery-ok", &[]);
    assert_eq!(run(&mut executor, &mut kb, 1), "F");
    assert_eq!(probe.take_halts(), "move", "the earlier child changed its result: halt the running one");
}

#[test]
fn reactive_sequence_restarts_at_the_first_child_after_paused() {
    let probe = Probe::new(&[("a", "S"), ("h", "PS")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(reactive_sequence([action("a", &[]), action("h", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "PS");
    assert_eq!(probe.take_ticks(), "a h a h", "errata Alg 8/9: reactive variants restart at child 1");
}

// ---- Alg 9: fallback with PAUSED --------------------------------------------------------------

#[test]
fn memory_fallback_ticks_the_ith_child_and_returns_paused_of_a_child() {
    let probe = Probe::new(&[("robot", "F"), ("human", "PPS"), ("never", "S")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(fallback([action("robot", &[]), action("human", &[]), action("never", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 3), "PPS");
    // Errata Alg 9 line 7: tick(f.children[i]), not tick(c); resume at child_index.
    assert_eq!(probe.take_ticks(), "robot human human human");
}

#[test]
fn memory_fallback_moves_on_after_a_failure_and_restarts_after_finishing() {
    let probe = Probe::new(&[("a", "F"), ("b", "RF")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(fallback([action("a", &[]), action("b", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 3), "RFF");
    assert_eq!(probe.take_ticks(), "a b b a b");
}

#[test]
fn reactive_fallback_halts_a_running_later_child_when_an_earlier_child_succeeds() {
    let probe = Probe::new(&[("search", "R")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(reactive_fallback([condition("(found)"), action("search", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "RR");
    kb.assert_atom("found", &[]);
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
    assert_eq!(probe.take_halts(), "search");
}

// ---- Alg 10: parallel with PAUSED -------------------------------------------------------------

#[test]
fn parallel_ticks_all_children_on_the_first_tick() {
    // The printed Alg 10 ticks children only inside `if p.paused` (never on a first tick).
    let probe = Probe::new(&[("a", "R"), ("b", "R")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(parallel(2, [action("a", &[]), action("b", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 1), "R");
    assert_eq!(probe.take_ticks(), "a b");
}

#[test]
fn parallel_keeps_running_while_a_child_runs_and_skips_paused_children() {
    let probe = Probe::new(&[("robot", "RRS"), ("human", "P")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(parallel(2, [action("robot", &[]), action("human", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "RR");
    assert_eq!(probe.take_ticks(), "robot human robot", "a paused child is not re-ticked");
    // The robot finishes; only the paused human remains: the parallel is PAUSED.
    assert_eq!(run(&mut executor, &mut kb, 1), "P");
    assert_eq!(probe.take_ticks(), "robot");
    assert!(executor.is_paused());
    // Still paused without a resume: nothing is ticked but the finished robot again.
    probe.script("human", "S");
    assert_eq!(run(&mut executor, &mut kb, 1), "P");
    assert_eq!(probe.take_ticks(), "robot");
    // The dispatcher resumes the tree: the human child is ticked again and succeeds.
    executor.resume();
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
    assert_eq!(probe.take_ticks(), "robot human");
}

#[test]
fn parallel_returns_paused_only_if_all_remaining_children_are_paused() {
    let probe = Probe::new(&[("h1", "P"), ("h2", "P"), ("r", "R")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(parallel(3, [action("h1", &[]), action("h2", &[]), action("r", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 1), "R");
    probe.script("r", "S");
    assert_eq!(run(&mut executor, &mut kb, 1), "P");
}

#[test]
fn parallel_with_paused_children_still_fails_when_too_many_fail() {
    let probe = Probe::new(&[("h", "P"), ("a", "RF"), ("b", "RF")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(parallel(2, [action("h", &[]), action("a", &[]), action("b", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "RF", "N − F = 1 < m = 2");
    assert_eq!(probe.take_halts(), "h", "the paused child is halted when the parallel finishes");
}

#[test]
fn parallel_succeeds_with_a_paused_child_once_enough_children_succeed() {
    let probe = Probe::new(&[("h", "P"), ("a", "RS")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(parallel(1, [action("h", &[]), action("a", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "RS");
}

// ---- Human Action Nodes -----------------------------------------------------------------------

fn han_with_effects() -> umbra_engine::tree::build::NodeSpec {
    human_action("place-screws", &[]).model(ActionModel::parse(&[], &["(in-place s1)"], &[]).unwrap())
}

#[test]
fn human_action_without_behaviour_is_paused_until_its_effects_appear() {
    let probe = Probe::new(&[("fasten", "S")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(sequence([han_with_effects(), action("fasten", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "PP");
    kb.assert_atom("in-place", &["s1"]);
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
    assert_eq!(probe.take_ticks(), "fasten");
}

#[test]
fn human_action_in_a_parallel_waits_for_resume_after_its_effects_appear() {
    let probe = Probe::new(&[("fasten-other", "RS")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(parallel(2, [han_with_effects(), action("fasten-other", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "RP");
    kb.assert_atom("in-place", &["s1"]);
    assert_eq!(run(&mut executor, &mut kb, 1), "P", "perception updated the KB but the rule has not fired");
    executor.resume();
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
}

#[test]
fn human_action_without_behaviour_or_model_is_a_compile_error() {
    let probe = Probe::new(&[]);
    let mut kb = KnowledgeBase::new();
    let document = TreeDocument::single("Main", human_action("remove-lamp", &[]).build());
    let error = Executor::new(&document, &probe.registry, &mut kb).err().unwrap();
    assert!(error.to_string().contains("human action `remove-lamp` needs a registered behaviour"), "{error}");
}

// ---- Decorators -------------------------------------------------------------------------------

#[test]
fn repeat_reticks_a_synchronous_child_within_the_tick_and_fails_on_failure() {
    let probe = Probe::new(&[("a", "S")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(decorate(NodeKind::Repeat { times: Some(3) }, action("a", &[])), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
    assert_eq!(probe.take_ticks(), "a a a");

    let probe = Probe::new(&[("a", "SRSF")]);
    let mut executor = probe.executor(decorate(NodeKind::Repeat { times: Some(3) }, action("a", &[])), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "RF");
}

/// BT.CPP 4: a Repeat whose child finished synchronously yields, and the root is ticked again
/// within the same tick, so a reactive ancestor re-checks its guard between the cycles.
#[test]
fn a_yielding_repeat_lets_a_reactive_ancestor_recheck_its_guard_between_cycles_within_the_tick() {
    let probe = Probe::new(&[("guard", "SSF"), ("a", "S")]);
    let mut kb = KnowledgeBase::new();
    let spec = reactive_sequence([action("guard", &[]), decorate(NodeKind::Repeat { times: Some(3) }, action("a", &[]))]);
    let mut executor = probe.executor(spec, &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 1), "F", "the guard failed before the third cycle, in the same tick");
    assert_eq!(probe.take_ticks(), "guard a guard a guard");
    assert_eq!(executor.tick_count(), 1);
}

/// BT.CPP 4's SequenceWithMemory keeps its place through a halt: halted by a reactive parent,
/// it resumes at the child it was at, not at the first.
#[test]
fn sequence_with_memory_resumes_where_it_was_after_a_halt() {
    let probe = Probe::new(&[("guard", "SFS"), ("a", "S"), ("b", "R")]);
    let mut kb = KnowledgeBase::new();
    let mut memory = sequence([action("a", &[]), action("b", &[])]);
    memory.node.kind = NodeKind::Sequence { mode: SequenceMode::MemoryAcrossFailure };
    let mut executor = probe.executor(reactive_sequence([action("guard", &[]), memory]), &mut kb);
    // Tick 1: a succeeds, the sequence yields, the re-ticked guard fails and halts it.
    assert_eq!(run(&mut executor, &mut kb, 3), "FRR");
    assert_eq!(probe.take_ticks(), "guard a guard guard b guard b", "after the halt it goes on at b, not a");
}

#[test]
fn repeat_forever_yields_running_after_each_success() {
    let probe = Probe::new(&[("a", "S")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(decorate(NodeKind::Repeat { times: None }, action("a", &[])), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 3), "RRR");
    assert_eq!(probe.take_ticks(), "a a a");
}

#[test]
fn retry_until_success_retries_up_to_n_attempts() {
    let probe = Probe::new(&[("a", "FFS")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(decorate(NodeKind::RetryUntilSuccess { attempts: Some(3) }, action("a", &[])), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
    assert_eq!(probe.take_ticks(), "a a a");

    let probe = Probe::new(&[("a", "F")]);
    let mut executor = probe.executor(decorate(NodeKind::RetryUntilSuccess { attempts: Some(3) }, action("a", &[])), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 1), "F");
    assert_eq!(probe.take_ticks(), "a a a");

    let probe = Probe::new(&[("a", "F")]);
    let mut executor = probe.executor(decorate(NodeKind::RetryUntilSuccess { attempts: None }, action("a", &[])), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "RR");
}

#[test]
fn force_success_and_force_failure_override_finished_statuses_only() {
    let probe = Probe::new(&[("a", "FSR")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(decorate(NodeKind::ForceSuccess, action("a", &[])), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 3), "SSR");

    let probe = Probe::new(&[("a", "SFR")]);
    let mut executor = probe.executor(decorate(NodeKind::ForceFailure, action("a", &[])), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 3), "FFR");
}

#[test]
fn timeout_halts_and_fails_a_child_still_running_after_n_ticks() {
    let probe = Probe::new(&[("slow", "R")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(decorate(NodeKind::Timeout { ticks: 3 }, action("slow", &[])), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 5), "RRRFR", "runs 3 ticks, fails on the 4th without ticking it, then starts afresh");
    assert_eq!(probe.take_halts(), "slow");

    let probe = Probe::new(&[("quick", "RS")]);
    let mut executor = probe.executor(decorate(NodeKind::Timeout { ticks: 3 }, action("quick", &[])), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "RS");
    assert_eq!(probe.take_halts(), "");
}

#[test]
fn delta_decorator_ticks_its_condition_only_in_its_phase() {
    // A PHAST-shaped tree: phase `approach` moves to phase `pour` once `(near cup)` holds.
    let probe = Probe::new(&[("guide", "S"), ("tilt", "S")]);
    let mut kb = KnowledgeBase::new();
    let delta = |phase: &str, guard: &str| decorate(NodeKind::Delta { phase: phase.to_owned() }, condition(guard));
    let tree = fallback([
        sequence([delta("approach", "(near cup)"), action("tilt", &[])]).label("pour"),
        sequence([fallback([delta("p0", "(and)"), delta("approach", "(and)")]), action("guide", &[])]).label("approach"),
    ]);
    let mut executor = probe.executor(tree, &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
    assert_eq!(probe.take_ticks(), "guide", "in p0 only the approach phase is enabled");
    kb.assert_atom("near", &["cup"]);
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
    assert_eq!(probe.take_ticks(), "tilt", "δ_approach((near cup)) fires in phase approach");
    kb.retract_atom("near", &["cup"]);
    assert_eq!(run(&mut executor, &mut kb, 1), "F", "phase pour has no outgoing edge: no δ fires");
    assert_eq!(probe.take_ticks(), "");
}

// ---- Halting, SubTrees, observation -----------------------------------------------------------

#[test]
fn halting_the_executor_halts_running_leaves_and_makes_nodes_idle() {
    let probe = Probe::new(&[("a", "R")]);
    let mut kb = KnowledgeBase::new();
    let mut executor = probe.executor(sequence([action("a", &[])]), &mut kb);
    run(&mut executor, &mut kb, 1);
    let root = executor.instance(0).unwrap();
    assert_eq!(root.status, Some(Status::Running));
    executor.halt(&mut kb, &mut ());
    assert_eq!(probe.take_halts(), "a");
    assert!(executor.instances().all(|instance| instance.status.is_none()));
}

#[test]
fn subtrees_are_inlined_and_statuses_are_observable_per_tree() {
    let probe = Probe::new(&[("a", "S"), ("b", "R")]);
    let mut kb = KnowledgeBase::new();
    let mut document = TreeDocument::single("Main", sequence([action("a", &[]), subtree("Sub")]).build());
    document.trees.insert("Sub".to_owned(), sequence([action("b", &[])]).build());
    let mut executor = Executor::new(&document, &probe.registry, &mut kb).unwrap();
    executor.record_trace();
    assert_eq!(run(&mut executor, &mut kb, 1), "R");
    let sub_root = document.trees["Sub"].root().unwrap();
    assert_eq!(executor.status_of("Sub", sub_root), Some(Status::Running));
    let main_root = document.trees["Main"].root().unwrap();
    assert_eq!(executor.status_of("Main", main_root), Some(Status::Running));
    let statuses: String = executor.trace().iter().map(|event| event.status.unwrap().letter()).collect();
    assert_eq!(statuses, "SRRRR", "a, b, Sub root, SubTree node, Main root (children report first)");
}

#[test]
fn recursive_and_unknown_subtrees_are_compile_errors() {
    let probe = Probe::new(&[]);
    let mut kb = KnowledgeBase::new();
    let mut document = TreeDocument::single("Main", sequence([subtree("Loop"), subtree("Missing")]).build());
    document.trees.insert("Loop".to_owned(), sequence([subtree("Main")]).build());
    let error = Executor::new(&document, &probe.registry, &mut kb).err().unwrap().to_string();
    assert!(error.contains("SubTree `Main` is recursive (Main → Loop → Main)"), "{error}");
    assert!(error.contains("SubTree `Missing` names no tree"), "{error}");
}

#[test]
fn compile_errors_list_every_problem_with_the_node() {
    let registry = umbra_engine::exec::BehaviorRegistry::<()>::new();
    let mut kb = KnowledgeBase::new();
    let tree = sequence([action("undefined-action", &[]), condition("(and (free) (at ?x))"), parallel(3, [action("AlwaysSuccess", &[])])]);
    let document = TreeDocument::single("Main", tree.build());
    let error = Executor::new(&document, &registry, &mut kb).err().unwrap();
    assert_eq!(error.problems.len(), 3, "{error}");
    let text = error.to_string();
    assert!(text.contains("node #1: no behaviour is registered for action `undefined-action`"), "{text}");
    assert!(text.contains("1:17: expected a variable bound by `forall`/`exists` (`?x` is unbound), found `?x`"), "{text}");
    assert!(text.contains("parallel threshold m = 3 must satisfy 1 ≤ m ≤ N = 1"), "{text}");
}
