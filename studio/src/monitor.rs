//! Watching a BehaviorTree.CPP run: the tree a process logged in a `.btlog` (BT.CPP's
//! FileLogger2) or publishes to monitors, shown on the canvas with the status of every node at
//! any moment of the run.
//!
//! The run is its status transitions, in order. The statuses after `k` transitions come from
//! the nearest checkpoint (a copy of every node's status, taken every [`CHECKPOINT_EVERY`]
//! transitions) and the transitions after it, so scrubbing a long run costs at most that many
//! steps. Like Groot2, a node BT.CPP reset to IDLE keeps showing what it returned last, faded.

use std::collections::HashMap;

use rustc_hash::FxHashMap;
use umbra_engine::format::btlog::{BtLog, Transition};
use umbra_engine::format::monitored::{MonitorHook, MonitorPhase, MonitorUpdate, MonitoredNode, MonitoredTree};
use umbra_engine::{NodeId, Status, TreeDocument};

use crate::run::ShownStatus;

/// Transitions between two checkpoints of every node's status.
pub const CHECKPOINT_EVERY: usize = 256;

/// The most transitions kept (about 24 MB for a 1,000-node tree): a longer run drops its oldest,
/// in blocks of an eighth of this, so a process watched for hours does not fill the browser's
/// memory.
pub const MAX_KEPT_TRANSITIONS: usize = 1 << 20;

/// One node's status at a moment of the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NodeMoment {
    /// Its status (`None`: IDLE).
    pub now: Option<Status>,
    /// What it returned or was last (kept when it goes IDLE).
    pub last: Option<Status>,
}

/// A process watched live through `umbra serve` (its Groot2 publisher).
#[derive(Clone, Debug, PartialEq)]
pub struct Live {
    /// The server's id of the monitor.
    pub id: String,
    /// Where the monitor is.
    pub phase: MonitorPhase,
    /// Why it was lost.
    pub error: Option<String>,
    /// The blackboards by tree instance, as last polled.
    pub blackboards: serde_json::Map<String, serde_json::Value>,
    /// Transitions the server had dropped before the studio asked for them.
    pub skipped: u64,
    /// The number of transitions the server has sent (the next update's `after`).
    pub received: u64,
    /// Requests the server made that came back with BT.CPP's whole buffer: transitions before
    /// them may be missing.
    pub full_buffers: u64,
    /// The process's hooks (breakpoints and status injections).
    pub hooks: Vec<MonitorHook>,
    /// The node waiting at its breakpoint, if one is.
    pub waiting_at: Option<u16>,
    /// Per node (by index): 1 + the server's index of its last transition (0: none yet).
    changed_before: Vec<u64>,
    /// `true` once the first update's statuses were taken in.
    reconciled: bool,
}

/// A watched run of a BT.CPP process.
pub struct MonitorSession {
    /// Where the run comes from (the log's file name, or the process's address).
    pub source: String,
    /// Set when the run is watched live.
    pub live: Option<Live>,
    /// When the run started, µs since the Unix epoch (the process's clock).
    pub started_usec: i64,
    tree: MonitoredTree,
    /// The monitored nodes in uid order; transitions refer to them by index.
    nodes: Vec<(u16, MonitoredNode)>,
    index_of_uid: FxHashMap<u16, u32>,
    transitions: Vec<(u64, u32, Option<Status>)>,
    /// Transitions naming a uid the tree does not have (counted, not shown).
    pub unknown_transitions: usize,
    /// The oldest transitions dropped to stay within [`MAX_KEPT_TRANSITIONS`].
    pub dropped_transitions: usize,
    checkpoints: Vec<Box<[NodeMoment]>>,
    latest: Box<[NodeMoment]>,
    /// The number of transitions shown; `None` follows the latest.
    pub cursor: Option<usize>,
}

impl MonitorSession {
    /// A session replaying the run `log` (read from the file `source`).
    pub fn from_log(source: impl Into<String>, log: &BtLog) -> Self {
        let mut session = Self::new(source.into(), log.start_usec, log.tree.clone());
        session.push(&log.transitions);
        session
    }

