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
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0100_0000_01b3;
    let mut hash = OFFSET;
    for event in events {
        let status = event.status.map_or(0_u8, |s| s.letter() as u8);
        for byte in event.tick.to_le_bytes().into_iter().chain(event.instance.to_le_bytes()).chain([status]) {
            hash ^= u64::from(byte);
            hash = hash.wrapping_mul(PRIME);
        }
    }
    hash
}
