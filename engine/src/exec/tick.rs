//! Tick semantics: thesis Table 2.1, with PAUSED handled per the corrected Alg 8–10.

use super::plan::{ChildRange, LeafRuntime, PhaseRef, Plan, PlanIndex, PlanNode, PlanOp};
use super::registry::{ConditionContext, LeafContext};
use super::scripting::ScriptFailure;
use super::trace::TraceEvent;
use crate::blackboard::Blackboard;
use crate::kb::KnowledgeBase;
use crate::logic::CompiledFormula;
use crate::status::Status;
use crate::tree::{FallbackMode, SequenceMode};

/// Run-time state of one plan node.
// Independent flags, each read where its doc says (a bit set would only hide them).
#[allow(clippy::struct_excessive_bools)]
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct NodeState {
    /// Status returned by the last tick; `None` = idle (never ticked, halted or reset).
    pub status: Option<Status>,
    /// Memory composites: the child to resume at.
    pub child_index: u32,
    /// Repeat / Retry counters, and what other nodes count (their docs say).
    pub counter: u32,
    /// Set when the node returned PAUSED; cleared when it returns anything else, is halted,
    /// or the executor is resumed (Alg 10: a parallel does not re-tick paused children).
    pub paused: bool,
    /// Tick number of the last tick (0 = never).
    pub ticked_at: u64,
    /// `IfThenElse` / `WhileDoElse` whose condition, a stateful action, finished while BT.CPP
    /// does not reset it: the action answers its last status without running again until the
    /// node finishes a branch or is halted ([`super::builtins`]).
    pub condition_stale: bool,
    /// A control or decorator that returned SKIPPED because its children were skipped: BT.CPP
    /// set it RUNNING as its tick began and does not store SKIPPED, so it stays RUNNING — its
    /// parent halts it later (running its `_onHalted`), and before its next tick only its
    /// `_while` is checked.
    pub held_running: bool,
    /// `WasEntryUpdated`, `SkipUnlessUpdated`, `WaitValueUpdate`: the watched entry's update
    /// count when the node last looked (kept through halts, as BT.CPP keeps it).
    pub updates_seen: u64,
    /// A child of a `ParallelAll` that finished since the parallel started: not ticked again
    /// until the parallel finishes or is halted.
    pub parallel_done: bool,
    /// `Sleep`, `Delay`, `Timeout`: when the node's time is up, on the executor's clock.
    pub deadline_msec: u64,
    /// A Human Action Node the dispatcher gave up waiting for: its next tick halts it and
    /// returns FAILURE ([`super::Executor::give_up_human_action`]).
    pub given_up: bool,
}

impl NodeState {
    /// RUNNING or PAUSED, or held RUNNING after a skip ([`NodeState::held_running`]).
    pub(super) fn is_active(self) -> bool {
        self.held_running || self.status.is_some_and(Status::is_active)
    }
}

/// One root tick's view of the executor: split borrows of plan (shared) and run-time state.
pub(crate) struct Ticker<'a, W> {
    pub plan: &'a Plan,
    pub state: &'a mut [NodeState],
    pub leaves: &'a mut [LeafRuntime<W>],
    pub formulas: &'a mut [CompiledFormula],
    pub barrier_values: &'a mut [f64],
    pub kb: &'a mut KnowledgeBase,
    pub world: &'a mut W,
    /// BehaviorTree.CPP's blackboard, which scripts read and write.
    pub blackboard: &'a mut Blackboard,
    /// Run-time errors of scripts, in order.
    pub script_errors: &'a mut Vec<ScriptFailure>,
    pub tick: u64,
    /// The executor's clock at this tick ([`super::Executor::tick_at_msec`]).
    pub now_msec: u64,
    pub phase: PhaseRef,
    pub visited: u64,
    /// Re-ticks of finished children the Repeat / RetryUntilSuccessful loops (and wake-ups)
    /// may still make in this tick ([`crate::Limits::max_repeats_per_tick`]).
    pub repeats_left: u64,
    /// Set by a node that yielded (returned RUNNING with work left, as BehaviorTree.CPP 4's
    /// Repeat, RetryUntilSuccessful and SequenceWithMemory do after a child that started this
    /// tick finished): the executor ticks the root again within the same tick, as BT.CPP's
    /// `tickOnce` does on its wake-up signal, so reactive ancestors re-check their earlier
    /// children in between.
    pub wake_up: bool,
    pub trace: Option<&'a mut Vec<TraceEvent>>,
    /// The DSNs' run-time state and the shared ordering memory ([`super::dynamic`]).
    pub dsns: &'a mut [super::dynamic::DsnRuntime],
    pub order_search: &'a mut crate::dsn::search::OrderSearch,
    pub motion: &'a dyn crate::dsn::weigh::MotionModel<W>,
}

