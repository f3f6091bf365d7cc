//! The tick executor.
//!
//! A [`TreeDocument`] is compiled once into a flat plan (SubTrees inlined, children contiguous,
//! leaves bound to behaviours from a [`BehaviorRegistry`], FOL conditions compiled against the
//! [`KnowledgeBase`]). Ticking then walks the plan without allocating (unless a trace is being
//! recorded).
//!
//! Semantics (thesis Table 2.1 and Alg 8–10 with their errata corrected: Alg 9 ticks
//! `f.children[i]`, Alg 10 ticks every child that is not paused):
//! - **Sequence** (memory, Alg 8): resumes at the RUNNING/PAUSED child, else starts at the first;
//!   returns the first status that is not SUCCESS. *Reactive*: starts at the first child every
//!   tick and halts a later child that was running. *MemoryAcrossFailure* (BT.CPP
//!   `SequenceWithMemory`): also resumes at a child that failed.
//! - **Fallback** (memory, Alg 9 with `tick(f.children[i])`): mirror image on FAILURE.
//! - **Parallel** (Alg 10 corrected): each tick, ticks every child that is not itself paused;
//!   SUCCESS iff ≥ m succeed, FAILURE iff > N − m fail, RUNNING if any runs, else PAUSED.
//! - **PAUSED** propagates like RUNNING through sequences, fallbacks and decorators. A node that
//!   returned PAUSED stays flagged until it returns something else, is halted, or
//!   [`Executor::resume`] is called — which is what the HRC dispatcher does when the human's
//!   expected effects appear (thesis §6.3.2, eq 6.8).
//! - **Decorators**: Inverter, Repeat(n), RetryUntilSuccess(n), ForceSuccess, ForceFailure,
//!   Timeout (milliseconds on the executor's clock, one per tick unless the caller gives the
//!   time, `timers`), δ_p(λ) (§6.4.4); see [`crate::tree::NodeKind`].
//! - **Halting**: a composite that finishes while a child is RUNNING/PAUSED halts it
//!   (recursively); halted nodes become idle and their behaviours get [`ActionBehavior::halt`].
//! - **BehaviorTree.CPP built-ins** run with BT.CPP 4's semantics: its other controls and
//!   decorators (`builtins`), the scripting nodes and pre- and post-condition attributes
//!   (`scripting`) and the nodes about entries (`entries`) on the [`Blackboard`], one scope per
//!   tree instance ([`Executor::blackboard`]), and `Sleep` and `Delay` on the executor's clock
//!   (`timers`).

mod builtins;
mod catalogue;
mod dynamic;
mod entries;
mod op;
mod plan;
mod registry;
pub mod script;
mod scripting;
mod tick;
mod timers;
mod trace;

pub use builtins::executes_builtin;
pub use catalogue::{BehaviourCatalogue, BehaviourKind, BehaviourSpec, CatalogueMismatch};
pub use dynamic::DsnState;
pub use plan::{CompileError, CompileProblem, PhaseRef, PlanIndex};
pub use registry::{
    ActionBehavior, BarrierFunction, BehaviorRegistry, ConditionBehavior, ConditionContext, Factory, LeafContext, SharedControlFunction,
};
pub(crate) use scripting::is_scripting_node;
pub use scripting::{ConstantCondition, ScriptCheck, ScriptFailure, check_scripts};
pub use trace::{TraceEvent, TraceHasher, trace_digest};

use plan::{LeafRuntime, Plan, PlanOp};
use tick::{NodeState, Ticker};

use crate::blackboard::Blackboard;
use crate::kb::KnowledgeBase;
use crate::limits::Limits;
use crate::logic::CompiledFormula;
use crate::status::Status;
use crate::tree::{NodeId, TreeDocument};

/// The phase a PHAST tree is in before any second-level sequence ran (thesis Alg 11, p₀).
pub const INITIAL_PHASE: &str = "p0";

/// The root blackboard entry where a tree with δ nodes keeps its current phase's name (a
/// string, [`INITIAL_PHASE`] until a phase is entered), for scripts, monitors and the studio.
/// It is written when the phase changes, so ticking stays allocation-free in between.
pub const PHASE_ENTRY: &str = "umbra_phase";

