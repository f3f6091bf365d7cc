//! Running the tree in the studio: tick the main tree against a simulated work cell of
//! `umbra_cells` ([`cell`]) or, where no cell fits, a knowledge base with scripted leaves (a
//! [`Scenario`]: actions apply their models' effects, script events change the KB); record every
//! tick, and replay the history with a timeline scrubber.

pub mod behaviors;
pub mod cell;

use std::collections::HashMap;
use std::rc::Rc;

use umbra_cells::Outcome;
use umbra_engine::exec::{Executor, PlanIndex};
use umbra_engine::model::ModelAtom;
use umbra_engine::{KnowledgeBase, Limits, NodeId, Status, TreeDocument};

use behaviors::{LeafScript, studio_registry};
use cell::CellRun;

/// The most ticks kept for replay; older ones are dropped.
pub const MAX_RECORDED_TICKS: usize = 5_000;

/// The world a run ticks against: an initial KB and the leaf script.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Scenario {
    /// Name of the KB (file name).
    pub kb_name: String,
    /// The KB file text (JSON).
    pub kb_text: String,
    /// Name of the script (file name).
    pub script_name: String,
    /// The script file text (JSON).
    pub script_text: String,
}

/// A KB state as text lines (objects, atoms, fluents, poses), shared between ticks that did not
/// change the KB.
pub type KbLines = Rc<Vec<String>>;

/// What happened in one tick.
#[derive(Clone, Debug)]
pub struct TickRecord {
    /// The tick number (1 for the first).
    pub tick: u64,
    /// The root's status.
    pub root: Status,
    /// Per plan instance: its status after the tick (`None` idle) and whether this tick reached it.
    pub instances: Box<[(Option<Status>, bool)]>,
    /// The KB after the tick.
    pub kb: KbLines,
    /// What happened in the simulated cell during the tick (empty for scripted runs).
    pub events: Box<[String]>,
}

/// A node's status as shown on the canvas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShownStatus {
    /// The last status.
    pub status: Status,
    /// `true` if the node was ticked in the shown tick (else the status is from an earlier tick).
    pub fresh: bool,
}

/// A run of the main tree.
pub struct RunSession {
    scenario: Scenario,
    leaves: LeafScript,
    initial_kb: KnowledgeBase,
    kb: KnowledgeBase,
    executor: Option<Executor<()>>,
    instance_nodes: Vec<(String, NodeId)>,
    history: Vec<TickRecord>,
    initial_lines: KbLines,
    /// Ticks per second while playing.
    pub tick_rate_hz: f32,
    /// `true` while ticking continuously.
    pub playing: bool,
    seconds_to_next_tick: f32,
    /// The replayed tick (index into the history); `None` follows the latest tick.
    pub cursor: Option<usize>,
    /// Why the scenario or the tree cannot run.
    pub error: Option<String>,
    /// The simulated cell the run ticks against; `None`: the scripted scenario.
    cell: Option<CellRun>,
    /// Why the cell's run stopped, once it has.
    outcome: Option<Outcome>,
    world_revision: u64,
}

impl RunSession {
    /// A session for `scenario` (not compiled yet).
    pub fn new(scenario: Scenario) -> Self {
        let mut session = Self {
            scenario: scenario.clone(),
            leaves: LeafScript::default(),
            initial_kb: KnowledgeBase::new(),
            kb: KnowledgeBase::new(),
            executor: None,
            instance_nodes: Vec::new(),
            history: Vec::new(),
            initial_lines: Rc::new(Vec::new()),
            tick_rate_hz: 4.0,
            playing: false,
            seconds_to_next_tick: 0.0,
            cursor: None,
            error: None,
            cell: None,
            outcome: None,
            world_revision: 0,
        };
        session.set_scenario(scenario);
        session
    }