/// Whether BT.CPP still holds a node RUNNING that returned SKIPPED after its tick ran
/// (`state` is its state after the tick): BT.CPP does not store SKIPPED, so the node keeps the
/// status it had — RUNNING if it set itself RUNNING as its tick began ([`PlanOp::starts_running`];
/// not a `RunOnce` that is done, which skips without starting), or if it was RUNNING before.
fn holds_running_after_skip(op: PlanOp, previous: NodeState, state: NodeState) -> bool {
    let done_once = matches!(op, PlanOp::RunOnce(_)) && state.counter != 0;
    (op.starts_running() && !done_once) || (previous.is_active() && !op.is_leaf())
}

pub(super) fn children(plan: &Plan, range: ChildRange) -> &[PlanIndex] {
    &plan.children[range.start as usize..(range.start + range.len) as usize]
}

impl<W> Ticker<'_, W> {
    /// Ticks the node at `index` and records its status.
    pub fn tick_node(&mut self, index: PlanIndex) -> Status {
        let node = self.plan.nodes[index as usize];
        let previous = self.state[index as usize];
        self.visited += 1;
        let scripts = node.scripts.map(|scripts| self.plan.node_scripts[scripts as usize]);
        let (status, ticked) = match scripts.and_then(|scripts| self.pre_conditions(index, scripts, previous)) {
            Some(status) => (status, false),
            None => (self.tick_op(index, node, previous), true),
        };
        if let Some(scripts) = scripts
            && status.is_finished()
        {
            self.post_conditions(index, scripts, status);
        }
        let state = &mut self.state[index as usize];
        state.status = Some(status);
        state.paused = status == Status::Paused;
        state.held_running = status == Status::Skipped && ticked && holds_running_after_skip(node.op, previous, *state);
        state.ticked_at = self.tick;
        if let Some(trace) = self.trace.as_deref_mut() {
            trace.push(TraceEvent { tick: self.tick, instance: index, status: Some(status) });
        }
        status
    }

    /// The node's own tick (without its pre- and post-conditions).
    fn tick_op(&mut self, index: PlanIndex, node: PlanNode, previous: NodeState) -> Status {
        match node.op {
            PlanOp::Sequence(mode) => self.sequence(index, node, mode, mode == SequenceMode::MemoryAcrossFailure, previous),
            PlanOp::DynamicSequence(dsn) => self.dynamic_sequence(index, node, dsn, previous),
            PlanOp::Fallback(mode) => self.fallback(index, node, mode, false, previous),
            PlanOp::AsyncSequence => self.sequence(index, node, SequenceMode::Memory, true, previous),
            PlanOp::AsyncFallback => self.fallback(index, node, FallbackMode::Memory, true, previous),
            PlanOp::ParallelAll(threshold) => self.parallel_all(index, node, threshold),
            PlanOp::Parallel(threshold) => self.parallel(node, threshold),
            PlanOp::Inverter => match self.tick_only_child(node) {
                Status::Success => Status::Failure,
                Status::Failure => Status::Success,
                other => other,
            },
            PlanOp::ForceSuccess => match self.tick_only_child(node) {
                Status::Failure => Status::Success,
                other => other,
            },
            PlanOp::ForceFailure => match self.tick_only_child(node) {
                Status::Success => Status::Failure,
                other => other,
            },
            PlanOp::Repeat(times) => self.counted_loop(index, node, times, Status::Success),
            PlanOp::Retry(attempts) => self.counted_loop(index, node, attempts, Status::Failure),
            PlanOp::Timeout(ticks) => self.timeout(index, node, ticks, previous),
            PlanOp::Delta(phase) => {
                // δ_p(λ) ≙ (s = p) ∧ λ (thesis §6.4.4).
                if phase == self.phase {
                    self.tick_only_child(node)
                } else {
                    self.halt_children(node.children);
                    Status::Failure
                }
            }
            PlanOp::SubTree => self.tick_only_child(node),
            PlanOp::Formula(formula) => {
                if self.formulas[formula as usize].evaluate(self.kb) {
                    Status::Success
                } else {
                    Status::Failure
                }
            }
            PlanOp::Leaf(_) if self.state[index as usize].given_up => {
                self.halt(index);
                self.state[index as usize].given_up = false;
                Status::Failure
            }
            PlanOp::Leaf(leaf) => self.leaf(node, leaf),
            PlanOp::IfThenElse => self.if_then_else(index, node, previous),
            PlanOp::WhileDoElse => self.while_do_else(index, node, previous),
            PlanOp::KeepRunningUntilFailure => self.keep_running_until_failure(node),
            PlanOp::Switch(spec) => self.switch(index, node, spec, previous),
            PlanOp::RunOnce(then_skip) => self.run_once(index, node, then_skip, previous),
            PlanOp::Loop(spec) => self.loop_node(index, node, spec, previous),
            PlanOp::EntryUpdated(key, otherwise) => self.entry_updated(index, node, key, otherwise, previous),
            PlanOp::WasEntryUpdated(key) => self.was_entry_updated(index, key),
            PlanOp::UnsetBlackboard(key) => self.unset_blackboard(index, key),
            PlanOp::Sleep(spec) => self.sleep(index, spec, previous),
            PlanOp::Delay(spec) => self.delay(index, node, spec, previous),
            PlanOp::Script(program) => self.script(index, program),
            PlanOp::ScriptCondition(program) => self.script_condition(index, program),
            PlanOp::SetBlackboard(spec) => self.set_blackboard(index, spec),
            PlanOp::Precondition(program, otherwise) => self.precondition(index, node, program, otherwise, previous),
            PlanOp::Invalid => Status::Failure,
        }
    }

    /// Asks for a wake-up re-tick of the root ([`Ticker::wake_up`]); `false` when this tick's
    /// re-ticks are used up (the node then goes on without yielding).
    fn yield_for_wake_up(&mut self) -> bool {
        if self.repeats_left == 0 {
            return false;
        }
        self.repeats_left -= 1;
        self.wake_up = true;
        true
    }

    pub(super) fn tick_only_child(&mut self, node: PlanNode) -> Status {
        match children(self.plan, node.children).first() {
            Some(&child) => self.tick_node(child),
            None => Status::Failure,
        }
    }

    /// Sequence. Memory modes follow Alg 8: resume at `child_index` if the sequence is RUNNING
    /// or PAUSED, else start at the first child; return the first non-SUCCESS status. Reactive
    /// mode restarts at the first child every tick and halts a later child that was running.
    /// One that `yields` (BT.CPP's `SequenceWithMemory` and `AsyncSequence`) returns RUNNING
    /// with a wake-up after a child that started this tick succeeded.
    fn sequence(&mut self, index: PlanIndex, node: PlanNode, mode: SequenceMode, yields: bool, previous: NodeState) -> Status {
        let plan = self.plan;
        let kids = children(plan, node.children);
        if mode == SequenceMode::Reactive {
            return self.reactive(kids, Status::Success);
        }
        // SequenceWithMemory resumes where it was until it succeeds — after a failure and after
        // a halt too (BT.CPP 4 keeps its index through `halt`).
        let resume = previous.is_active() || mode == SequenceMode::MemoryAcrossFailure;
        let start = if resume { previous.child_index as usize } else { 0 };
        // `counter`: the children skipped since the sequence started (BT.CPP's `skipped_count_`).
        if !previous.is_active() {
            self.state[index as usize].counter = 0;
        }
        for (position, &child) in kids.iter().enumerate().skip(start) {
            let child_was_active = self.state[child as usize].is_active();
            let status = self.tick_node(child);
            if status == Status::Skipped {
                self.state[index as usize].counter += 1;
                continue;
            }
            if status == Status::Failure {
                // BT.CPP halts every child (SequenceWithMemory: the failed one and those after it).
                let first = if mode == SequenceMode::MemoryAcrossFailure { position } else { 0 };
                self.halt_all(&kids[first..]);
            }
            if status != Status::Success {
                self.state[index as usize].child_index = position as u32;
                return status;
            }
            if yields && !child_was_active && position + 1 < kids.len() && self.yield_for_wake_up() {
                self.state[index as usize].child_index = (position + 1) as u32;
                return Status::Running;
            }
        }
        self.finish_memory_composite(index, kids, Status::Success)
    }

    /// A reactive sequence (`passes` = SUCCESS) or fallback (`passes` = FAILURE): every tick
    /// from the first child, going on past children that return `passes` or are skipped (a
    /// skipped one held RUNNING is halted at once, as BT.CPP resets it).
    fn reactive(&mut self, kids: &[PlanIndex], passes: Status) -> Status {
        let mut all_skipped = true;
        for (position, &child) in kids.iter().enumerate() {
            let status = self.tick_node(child);
            all_skipped &= status == Status::Skipped;
            if status == Status::Skipped {
                self.halt(child);
            } else if status != passes {
                return self.end_reactive(kids, position, status);
            }
        }
        self.halt_all(kids);
        if all_skipped { Status::Skipped } else { passes }
    }

    /// A reactive sequence or fallback ends its tick at `position` with `status`: a running child
    /// stays and every other is halted (BT.CPP halts those held RUNNING after a skip); a finished
    /// one ends the node and all are halted.
    fn end_reactive(&mut self, kids: &[PlanIndex], position: usize, status: Status) -> Status {
        if status.is_active() {
            self.halt_all(&kids[..position]);
            self.halt_all(&kids[position + 1..]);
        } else {
            self.halt_all(kids);
        }
        status
    }

    /// A memory sequence or fallback that went through all its children: `finished`, or SKIPPED
    /// when every child was skipped; children held RUNNING are halted (BT.CPP resets them all).
    fn finish_memory_composite(&mut self, index: PlanIndex, kids: &[PlanIndex], finished: Status) -> Status {
        self.halt_all(kids);
        let children = kids.len();
        let state = &mut self.state[index as usize];
        let all_skipped = state.counter as usize == children;
        state.child_index = 0;
        state.counter = 0;
        if all_skipped { Status::Skipped } else { finished }
    }

    /// Fallback: Alg 9 (corrected: ticks `f.children[i]`) for memory mode; reactive mode
    /// restarts at the first child every tick and halts a later child that was running. One that
    /// `yields` (BT.CPP's `AsyncFallback`) returns RUNNING with a wake-up after a child that
    /// started this tick failed.
    fn fallback(&mut self, index: PlanIndex, node: PlanNode, mode: FallbackMode, yields: bool, previous: NodeState) -> Status {
        let plan = self.plan;
        let kids = children(plan, node.children);
        if mode == FallbackMode::Reactive {
            return self.reactive(kids, Status::Failure);
        }
        let start = if previous.is_active() { previous.child_index as usize } else { 0 };
        if !previous.is_active() {
            self.state[index as usize].counter = 0;
        }
        for (position, &child) in kids.iter().enumerate().skip(start) {
            let child_was_active = self.state[child as usize].is_active();
            match self.tick_node(child) {
                Status::Failure => {
                    if yields && !child_was_active && position + 1 < kids.len() && self.yield_for_wake_up() {
                        self.state[index as usize].child_index = (position + 1) as u32;
                        return Status::Running;
                    }
                }
                Status::Skipped => self.state[index as usize].counter += 1,
                status => {
                    if status == Status::Success {
                        self.halt_all(kids);
                    }
                    self.state[index as usize].child_index = position as u32;
                    return status;
                }
            }
        }
        self.finish_memory_composite(index, kids, Status::Failure)
    }

    /// Parallel, Alg 10 corrected: every tick, tick each child that is not itself paused (a
    /// paused child counts as PAUSED until the executor is resumed); SUCCESS iff ≥ m children
    /// succeed, FAILURE iff more than N − m fail (N − F < m), RUNNING if any child runs, else
    /// PAUSED. Children still running or paused when the parallel finishes are halted. Skipped
    /// children (BT.CPP's SKIPPED) do not count: N is the others, m at most N; all skipped is
    /// SKIPPED.
    fn parallel(&mut self, node: PlanNode, threshold: u32) -> Status {
        let plan = self.plan;
        let kids = children(plan, node.children);
        let (mut successes, mut failures, mut running, mut skipped) = (0_u32, 0_u32, 0_u32, 0_u32);
        for &child in kids {
            let status = if self.state[child as usize].paused { Status::Paused } else { self.tick_node(child) };
            match status {
                Status::Success => successes += 1,
                Status::Failure => failures += 1,
                Status::Running => running += 1,
                Status::Skipped => skipped += 1,
                Status::Paused => {}
            }
        }
        // Skipped children do not count: m applies to the others (at most all of them).
        let n = kids.len() as u32 - skipped;
        if n == 0 {
            return Status::Skipped;
        }
        let threshold = threshold.min(n);
        if successes >= threshold {
            self.halt_all(kids);
            Status::Success
        } else if n - failures < threshold {
            self.halt_all(kids);
            Status::Failure
        } else if running > 0 {
            Status::Running
        } else {
            Status::Paused
        }
    }

    /// Repeat(n) (`counted_status` = SUCCESS) and RetryUntilSuccess(n) (`counted_status` =
    /// FAILURE), the same loop with SUCCESS and FAILURE swapped: the child is re-ticked within one
    /// tick while it returns `counted_status`, until it did so `limit` times (then the decorator
    /// returns it); the other finished status ends the loop with that status. As in BT.CPP 4,
    /// after a child that started this tick finished the loop yields (RUNNING and a wake-up:
    /// the root is ticked again at once), while a child that was running loops on directly.
    /// `None` loops forever, one counted result per tick (RUNNING in between); a limit of 0
    /// returns `counted_status` at once. Once the tick's re-ticks are used up
    /// ([`Ticker::repeats_left`]) the loop returns RUNNING and goes on, with its count, at the
    /// next tick.
    fn counted_loop(&mut self, index: PlanIndex, node: PlanNode, limit: Option<u32>, counted_status: Status) -> Status {
        // The count survives a skipped child (BT.CPP keeps it); finishing and halting reset it.
        if limit == Some(0) {
            return counted_status;
        }
        loop {
            let child_was_active = children(self.plan, node.children).first().is_some_and(|&child| self.state[child as usize].is_active());
            let status = self.tick_only_child(node);
            if status == counted_status {
                let counter = &mut self.state[index as usize].counter;
                *counter = counter.saturating_add(1);
                match limit {
                    Some(n) if *counter >= n => {
                        *counter = 0;
                        return counted_status;
                    }
                    // BT.CPP yields after a child that started this tick finished; one that was
                    // already running loops on at once.
                    Some(_) if !child_was_active && self.yield_for_wake_up() => return Status::Running,
                    Some(_) if self.repeats_left == 0 => return Status::Running,
                    Some(_) => self.repeats_left -= 1,
                    None => return Status::Running,
                }
            } else {
                if status.is_finished() {
                    self.state[index as usize].counter = 0;
                }
                // BT.CPP resets a skipped child at once (halting it if it is held RUNNING).
                if status == Status::Skipped {
                    self.halt_children(node.children);
                }
                return status;
            }
        }
    }

    fn leaf(&mut self, node: PlanNode, leaf: u32) -> Status {
        let plan = self.plan;
        let info = &plan.leaf_info[leaf as usize];
        let tree = plan.tree_names[node.tree as usize].as_str();
        let (tick, scope) = (self.tick, node.scope);
        let condition_context = || ConditionContext {
            kb: &*self.kb,
            world: &*self.world,
            call: &info.call,
            node: (tree, node.node),
            tick,
            blackboard: &*self.blackboard,
            scope,
        };
        match &mut self.leaves[leaf as usize] {
            LeafRuntime::Action(behavior) | LeafRuntime::Human(behavior) => {
                let mut ctx = LeafContext {
                    kb: self.kb,
                    world: self.world,
                    call: &info.call,
                    model: info.model.as_ref(),
                    node: (tree, node.node),
                    tick: self.tick,
                    blackboard: self.blackboard,
                    scope: node.scope,
                };
                behavior.tick(&mut ctx)
            }
            LeafRuntime::HumanExpectation(formula) => {
                if self.formulas[*formula as usize].evaluate(self.kb) {
                    Status::Success
                } else {
                    Status::Paused
                }
            }
            LeafRuntime::Condition(behavior) => {
                if behavior.check(&condition_context()) {
                    Status::Success
                } else {
                    Status::Failure
                }
            }
            LeafRuntime::Barrier(function) => {
                let value = function.value(&condition_context());
                self.barrier_values[leaf as usize] = value;
                if value >= 0.0 { Status::Success } else { Status::Failure }
            }
            LeafRuntime::SharedControl(function) => {
                let mut ctx = LeafContext {
                    kb: self.kb,
                    world: self.world,
                    call: &info.call,
                    model: info.model.as_ref(),
                    node: (tree, node.node),
                    tick: self.tick,
                    blackboard: self.blackboard,
                    scope: node.scope,
                };
                function.apply(&mut ctx);
                Status::Success
            }
        }
    }

    pub(super) fn halt_children(&mut self, range: ChildRange) {
        let plan = self.plan;
        self.halt_all(children(plan, range));
    }

    pub(super) fn halt_all(&mut self, nodes: &[PlanIndex]) {
        for &node in nodes {
            self.halt(node);
        }
    }

    /// Halts a RUNNING or PAUSED node and its active descendants; they become idle. Finished
    /// nodes hold no resources and keep their last status.
    pub fn halt(&mut self, index: PlanIndex) {
        let state = self.state[index as usize];
        if !state.is_active() {
            return;
        }
        let node = self.plan.nodes[index as usize];
        self.halt_children(node.children);
        if let PlanOp::Leaf(leaf) = node.op {
            let plan = self.plan;
            let info = &plan.leaf_info[leaf as usize];
            let tree = plan.tree_names[node.tree as usize].as_str();
            if let LeafRuntime::Action(behavior) | LeafRuntime::Human(behavior) = &mut self.leaves[leaf as usize] {
                let mut ctx = LeafContext {
                    kb: self.kb,
                    world: self.world,
                    call: &info.call,
                    model: info.model.as_ref(),
                    node: (tree, node.node),
                    tick: self.tick,
                    blackboard: self.blackboard,
                    scope: node.scope,
                };
                behavior.halt(&mut ctx);
            }
        }
        // A SequenceWithMemory keeps the child it resumes at (BT.CPP 4 does not reset it on halt).
        let child_index = if matches!(node.op, PlanOp::Sequence(SequenceMode::MemoryAcrossFailure)) { state.child_index } else { 0 };
        if let PlanOp::ParallelAll(_) = node.op {
            self.forget_parallel_done(node.children);
        }
        self.state[index as usize] = NodeState {
            ticked_at: state.ticked_at,
            child_index,
            updates_seen: state.updates_seen,
            parallel_done: state.parallel_done,
            ..NodeState::default()
        };
        if let Some(scripts) = node.scripts {
            self.on_halted(index, self.plan.node_scripts[scripts as usize]);
        }
        if let Some(trace) = self.trace.as_deref_mut() {
            trace.push(TraceEvent { tick: self.tick, instance: index, status: None });
        }
    }
}
