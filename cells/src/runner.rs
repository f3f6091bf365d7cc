//! Running a tree in a cell: the fixed-rate loop, the Human-Action-Node dispatcher, the
//! incremental trace digest and the [`SimulationReport`].
//!
//! Each tick: the world advances one period ([`Cell::step`]: belts, humans, faults,
//! perception → KB); Human Action Nodes paused at the previous tick whose eq 6.8 rule now fires
//! re-activate the tree ([`Executor::resume`], the dispatcher's `activate(t)`; the rules and
//! their incremental matcher are the engine's, [`umbra_engine::dispatch::rules`]); then the root
//! is ticked once against the KB and the world. A tree that finishes is ticked again from its
//! root while the cell's task is not done ("as long as the tree is ticked, the robot will keep
//! performing these tasks", §2.3.1), unless [`RunOptions::restart_on_finish`] is off.

use serde::Serialize;
use umbra_engine::dispatch::rules::{RuleId, RuleMatcher, rule_literals};
use umbra_engine::exec::{Executor, PlanIndex, TraceHasher};
use umbra_engine::kb::KnowledgeBase;
use umbra_engine::{Limits, Status, TreeDocument};

use crate::cell::{Cell, CellError, CellEvent, CellInfo, EventLevel, Metric};
use crate::scene::Scene;

/// How a run is set up.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunOptions {
    /// Seed of every random stream of the cell.
    pub seed: u64,
    /// Stop after this many ticks (default: the cell's [`CellInfo::default_max_ticks`]).
    pub max_ticks: Option<u64>,
    /// Tick a finished tree again while the task is not done (default `true`).
    pub restart_on_finish: bool,
    /// The tree depth and SubTree budgets the executor compiles within.
    pub limits: Limits,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self { seed: 1, max_ticks: None, restart_on_finish: true, limits: Limits::default() }
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The cell's task is done.
    TaskComplete,
    /// The tree finished and restarting was off.
    TreeFinished,
    /// The tick limit was reached first.
    TickLimit,
}

/// What a run produced.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimulationReport {
    /// The cell.
    pub cell: String,
    /// The executed tree.
    pub tree: String,
    /// The seed.
    pub seed: u64,
    /// Ticks executed.
    pub ticks: u64,
    /// Simulated seconds.
    pub sim_time_secs: f64,
    /// Why the run stopped.
    pub outcome: Outcome,
    /// The root's status at the last tick.
    pub final_status: Option<Status>,
    /// How often the root finished (SUCCESS or FAILURE) and was restarted or stopped.
    pub tree_runs: u64,
    /// How often a paused tree was re-activated because a human's effects appeared.
    pub resumes: u64,
    /// FNV-1a digest of the whole tick trace (equal to `umbra_engine::exec::trace_digest`).
    pub trace_digest: u64,
    /// Number of trace events.
    pub trace_events: u64,
    /// The cell's metrics at the end.
    pub metrics: Vec<Metric>,
    /// Warnings of the world (injected faults, missed cubes), in order.
    pub warnings: Vec<CellEvent>,
}

impl SimulationReport {
    /// The value of metric `name`.
    pub fn metric(&self, name: &str) -> Option<f64> {
        self.metrics.iter().find(|metric| metric.name == name).map(|metric| metric.value)
    }
}

/// A paused Human Action Node and what its tree waits for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HumanWait {
    /// The HAN's instance.
    pub index: PlanIndex,
    /// Its call, e.g. `place-screws(s1, s2, s3)`.
    pub task: String,
    /// Its rule's literals that do not hold, e.g. `(in-place s3)`.
    pub unmet: Vec<String>,
}

/// A Dynamic Sequence Node's order as viewers show it.
#[derive(Clone, Debug, PartialEq)]
pub struct DsnOrder {
    /// The DSN's instance.
    pub index: PlanIndex,
    /// The units finished in this run of the DSN, in the order they ran (their last child's name).
    pub done: Vec<String>,
    /// The chosen order of the rest; the first is running.
    pub planned: Vec<String>,
    /// The instance of each unit's last child, in the order of `done` then `planned` (for
    /// numbering the DSN's children on a canvas).
    pub children: Vec<PlanIndex>,
    /// The chosen order's cost (eq 6.2–6.7; may be negative).
    pub cost: f64,
    /// How the order was found.
    pub method: Option<&'static str>,
    /// Why the DSN failed without ticking a child (or, if it waits for the world, why it waits).
    pub failure: Option<String>,
    /// The DSN waits for the world instead of failing.
    pub waits_for_world: bool,
}

