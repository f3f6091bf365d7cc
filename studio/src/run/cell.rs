//! Running the tree in a simulated work cell of [`umbra_cells`] (conveyor, nut-and-bolt, lamp,
//! screwing, pouring, forging): the cell's world advances one fixed step per tick, its
//! perception writes the KB and its behaviours act on the world, deterministically for a seed.

use umbra_cells::hrc::{TreeRow, dispatched_trees};
use umbra_cells::{AnyDispatch, AnySimulation, CellEntry, CellError, Outcome, RunOptions, cell_entries};
use umbra_engine::exec::PlanIndex;
use umbra_engine::{KnowledgeBase, Limits, NodeId, Status, TreeDocument};

/// A cell picked in the Run panel, and its running simulation (built on the first tick).
pub struct CellRun {
    entry: &'static CellEntry,
    seed: u64,
    initial_kb: KnowledgeBase,
    simulation: Option<Running>,
    /// The DSNs' orders, the awaited human actions and the dispatched trees after the last step
    /// (read every frame).
    orders: Vec<umbra_cells::DsnOrder>,
    waits: Vec<umbra_cells::HumanWait>,
    dispatched: Vec<TreeRow>,
    phase: String,
}

/// The main tree alone, or the trees the document's `umbra:dispatch` names on one robot
/// through the dispatcher (thesis §6.3).
enum Running {
    Tree(Box<dyn AnySimulation>),
    Dispatched(Box<dyn AnyDispatch>),
}

/// What one tick of a cell produced.
pub struct CellTick {
    /// The tick number (1 for the first).
    pub tick: u64,
    /// The root's status.
    pub root: Status,
    /// Per plan instance: its status and whether this tick reached it.
    pub instances: Box<[(Option<Status>, bool)]>,
    /// The world's events of this tick, as `t=1.20 s: text` lines.
    pub events: Vec<String>,
    /// Why the run stopped, if it did at this tick.
    pub outcome: Option<Outcome>,
}

impl CellRun {
    /// The cell named `name` run with `seed`; the initial KB is the cell's at that seed.
    pub fn new(name: &str, seed: u64) -> Result<Self, CellError> {
        let entry = umbra_cells::find_cell(name)?;
        let initial_kb = entry.initial_kb(seed)?;
        Ok(Self {
            entry,
            seed,
            initial_kb,
            simulation: None,
            orders: Vec::new(),
            waits: Vec::new(),
            dispatched: Vec::new(),
            phase: String::new(),
        })
    }

