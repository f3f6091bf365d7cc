//! The tree dispatcher of human–robot collaboration (thesis §6.3, Fig 6.7, eq 6.8).
//!
//! A [`Dispatcher`] owns several trees, each an [`Executor`] describing one robot task, on a
//! *ready* and a *paused* list. The robot works on one tree at a time: it keeps ticking the
//! current tree while it runs; when the tree's root returns PAUSED (a Human Action Node waits
//! for the human) the tree moves to the paused list and the robot takes the next ready tree by
//! the [`Policy`]. Perception writes the knowledge base; each HAN's rule (eq 6.8, compiled from
//! its PDDL effects when the tree is added) is armed when the HAN pauses and matched
//! incrementally against the KB's changes ([`rules::RuleMatcher`]); when it fires the tree is
//! resumed ([`Executor::resume`]) and goes back to the ready list, to continue at the paused
//! node (Alg 8–10 semantics). A HAN inside a parallel node pauses only its branch — the root
//! keeps RUNNING and the robot stays on the tree — and its rule resumes that branch.
//!
//! **Failure criteria.** A HAN that is not the last child of a fallback is a *human-first*
//! fallback: the robot's branch after it is the plan B. If its rule has not fired within the
//! HAN's timeout — its metadata [`TIMEOUT_KEY`], else [`Dispatcher::set_timeout_factor`] × its
//! expected duration [`DURATION_KEY`] — the dispatcher gives up on the human
//! ([`Executor::give_up_human_action`]), the fallback goes on to the robot's branch, and a
//! [`DispatchEvent::RobotTakesOver`] notifies whoever shows the human what the robot does.

pub mod rules;

use rules::{RuleId, RuleLiteral, RuleMatcher, rule_literals};

use crate::exec::{Executor, PlanIndex};
use crate::kb::KnowledgeBase;
use crate::model::ActionModel;
use crate::status::Status;
use crate::tree::{LeafCall, NodeKind, TreeDocument};

/// Document metadata: the trees of the document that run on one robot through the
/// dispatcher, by name, in priority order (first = highest), separated by spaces or commas (so a
/// listed tree's name has neither, [`is_dispatchable_name`]) —
/// e.g. `Lamp Gearbox` for Fig 6.10a. Read by [`dispatch_list`]; absent, the document runs its
/// main tree alone.
pub const DISPATCH_KEY: &str = "umbra:dispatch";
/// HAN metadata: how long the human is expected to take, in seconds.
pub const DURATION_KEY: &str = "umbra:duration_secs";
/// HAN metadata: how long to wait for the human before the robot takes over, in seconds.
pub const TIMEOUT_KEY: &str = "umbra:timeout_secs";

/// Which ready tree the robot takes when it is free.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Policy {
    /// The highest priority; among equals the one that waited longest (round-robin).
    #[default]
    PriorityThenRoundRobin,
    /// The one that waited longest, whatever its priority.
    RoundRobin,
    /// The first added.
    InsertionOrder,
}

/// Which list a tree is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TreeList {
    /// Ready: the robot may tick it.
    Ready,
    /// Paused at a HAN until its rule fires.
    Paused,
    /// Finished with this status.
    Finished(Status),
}

/// What happened during a dispatcher tick, for traces, the studio and rerun.
#[derive(Clone, Debug, PartialEq)]
pub enum DispatchEvent {
    /// A tree's root returned PAUSED: it moved to the paused list.
    Paused {
        /// The tree.
        tree: usize,
    },
    /// A HAN's rule fired: its tree was resumed.
    Resumed {
        /// The tree.
        tree: usize,
        /// The HAN instance.
        han: PlanIndex,
    },
    /// The human did not finish in time: the robot's branch of the fallback takes over.
    RobotTakesOver {
        /// The tree.
        tree: usize,
        /// The HAN instance.
        han: PlanIndex,
        /// The HAN's call, e.g. `place-screws(s1, s2, s3)`.
        task: String,
        /// How long the robot waited.
        waited_msec: u64,
    },
    /// A tree finished.
    Finished {
        /// The tree.
        tree: usize,
        /// Its root's status.
        status: Status,
    },
}