/// A node instance of the running tree, for viewers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NodeView {
    /// The executor's instance index (tick order).
    pub index: PlanIndex,
    /// The parent instance.
    pub parent: Option<PlanIndex>,
    /// Depth below the root.
    pub depth: usize,
    /// Display name (label, or the kind's summary).
    pub name: String,
    /// The JSON type name of the node kind (`sequence`, `cbf`, …).
    pub kind: &'static str,
}

/// Read access to a running simulation, for observers (the rerun streamer, progress bars).
pub trait SimulationView {
    /// The cell.
    fn info(&self) -> CellInfo;
    /// The executed document.
    fn document(&self) -> &TreeDocument;
    /// The name of the executed tree.
    fn tree_name(&self) -> &str;
    /// Ticks so far.
    fn tick(&self) -> u64;
    /// The tick limit of this run.
    fn max_ticks(&self) -> u64;
    /// Simulated seconds so far.
    fn sim_time_secs(&self) -> f64;
    /// The robot's knowledge base.
    fn kb(&self) -> &KnowledgeBase;
    /// The node instances, in tick order.
    fn nodes(&self) -> &[NodeView];
    /// Last status of instance `index` and the tick at which it was last ticked (0 = never).
    fn node_status(&self, index: PlanIndex) -> (Option<Status>, u64);
    /// The last h(x) of a CBF instance (`None` for other nodes, NaN before its first tick).
    fn barrier_value(&self, index: PlanIndex) -> Option<f64>;
    /// The cell's metrics now.
    fn metrics(&self) -> Vec<Metric>;
    /// Every Dynamic Sequence Node's current order (thesis §6.2.4), in plan order.
    fn dsn_orders(&self) -> Vec<DsnOrder> {
        Vec::new()
    }
    /// The PHAST phase the tree is in (§6.4.4; `p0` for trees without phases).
    fn phase_name(&self) -> &str {
        umbra_engine::INITIAL_PHASE
    }
    /// The Human Action Nodes the tree waits for, each with the literals of its eq 6.8 rule
    /// that do not hold yet.
    fn waiting_for_humans(&self) -> Vec<HumanWait> {
        Vec::new()
    }
    /// The world's events of the last tick.
    fn events(&self) -> &[CellEvent];
    /// The unchanging part of the scene.
    fn static_scene(&self, scene: &mut Scene);
    /// The changing part of the scene.
    fn scene(&self, scene: &mut Scene);
}

/// Watches a running simulation.
pub trait Observer {
    /// Called once before the first tick.
    fn start(&mut self, view: &dyn SimulationView) -> Result<(), CellError> {
        let _ = view;
        Ok(())
    }

    /// Called after every tick.
    fn tick(&mut self, view: &dyn SimulationView) -> Result<(), CellError>;

    /// Called once after the last tick.
    fn finish(&mut self, view: &dyn SimulationView, report: &SimulationReport) -> Result<(), CellError> {
        let _ = (view, report);
        Ok(())
    }
}

/// An observer that does nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    fn tick(&mut self, _view: &dyn SimulationView) -> Result<(), CellError> {
        Ok(())
    }
}

/// A running simulation of cell `C`.
pub struct Simulation<C: Cell> {
    world: C,
    kb: KnowledgeBase,
    executor: Executor<C>,
    document: TreeDocument,
    tree_name: String,
    nodes: Vec<NodeView>,
    /// Each Human Action Node instance with effects and its eq 6.8 rule.
    human_actions: Vec<(PlanIndex, RuleId)>,
    rules: RuleMatcher,
    /// Each DSN's child instances, in child order (for [`DsnOrder::children`]).
    dsn_children: Vec<Vec<PlanIndex>>,
    options: RunOptions,
    max_ticks: u64,
    events: Vec<CellEvent>,
    warnings: Vec<CellEvent>,
    hasher: TraceHasher,
    trace_events: u64,
    last_status: Option<Status>,
    tree_runs: u64,
    resumes: u64,
    outcome: Option<Outcome>,
}