/// A compiled tree ready to be ticked. `W` is the world type behaviours see (default `()`).
pub struct Executor<W = ()> {
    plan: Plan,
    state: Vec<NodeState>,
    leaves: Vec<LeafRuntime<W>>,
    formulas: Vec<CompiledFormula>,
    barrier_values: Vec<f64>,
    tick_count: u64,
    /// The clock at the last tick, in milliseconds ([`Executor::tick_at_msec`]).
    clock_msec: u64,
    /// How far [`Executor::tick`] moves the clock (1 ms unless set).
    tick_period_msec: u64,
    phase: PhaseRef,
    visited_last_tick: u64,
    /// [`Limits::max_repeats_per_tick`].
    max_repeats_per_tick: u64,
    trace: Option<Vec<TraceEvent>>,
    /// BehaviorTree.CPP's blackboard: one scope per tree instance ([`crate::blackboard`]).
    blackboard: Blackboard,
    /// The blackboard before the first tick, for [`Executor::reset`].
    initial_blackboard: Blackboard,
    script_errors: Vec<ScriptFailure>,
    /// The Dynamic Sequence Nodes ([`dynamic`]), with one ordering memory sized to the largest.
    dsns: Vec<dynamic::DsnRuntime>,
    order_search: crate::dsn::search::OrderSearch,
    motion: std::rc::Rc<dyn crate::dsn::weigh::MotionModel<W>>,
}

/// A node instance of the plan, as seen from outside (for status colours and traces).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NodeInstance<'a> {
    /// The instance index.
    pub index: PlanIndex,
    /// The tree the node belongs to.
    pub tree: &'a str,
    /// The node within that tree.
    pub node: NodeId,
    /// The parent instance (`None` for the root).
    pub parent: Option<PlanIndex>,
    /// Status of the last tick that reached it; `None` if idle.
    pub status: Option<Status>,
    /// The tick at which it was last ticked (0 = never).
    pub ticked_at: u64,
}

