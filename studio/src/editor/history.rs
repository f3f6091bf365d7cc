//! Undo/redo history of [`Command`]s, with merging of consecutive edits of one field (typing a
//! formula is one undo step, not one per key).

use std::collections::VecDeque;

use super::command::Command;

/// The default number of undo steps kept: enough for a long editing session, bounded so a
/// session never grows without limit.
pub const DEFAULT_UNDO_LIMIT: usize = 10_000;

/// One undoable step.
#[derive(Clone, Debug, PartialEq)]
pub struct HistoryEntry {
    /// What the user did ("delete", "edit formula").
    pub label: String,
    /// Re-applies the step.
    pub forward: Command,
    /// Undoes the step.
    pub inverse: Command,
    /// Consecutive entries with the same key are merged into one.
    pub merge_key: Option<String>,
    /// A unique id of the document state after this step (for the dirty marker).
    pub state: u64,
}

/// Linear undo/redo stacks.
#[derive(Clone, Debug)]
pub struct History {
    undo: VecDeque<HistoryEntry>,
    redo: Vec<HistoryEntry>,
    limit: usize,
    next_state: u64,
    /// The state reached by the oldest step that was dropped to respect the limit.
    floor_state: u64,
}

impl Default for History {
    fn default() -> Self {
        Self::with_limit(DEFAULT_UNDO_LIMIT)
    }
}

impl History {
    /// A history keeping at most `limit` undo steps (at least 1).
    pub fn with_limit(limit: usize) -> Self {
        Self { undo: VecDeque::new(), redo: Vec::new(), limit: limit.max(1), next_state: 1, floor_state: 0 }
    }

    /// Records a step that was just applied. Merges it into the previous step when both carry the
    /// same `merge_key` and nothing was undone in between.
    pub fn record(&mut self, label: &str, forward: Command, inverse: Command, merge_key: Option<String>) {
        self.redo.clear();
        let state = self.next_state;
        self.next_state += 1;
        if let Some(key) = &merge_key
            && let Some(top) = self.undo.back_mut()
            && top.merge_key.as_ref() == Some(key)
        {
            top.forward = forward;
            top.state = state;
            return;
        }
        self.undo.push_back(HistoryEntry { label: label.to_owned(), forward, inverse, merge_key, state });
        while self.undo.len() > self.limit {
            if let Some(dropped) = self.undo.pop_front() {
                self.floor_state = dropped.state;
            }
        }
    }

    /// `true` if the next edit with the last step's merge key would merge into it.
    pub fn is_merging(&self) -> bool {
        self.undo.back().is_some_and(|top| top.merge_key.is_some())
    }

    /// Stops merging into the last step (e.g. when a text field loses focus).
    pub fn seal(&mut self) {
        if let Some(top) = self.undo.back_mut() {
            top.merge_key = None;
        }
    }

    /// Takes the step to undo; the caller applies its `inverse` and calls [`History::undone`].
    pub fn pop_undo(&mut self) -> Option<HistoryEntry> {
        self.undo.pop_back()
    }

    /// Puts an undone step on the redo stack.
    pub fn undone(&mut self, mut entry: HistoryEntry) {
        entry.merge_key = None;
        self.redo.push(entry);
    }

    /// Puts back a step whose undo failed.
    pub fn restore_undo(&mut self, entry: HistoryEntry) {
        self.undo.push_back(entry);
    }

    /// Takes the step to redo; the caller applies its `forward` and calls [`History::redone`].
    pub fn pop_redo(&mut self) -> Option<HistoryEntry> {
        self.redo.pop()
    }

    /// Puts a redone step back on the undo stack.
    pub fn redone(&mut self, entry: HistoryEntry) {
        self.undo.push_back(entry);
    }

    /// Puts back a step whose redo failed.
    pub fn restore_redo(&mut self, entry: HistoryEntry) {
        self.redo.push(entry);
    }

    /// The label of the step [`History::pop_undo`] would return.
    pub fn undo_label(&self) -> Option<&str> {
        self.undo.back().map(|entry| entry.label.as_str())
    }

    /// The label of the step [`History::pop_redo`] would return.
    pub fn redo_label(&self) -> Option<&str> {
        self.redo.last().map(|entry| entry.label.as_str())
    }

    /// Number of steps that can be undone.
    pub fn undo_len(&self) -> usize {
        self.undo.len()
    }

    /// Number of steps that can be redone.
    pub fn redo_len(&self) -> usize {
        self.redo.len()
    }

    /// The id of the current document state (0 = as loaded).
    pub fn state(&self) -> u64 {
        self.undo.back().map_or(self.floor_state, |entry| entry.state)
    }

    /// Forgets everything (after opening another document).
    pub fn clear(&mut self) {
        self.undo.clear();
        self.redo.clear();
        self.floor_state = 0;
    }
}