impl<C: Cell> Simulation<C> {
    /// Sets up cell `C` with `config` and runs `tree` (default: the cell's reference tree).
    pub fn new(config: &C::Config, tree: Option<TreeDocument>, options: RunOptions) -> Result<Self, CellError> {
        let (world, mut kb) = C::new(config, options.seed)?;
        let document = match tree {
            Some(document) => document,
            None => C::reference_tree()?,
        };
        let registry = C::registry();
        let mut executor = Executor::with_limits(&document, &registry, &mut kb, &options.limits)?;
        executor.record_trace();
        let tree_name = document.main_tree_name().unwrap_or_default().to_owned();
        let nodes = node_views(&executor, &document);
        let mut rules = RuleMatcher::new();
        let human_actions = human_action_rules(&world, &executor, &mut kb, &mut rules);
        let dsn_children = executor
            .dsn_states()
            .map(|dsn| executor.instances().filter(|instance| instance.parent == Some(dsn.index)).map(|instance| instance.index).collect())
            .collect();
        let max_ticks = options.max_ticks.unwrap_or(C::info().default_max_ticks);
        Ok(Self {
            world,
            kb,
            executor,
            document,
            tree_name,
            nodes,
            human_actions,
            rules,
            dsn_children,
            options,
            max_ticks,
            events: Vec::new(),
            warnings: Vec::new(),
            hasher: TraceHasher::new(),
            trace_events: 0,
            last_status: None,
            tree_runs: 0,
            resumes: 0,
            outcome: None,
        })
    }

    /// The world (ground truth).
    pub fn world(&self) -> &C {
        &self.world
    }

    /// Mutable access to the world between ticks (e.g. to move a part at run time).
    pub fn world_mut(&mut self) -> &mut C {
        &mut self.world
    }

    /// The robot's knowledge base.
    pub fn knowledge_base(&self) -> &KnowledgeBase {
        &self.kb
    }

    /// The executor.
    pub fn executor(&self) -> &Executor<C> {
        &self.executor
    }

    /// Why the run stopped, once it has.
    pub fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }

    /// Advances one tick; returns the outcome once the run is over (then does nothing).
    pub fn step(&mut self) -> Option<Outcome> {
        if self.outcome.is_some() {
            return self.outcome;
        }
        self.world.step(&mut self.kb);
        self.events.clear();
        self.world.drain_events(&mut self.events);
        self.warnings.extend(self.events.iter().filter(|event| event.level == EventLevel::Warning).cloned());
        self.dispatch_human_actions();
        // Sleep, Delay and Timeout measure the cell's simulated time.
        let now_msec = milliseconds(self.world.sim_time_secs());
        let status = self.executor.tick_at_msec(&mut self.kb, &mut self.world, now_msec);
        for event in self.executor.take_trace() {
            self.hasher.push(&event);
            self.trace_events += 1;
        }
        self.last_status = Some(status);
        // Rules are armed when their HAN pauses (and fire, at the earliest, after the next step).
        for &(index, rule) in &self.human_actions {
            if self.executor.is_node_paused(index) && !self.rules.is_armed(rule) {
                self.rules.arm(rule, &self.kb);
            }
        }
        if status.is_finished() {
            self.tree_runs += 1;
        }
        self.outcome = if self.world.is_done(&self.kb) {
            Some(Outcome::TaskComplete)
        } else if status.is_finished() && !self.options.restart_on_finish {
            Some(Outcome::TreeFinished)
        } else if self.executor.tick_count() >= self.max_ticks {
            Some(Outcome::TickLimit)
        } else {
            None
        };
        self.outcome
    }

    /// Runs to the end, calling `observer` after every tick.
    pub fn run(&mut self, observer: &mut dyn Observer) -> Result<SimulationReport, CellError> {
        observer.start(self)?;
        while self.outcome.is_none() {
            self.step();
            observer.tick(self)?;
        }
        let report = self.report();
        observer.finish(self, &report)?;
        Ok(report)
    }

    /// The report of the run so far.
    pub fn report(&self) -> SimulationReport {
        SimulationReport {
            cell: C::info().name.to_owned(),
            tree: self.tree_name.clone(),
            seed: self.options.seed,
            ticks: self.executor.tick_count(),
            sim_time_secs: self.world.sim_time_secs(),
            outcome: self.outcome.unwrap_or(Outcome::TickLimit),
            final_status: self.last_status,
            tree_runs: self.tree_runs,
            resumes: self.resumes,
            trace_digest: self.hasher.digest(),
            trace_events: self.trace_events,
            metrics: self.world.metrics(),
            warnings: self.warnings.clone(),
        }
    }

    /// Eq 6.8: when the rule of a Human Action Node that was PAUSED at the last tick fires (all
    /// its add effects true, no delete effect true), the tree is re-activated.
    fn dispatch_human_actions(&mut self) {
        let fired = self.rules.update(&self.kb);
        let activate = self.human_actions.iter().any(|&(index, rule)| fired.contains(&rule) && self.executor.is_node_paused(index));
        if activate {
            self.executor.resume();
            self.resumes += 1;
        }
    }
}