impl<W: 'static> Executor<W> {
    /// Compiles the document's main tree with the default [`Limits`].
    pub fn new(document: &TreeDocument, registry: &BehaviorRegistry<W>, kb: &mut KnowledgeBase) -> Result<Self, CompileError> {
        Self::with_limits(document, registry, kb, &Limits::default())
    }

    /// Compiles the document's main tree within `limits` (see [`Executor::for_tree`]).
    pub fn with_limits(
        document: &TreeDocument,
        registry: &BehaviorRegistry<W>,
        kb: &mut KnowledgeBase,
        limits: &Limits,
    ) -> Result<Self, CompileError> {
        let Some(name) = document.main_tree_name() else {
            let message = if document.trees.is_empty() {
                "the document has no trees".to_owned()
            } else {
                format!("the document has {} trees and names no main tree", document.trees.len())
            };
            return Err(CompileError { problems: vec![CompileProblem { tree: String::new(), node: None, message }] });
        };
        Self::for_tree(document, name, &[], registry, kb, limits)
    }

    /// Compiles the tree `tree_name`; SubTree references resolve in the document, then in
    /// `libraries` in order. A tree deeper than [`Limits::max_tree_depth`] or with more than
    /// [`Limits::max_subtree_instances`] instances is refused before anything is inlined.
    pub fn for_tree(
        document: &TreeDocument,
        tree_name: &str,
        libraries: &[&TreeDocument],
        registry: &BehaviorRegistry<W>,
        kb: &mut KnowledgeBase,
        limits: &Limits,
    ) -> Result<Self, CompileError> {
        let compiled = plan::compile(document, tree_name, libraries, registry, kb, limits)?;
        let documents: Vec<&TreeDocument> = std::iter::once(document).chain(libraries.iter().copied()).collect();
        let dsns = dynamic::compile_dsns(&compiled.plan, &compiled.leaves, &documents, kb, None);
        let order_search = order_search_for(&dsns);
        let motion = registry.motion.clone().unwrap_or_else(|| std::rc::Rc::new(crate::dsn::weigh::KbMotion));
        let nodes = compiled.plan.nodes.len();
        let leaves = compiled.leaves.len();
        Ok(Self {
            plan: compiled.plan,
            state: vec![NodeState::default(); nodes],
            leaves: compiled.leaves,
            formulas: compiled.formulas,
            barrier_values: vec![f64::NAN; leaves],
            tick_count: 0,
            clock_msec: 0,
            tick_period_msec: 1,
            phase: PhaseRef::Initial,
            visited_last_tick: 0,
            max_repeats_per_tick: limits.max_repeats_per_tick,
            trace: None,
            initial_blackboard: compiled.blackboard.clone(),
            blackboard: compiled.blackboard,
            script_errors: Vec::new(),
            dsns,
            order_search,
            motion,
        })
    }

    /// Recompiles the DSNs with eq 6.3's `A` = `actions` (the domain's ground actions) instead
    /// of the tree's own action models. Call it before the first tick.
    pub fn set_domain_actions(
        &mut self,
        document: &TreeDocument,
        libraries: &[&TreeDocument],
        actions: &[crate::ActionModel],
        kb: &mut KnowledgeBase,
    ) {
        let documents: Vec<&TreeDocument> = std::iter::once(document).chain(libraries.iter().copied()).collect();
        self.dsns = dynamic::compile_dsns(&self.plan, &self.leaves, &documents, kb, Some(actions));
        self.order_search = order_search_for(&self.dsns);
    }

    /// Ticks the root once and returns its status. The clock that `Sleep`, `Delay` and `Timeout`
    /// read moves on by the tick period ([`Executor::set_tick_period_msec`], 1 ms unless set);
    /// the first tick is at 0 ms.
    pub fn tick(&mut self, kb: &mut KnowledgeBase, world: &mut W) -> Status {
        let now_msec = if self.tick_count == 0 { self.clock_msec } else { self.clock_msec.saturating_add(self.tick_period_msec) };
        self.tick_at_msec(kb, world, now_msec)
    }

    /// Ticks the root once at `now_msec` on the caller's clock (a robot's, the wall clock's or
    /// a simulation's, in milliseconds), which `Sleep`, `Delay` and `Timeout` measure. A time
    /// before the last tick's counts as the last tick's: the clock never goes back.
    pub fn tick_at_msec(&mut self, kb: &mut KnowledgeBase, world: &mut W, now_msec: u64) -> Status {
        self.clock_msec = self.clock_msec.max(now_msec);
        self.tick_count = self.tick_count.saturating_add(1);
        let mut ticker = self.ticker(kb, world);
        let mut status = ticker.tick_node(0);
        // A node yielded to make the tree interruptible: tick again from the root, within this
        // tick (BehaviorTree.CPP's `tickOnce` on a wake-up signal).
        while status == Status::Running && std::mem::take(&mut ticker.wake_up) {
            status = ticker.tick_node(0);
        }
        let visited = ticker.visited;
        self.visited_last_tick = visited;
        self.update_phase();
        status
    }

    /// Halts every running or paused node (they become idle; behaviours get `halt`).
    pub fn halt(&mut self, kb: &mut KnowledgeBase, world: &mut W) {
        self.ticker(kb, world).halt(0);
    }

    fn ticker<'a>(&'a mut self, kb: &'a mut KnowledgeBase, world: &'a mut W) -> Ticker<'a, W> {
        Ticker {
            plan: &self.plan,
            state: &mut self.state,
            leaves: &mut self.leaves,
            formulas: &mut self.formulas,
            barrier_values: &mut self.barrier_values,
            kb,
            world,
            blackboard: &mut self.blackboard,
            script_errors: &mut self.script_errors,
            tick: self.tick_count,
            now_msec: self.clock_msec,
            phase: self.phase,
            visited: 0,
            repeats_left: self.max_repeats_per_tick,
            wake_up: false,
            trace: self.trace.as_mut(),
            dsns: &mut self.dsns,
            order_search: &mut self.order_search,
            motion: &*self.motion,
        }
    }

    /// Halts the tree and forgets all statuses, counters, the phase and the tick count.
    pub fn reset(&mut self, kb: &mut KnowledgeBase, world: &mut W) {
        self.halt(kb, world);
        self.state.fill(NodeState::default());
        self.barrier_values.fill(f64::NAN);
        self.tick_count = 0;
        self.clock_msec = 0;
        self.phase = PhaseRef::Initial;
        self.visited_last_tick = 0;
        self.blackboard = self.initial_blackboard.clone();
        self.script_errors.clear();
        for dsn in &mut self.dsns {
            dsn.start();
            dsn.choices = 0;
            dsn.strips_rejections = 0;
            dsn.method = None;
        }
        if let Some(trace) = &mut self.trace {
            trace.clear();
        }
    }
}

