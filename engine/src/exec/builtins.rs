//! BehaviorTree.CPP 4 built-in controls and decorators that Umbra executes with BT.CPP's own
//! semantics (checked against BT.CPP 4.8.2 by the differential harness). They are imported as
//! custom nodes of that name (`NodeKind::CustomControl` / `CustomDecorator`); the compiler turns
//! the names listed here into executable operations. The static analysis does not look inside
//! them (it says so).
//!
//! | Node | Children | Tick |
//! |---|---|---|
//! | `IfThenElse` | 2 or 3 | not reactive: the condition (first child) once, then the branch it picked until that finishes; a failed condition without a third child fails — and, as in BT.CPP, is not reset: a stateful action there answers FAILURE without running again until the node finishes a branch or is halted |
//! | `WhileDoElse` | 2 or 3 | reactive: the condition every tick; the branch not taken is halted — but, as in BT.CPP, a stateful action as the condition is not reset while the node runs: it answers its last status without running again |
//! | `KeepRunningUntilFailure` | 1 | RUNNING while the child succeeds, runs or is skipped; FAILURE when it fails |
//! | `Switch2` … `Switch6` | N + 1 | ticks the child of the first `case_i` equal to `variable` (as strings, else as integers read from the start of the text or enum names, else as reals within the single-precision epsilon), else the last child; a child it leaves while running is halted |
//! | `RunOnce` | 1 | ticks its child until it finished once; from then on SKIPPED (or, with `then_skip="false"`, the child's last status) without ticking it |
//! | `AsyncSequence` | 1 or more | `Sequence`, but after a child that started this tick succeeded it returns RUNNING and asks for a wake-up (the root is ticked again at once), so reactive ancestors check their conditions in between |
//! | `AsyncFallback` | 1 or more | the same for `Fallback`, after a child that started this tick failed |
//! | `ParallelAll` | 1 or more | ticks every child that has not finished since it started, until all finished (or were skipped in this tick): FAILURE if at least `max_failures` failed (default 1; negative: counted from the number of children), else SUCCESS |

use super::plan::{LeafRuntime, Plan, PlanIndex, PlanNode, PlanOp};
use super::tick::{NodeState, Ticker, children};
use crate::blackboard::{Blackboard, PortText, parse_flag};
use crate::status::Status;
use crate::tree::{LeafCall, NodeKind};

/// The BT.CPP controls Umbra executes, with the numbers of children BT.CPP accepts.
pub(crate) const CONTROLS: [(&str, [usize; 2]); 10] = [
    ("AsyncSequence", [1, usize::MAX]),
    ("AsyncFallback", [1, usize::MAX]),
    ("ParallelAll", [1, usize::MAX]),
    ("IfThenElse", [2, 3]),
    ("WhileDoElse", [2, 3]),
    ("Switch2", [3, 3]),
    ("Switch3", [4, 4]),
    ("Switch4", [5, 5]),
    ("Switch5", [6, 6]),
    ("Switch6", [7, 7]),
];

/// The BT.CPP decorators Umbra executes.
pub(crate) const DECORATORS: [&str; 2] = ["KeepRunningUntilFailure", "RunOnce"];

/// A `SwitchN`'s `variable` and `case_1` … `case_N` ports (a missing case matches nothing).
#[derive(Clone, Debug)]
pub(crate) struct SwitchSpec {
    variable: Option<PortText>,
    cases: Vec<Option<PortText>>,
}