    /// A session watching the process at `address` live through the server's monitor `id`,
    /// from its first update (which carries the tree).
    pub fn live(id: &str, address: &str, update: &MonitorUpdate, tree: MonitoredTree) -> Self {
        let mut session = Self::new(address.to_owned(), update.started_usec, tree);
        let nodes = session.nodes.len();
        session.live = Some(Live {
            id: id.to_owned(),
            phase: update.phase,
            error: None,
            blackboards: serde_json::Map::new(),
            skipped: 0,
            received: 0,
            full_buffers: 0,
            hooks: Vec::new(),
            waiting_at: None,
            changed_before: vec![0; nodes],
            reconciled: false,
        });
        session.apply(update);
        session
    }

    /// Takes in a monitor's update: its transitions (noting any the server no longer had),
    /// phase and blackboards. After BT.CPP's buffer overflowed (transitions may be missing),
    /// every node is set to the status the server polled with it, so the canvas shows the
    /// process as it is.
    pub fn apply(&mut self, update: &MonitorUpdate) {
        let transitions = update.decoded_transitions();
        self.push(&transitions);
        if let Some(live) = self.live.as_mut() {
            for (offset, transition) in transitions.iter().enumerate() {
                if let Some(&index) = self.index_of_uid.get(&transition.uid) {
                    live.changed_before[index as usize] = update.first + offset as u64 + 1;
                }
            }
        }
        // The statuses polled at attach (a node running since before produces no transition),
        // and again whenever transitions may have been lost.
        let first = self.live.as_ref().is_some_and(|live| !live.reconciled);
        let lossy = self.live.as_ref().is_some_and(|live| update.full_buffers > live.full_buffers);
        if first || lossy {
            self.reconcile(update.decoded_statuses(), update.statuses_at);
        }
        let Some(live) = self.live.as_mut() else { return };
        live.reconciled = true;
        live.skipped += update.first.saturating_sub(live.received);
        live.received = update.first + update.transitions.len() as u64;
        live.phase = update.phase;
        live.error.clone_from(&update.error);
        live.full_buffers = update.full_buffers;
        live.hooks.clone_from(&update.hooks);
        live.waiting_at = update.waiting_at;
        if !update.blackboards.is_empty() {
            live.blackboards.clone_from(&update.blackboards);
        }
    }

    fn new(source: String, started_usec: i64, tree: MonitoredTree) -> Self {
        let nodes: Vec<(u16, MonitoredNode)> = tree.nodes.iter().map(|(uid, node)| (*uid, node.clone())).collect();
        let index_of_uid = nodes.iter().enumerate().map(|(index, (uid, _))| (*uid, u32::try_from(index).unwrap_or(u32::MAX))).collect();
        let latest: Box<[NodeMoment]> = vec![NodeMoment::default(); nodes.len()].into();
        Self {
            source,
            live: None,
            started_usec,
            tree,
            nodes,
            index_of_uid,
            transitions: Vec::new(),
            unknown_transitions: 0,
            dropped_transitions: 0,
            checkpoints: vec![latest.clone()],
            latest,
            cursor: None,
        }
    }

    /// Appends transitions (in the order they happened).
    pub fn push(&mut self, transitions: &[Transition]) {
        for transition in transitions {
            let Some(&index) = self.index_of_uid.get(&transition.uid) else {
                self.unknown_transitions += 1;
                continue;
            };
            if self.transitions.len().is_multiple_of(CHECKPOINT_EVERY)
                && self.transitions.len() / CHECKPOINT_EVERY == self.checkpoints.len()
            {
                self.checkpoints.push(self.latest.clone());
            }
            apply(&mut self.latest, index, transition.status);
            self.transitions.push((transition.offset_usec, index, transition.status));
        }
        if self.transitions.len() > MAX_KEPT_TRANSITIONS + MAX_KEPT_TRANSITIONS / 8 {
            self.drop_oldest(self.transitions.len() - MAX_KEPT_TRANSITIONS);
        }
    }

