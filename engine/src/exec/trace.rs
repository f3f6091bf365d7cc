//! Recorded tick traces: which node instance returned which status at which tick.

use serde::{Deserialize, Serialize};

use super::plan::PlanIndex;
use crate::hash::Fnv1a;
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

/// A stable 64-bit FNV-1a digest ([`crate::hash`]) of a trace, for "same seed ⇒ identical trace" checks.
pub fn trace_digest(events: &[TraceEvent]) -> u64 {
    let mut hasher = TraceHasher::new();
    for event in events {
        hasher.push(event);
    }
    hasher.digest()
}

/// The digest of [`trace_digest`], fed one event at a time (long simulations need not keep the
/// whole trace).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraceHasher {
    hash: Fnv1a,
}

impl TraceHasher {
    /// The digest of an empty trace.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one event: its tick, instance and status letter, little-endian.
    pub fn push(&mut self, event: &TraceEvent) {
        let status = event.status.map_or(0_u8, |s| s.letter() as u8);
        self.hash.write(&event.tick.to_le_bytes());
        self.hash.write(&event.instance.to_le_bytes());
        self.hash.write(&[status]);
    }

    /// The digest so far.
    pub fn digest(&self) -> u64 {
        self.hash.finish()
    }
}