/// The operation of a BT.CPP built-in control or decorator with `children` children.
pub(crate) fn builtin_op(kind: &NodeKind, children: usize, plan: &mut Plan) -> Result<PlanOp, String> {
    let (NodeKind::CustomControl(call) | NodeKind::CustomDecorator(call)) = kind else {
        return Err("not a BehaviorTree.CPP built-in".to_owned());
    };
    if let NodeKind::CustomDecorator(_) = kind {
        return match call.name.as_str() {
            "RunOnce" => run_once(call),
            _ => Ok(PlanOp::KeepRunningUntilFailure),
        };
    }
    let counts = CONTROLS.iter().find(|(name, _)| *name == call.name).map_or([0, 0], |(_, counts)| *counts);
    if !(counts[0]..=counts[1]).contains(&children) {
        return Err(if counts[0] == counts[1] {
            format!("`{}` needs {} children ({} cases and the default), not {children}", call.name, counts[0], counts[0] - 1)
        } else if counts[1] == usize::MAX {
            format!("`{}` needs at least {} child", call.name, counts[0])
        } else {
            format!("`{}` needs {} or {} children, not {children}", call.name, counts[0], counts[1])
        });
    }
    Ok(match call.name.as_str() {
        "AsyncSequence" => PlanOp::AsyncSequence,
        "AsyncFallback" => PlanOp::AsyncFallback,
        "ParallelAll" => PlanOp::ParallelAll(parallel_all_threshold(call, children)?),
        "IfThenElse" => PlanOp::IfThenElse,
        "WhileDoElse" => PlanOp::WhileDoElse,
        _ => {
            let cases = (1..children).map(|case| call.ports.get(&format!("case_{case}")).map(|value| PortText::of(value))).collect();
            plan.switches.push(SwitchSpec { variable: call.ports.get("variable").map(|value| PortText::of(value)), cases });
            PlanOp::Switch((plan.switches.len() - 1) as u32)
        }
    })
}

/// `ParallelAll`'s failure threshold from `max_failures` (default 1; a negative count is
/// counted from the number of children, `-1` being all of them).
fn parallel_all_threshold(call: &LeafCall, children: usize) -> Result<u32, String> {
    let children = i64::try_from(children).unwrap_or(i64::MAX);
    let threshold = match call.ports.get("max_failures") {
        None => 1,
        Some(text) => {
            let count = leading_integer(text).ok_or_else(|| format!("`max_failures` is {text:?}; expected an integer"))?;
            if count < 0 { (children + count + 1).max(0) } else { count }
        }
    };
    match u32::try_from(threshold) {
        Ok(threshold) if i64::from(threshold) <= children => Ok(threshold),
        _ => Err(format!("`max_failures` is {threshold}, more than the {children} children: `ParallelAll` could never fail")),
    }
}

fn run_once(call: &LeafCall) -> Result<PlanOp, String> {
    match call.ports.get("then_skip") {
        None => Ok(PlanOp::RunOnce(true)),
        Some(text) => parse_flag(text).map(PlanOp::RunOnce).ok_or_else(|| format!("`then_skip` is {text:?}; expected true or false")),
    }
}

/// BT.CPP's `CheckStringEquality`: the same text, or the same integer (read from the start of
/// each text, or an enum name), or reals within the single-precision epsilon.
fn switch_matches(variable: &str, case: &str, board: &Blackboard) -> bool {
    if variable == case {
        return true;
    }
    let integer = |text: &str| board.enum_value(text).or_else(|| leading_integer(text));
    if let (Some(a), Some(b)) = (integer(variable), integer(case))
        && a == b
    {
        return true;
    }
    matches!((leading_real(variable), leading_real(case)), (Some(a), Some(b)) if (a - b).abs() <= f64::from(f32::EPSILON))
}

/// The integer at the start of `text` (C++'s `std::from_chars` into an `int`: an optional `-`,
/// then digits).
pub(super) fn leading_integer(text: &str) -> Option<i64> {
    let digits = text.strip_prefix('-').unwrap_or(text);
    let length = digits.bytes().take_while(u8::is_ascii_digit).count();
    if length == 0 {
        return None;
    }
    text[..text.len() - digits.len() + length].parse::<i32>().ok().map(i64::from)
}