impl<C: Cell> SimulationView for Simulation<C> {
    fn info(&self) -> CellInfo {
        C::info()
    }

    fn document(&self) -> &TreeDocument {
        &self.document
    }

    fn tree_name(&self) -> &str {
        &self.tree_name
    }

    fn tick(&self) -> u64 {
        self.executor.tick_count()
    }

    fn max_ticks(&self) -> u64 {
        self.max_ticks
    }

    fn sim_time_secs(&self) -> f64 {
        self.world.sim_time_secs()
    }

    fn kb(&self) -> &KnowledgeBase {
        &self.kb
    }

    fn nodes(&self) -> &[NodeView] {
        &self.nodes
    }

    fn node_status(&self, index: PlanIndex) -> (Option<Status>, u64) {
        self.executor.instance(index).map_or((None, 0), |instance| (instance.status, instance.ticked_at))
    }

    fn barrier_value(&self, index: PlanIndex) -> Option<f64> {
        self.executor.barrier_value(index)
    }

    fn metrics(&self) -> Vec<Metric> {
        self.world.metrics()
    }

    fn waiting_for_humans(&self) -> Vec<HumanWait> {
        self.human_actions
            .iter()
            .filter(|&&(_, rule)| self.rules.is_armed(rule))
            .map(|&(index, rule)| HumanWait {
                index,
                task: self.nodes.get(index as usize).map_or_else(String::new, |node| node.name.clone()),
                unmet: self.rules.unmet(rule).map(|literal| literal.text.clone()).collect(),
            })
            .collect()
    }

    fn phase_name(&self) -> &str {
        self.executor.phase_name()
    }

    fn dsn_orders(&self) -> Vec<DsnOrder> {
        self.executor
            .dsn_states()
            .zip(&self.dsn_children)
            .map(|(state, kids)| {
                let name = |&unit: &usize| state.model.units()[unit].name.clone();
                let child = |&unit: &usize| state.model.units()[unit].children.end.checked_sub(1).and_then(|last| kids.get(last).copied());
                DsnOrder {
                    index: state.index,
                    done: state.done.iter().map(name).collect(),
                    planned: state.planned.iter().map(name).collect(),
                    children: state.done.iter().chain(state.planned).filter_map(child).collect(),
                    cost: state.cost,
                    method: state.method.map(umbra_engine::dsn::search::OrderMethod::name),
                    failure: state.failure.map(str::to_owned),
                    waits_for_world: state.waits_for_world,
                }
            })
            .collect()
    }

    fn events(&self) -> &[CellEvent] {
        &self.events
    }

    fn static_scene(&self, scene: &mut Scene) {
        self.world.static_scene(scene);
    }

    fn scene(&self, scene: &mut Scene) {
        self.world.scene(scene);
    }
}

fn node_views<C: Cell>(executor: &Executor<C>, document: &TreeDocument) -> Vec<NodeView> {
    let mut views: Vec<NodeView> = Vec::with_capacity(executor.instance_count());
    for instance in executor.instances() {
        let node = document.tree(instance.tree).and_then(|tree| tree.get(instance.node));
        let depth = instance.parent.and_then(|parent| views.get(parent as usize)).map_or(0, |parent| parent.depth + 1);
        views.push(NodeView {
            index: instance.index,
            parent: instance.parent,
            depth,
            name: node.map_or_else(|| format!("{}", instance.node), umbra_engine::Node::display_name),
            kind: node.map_or("unknown", |node| node.kind.type_name()),
        });
    }
    views
}

/// The eq 6.8 rule of every Human Action Node instance whose model (the node's, else the cell's)
/// has effects, added to `rules` disarmed.
fn human_action_rules<C: Cell>(
    world: &C,
    executor: &Executor<C>,
    kb: &mut KnowledgeBase,
    rules: &mut RuleMatcher,
) -> Vec<(PlanIndex, RuleId)> {
    executor
        .human_actions()
        .filter_map(|(index, call, model)| {
            let model = model.cloned().or_else(|| world.human_action_model(call))?;
            (!model.add.is_empty() || !model.del.is_empty()).then(|| (index, rules.add_rule(rule_literals(&model, kb))))
        })
        .collect()
}

/// Simulated seconds as whole milliseconds (0 before the start; saturating).
// The value is finite and not negative here, and `as` saturates at `u64::MAX`.
#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
pub(crate) fn milliseconds(secs: f64) -> u64 {
    if secs.is_finite() && secs > 0.0 { (secs * 1000.0).round() as u64 } else { 0 }
}