/// A HAN of a dispatched tree and its rule.
#[derive(Clone, Debug)]
struct HumanWait {
    han: PlanIndex,
    task: String,
    rule: RuleId,
    timeout_msec: Option<u64>,
    armed_at_msec: u64,
}

struct Dispatched<W> {
    name: String,
    executor: Executor<W>,
    priority: i32,
    list: TreeList,
    waits: Vec<HumanWait>,
    /// When it last became ready (for round-robin).
    ready_since: u64,
}

/// Why a paused tree waits: a HAN and the literals of its rule that do not hold.
#[derive(Clone, Debug, PartialEq)]
pub struct Waiting<'a> {
    /// The HAN instance.
    pub han: PlanIndex,
    /// Its call.
    pub task: &'a str,
    /// The rule's literals that do not hold yet.
    pub unmet: Vec<&'a RuleLiteral>,
    /// When the robot gives up on the human, if it does.
    pub deadline_msec: Option<u64>,
}

/// The dispatcher. See the module documentation.
pub struct Dispatcher<W> {
    trees: Vec<Dispatched<W>>,
    matcher: RuleMatcher,
    /// The tree of each rule and its position in the tree's waits.
    rule_owner: Vec<(usize, usize)>,
    policy: Policy,
    timeout_factor: f64,
    current: Option<usize>,
    /// Counts ready transitions, for round-robin.
    sequence: u64,
    events: Vec<DispatchEvent>,
}

