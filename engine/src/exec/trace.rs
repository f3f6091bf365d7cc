//! Recorded tick traces: which node instance returned which status at which tick.

use serde::{Deserialize, Serialize};

use super::plan::PlanIndex;
use crate::status::Status;

/// One entry of a tick trace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct TraceEvent {
    /// The executor tick (1 for the first).
    pub tick: u64,
    /// The node instance (see [`super::Executor::instance`]).
    pub instance: PlanIndex,
    /// The returned status; `None` when the node was halted (it became idle).
    pub status: Option<Status>,
}

/// A stable 64-bit FNV-1a digest of a trace, for "same seed ⇒ identical trace" checks.
pub fn trace_digest(events: &[TraceEvent]) -> u64 {
    let mut hasher = TraceHasher::new();
    for event in events {
        hasher.push(event);
    }
    hasher.digest()
}

/// The digest of [`trace_digest`], fed one event at a time (long simulations need not keep the
/// whole trace).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TraceHasher {
    hash: u64,
}

impl Default for TraceHasher {
    fn default() -> Self {
        Self::new()
    }
}

impl TraceHasher {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0100_0000_01b3;

    /// The digest of an empty trace.
    pub fn new() -> Self {
        Self { hash: Self::OFFSET }
    }

    /// Adds one event.
    pub fn push(&mut self, event: &TraceEvent) {
        let status = event.status.map_or(0_u8, |s| s.letter() as u8);
        for byte in event.tick.to_le_bytes().into_iter().chain(event.instance.to_le_bytes()).chain([status]) {
            self.hash ^= u64::from(byte);
            self.hash = self.hash.wrapping_mul(Self::PRIME);
        }
    }

    /// The digest so far.
    pub fn digest(&self) -> u64 {
        self.hash
    }
}