    /// Adds a transition, at the latest time, for every node whose status differs from
    /// `statuses` (`[uid, BT.CPP status byte]`, 10 + s for IDLE after s, polled when the server
    /// had `statuses_at` transitions) and that has no transition since.
    fn reconcile(&mut self, statuses: Vec<(u16, Option<Status>)>, statuses_at: u64) {
        let offset = self.offset_usec_at(self.transitions.len());
        let mut corrections = Vec::new();
        for (uid, status) in statuses {
            let Some(&index) = self.index_of_uid.get(&uid) else { continue };
            let changed_since = self.live.as_ref().is_some_and(|live| live.changed_before[index as usize] > statuses_at);
            if !changed_since && self.latest[index as usize].now != status {
                corrections.push(Transition { offset_usec: offset, uid, status });
            }
        }
        self.push(&corrections);
    }

    /// Drops about `count` of the oldest transitions, in whole checkpoint blocks, so the first
    /// kept checkpoint is still the state before the first kept transition.
    fn drop_oldest(&mut self, count: usize) {
        let blocks = count.div_ceil(CHECKPOINT_EVERY).min(self.checkpoints.len() - 1);
        let dropped = blocks * CHECKPOINT_EVERY;
        self.transitions.drain(..dropped);
        self.checkpoints.drain(..blocks);
        self.dropped_transitions += dropped;
        self.cursor = self.cursor.map(|cursor| cursor.saturating_sub(dropped));
    }

    /// The document made of the process's tree: one tree per tree instance.
    pub fn document(&self) -> &TreeDocument {
        &self.tree.document
    }

    /// The number of transitions.
    pub fn len(&self) -> usize {
        self.transitions.len()
    }

    /// `true` before the first transition.
    pub fn is_empty(&self) -> bool {
        self.transitions.is_empty()
    }

    /// The number of transitions shown (the cursor's, or all).
    pub fn shown_count(&self) -> usize {
        self.cursor.map_or(self.transitions.len(), |cursor| cursor.min(self.transitions.len()))
    }

    /// µs since the start at transition `count` (after that many transitions; 0 before any).
    pub fn offset_usec_at(&self, count: usize) -> u64 {
        count.checked_sub(1).and_then(|index| self.transitions.get(index)).map_or(0, |(offset, _, _)| *offset)
    }

    /// The `index`-th transition: when, which node (uid and node) and its new status.
    pub fn transition(&self, index: usize) -> Option<(u64, u16, &MonitoredNode, Option<Status>)> {
        let (offset, node, status) = *self.transitions.get(index)?;
        let (uid, monitored) = &self.nodes[node as usize];
        Some((offset, *uid, monitored, status))
    }

    /// Every node's status after `count` transitions.
    pub fn moments_at(&self, count: usize) -> std::borrow::Cow<'_, [NodeMoment]> {
        let count = count.min(self.transitions.len());
        if count == self.transitions.len() {
            // The latest moment is kept: no copy per frame while following a live run.
            return std::borrow::Cow::Borrowed(&self.latest);
        }
        let checkpoint = (count / CHECKPOINT_EVERY).min(self.checkpoints.len() - 1);
        let mut moments = self.checkpoints[checkpoint].clone();
        for &(_, index, status) in &self.transitions[checkpoint * CHECKPOINT_EVERY..count] {
            apply(&mut moments, index, status);
        }
        std::borrow::Cow::Owned(moments.into_vec())
    }

    /// The statuses of tree `tree`'s nodes at the shown moment, for the canvas: a node's status
    /// now (fresh), or faded what it was before BT.CPP reset it.
    pub fn shown_statuses(&self, tree: &str) -> HashMap<NodeId, ShownStatus> {
        let moments = self.moments_at(self.shown_count());
        let mut statuses = HashMap::new();
        for ((_, node), moment) in self.nodes.iter().zip(moments.iter()) {
            if node.tree == tree
                && let Some(status) = moment.now.or(moment.last)
            {
                statuses.insert(node.node, ShownStatus { status, fresh: moment.now.is_some() });
            }
        }
        statuses
    }

    /// The nodes RUNNING at the shown moment, in uid order (tree order within each instance).
    pub fn running_nodes(&self) -> Vec<(u16, &MonitoredNode)> {
        let moments = self.moments_at(self.shown_count());
        self.nodes
            .iter()
            .zip(moments.iter())
            .filter(|(_, moment)| moment.now == Some(Status::Running))
            .map(|((uid, node), _)| (*uid, node))
            .collect()
    }

    /// The nodes whose type, name or tree instance contains `query` (any case), in uid order.
    pub fn find(&self, query: &str) -> Vec<(u16, &MonitoredNode)> {
        let query = query.trim().to_lowercase();
        if query.is_empty() {
            return Vec::new();
        }
        let matches = |text: &str| text.to_lowercase().contains(&query);
        self.nodes
            .iter()
            .filter(|(_, node)| matches(&node.kind) || node.name.as_deref().is_some_and(matches) || matches(&node.tree_path))
            .map(|(uid, node)| (*uid, node))
            .collect()
    }

    /// The uid of a node of the document, if the process monitors it.
    pub fn uid_of(&self, tree: &str, node: NodeId) -> Option<u16> {
        self.nodes.iter().find(|(_, monitored)| monitored.tree == tree && monitored.node == node).map(|(uid, _)| *uid)
    }

    /// For the timeline strip: the status the `index`-th transition gave the root node (the
    /// lowest uid), or `None` for transitions of other nodes.
    pub fn root_status_at(&self, index: usize) -> Option<Option<Status>> {
        let (_, node, status) = *self.transitions.get(index)?;
        (node == 0).then_some(status)
    }
}

