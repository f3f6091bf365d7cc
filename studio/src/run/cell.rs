//! Running the tree in a simulated work cell of [`umbra_cells`] (conveyor, nut-and-bolt, lamp,
//! screwing, pouring, forging): the cell's world advances one fixed step per tick, its
//! perception writes the KB and its behaviours act on the world, deterministically for a seed.

use umbra_cells::{AnySimulation, CellEntry, CellError, Outcome, RunOptions, cell_entries};
use umbra_engine::exec::PlanIndex;
use umbra_engine::{KnowledgeBase, NodeId, Status, TreeDocument};

/// A cell picked in the Run panel, and its running simulation (built on the first tick).
pub struct CellRun {
    entry: &'static CellEntry,
    seed: u64,
    initial_kb: KnowledgeBase,
    simulation: Option<Box<dyn AnySimulation>>,
    /// The DSNs' orders and the awaited human actions after the last step (read every frame).
    orders: Vec<umbra_cells::DsnOrder>,
    waits: Vec<umbra_cells::HumanWait>,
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
        Ok(Self { entry, seed, initial_kb, simulation: None, orders: Vec::new(), waits: Vec::new() })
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
    }

    /// Sets the cell up for `document`; returns the tree and node of every plan instance.
    pub fn start(&mut self, document: &TreeDocument) -> Result<Vec<(String, NodeId)>, CellError> {
        let simulation = self.entry.build(None, Some(document.clone()), options(self.seed))?;
        let nodes = simulation.instance_nodes();
        self.orders = simulation.view().dsn_orders();
        self.waits = simulation.view().waiting_for_humans();
        self.simulation = Some(simulation);
        Ok(nodes)
    }

    /// `true` once [`Self::start`] succeeded (and until [`Self::reset`]).
    pub fn is_started(&self) -> bool {
        self.simulation.is_some()
    }

    /// Advances the world and ticks the tree once; `None` if the cell is not started.
    pub fn step(&mut self) -> Option<CellTick> {
        let simulation = self.simulation.as_mut()?;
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
        self.orders = view.dsn_orders();
        self.waits = view.waiting_for_humans();
        Some(CellTick { tick, root, instances, events, outcome })
    }

    /// The robot's knowledge base now (the initial one before the first tick).
    pub fn kb(&self) -> &KnowledgeBase {
        self.simulation.as_ref().map_or(&self.initial_kb, |simulation| simulation.view().kb())
    }

    /// The cell's metrics now, as `name = value` texts.
    pub fn metrics(&self) -> Vec<String> {
        self.simulation
            .as_ref()
            .map(|simulation| simulation.view().metrics().iter().map(|metric| format!("{} = {}", metric.name, metric.value)).collect())
            .unwrap_or_default()
    }

    /// Every Dynamic Sequence Node's current order (empty before the first tick).
    pub fn dsn_orders(&self) -> &[umbra_cells::DsnOrder] {
        &self.orders
    }

    /// The Human Action Nodes the tree waits for, with what is missing.
    pub fn waiting_for_humans(&self) -> &[umbra_cells::HumanWait] {
        &self.waits
    }

    /// The last h(x) of CBF instance `index`.
    pub fn barrier_value(&self, index: PlanIndex) -> Option<f64> {
        self.simulation.as_ref()?.view().barrier_value(index)
    }

    /// `true` while the root is PAUSED, waiting for the cell's simulated human.
    pub fn is_paused(&self) -> bool {
        self.simulation.as_ref().is_some_and(|simulation| simulation.is_paused())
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
