//! The nodes that measure time — BehaviorTree.CPP's `Sleep` and `Delay`, and `Timeout` — on
//! the executor's clock ([`super::Executor::tick_at_msec`]; by default a tick lasts one
//! millisecond, so a BT.CPP file's `msec` counts ticks). BT.CPP measures the wall clock with
//! timer threads; Umbra reads its clock when a node is ticked, so a run is deterministic and a
//! simulation can run faster than real time. Checked against BT.CPP on the wall clock, with
//! margins, by `tests/btcpp_wall_clock.rs`.
//!
//! | Node | Tick |
//! |---|---|
//! | `Sleep msec="50"` | RUNNING until 50 ms have passed since its first tick, then SUCCESS; `msec="0"` succeeds at once |
//! | `Delay delay_msec="50"` | RUNNING until 50 ms have passed since its first tick, then ticks its child until it finishes; `delay_msec="0"` ticks it at once (in BT.CPP its timer thread races the tick: at once or a tick later) |
//! | `Timeout msec="50"` | ticks its child; at the first tick 50 ms or more after the child started, a child still running is halted and the node fails without ticking it; `msec="0"` never times out |
//!
//! The durations may name an entry (`msec="{wait}"`), read when the node starts. One
//! difference: BT.CPP's timer thread halts a timed-out child the moment the time is up, Umbra
//! at the next tick.

use super::builtins::leading_integer;
use super::plan::{Plan, PlanIndex, PlanNode, PlanOp};
use super::tick::{NodeState, Ticker};
use crate::blackboard::entry_reference;
use crate::status::Status;
use crate::tree::{LeafCall, NodeKind};

/// Whether `kind` is BT.CPP's `Sleep` or `Delay`, which Umbra executes (`Timeout` is a node
/// kind of its own, [`NodeKind::Timeout`]).
pub(crate) fn is_timer_node(kind: &NodeKind) -> bool {
    match kind {
        NodeKind::Action(call) => call.name == "Sleep",
        NodeKind::CustomDecorator(call) => call.name == "Delay",
        _ => false,
    }
}

/// A duration port: milliseconds written in the port, or the entry holding them.
#[derive(Clone, Debug)]
pub(crate) enum Duration {
    Fixed(u64),
    Entry(String),
}

/// The operation of `Sleep` or `Delay`, its duration read into `plan`.
pub(crate) fn timer_op(kind: &NodeKind, plan: &mut Plan) -> Result<PlanOp, String> {
    let (call, port) = match kind {
        NodeKind::Action(call) => (call, "msec"),
        NodeKind::CustomDecorator(call) => (call, "delay_msec"),
        _ => return Err("not a BehaviorTree.CPP timer node".to_owned()),
    };
    plan.durations.push(duration(call, port)?);
    let index = (plan.durations.len() - 1) as u32;
    Ok(if let NodeKind::Action(_) = kind { PlanOp::Sleep(index) } else { PlanOp::Delay(index) })
}

fn duration(call: &LeafCall, port: &str) -> Result<Duration, String> {
    let text = call.ports.get(port).ok_or_else(|| format!("`{}` needs its duration in milliseconds in a `{port}` port", call.name))?;
    match entry_reference(text) {
        Some(key) => Ok(Duration::Entry(key.to_owned())),
        None => milliseconds(text).map(Duration::Fixed).ok_or_else(|| format!("`{port}` is {text:?}; expected a number of milliseconds")),
    }
}

/// A number of milliseconds as BT.CPP reads an `unsigned` port: the digits at the start.
fn milliseconds(text: &str) -> Option<u64> {
    if text.starts_with('-') {
        return None;
    }
    leading_integer(text).and_then(|msec| u64::try_from(msec).ok())
}

impl<W> Ticker<'_, W> {
    /// The duration `spec` for node `index`, read from its entry if it names one; `None` (the
    /// error kept) if that entry holds no number of milliseconds.
    fn duration_msec(&mut self, index: PlanIndex, spec: u32) -> Option<u64> {
        let key = match &self.plan.durations[spec as usize] {
            Duration::Fixed(msec) => return Some(*msec),
            Duration::Entry(key) => key,
        };
        let scope = self.plan.nodes[index as usize].scope;
        let text = self.blackboard.get(scope, key).map(ToString::to_string);
        let msec = text.as_deref().and_then(milliseconds);
        if msec.is_none() {
            let message = match text {
                Some(text) => format!("the entry `{key}` holds {text:?}, not a number of milliseconds"),
                None => format!("the entry `{key}` has no value"),
            };
            self.keep_error(index, "duration", message);
        }
        msec
    }

    /// `Sleep`: `deadline_msec` is when it succeeds.
    pub(super) fn sleep(&mut self, index: PlanIndex, spec: u32, previous: NodeState) -> Status {
        if previous.is_active() {
            return if self.now_msec >= previous.deadline_msec { Status::Success } else { Status::Running };
        }
        match self.duration_msec(index, spec) {
            None => Status::Failure,
            Some(0) => Status::Success,
            Some(msec) => {
                self.state[index as usize].deadline_msec = self.now_msec.saturating_add(msec);
                Status::Running
            }
        }
    }

    /// `Delay`: `deadline_msec` is when it starts ticking its child.
    pub(super) fn delay(&mut self, index: PlanIndex, node: PlanNode, spec: u32, previous: NodeState) -> Status {
        if !previous.is_active() {
            let Some(msec) = self.duration_msec(index, spec) else { return Status::Failure };
            self.state[index as usize].deadline_msec = self.now_msec.saturating_add(msec);
            if msec > 0 {
                return Status::Running;
            }
        } else if self.now_msec < previous.deadline_msec {
            return Status::Running;
        }
        self.tick_only_child(node)
    }

    /// `Timeout`: `deadline_msec` is when a child still running is halted (never for 0 ms).
    pub(super) fn timeout(&mut self, index: PlanIndex, node: PlanNode, msec: u32, previous: NodeState) -> Status {
        if !previous.is_active() {
            let deadline = if msec == 0 { u64::MAX } else { self.now_msec.saturating_add(u64::from(msec)) };
            self.state[index as usize].deadline_msec = deadline;
        } else if self.now_msec >= previous.deadline_msec {
            self.halt_children(node.children);
            return Status::Failure;
        }
        self.tick_only_child(node)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn milliseconds_are_read_as_behaviortree_cpp_reads_an_unsigned_port() {
        assert_eq!(milliseconds("50"), Some(50));
        assert_eq!(milliseconds("50ms"), Some(50));
        assert_eq!(milliseconds("-5"), None);
        assert_eq!(milliseconds("x"), None);
    }
}