/// The real at the start of `text` (the longest prefix of number characters that reads as one,
/// or `inf`, `infinity` or `nan` in any case, with a sign: as C's `strtod` reads it).
pub(super) fn leading_real(text: &str) -> Option<f64> {
    let trimmed = text.trim_start();
    let unsigned = trimmed.strip_prefix(['+', '-']).unwrap_or(trimmed);
    for word in ["infinity", "inf", "nan"] {
        if unsigned.get(..word.len()).is_some_and(|start| start.eq_ignore_ascii_case(word)) {
            return trimmed[..trimmed.len() - unsigned.len() + word.len()].parse().ok();
        }
    }
    let run = trimmed.bytes().take_while(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E')).count();
    (1..=run).rev().find_map(|end| trimmed[..end].parse::<f64>().ok())
}

/// A BT.CPP status port (`SUCCESS`, `FAILURE`, `RUNNING` or `SKIPPED`, as BT.CPP spells them).
pub(crate) fn parse_status_name(text: &str) -> Option<Status> {
    Some(match text {
        "SUCCESS" => Status::Success,
        "FAILURE" => Status::Failure,
        "RUNNING" => Status::Running,
        "SKIPPED" => Status::Skipped,
        _ => return None,
    })
}

/// Whether Umbra's executor runs `kind` as the BehaviorTree.CPP built-in of that name: a custom
/// control or decorator of this module, or a scripting node ([`super::scripting`]).
pub fn executes_builtin(kind: &NodeKind) -> bool {
    if super::scripting::is_scripting_node(kind) || super::entries::is_entry_node(kind) || super::timers::is_timer_node(kind) {
        return true;
    }
    match kind {
        NodeKind::CustomControl(call) => CONTROLS.iter().any(|(control, _)| *control == call.name),
        NodeKind::CustomDecorator(call) => DECORATORS.contains(&call.name.as_str()),
        _ => false,
    }
}

impl<W> Ticker<'_, W> {
    /// `IfThenElse`: the branch picked is kept in `child_index` (0 = ask the condition) until it
    /// finishes or the node is halted.
    pub(super) fn if_then_else(&mut self, index: PlanIndex, node: PlanNode, previous: NodeState) -> Status {
        let kids = children(self.plan, node.children);
        let mut branch = if previous.status.is_some_and(Status::is_active) { previous.child_index as usize } else { 0 };
        if branch == 0 {
            let Some(&condition) = kids.first() else { return Status::Failure };
            if previous.condition_stale {
                return Status::Failure;
            }
            match self.tick_node(condition) {
                Status::Success => branch = 1,
                Status::Failure if kids.len() == 3 => branch = 2,
                other => {
                    let keeps_failure = other == Status::Failure && self.is_stateful_action(condition);
                    let state = &mut self.state[index as usize];
                    state.child_index = 0;
                    state.condition_stale = keeps_failure;
                    return other;
                }
            }
        }
        let Some(&picked) = kids.get(branch) else { return Status::Failure };
        self.state[index as usize].child_index = branch as u32;
        let status = self.tick_node(picked);
        if status.is_active() {
            return status;
        }
        self.halt_all(kids);
        self.state[index as usize].child_index = 0;
        self.state[index as usize].condition_stale = false;
        status
    }

    /// Whether the plan node `index` is an action leaf (a BT.CPP stateful action, which
    /// returns its last finished status until reset instead of running again).
    fn is_stateful_action(&self, index: PlanIndex) -> bool {
        match self.plan.nodes[index as usize].op {
            PlanOp::Leaf(leaf) => matches!(self.leaves[leaf as usize], LeafRuntime::Action(_) | LeafRuntime::Human(_)),
            _ => false,
        }
    }

    /// `WhileDoElse`: the condition every tick, then its branch; the other branch is halted.
    /// While the node runs, BT.CPP does not reset a condition that finished: a stateful action
    /// there answers its last status without running again until the node finishes or is
    /// halted (`condition_stale`).
    pub(super) fn while_do_else(&mut self, index: PlanIndex, node: PlanNode, previous: NodeState) -> Status {
        let kids = children(self.plan, node.children);
        let Some(&condition) = kids.first() else { return Status::Failure };
        let stale = previous.condition_stale && previous.status.is_some_and(Status::is_active);
        let condition_status = match self.state[condition as usize].status {
            Some(last) if stale => last,
            _ => self.tick_node(condition),
        };
        let status = match condition_status {
            Status::Success => {
                if let Some(&otherwise) = kids.get(2) {
                    self.halt(otherwise);
                }
                match kids.get(1) {
                    Some(&then) => self.tick_node(then),
                    None => Status::Failure,
                }
            }
            Status::Failure => match (kids.get(1), kids.get(2)) {
                (Some(&then), Some(&otherwise)) => {
                    self.halt(then);
                    self.tick_node(otherwise)
                }
                _ => Status::Failure,
            },
            active => {
                self.state[index as usize].condition_stale = false;
                return active;
            }
        };
        if status.is_active() {
            self.state[index as usize].condition_stale = self.is_stateful_action(condition);
        } else {
            self.halt_all(kids);
            self.state[index as usize].condition_stale = false;
        }
        status
    }

    /// `SwitchN`: the running child is kept in `counter` (its position + 1; 0 = none).
    pub(super) fn switch(&mut self, index: PlanIndex, node: PlanNode, spec: u32, previous: NodeState) -> Status {
        let kids = children(self.plan, node.children);
        let spec = &self.plan.switches[spec as usize];
        let mut matched = kids.len() - 1;
        if let Some(variable) = spec.variable.as_ref().and_then(|variable| variable.read(self.blackboard, node.scope)) {
            let board = &*self.blackboard;
            let equals_variable = |case: &Option<PortText>| {
                case.as_ref().and_then(|case| case.read(board, node.scope)).is_some_and(|case| switch_matches(&variable, &case, board))
            };
            if let Some(case) = spec.cases.iter().position(equals_variable) {
                matched = case;
            }
        }
        let running = previous.counter.checked_sub(1).map(|running| running as usize);
        if let Some(running) = running.filter(|&running| running != matched) {
            self.halt(kids[running]);
        }
        let status = self.tick_node(kids[matched]);
        self.state[index as usize].counter = match status {
            Status::Running | Status::Paused => (matched + 1) as u32,
            Status::Skipped => 0,
            Status::Success | Status::Failure => {
                self.halt_all(kids);
                0
            }
        };
        status
    }

    /// `RunOnce`: `counter` is 0 until the child finished, then 1 (SUCCESS) or 2 (FAILURE).
    pub(super) fn run_once(&mut self, index: PlanIndex, node: PlanNode, then_skip: bool, previous: NodeState) -> Status {
        match previous.counter {
            0 => {}
            _ if then_skip => return Status::Skipped,
            1 => return Status::Success,
            _ => return Status::Failure,
        }
        let status = self.tick_only_child(node);
        if status.is_finished() {
            self.state[index as usize].counter = if status == Status::Success { 1 } else { 2 };
        }
        status
    }

    /// `ParallelAll`: ticks every child that did not finish since the parallel started (those
    /// that did are flagged [`NodeState::parallel_done`]; `counter` counts the failures) until
    /// all finished or are skipped: then FAILURE if at least `threshold` failed, else SUCCESS;
    /// SKIPPED when every child was skipped in one tick.
    pub(super) fn parallel_all(&mut self, index: PlanIndex, node: PlanNode, threshold: u32) -> Status {
        let kids = children(self.plan, node.children);
        let (mut done, mut skipped) = (0, 0);
        for &child in kids {
            if !self.state[child as usize].parallel_done {
                match self.tick_node(child) {
                    Status::Success => self.state[child as usize].parallel_done = true,
                    Status::Failure => {
                        self.state[child as usize].parallel_done = true;
                        self.state[index as usize].counter += 1;
                    }
                    Status::Skipped => skipped += 1,
                    Status::Running | Status::Paused => {}
                }
            }
            done += usize::from(self.state[child as usize].parallel_done);
        }
        if skipped == kids.len() {
            return Status::Skipped;
        }
        if skipped + done < kids.len() {
            return Status::Running;
        }
        self.halt_all(kids);
        self.forget_parallel_done(node.children);
        let failures = std::mem::take(&mut self.state[index as usize].counter);
        if failures >= threshold { Status::Failure } else { Status::Success }
    }

    /// Clears the [`NodeState::parallel_done`] flags of a `ParallelAll`'s children.
    pub(super) fn forget_parallel_done(&mut self, range: super::plan::ChildRange) {
        for &child in children(self.plan, range) {
            self.state[child as usize].parallel_done = false;
        }
    }

    /// `KeepRunningUntilFailure`: a success starts the child again at the next tick.
    pub(super) fn keep_running_until_failure(&mut self, node: PlanNode) -> Status {
        match self.tick_only_child(node) {
            // BT.CPP answers RUNNING for a skipped child too.
            Status::Success | Status::Skipped => Status::Running,
            other => other,
        }
    }
}