    /// The cell's name (`conveyor`, …).
    pub fn name(&self) -> &'static str {
        self.entry.info().name
    }

    /// The cell's entry (title, reference tree, …).
    pub fn entry(&self) -> &'static CellEntry {
        self.entry
    }

    /// The seed of every random stream of the cell.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The robot's knowledge before the first tick.
    pub fn initial_kb(&self) -> &KnowledgeBase {
        &self.initial_kb
    }

    /// Forgets the running simulation (after an edit or a reset).
    pub fn reset(&mut self) {
        self.simulation = None;
        self.orders.clear();
        self.waits.clear();
        self.dispatched.clear();
        self.phase.clear();
    }

    /// Sets the cell up for `document` — its main tree, or the trees its `umbra:dispatch`
    /// metadata names, through the dispatcher; returns the tree and node of every plan instance
    /// (of every dispatched tree in turn).
    pub fn start(&mut self, document: &TreeDocument) -> Result<Vec<(String, NodeId)>, CellError> {
        let trees = dispatched_trees(document)?;
        let (simulation, nodes) = if trees.is_empty() {
            let simulation = self.entry.build(None, Some(document.clone()), options(self.seed))?;
            let nodes = simulation.instance_nodes();
            (Running::Tree(simulation), nodes)
        } else {
            let simulation = self.entry.start_dispatch(None, self.seed, &trees, None, &Limits::default())?;
            let nodes = simulation.view().instances().into_iter().map(|instance| (instance.tree, instance.node)).collect();
            (Running::Dispatched(simulation), nodes)
        };
        self.simulation = Some(simulation);
        self.read_views();
        Ok(nodes)
    }

    /// `true` once [`Self::start`] succeeded (and until [`Self::reset`]).
    pub fn is_started(&self) -> bool {
        self.simulation.is_some()
    }

    /// Advances the world and ticks the tree (or the dispatcher) once; `None` if the cell is
    /// not started.
    pub fn step(&mut self) -> Option<CellTick> {
        let (tick, dispatched) = match self.simulation.as_mut()? {
            Running::Tree(simulation) => {
                let outcome = simulation.step();
                let view = simulation.view();
                let tick = view.tick();
                let count = view.nodes().len();
                let instances: Box<[(Option<Status>, bool)]> = (0..count)
                    .map(|index| {
                        let (status, ticked_at) = view.node_status(index as PlanIndex);
                        (status, ticked_at == tick && tick > 0)
                    })
                    .collect();
                let root = instances.first().and_then(|(status, _)| *status).unwrap_or(Status::Running);
                let events = view.events().iter().map(|event| format!("t={:.2} s: {}", event.sim_time_secs, event.message)).collect();
                (CellTick { tick, root, instances, events, outcome }, None)
            }
            Running::Dispatched(simulation) => {
                let outcome = simulation.step();
                let view = simulation.view();
                let tick = view.tick();
                let instances = view.instances().iter().map(|instance| (instance.status, instance.ticked_this_tick)).collect();
                // The timeline shows the ticked tree's root; PAUSED when the robot waited.
                let root = view.ticked().map_or(Status::Paused, |(_, status)| status);
                let trees = view.trees();
                let events = view
                    .events()
                    .iter()
                    .map(|event| format!("t={:.2} s: {}", view.sim_time_secs(), umbra_cells::hrc::describe_event(event, &trees)))
                    .collect();
                (CellTick { tick, root, instances, events, outcome }, Some(trees))
            }
        };
        // A dispatched run's rows were read for the events already.
        match dispatched {
            Some(trees) => self.dispatched = trees,
            None => self.read_views(),
        }
        Some(tick)
    }

    /// Caches what the Run tab shows every frame.
    fn read_views(&mut self) {
        match &self.simulation {
            Some(Running::Tree(simulation)) => {
                self.orders = simulation.view().dsn_orders();
                self.waits = simulation.view().waiting_for_humans();
                simulation.view().phase_name().clone_into(&mut self.phase);
            }
            Some(Running::Dispatched(simulation)) => self.dispatched = simulation.view().trees(),
            None => {}
        }
    }

    /// The robot's knowledge base now (the initial one before the first tick).
    pub fn kb(&self) -> &KnowledgeBase {
        match &self.simulation {
            Some(Running::Tree(simulation)) => simulation.view().kb(),
            Some(Running::Dispatched(simulation)) => simulation.view().kb(),
            None => &self.initial_kb,
        }
    }

    /// The cell's metrics now, as `name = value` texts.
    pub fn metrics(&self) -> Vec<String> {
        let metrics = match &self.simulation {
            Some(Running::Tree(simulation)) => simulation.view().metrics(),
            Some(Running::Dispatched(simulation)) => simulation.view().metrics(),
            None => Vec::new(),
        };
        metrics.iter().map(|metric| format!("{} = {}", metric.name, metric.display_value())).collect()
    }

    /// Every Dynamic Sequence Node's current order (empty before the first tick and in
    /// dispatched runs).
    pub fn dsn_orders(&self) -> &[umbra_cells::DsnOrder] {
        &self.orders
    }

    /// The Human Action Nodes the tree waits for, with what is missing (a single tree's run;
    /// a dispatched run tells it per tree in [`Self::dispatched_trees`]).
    pub fn waiting_for_humans(&self) -> &[umbra_cells::HumanWait] {
        &self.waits
    }

    /// The PHAST phase the tree is in after the last step (§6.4.4; `p0` before a phase was
    /// entered, empty before the first tick and in dispatched runs).
    pub fn phase(&self) -> &str {
        &self.phase
    }

    /// A dispatched run's trees: ready, paused (with the unmet literals of each awaited HAN's
    /// rule) or finished, and which the robot works on; empty for a single tree's run.
    pub fn dispatched_trees(&self) -> &[TreeRow] {
        &self.dispatched
    }

    /// The last h(x) of CBF instance `index` (a single tree's run).
    pub fn barrier_value(&self, index: PlanIndex) -> Option<f64> {
        match self.simulation.as_ref()? {
            Running::Tree(simulation) => simulation.view().barrier_value(index),
            Running::Dispatched(_) => None,
        }
    }

    /// `true` while the root is PAUSED, waiting for the cell's simulated human (in a
    /// dispatched run: while a tree is paused and none is ready).
    pub fn is_paused(&self) -> bool {
        match &self.simulation {
            Some(Running::Tree(simulation)) => simulation.is_paused(),
            Some(Running::Dispatched(_)) => {
                use umbra_engine::dispatch::TreeList;
                self.dispatched.iter().any(|row| row.list == TreeList::Paused)
                    && !self.dispatched.iter().any(|row| row.list == TreeList::Ready)
            }
            None => false,
        }
    }
}

/// The cells the Run panel offers: (name, title).
pub fn available_cells() -> impl Iterator<Item = (&'static str, &'static str)> {
    cell_entries().iter().map(|entry| {
        let info = entry.info();
        (info.name, info.title)
    })
}

fn options(seed: u64) -> RunOptions {
    RunOptions { seed, ..RunOptions::default() }
}

/// What [`Outcome`] means, for the log.
pub fn describe_outcome(outcome: Outcome) -> &'static str {
    match outcome {
        Outcome::TaskComplete => "the cell's task is complete",
        Outcome::TreeFinished => "the tree finished",
        Outcome::TickLimit => "the cell's tick limit was reached",
    }
}
