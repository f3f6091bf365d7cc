//! The operations of a compiled plan: what each node instance does when it is ticked.

use super::plan::PhaseRef;
use crate::status::Status;
use crate::tree::{FallbackMode, SequenceMode};

#[derive(Clone, Copy, Debug)]
pub(crate) enum PlanOp {
    Sequence(SequenceMode),
    /// A Dynamic Sequence Node (index into the executor's DSNs, [`super::dynamic`]).
    DynamicSequence(u32),
    Fallback(FallbackMode),
    Parallel(u32),
    Inverter,
    Repeat(Option<u32>),
    Retry(Option<u32>),
    ForceSuccess,
    ForceFailure,
    Timeout(u32),
    /// BehaviorTree.CPP built-ins ([`super::builtins`]).
    IfThenElse,
    WhileDoElse,
    KeepRunningUntilFailure,
    /// A `SwitchN` (index into [`Plan::switches`]) and `RunOnce` (`then_skip`).
    Switch(u32),
    RunOnce(bool),
    AsyncSequence,
    AsyncFallback,
    /// `ParallelAll` and its failure threshold.
    ParallelAll(u32),
    /// BehaviorTree.CPP's entry nodes ([`super::entries`]): a loop (index into [`Plan::loops`]),
    /// `SkipUnlessUpdated` / `WaitValueUpdate` (index into [`Plan::entry_keys`], the status when
    /// not updated), `WasEntryUpdated` and `UnsetBlackboard` (index into [`Plan::unset_keys`]).
    Loop(u32),
    EntryUpdated(u32, Status),
    WasEntryUpdated(u32),
    UnsetBlackboard(u32),
    /// BehaviorTree.CPP's `Sleep` and `Delay` ([`super::timers`]; index into [`Plan::durations`]).
    Sleep(u32),
    Delay(u32),
    /// BehaviorTree.CPP's scripting nodes ([`super::scripting`]): a program, a `SetBlackboard`,
    /// a `Precondition`'s `if` program and `else` status.
    Script(u32),
    ScriptCondition(u32),
    SetBlackboard(u32),
    Precondition(u32, Status),
    Delta(PhaseRef),
    SubTree,
    Formula(u32),
    Leaf(u32),
    /// Placeholder for a node that had a compile problem (never executed).
    Invalid,
}

impl PlanOp {
    /// Whether BT.CPP's node sets itself RUNNING as its tick begins (every control and
    /// decorator but `Precondition`, `SwitchN`, the loops and the entry-updated decorators): one
    /// that then returns SKIPPED stays RUNNING there (`RunOnce` only when its child was skipped,
    /// not once it is done).
    pub(crate) fn starts_running(self) -> bool {
        !self.is_leaf() && !matches!(self, Self::Precondition(..) | Self::Switch(_) | Self::Loop(_) | Self::EntryUpdated(..))
    }

    /// Whether the node is a leaf (it has no children to skip).
    pub(crate) fn is_leaf(self) -> bool {
        matches!(
            self,
            Self::Formula(_)
                | Self::Leaf(_)
                | Self::Script(_)
                | Self::ScriptCondition(_)
                | Self::SetBlackboard(_)
                | Self::WasEntryUpdated(_)
                | Self::UnsetBlackboard(_)
                | Self::Sleep(_)
                | Self::Invalid
        )
    }
}