    /// Switches to another scenario (resets the run; leaves the cell if one was picked).
    pub fn set_scenario(&mut self, scenario: Scenario) {
        self.error = None;
        self.cell = None;
        self.world_revision += 1;
        self.scenario = scenario;
        match KnowledgeBase::from_json(&self.scenario.kb_text, &Limits::default())
            .map_err(|error| format!("{}: {error}", self.scenario.kb_name))
        {
            Ok(kb) => self.initial_kb = kb,
            Err(error) => {
                self.initial_kb = KnowledgeBase::new();
                self.error = Some(error);
            }
        }
        match LeafScript::from_json(&self.scenario.script_text) {
            Ok(leaves) => self.leaves = leaves,
            Err(error) => {
                self.leaves = LeafScript::default();
                self.error = Some(format!("{}: {error}", self.scenario.script_name));
            }
        }
        self.initial_lines = kb_lines(&self.initial_kb);
        self.invalidate();
    }

    /// Runs against the simulated cell `name` with `seed` (resets the run). On error (an unknown
    /// cell) the run stays as it was and the error is returned.
    pub fn set_cell(&mut self, name: &str, seed: u64) -> Result<(), String> {
        let cell = CellRun::new(name, seed).map_err(|error| error.to_string())?;
        self.error = None;
        self.initial_kb = cell.initial_kb().clone();
        self.initial_lines = kb_lines(&self.initial_kb);
        self.cell = Some(cell);
        self.world_revision += 1;
        self.invalidate();
        Ok(())
    }

    /// Counts changes of what the run ticks against (scenario, cell, seed).
    pub fn world_revision(&self) -> u64 {
        self.world_revision
    }

    /// The simulated cell the run ticks against, if one is picked.
    pub fn cell(&self) -> Option<&CellRun> {
        self.cell.as_ref()
    }

