//! Reading a recording back: which entities were logged, how many rows, with which
//! components and timelines. Used by tests on `memory()` recordings and by tools that check
//! what a run streamed.

use std::collections::{BTreeMap, BTreeSet};

use rerun::log::{Chunk, LogMsg};

/// What was logged to one entity.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct EntitySummary {
    /// Number of rows over all chunks.
    pub rows: usize,
    /// Component descriptors (`Archetype:component`).
    pub components: BTreeSet<String>,
    /// Timelines the rows are on (empty for static data only).
    pub timelines: BTreeSet<String>,
}

/// A decoded recording.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RecordingSummary {
    /// Data entities of the recording store, by path (`/world/robot/tcp`).
    pub entities: BTreeMap<String, EntitySummary>,
    /// Number of messages that belong to a blueprint store.
    pub blueprint_messages: usize,
    /// Messages whose chunk could not be decoded.
    pub undecodable: usize,
}

impl RecordingSummary {
    /// Decodes `messages` (e.g. from `MemorySinkStorage::take`).
    pub fn from_messages(messages: &[LogMsg]) -> Self {
        let mut summary = Self::default();
        for message in messages {
            summary.add(message);
        }
        summary
    }

    /// Adds one message (as a sink receives them).
    pub fn add(&mut self, message: &LogMsg) {
        if message.store_id().is_blueprint() {
            self.blueprint_messages += 1;
            return;
        }
        let LogMsg::ArrowMsg(_, arrow) = message else { return };
        let Ok(chunk) = Chunk::from_arrow_msg(arrow) else {
            self.undecodable += 1;
            return;
        };
        let entry = self.entities.entry(chunk.entity_path().to_string()).or_default();
        entry.rows += chunk.num_rows();
        entry.components.extend(chunk.component_descriptors().map(ToString::to_string));
        entry.timelines.extend(chunk.timelines().keys().map(ToString::to_string));
    }

    /// Entities whose path starts with `prefix`.
    pub fn under<'a>(&'a self, prefix: &'a str) -> impl Iterator<Item = (&'a String, &'a EntitySummary)> + 'a {
        self.entities.iter().filter(move |(path, _)| path.starts_with(prefix))
    }

    /// `true` if `path` got a component whose descriptor contains `archetype`.
    pub fn has_archetype(&self, path: &str, archetype: &str) -> bool {
        self.entities.get(path).is_some_and(|entity| entity.components.iter().any(|c| c.contains(archetype)))
    }
}
