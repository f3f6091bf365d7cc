//! Diagnostics: the engine's document check ([`umbra_engine::analysis::analyze`], exactly what
//! `umbra check` runs) of the document being edited, in the world it will run in — the loaded
//! PDDL domain with the loaded problem or the run's knowledge base as the initial state, the
//! picked cell's behaviours, the warnings of the last import. The engine owns every check; this
//! module decides when to run it and keeps the result.

use std::collections::HashMap;

use umbra_engine::analysis::{AnalysisCache, CheckWorld, analyze_with_cache};
pub use umbra_engine::analysis::{Code, Diagnostic, Report, Severity};
use umbra_engine::format::btcpp::ImportWarning;
use umbra_engine::{NodeId, TreeDocument};

/// How long after the last edit diagnostics are recomputed.
pub const DIAGNOSTICS_DEBOUNCE_SECS: f64 = 0.3;

/// The diagnostics of the document, what they were computed for, and when to compute them
/// next.
#[derive(Default)]
pub struct Diagnostics {
    /// The last report, errors first.
    pub report: Report,
    /// The world the checks run in, with the key it was built for.
    world: Option<(u64, CheckWorld)>,
    /// What the last check keeps for the next one in the same world: after an edit only the
    /// queries the edit changed are solved again.
    cache: AnalysisCache,
    /// (document revision, world key) of [`Diagnostics::report`].
    checked: Option<(u64, u64)>,
    /// The document revision seen at the end of the last frame, and when it last changed.
    seen: Option<(u64, f64)>,
}

impl Diagnostics {
    /// Records the document revision at the end of a frame at time `now_secs`; `true` if the
    /// document changed since the last frame (an edit: the debounce restarts).
    pub fn note_revision(&mut self, document_revision: u64, now_secs: f64) -> bool {
        match self.seen {
            Some((seen, _)) if seen == document_revision => false,
            Some(_) => {
                self.seen = Some((document_revision, now_secs));
                true
            }
            None => {
                self.seen = Some((document_revision, f64::NEG_INFINITY));
                false
            }
        }
    }

    /// Seconds to wait before checking `document_revision` at `now_secs`: 0 when the check is
    /// due — the debounce after the last edit has passed, or only the world changed (another
    /// cell, seed, knowledge base or domain is checked at once).
    pub fn wait_secs(&self, document_revision: u64, now_secs: f64) -> f64 {
        let only_the_world_changed = self.checked_revision().is_none_or(|checked| checked == document_revision);
        let edited_at = self.seen.map_or(f64::NEG_INFINITY, |(_, at)| at);
        if only_the_world_changed { 0.0 } else { (edited_at + DIAGNOSTICS_DEBOUNCE_SECS - now_secs).max(0.0) }
    }
    /// `true` if the report is for this document revision in this world.
    pub fn is_current(&self, document_revision: u64, world_key: u64) -> bool {
        self.checked == Some((document_revision, world_key))
    }

    /// The document revision the report was computed for (`None` before the first check or
    /// after [`Diagnostics::invalidate`]).
    pub fn checked_revision(&self) -> Option<u64> {
        self.checked.map(|(revision, _)| revision)
    }

    /// Forgets that the report is current (it stays shown until the next check).
    pub fn invalidate(&mut self) {
        self.checked = None;
    }

    /// Checks `document`; the world is rebuilt (by `world`) only when `world_key` changed.
    pub fn check(
        &mut self,
        document: &TreeDocument,
        import_warnings: &[ImportWarning],
        document_revision: u64,
        world_key: u64,
        world: impl FnOnce() -> CheckWorld,
    ) {
        if self.world.as_ref().is_none_or(|(key, _)| *key != world_key) {
            self.world = Some((world_key, world()));
            self.cache = AnalysisCache::new();
        }
        if let Some((_, world)) = &self.world {
            self.report = analyze_with_cache(&world.input(document, import_warnings), &mut self.cache);
        }
        self.checked = Some((document_revision, world_key));
    }

    /// The diagnostics, errors first.
    pub fn all(&self) -> &[Diagnostic] {
        &self.report.diagnostics
    }

    /// Counts by severity: (errors, warnings, infos).
    pub fn counts(&self) -> (usize, usize, usize) {
        (self.report.count(Severity::Error), self.report.count(Severity::Warning), self.report.count(Severity::Info))
    }

    /// The worst severity marking each node of tree `tree`.
    pub fn marks(&self, tree: &str) -> HashMap<NodeId, Severity> {
        let mut marks: HashMap<NodeId, Severity> = HashMap::new();
        for diagnostic in self.all().iter().filter(|d| d.tree() == Some(tree)) {
            for node in diagnostic.nodes_in_tree() {
                let entry = marks.entry(node).or_insert(diagnostic.severity);
                *entry = (*entry).min(diagnostic.severity);
            }
        }
        marks
    }
}