fn apply(moments: &mut [NodeMoment], index: u32, status: Option<Status>) {
    let moment = &mut moments[index as usize];
    moment.now = status;
    if status.is_some() {
        moment.last = status;
    }
}

/// One transition as a line of text: time, node, instance, new status.
pub fn describe(offset_usec: u64, uid: u16, node: &MonitoredNode, status: Option<Status>) -> String {
    let status = status.map_or_else(|| "IDLE".to_owned(), |status| status.to_string());
    let named = match &node.name {
        Some(name) if *name != node.kind => format!(" \"{name}\""),
        _ => String::new(),
    };
    let instance = if node.tree_path.is_empty() { String::new() } else { format!(" in {}", node.tree_path) };
    #[allow(clippy::cast_precision_loss)] // a display of milliseconds
    let millis = offset_usec as f64 / 1000.0;
    format!("{millis:.3} ms · #{uid} {}{named}{instance} → {status}", node.kind)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use umbra_engine::Limits;
    use umbra_engine::format::monitored::read_monitored_tree;

    fn session(transitions: usize) -> MonitorSession {
        let xml = r#"<root BTCPP_format="4"><BehaviorTree ID="M" _fullpath=""><Sequence name="main" _uid="1"><AlwaysSuccess _uid="2"/><Sleep msec="5" _uid="3"/></Sequence></BehaviorTree></root>"#;
        let tree = read_monitored_tree(xml, &Limits::default()).unwrap();
        let mut session = MonitorSession::new("run.btlog".to_owned(), 0, tree);
        let cycle = [(1, Some(Status::Running)), (2, Some(Status::Success)), (3, Some(Status::Running)), (3, None), (2, None), (1, None)];
        let all: Vec<Transition> = (0..transitions)
            .map(|index| {
                let (uid, status) = cycle[index % cycle.len()];
                Transition { offset_usec: index as u64 * 10, uid, status }
            })
            .collect();
        session.push(&all);
        session
    }

    #[test]
    fn every_moment_of_a_long_run_equals_replaying_it_from_the_start() {
        let session = session(CHECKPOINT_EVERY * 3 + 17);
        let mut replayed = vec![NodeMoment::default(); 3];
        for count in 0..=session.len() {
            assert_eq!(*session.moments_at(count), *replayed, "after {count} transitions");
            if let Some((_, uid, _, status)) = session.transition(count) {
                apply(&mut replayed, u32::from(uid) - 1, status);
            }
        }
    }

    #[test]
    fn a_long_run_keeps_its_latest_transitions_and_their_moments() {
        let mut short = session(6);
        short.drop_oldest(1);
        assert_eq!((short.len(), short.dropped_transitions), (6, 0), "less than a block: nothing to drop");
        let mut session = session(CHECKPOINT_EVERY * 2 + 6);
        let latest = session.moments_at(session.len()).into_owned();
        let middle = session.moments_at(CHECKPOINT_EVERY + 3).into_owned();
        session.drop_oldest(CHECKPOINT_EVERY);
        assert_eq!((session.len(), session.dropped_transitions), (CHECKPOINT_EVERY + 6, CHECKPOINT_EVERY));
        assert_eq!(session.moments_at(session.len()), latest);
        assert_eq!(session.moments_at(3), middle, "moments are counted from the first kept transition");
    }

    #[test]
    fn the_polled_statuses_correct_the_canvas_at_attach_and_after_a_full_buffer() {
        let tree = session(0).tree;
        let update = |first: u64, full_buffers: u64, transitions: Vec<[u64; 3]>, statuses: Vec<[u16; 2]>, statuses_at: u64| MonitorUpdate {
            address: "127.0.0.1:1667".to_owned(),
            phase: MonitorPhase::Attached,
            error: None,
            tree_xml: None,
            started_usec: 0,
            first,
            transitions,
            statuses,
            blackboards: serde_json::Map::new(),
            full_buffers,
            hooks: Vec::new(),
            waiting_at: None,
            statuses_at,
        };
        let now = |live: &MonitorSession| live.moments_at(live.len()).iter().map(|moment| moment.now).collect::<Vec<_>>();
        // At attach the root was already running (no transition says so); node 2's transition
        // came after the statuses were polled, so it is kept.
        let mut live = MonitorSession::live("m1", "127.0.0.1:1667", &update(0, 0, vec![[5, 2, 2]], vec![[1, 1], [2, 1]], 0), tree);
        assert_eq!(now(&live), [Some(Status::Running), Some(Status::Success), None]);
        // No loss: later statuses do not touch the transitions.
        live.apply(&update(1, 0, vec![], vec![[1, 2], [2, 2], [3, 2]], 1));
        assert_eq!(now(&live), [Some(Status::Running), Some(Status::Success), None]);
        // A full buffer: the statuses (polled after transition 2) correct nodes 2 and 3, not node
        // 1, whose transition at index 2 is newer than them.
        live.apply(&update(1, 1, vec![[9, 1, 3], [10, 1, 1]], vec![[1, 3], [2, 12], [3, 1]], 2));
        assert_eq!(now(&live), [Some(Status::Running), None, Some(Status::Running)]);
        assert_eq!(live.live.as_ref().unwrap().full_buffers, 1);
        assert_eq!(live.offset_usec_at(live.len()), 10, "corrections at the latest time");
    }

    #[test]
    fn the_canvas_shows_live_statuses_and_faded_last_ones() {
        let mut session = session(4);
        let tree = session.document().main_tree_name().unwrap().to_owned();
        let statuses = session.shown_statuses(&tree);
        let by_uid = |uid: u16| statuses[&session.tree.nodes[&uid].node];
        assert_eq!(by_uid(2), ShownStatus { status: Status::Success, fresh: true });
        assert_eq!(by_uid(3), ShownStatus { status: Status::Running, fresh: false }, "reset to IDLE: faded");
        assert_eq!(session.running_nodes().iter().map(|(uid, _)| *uid).collect::<Vec<_>>(), [1]);
        assert_eq!(session.find("SLEEP").iter().map(|(uid, _)| *uid).collect::<Vec<_>>(), [3], "any case, by type");
        assert_eq!(session.find("main").len(), 1, "by name");
        assert!(session.find("  ").is_empty());
        session.cursor = Some(1);
        assert_eq!(session.shown_statuses(&tree).len(), 1);
        assert_eq!(session.offset_usec_at(2), 10);
        session.push(&[Transition { offset_usec: 99, uid: 77, status: None }]);
        assert_eq!(session.unknown_transitions, 1);
        let (offset, uid, node, status) = session.transition(1).unwrap();
        assert_eq!(describe(offset, uid, node, status), "0.010 ms · #2 AlwaysSuccess → SUCCESS");
    }
}