impl<W: 'static> Dispatcher<W> {
    /// An empty dispatcher with `policy`, waiting 1.5 × a human-first HAN's duration.
    pub fn new(policy: Policy) -> Self {
        Self {
            trees: Vec::new(),
            matcher: RuleMatcher::new(),
            rule_owner: Vec::new(),
            policy,
            timeout_factor: 1.5,
            current: None,
            sequence: 0,
            events: Vec::new(),
        }
    }

    /// How many times its expected duration the robot waits for a human-first HAN.
    pub fn set_timeout_factor(&mut self, factor: f64) {
        if factor.is_finite() && factor > 0.0 {
            self.timeout_factor = factor;
        }
    }

    /// Adds a ready tree compiled from `document`. Each HAN's rule is compiled from
    /// `han_model(call)` (the domain's model of the human's action) or else the node's own
    /// model; a HAN with neither is refused, since nothing could ever resume its tree.
    pub fn add_tree(
        &mut self,
        name: &str,
        document: &TreeDocument,
        executor: Executor<W>,
        priority: i32,
        kb: &mut KnowledgeBase,
        han_model: &dyn Fn(&LeafCall) -> Option<ActionModel>,
    ) -> Result<usize, String> {
        let tree = self.trees.len();
        let mut waits = Vec::new();
        for (han, call, model) in executor.human_actions() {
            let Some(model) = han_model(call).or_else(|| model.cloned()) else {
                return Err(format!("tree `{name}`: the human action `{call}` has no model, so no rule could resume the tree"));
            };
            let literals = rule_literals(&model, kb);
            let rule = self.matcher.add_rule(literals);
            self.rule_owner.push((tree, waits.len()));
            let timeout_msec = self.timeout_of(document, &executor, han);
            waits.push(HumanWait { han, task: call.to_string(), rule, timeout_msec, armed_at_msec: 0 });
        }
        self.sequence += 1;
        self.trees.push(Dispatched { name: name.to_owned(), executor, priority, list: TreeList::Ready, waits, ready_since: self.sequence });
        Ok(tree)
    }

    /// A human-first HAN's timeout: its metadata's, or the factor times its duration.
    fn timeout_of(&self, document: &TreeDocument, executor: &Executor<W>, han: PlanIndex) -> Option<u64> {
        let instance = executor.instance(han)?;
        let tree = document.tree(instance.tree)?;
        let node = tree.get(instance.node)?;
        let parent = node.parent.and_then(|parent| tree.get(parent));
        let human_first = parent
            .is_some_and(|parent| matches!(parent.kind, NodeKind::Fallback { .. }) && parent.children().last() != Some(&instance.node));
        let seconds = |key: &str| node.metadata.get(key).and_then(|text| text.parse::<f64>().ok()).filter(|s| s.is_finite() && *s >= 0.0);
        let timeout_secs =
            seconds(TIMEOUT_KEY).or_else(|| human_first.then(|| seconds(DURATION_KEY)).flatten().map(|d| d * self.timeout_factor));
        timeout_secs.map(milliseconds)
    }

    /// One dispatcher step at `now_msec`: fire the rules the KB's changes satisfy (and the
    /// timeouts that ran out), then tick the robot's tree — the current one while it runs, else
    /// the next ready one by the policy. Returns the tree ticked and its status, or `None` when
    /// no tree is ready (the robot waits). [`Dispatcher::take_events`] tells what happened.
    pub fn tick(&mut self, kb: &mut KnowledgeBase, world: &mut W, now_msec: u64) -> Option<(usize, Status)> {
        self.fire_rules(kb);
        self.give_up_late_humans(now_msec);
        let tree = match self.current.filter(|&tree| self.trees[tree].list == TreeList::Ready) {
            Some(tree) => tree,
            None => self.next_ready()?,
        };
        self.current = Some(tree);
        let status = self.trees[tree].executor.tick_at_msec(kb, world, now_msec);
        self.arm_paused_humans(tree, kb, now_msec);
        match status {
            Status::Paused => {
                self.trees[tree].list = TreeList::Paused;
                self.current = None;
                self.events.push(DispatchEvent::Paused { tree });
            }
            Status::Success | Status::Failure => {
                self.trees[tree].list = TreeList::Finished(status);
                self.current = None;
                for wait in &self.trees[tree].waits {
                    self.matcher.disarm(wait.rule);
                }
                self.events.push(DispatchEvent::Finished { tree, status });
            }
            _ => {}
        }
        // A rule armed by this tick may already hold (the human was quicker than the robot).
        self.fire_rules(kb);
        Some((tree, status))
    }

    fn next_ready(&self) -> Option<usize> {
        let ready = self.trees.iter().enumerate().filter(|(_, tree)| tree.list == TreeList::Ready);
        match self.policy {
            Policy::PriorityThenRoundRobin => {
                ready.min_by_key(|(index, tree)| (std::cmp::Reverse(tree.priority), tree.ready_since, *index)).map(|(index, _)| index)
            }
            Policy::RoundRobin => ready.min_by_key(|(index, tree)| (tree.ready_since, *index)).map(|(index, _)| index),
            Policy::InsertionOrder => ready.map(|(index, _)| index).next(),
        }
    }

    /// Arms the rules of the tree's HANs that paused in its last tick.
    fn arm_paused_humans(&mut self, tree: usize, kb: &KnowledgeBase, now_msec: u64) {
        let entry = &mut self.trees[tree];
        for wait in &mut entry.waits {
            if entry.executor.is_node_paused(wait.han) && !self.matcher.is_armed(wait.rule) {
                self.matcher.arm(wait.rule, kb);
                wait.armed_at_msec = now_msec;
            }
        }
    }

    fn fire_rules(&mut self, kb: &KnowledgeBase) {
        let fired = self.matcher.update(kb);
        for &rule in fired {
            let (tree, position) = self.rule_owner[rule as usize];
            let entry = &mut self.trees[tree];
            let han = entry.waits[position].han;
            if !entry.executor.is_node_paused(han) {
                continue;
            }
            entry.executor.resume();
            if entry.list == TreeList::Paused {
                entry.list = TreeList::Ready;
                self.sequence += 1;
                entry.ready_since = self.sequence;
            }
            self.events.push(DispatchEvent::Resumed { tree, han });
        }
    }

    fn give_up_late_humans(&mut self, now_msec: u64) {
        for (tree, entry) in self.trees.iter_mut().enumerate() {
            for wait in &entry.waits {
                let Some(timeout) = wait.timeout_msec else { continue };
                let waited_msec = now_msec.saturating_sub(wait.armed_at_msec);
                if !self.matcher.is_armed(wait.rule) || waited_msec < timeout {
                    continue;
                }
                self.matcher.disarm(wait.rule);
                entry.executor.give_up_human_action(wait.han);
                if entry.list == TreeList::Paused {
                    entry.list = TreeList::Ready;
                    self.sequence += 1;
                    entry.ready_since = self.sequence;
                }
                self.events.push(DispatchEvent::RobotTakesOver { tree, han: wait.han, task: wait.task.clone(), waited_msec });
            }
        }
    }

    /// The events since the last call.
    pub fn take_events(&mut self) -> Vec<DispatchEvent> {
        std::mem::take(&mut self.events)
    }

    /// Every tree's name and list.
    pub fn lists(&self) -> impl Iterator<Item = (&str, TreeList)> {
        self.trees.iter().map(|tree| (tree.name.as_str(), tree.list))
    }

    /// The tree the robot works on (ticked last and still running).
    pub fn current(&self) -> Option<usize> {
        self.current
    }

    /// The executor of tree `tree`.
    pub fn executor(&self, tree: usize) -> Option<&Executor<W>> {
        self.trees.get(tree).map(|tree| &tree.executor)
    }

    /// Why tree `tree` waits: each armed HAN with the literals of its rule that do not hold.
    pub fn waiting(&self, tree: usize) -> Vec<Waiting<'_>> {
        let Some(entry) = self.trees.get(tree) else { return Vec::new() };
        entry
            .waits
            .iter()
            .filter(|wait| self.matcher.is_armed(wait.rule))
            .map(|wait| Waiting {
                han: wait.han,
                task: &wait.task,
                unmet: self.matcher.unmet(wait.rule).collect(),
                deadline_msec: wait.timeout_msec.map(|timeout| wait.armed_at_msec + timeout),
            })
            .collect()
    }

    /// `true` when every tree finished.
    pub fn is_done(&self) -> bool {
        self.trees.iter().all(|tree| matches!(tree.list, TreeList::Finished(_)))
    }
}