impl<W> Executor<W> {
    /// Clears every PAUSED flag so paused children of parallel nodes are ticked again — the
    /// dispatcher's `activate(t)` of thesis §6.3.2.
    pub fn resume(&mut self) {
        for state in &mut self.state {
            state.paused = false;
        }
    }

    /// Every Dynamic Sequence Node's current order, cost and failure reason, in plan order.
    pub fn dsn_states(&self) -> impl Iterator<Item = DsnState<'_>> {
        self.dsns.iter().map(dynamic::DsnRuntime::view)
    }

    /// The Human Action Node instances, in plan order: instance, call and designer-given model.
    pub fn human_actions(&self) -> impl Iterator<Item = (PlanIndex, &crate::tree::LeafCall, Option<&crate::ActionModel>)> {
        self.plan.nodes.iter().enumerate().filter_map(|(index, node)| match node.op {
            PlanOp::Leaf(leaf) if matches!(self.leaves[leaf as usize], LeafRuntime::Human(_) | LeafRuntime::HumanExpectation(_)) => {
                let info = &self.plan.leaf_info[leaf as usize];
                Some((index as PlanIndex, &info.call, info.model.as_ref()))
            }
            _ => None,
        })
    }

    /// Whether the node at `index` returned PAUSED and was not resumed since.
    pub fn is_node_paused(&self, index: PlanIndex) -> bool {
        self.state.get(index as usize).is_some_and(|state| state.paused && state.status == Some(Status::Paused))
    }

    /// Stops waiting for the Human Action Node at `index`: its next tick halts it and returns
    /// FAILURE, so a human-first fallback goes on to the robot's branch (thesis §6.3: the
    /// failure criterion of a HAN). Every PAUSED flag is cleared, as [`Executor::resume`] does.
    /// `false` if `index` is not a HAN.
    pub fn give_up_human_action(&mut self, index: PlanIndex) -> bool {
        if !self.human_actions().any(|(han, _, _)| han == index) {
            return false;
        }
        self.state[index as usize].given_up = true;
        self.resume();
        true
    }

    /// `true` if the root returned PAUSED on the last tick.
    pub fn is_paused(&self) -> bool {
        self.state.first().is_some_and(|state| state.status == Some(Status::Paused))
    }

    /// Number of ticks so far.
    pub fn tick_count(&self) -> u64 {
        self.tick_count
    }

    /// The clock at the last tick, in milliseconds.
    pub fn clock_msec(&self) -> u64 {
        self.clock_msec
    }

    /// How far each [`Executor::tick`] moves the clock (a simulation's time step; 1 ms unless
    /// set, so a BT.CPP file's milliseconds count ticks).
    pub fn set_tick_period_msec(&mut self, period_msec: u64) {
        self.tick_period_msec = period_msec;
    }

    /// Number of node ticks during the last root tick (each visit counted).
    pub fn visited_last_tick(&self) -> u64 {
        self.visited_last_tick
    }

    /// Number of node instances in the plan.
    pub fn instance_count(&self) -> usize {
        self.plan.nodes.len()
    }

    /// The instance at `index`.
    pub fn instance(&self, index: PlanIndex) -> Option<NodeInstance<'_>> {
        let node = self.plan.nodes.get(index as usize)?;
        let state = self.state[index as usize];
        Some(NodeInstance {
            index,
            tree: &self.plan.tree_names[node.tree as usize],
            node: node.node,
            parent: node.parent,
            status: state.status,
            ticked_at: state.ticked_at,
        })
    }

    /// All instances in depth-first (tick) order.
    pub fn instances(&self) -> impl Iterator<Item = NodeInstance<'_>> {
        (0..self.plan.nodes.len() as PlanIndex).filter_map(|index| self.instance(index))
    }

    /// The instances of `node` of tree `tree` (several if the tree is used by several SubTrees).
    pub fn instances_of(&self, tree: &str, node: NodeId) -> impl Iterator<Item = NodeInstance<'_>> {
        self.instances().filter(move |instance| instance.tree == tree && instance.node == node)
    }

    /// The last status of the first instance of `node` in `tree` (`None`: idle or absent).
    pub fn status_of(&self, tree: &str, node: NodeId) -> Option<Status> {
        self.instances_of(tree, node).next().and_then(|instance| instance.status)
    }

    /// The root's last status.
    pub fn root_status(&self) -> Option<Status> {
        self.state.first().and_then(|state| state.status)
    }

    /// The last h(x) of a CBF instance (NaN before its first tick; `None` if not a CBF).
    pub fn barrier_value(&self, index: PlanIndex) -> Option<f64> {
        match self.plan.nodes.get(index as usize)?.op {
            PlanOp::Leaf(leaf) if matches!(self.leaves[leaf as usize], LeafRuntime::Barrier(_)) => Some(self.barrier_values[leaf as usize]),
            _ => None,
        }
    }

    /// The current PHAST phase: the root child entered last in the previous tick, or p₀
    /// ([`INITIAL_PHASE`]; see `update_phase`).
    pub fn phase(&self) -> PhaseRef {
        self.phase
    }

    /// BehaviorTree.CPP's blackboard as the scripts left it.
    pub fn blackboard(&self) -> &Blackboard {
        &self.blackboard
    }

    /// The blackboard, to seed entries before a tick (or change them between ticks).
    pub fn blackboard_mut(&mut self) -> &mut Blackboard {
        &mut self.blackboard
    }

    /// The run-time errors of scripts since the last call (where BT.CPP throws, the node
    /// failed), oldest first.
    pub fn take_script_errors(&mut self) -> Vec<ScriptFailure> {
        std::mem::take(&mut self.script_errors)
    }

    /// Starts recording a trace (clearing a previous one).
    pub fn record_trace(&mut self) {
        self.trace = Some(Vec::new());
    }

    /// The recorded trace (empty if not recording).
    pub fn trace(&self) -> &[TraceEvent] {
        self.trace.as_deref().unwrap_or(&[])
    }

    /// Takes the recorded trace, leaving recording on with an empty trace.
    pub fn take_trace(&mut self) -> Vec<TraceEvent> {
        self.trace.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// The phase after a tick (§6.4.4): the root's child entered last — ticked this tick and
    /// not failed (a phase whose guard did not hold was not entered) — or p₀ when every child
    /// failed or the child entered is the fall-back phase: the SCT semantics of
    /// [`crate::phast::sct`]. A tick that did not reach the root's children keeps the phase.
    fn update_phase(&mut self) {
        let Some(root) = self.plan.nodes.first() else { return };
        let start = root.children.start as usize;
        let kids = &self.plan.children[start..start + root.children.len as usize];
        let ticked = |child: &PlanIndex| self.state[*child as usize].ticked_at == self.tick_count;
        if !kids.iter().any(ticked) {
            return;
        }
        let entered = kids.iter().rposition(|child| ticked(child) && self.state[*child as usize].status != Some(Status::Failure));
        let phase = entered.and_then(|position| self.plan.root_phases.get(position)).map_or(PhaseRef::Initial, |(phase, _)| *phase);
        let announce = self.plan.has_deltas && (phase != self.phase || self.tick_count == 1);
        self.phase = phase;
        if announce {
            let name = self.phase_name().to_owned();
            self.blackboard.set(Blackboard::ROOT, PHASE_ENTRY, crate::blackboard::Value::Str(name));
        }
    }

    /// The current PHAST phase's name: the label of its root child, or [`INITIAL_PHASE`].
    pub fn phase_name(&self) -> &str {
        match self.phase {
            PhaseRef::Initial => INITIAL_PHASE,
            PhaseRef::RootChild(position) => self.plan.root_phases.get(position as usize).map_or(INITIAL_PHASE, |(_, name)| name.as_str()),
        }
    }
}

impl Executor<()> {
    /// Ticks a tree whose behaviours need no world (`W = ()`).
    pub fn tick_kb(&mut self, kb: &mut KnowledgeBase) -> Status {
        self.tick(kb, &mut ())
    }
}

/// Ordering memory for the largest of `dsns` (one per executor: a Held–Karp table for 16
/// children is about 9 MB).
fn order_search_for(dsns: &[dynamic::DsnRuntime]) -> crate::dsn::search::OrderSearch {
    let units = dsns.iter().map(|dsn| dsn.model.units().len()).max().unwrap_or(0);
    let words = dsns.iter().map(|dsn| dsn.model.words()).max().unwrap_or(1);
    crate::dsn::search::OrderSearch::new(units, words)
}