    /// Why the cell's run stopped, once it has (`None` while it goes on, and for scripted runs).
    pub fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }

    /// The scenario (used when no cell is picked).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The leaf script (the studio registry uses it for diagnostics too).
    pub fn leaves(&self) -> &LeafScript {
        &self.leaves
    }

    /// A copy of the initial KB (diagnostics compile against it).
    pub fn initial_kb(&self) -> KnowledgeBase {
        self.initial_kb.clone()
    }

    /// The initial KB.
    pub fn initial_kb_ref(&self) -> &KnowledgeBase {
        &self.initial_kb
    }

    /// Forgets the compiled tree and the history (after an edit or a reset).
    pub fn invalidate(&mut self) {
        self.executor = None;
        self.history.clear();
        self.cursor = None;
        self.playing = false;
        self.kb = self.initial_kb.clone();
        self.instance_nodes.clear();
        self.outcome = None;
        if let Some(cell) = &mut self.cell {
            cell.reset();
        }
    }

    /// `true` if at least one tick was recorded.
    pub fn has_history(&self) -> bool {
        !self.history.is_empty()
    }

    /// The recorded ticks.
    pub fn history(&self) -> &[TickRecord] {
        &self.history
    }

    /// The KB as it is now (the cell's robot knowledge when running a cell).
    pub fn kb(&self) -> &KnowledgeBase {
        match &self.cell {
            Some(cell) => cell.kb(),
            None => &self.kb,
        }
    }

    fn compile(&mut self, document: &TreeDocument) -> Result<(), String> {
        if let Some(error) = &self.error {
            return Err(error.clone());
        }
        if let Some(cell) = &mut self.cell {
            self.instance_nodes = cell.start(document).map_err(|error| format!("cell `{}`: {error}", cell.name()))?;
            return Ok(());
        }
        let registry = studio_registry(document, &self.leaves);
        self.kb = self.initial_kb.clone();
        let executor = Executor::new(document, &registry, &mut self.kb).map_err(|error| error.to_string())?;
        self.instance_nodes = executor.instances().map(|instance| (instance.tree.to_owned(), instance.node)).collect();
        self.executor = Some(executor);
        Ok(())
    }

    /// Ticks once (compiling first if needed); returns the root status.
    pub fn step(&mut self, document: &TreeDocument) -> Result<Status, String> {
        if self.cell.is_some() {
            return self.step_cell(document);
        }
        if self.executor.is_none() {
            self.compile(document)?;
        }
        let Some(executor) = self.executor.as_mut() else { return Err("the tree is not compiled".to_owned()) };
        let tick = executor.tick_count() + 1;
        self.leaves.script.apply_events(tick, &mut self.kb).map_err(|error| format!("script event at tick {tick}: {error}"))?;
        let version_before = self.history.last().map(|record| Rc::clone(&record.kb));
        let root = executor.tick_kb(&mut self.kb);
        let instances: Box<[(Option<Status>, bool)]> =
            executor.instances().map(|instance| (instance.status, instance.ticked_at == tick)).collect();
        let lines = kb_lines(&self.kb);
        let kb = match version_before {
            Some(previous) if *previous == *lines => previous,
            _ if self.history.is_empty() && *self.initial_lines == *lines => Rc::clone(&self.initial_lines),
            _ => lines,
        };
        self.record(TickRecord { tick, root, instances, kb, events: Box::default() });
        Ok(root)
    }

    fn step_cell(&mut self, document: &TreeDocument) -> Result<Status, String> {
        if self.outcome.is_some() {
            return Err("the cell's run is over: reset to run it again".to_owned());
        }
        if !self.cell.as_ref().is_some_and(CellRun::is_started) {
            self.compile(document)?;
        }
        let Some(cell) = self.cell.as_mut() else { return Err("no cell is picked".to_owned()) };
        let Some(tick) = cell.step() else { return Err("the cell is not set up".to_owned()) };
        let lines = kb_lines(cell.kb());
        let kb = match self.history.last() {
            Some(previous) if *previous.kb == *lines => Rc::clone(&previous.kb),
            _ => lines,
        };
        self.outcome = tick.outcome;
        self.record(TickRecord { tick: tick.tick, root: tick.root, instances: tick.instances, kb, events: tick.events.into() });
        Ok(tick.root)
    }

    fn record(&mut self, record: TickRecord) {
        self.history.push(record);
        if self.history.len() > MAX_RECORDED_TICKS {
            self.history.remove(0);
            self.cursor = self.cursor.map(|cursor| cursor.saturating_sub(1));
        }
    }

    /// Advances a playing run by `dt_secs` of wall time; returns the statuses of the ticks run.
    pub fn advance(&mut self, document: &TreeDocument, dt_secs: f32) -> Result<Vec<Status>, String> {
        let mut statuses = Vec::new();
        if !self.playing {
            return Ok(statuses);
        }
        self.seconds_to_next_tick -= dt_secs;
        // At most a few ticks per frame, so a slow frame does not snowball.
        for _ in 0..8 {
            if self.seconds_to_next_tick > 0.0 {
                break;
            }
            self.seconds_to_next_tick += 1.0 / self.tick_rate_hz.max(0.1);
            let status = self.step(document)?;
            statuses.push(status);
            // A cell restarts a finished tree until its task is done; a scripted run stops.
            let over = if self.cell.is_some() { self.outcome.is_some() } else { status.is_finished() };
            if over {
                self.playing = false;
                self.seconds_to_next_tick = 0.0;
                break;
            }
        }
        Ok(statuses)
    }

    /// Starts ticking continuously from the latest tick.
    pub fn play(&mut self) {
        self.playing = true;
        self.cursor = None;
        self.seconds_to_next_tick = 0.0;
    }

    /// Seconds until the next tick while playing.
    pub fn seconds_to_next_tick(&self) -> f32 {
        self.seconds_to_next_tick.max(0.0)
    }

    /// The shown tick record: the cursor's or the latest.
    pub fn shown_record(&self) -> Option<&TickRecord> {
        match self.cursor {
            Some(index) => self.history.get(index),
            None => self.history.last(),
        }
    }

    /// The KB lines at the shown tick (the initial KB before the first tick) and the lines of the
    /// tick before it (to mark what changed).
    pub fn shown_kb(&self) -> (KbLines, KbLines) {
        let index = self.cursor.unwrap_or(self.history.len().saturating_sub(1));
        match self.history.get(index) {
            Some(record) => {
                let previous = if index == 0 { Rc::clone(&self.initial_lines) } else { Rc::clone(&self.history[index - 1].kb) };
                (Rc::clone(&record.kb), previous)
            }
            None => (Rc::clone(&self.initial_lines), Rc::clone(&self.initial_lines)),
        }
    }

    /// The statuses of the nodes of tree `tree` at the shown tick (first instance of each node).
    pub fn shown_statuses(&self, tree: &str) -> HashMap<NodeId, ShownStatus> {
        let mut statuses = HashMap::new();
        let Some(record) = self.shown_record() else { return statuses };
        for ((instance_tree, node), (status, fresh)) in self.instance_nodes.iter().zip(record.instances.iter()) {
            if instance_tree == tree
                && let Some(status) = status
            {
                statuses.entry(*node).or_insert(ShownStatus { status: *status, fresh: *fresh });
            }
        }
        statuses
    }

    /// Where each child of a running Dynamic Sequence Node of tree `tree` stands in its current
    /// order (1 = first; finished children first), live.
    pub fn dsn_positions(&self, tree: &str) -> HashMap<NodeId, usize> {
        let mut positions = HashMap::new();
        let Some(cell) = &self.cell else { return positions };
        for order in cell.dsn_orders() {
            for (position, &child) in order.children.iter().enumerate() {
                if let Some((instance_tree, node)) = self.instance_nodes.get(child as usize)
                    && instance_tree == tree
                {
                    positions.entry(*node).or_insert(position + 1);
                }
            }
        }
        positions
    }

    /// The live order of the first instance of the Dynamic Sequence Node `node` of tree `tree`
    /// in a cell's run (`None` before its first tick and for scripted runs).
    pub fn dsn_order(&self, tree: &str, node: NodeId) -> Option<&umbra_cells::DsnOrder> {
        let cell = self.cell.as_ref()?;
        cell.dsn_orders().iter().find(|order| {
            self.instance_nodes
                .get(order.index as usize)
                .is_some_and(|(instance_tree, instance_node)| instance_tree == tree && *instance_node == node)
        })
    }

    /// The last h(x) of the first CBF instance of `node` (NaN before its first tick).
    pub fn barrier_value(&self, tree: &str, node: NodeId) -> Option<f64> {
        let index = self.instance_nodes.iter().position(|(t, n)| t == tree && *n == node)? as PlanIndex;
        match &self.cell {
            Some(cell) => cell.barrier_value(index),
            None => self.executor.as_ref()?.barrier_value(index),
        }
    }

    /// `true` if the root is PAUSED, waiting for a human co-worker.
    pub fn is_paused(&self) -> bool {
        match &self.cell {
            Some(cell) => cell.is_paused(),
            None => self.executor.as_ref().is_some_and(Executor::is_paused),
        }
    }

    /// Simulates the human finishing a Human Action Node: applies its model's effects to the KB
    /// and lets paused nodes be ticked again (thesis §6.3.2).
    pub fn complete_human_action(&mut self, model: &umbra_engine::ActionModel) {
        let args = |atom: &ModelAtom| atom.args.clone();
        for atom in &model.del {
            let owned = args(atom);
            let refs: Vec<&str> = owned.iter().map(String::as_str).collect();
            self.kb.retract_atom(&atom.predicate, &refs);
        }
        for atom in &model.add {
            let owned = args(atom);
            let refs: Vec<&str> = owned.iter().map(String::as_str).collect();
            self.kb.assert_atom(&atom.predicate, &refs);
        }
        if let Some(executor) = self.executor.as_mut() {
            executor.resume();
        }
    }
}

fn kb_lines(kb: &KnowledgeBase) -> KbLines {
    Rc::new(kb.describe().lines().map(str::to_owned).collect())
}