/// Why a document's [`DISPATCH_KEY`] cannot be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DispatchListError {
    /// A name is not a tree of the document.
    #[error("metadata `{key}` names `{name}`, which is not a tree of the document (it has {known})", key = DISPATCH_KEY)]
    UnknownTree {
        /// The name given.
        name: String,
        /// The document's trees, comma-separated.
        known: String,
    },
    /// A tree is named twice.
    #[error("metadata `{key}` names `{0}` twice; a tree runs once", key = DISPATCH_KEY)]
    Duplicate(String),
}

/// The trees `document`'s [`DISPATCH_KEY`] names, in priority order; empty when the key is
/// absent or blank. Every front end (the analysis, `umbra sim`, the studio) reads it here.
pub fn dispatch_list(document: &TreeDocument) -> Result<Vec<&str>, DispatchListError> {
    let Some(value) = document.metadata.get(DISPATCH_KEY) else { return Ok(Vec::new()) };
    let mut names: Vec<&str> = Vec::new();
    for name in dispatch_names(value) {
        let Some((tree, _)) = document.trees.get_key_value(name) else {
            let known = document.trees.keys().map(String::as_str).collect::<Vec<_>>().join(", ");
            return Err(DispatchListError::UnknownTree { name: name.to_owned(), known });
        };
        if names.contains(&name) {
            return Err(DispatchListError::Duplicate(name.to_owned()));
        }
        names.push(tree.as_str());
    }
    Ok(names)
}

/// The names a [`DISPATCH_KEY`] value lists, as written (unchecked).
pub fn dispatch_names(value: &str) -> impl Iterator<Item = &str> {
    value.split([' ', ',']).map(str::trim).filter(|name| !name.is_empty())
}

/// `true` if a tree called `name` can be listed in [`DISPATCH_KEY`] (no spaces or commas, which
/// separate the names).
pub fn is_dispatchable_name(name: &str) -> bool {
    !name.is_empty() && !name.contains([' ', ','])
}

/// The [`DISPATCH_KEY`] value that names `trees` in this order (each
/// [`is_dispatchable_name`]; others could not be read back).
pub fn dispatch_value<'a>(trees: impl IntoIterator<Item = &'a str>) -> String {
    trees.into_iter().collect::<Vec<_>>().join(" ")
}

/// Seconds (finite, non-negative) as whole milliseconds.
#[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)] // callers pass finite seconds ≥ 0; `as` saturates
fn milliseconds(secs: f64) -> u64 {
    (secs * 1000.0).round() as u64
}
