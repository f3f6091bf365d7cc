//! The [`Cell`] trait every simulated work cell implements, and what cells report.

use std::fmt::Debug;

use serde::Serialize;
use serde::de::DeserializeOwned;
use thiserror::Error;
use umbra_engine::exec::{BehaviorRegistry, BehaviourCatalogue};
use umbra_engine::format::json;
use umbra_engine::kb::KnowledgeBase;
use umbra_engine::tree::LeafCall;
use umbra_engine::{ActionModel, TreeDocument};

use crate::scene::Scene;

/// Why a simulation could not be set up or run.
#[derive(Debug, Error)]
pub enum CellError {
    /// No cell of that name.
    #[error("no cell named `{name}`; the cells are: {}", known.join(", "))]
    UnknownCell {
        /// The requested name.
        name: String,
        /// The available names.
        known: Vec<String>,
    },
    /// The cell configuration is not valid JSON of the cell's schema (message has line:col).
    #[error("cell `{cell}` configuration: {message}")]
    Config {
        /// The cell.
        cell: String,
        /// What is wrong.
        message: String,
    },
    /// A shipped reference tree could not be read (a packaging bug, reported rather than panicking).
    #[error("reference tree of cell `{cell}`: {source}")]
    ReferenceTree {
        /// The cell.
        cell: String,
        /// The parse error.
        #[source]
        source: json::JsonError,
    },
    /// The tree does not compile against the cell's behaviours.
    #[error(transparent)]
    Compile(#[from] umbra_engine::exec::CompileError),
    /// A knowledge-base set-up step failed.
    #[error(transparent)]
    Kb(#[from] umbra_engine::kb::KbError),
    /// A shipped PDDL file could not be read.
    #[error("cell `{cell}` PDDL: {message}")]
    Pddl {
        /// The cell.
        cell: String,
        /// What is wrong.
        message: String,
    },
    /// The document's `umbra:dispatch` metadata cannot be used.
    #[error(transparent)]
    Dispatch(#[from] umbra_engine::dispatch::DispatchListError),
    /// An observer (a rerun sink, a progress display) failed.
    #[error("observer: {0}")]
    Observer(String),
}

/// The mean and the largest of non-negative samples (a path deviation per tick, …), for metrics;
/// both 0 before the first sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tally {
    sum: f64,
    max: f64,
    count: u64,
}

impl Tally {
    /// Adds a sample.
    pub fn add(&mut self, value: f64) {
        self.sum += value;
        self.max = self.max.max(value);
        self.count += 1;
    }

    /// The mean of the samples.
    #[allow(clippy::cast_precision_loss)] // tick counts of one run
    pub fn mean(&self) -> f64 {
        if self.count == 0 { 0.0 } else { self.sum / self.count as f64 }
    }

    /// The largest sample.
    pub fn max(&self) -> f64 {
        self.max
    }
}

/// Static facts about a cell.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct CellInfo {
    /// The name used on the command line (`umbra sim NAME`).
    pub name: &'static str,
    /// A one-line title.
    pub title: &'static str,
    /// Where the cell comes from in the thesis.
    pub thesis: &'static str,
    /// The default tick limit of a run.
    pub default_max_ticks: u64,
    /// The reference tree as Umbra JSON (shipped in `assets/trees/cells/`).
    #[serde(skip)]
    pub reference_tree_json: &'static str,
}

/// One number a cell reports: `cubes_placed = 12`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metric {
    /// snake_case name with its unit (`throughput_per_min`).
    pub name: &'static str,
    /// The value.
    pub value: f64,
}

impl Metric {
    /// A metric.
    pub fn new(name: &'static str, value: f64) -> Self {
        Self { name, value }
    }

    /// The value as reports show it: whole numbers without decimals, others to 3 decimals.
    pub fn display_value(&self) -> String {
        let value = self.value;
        if value.fract() == 0.0 && value.abs() < 1e12 { format!("{value:.0}") } else { format!("{value:.3}") }
    }
}

/// How important a cell event is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventLevel {
    /// Normal progress (a cube arrived, a part was placed).
    Info,
    /// Something the tree should react to (a fault was injected, a cube was missed).
    Warning,
}

/// Something that happened in the simulated world.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CellEvent {
    /// Simulated time in seconds.
    pub sim_time_secs: f64,
    /// Importance.
    pub level: EventLevel,
    /// What happened.
    pub message: String,
}

/// A simulated work cell: the world (ground truth: geometry, simulated time, seeded RNG), its
/// behaviours, its reference tree and what it reports.
///
/// The [`KnowledgeBase`] is the robot's belief: behaviours and the cell's perception write to it.
/// The world (`Self`) is the truth that behaviours act on and perception observes, so a tree
/// can believe something that is not so (a nut that slipped out of the gripper).
pub trait Cell: Sized + 'static {
    /// The cell's configuration (JSON with defaults; unknown fields are errors).
    type Config: Default + Clone + Debug + Serialize + DeserializeOwned;

    /// Name, title, thesis reference and default tick limit.
    fn info() -> CellInfo;

    /// Builds the world and the robot's initial knowledge from a configuration and a seed.
    fn new(config: &Self::Config, seed: u64) -> Result<(Self, KnowledgeBase), CellError>;

    /// The behaviours (actions, conditions, barrier functions, SCAN functions) of the cell.
    fn registry() -> BehaviorRegistry<Self>;

    /// The same behaviours as data (names, kinds, parameters), for checking a tree against the
    /// cell without building its world (the analysis's [`BehaviourCatalogue`]). A test keeps
    /// it equal to [`Cell::registry`].
    fn behaviours() -> BehaviourCatalogue;

    /// The cell's reference tree ([`CellInfo::reference_tree_json`]).
    fn reference_tree() -> Result<TreeDocument, CellError> {
        let info = Self::info();
        load_reference_tree(info.name, info.reference_tree_json)
    }

    /// The cell's simulated time and the events of the world since they were last drained.
    fn clock(&self) -> &SimClock;

    /// Mutable access to [`Cell::clock`] (to drain its events).
    fn clock_mut(&mut self) -> &mut SimClock;

    /// The fixed simulation step: the time between two ticks.
    fn tick_period_secs(&self) -> f64 {
        self.clock().tick_period_secs()
    }

    /// Simulated time since the start.
    fn sim_time_secs(&self) -> f64 {
        self.clock().now_secs()
    }

    /// Advances the world by one tick period before the tree is ticked: belts, humans,
    /// disturbances and faults, sensor streams, and perception updating `kb`.
    fn step(&mut self, kb: &mut KnowledgeBase);

    /// `true` when the cell's task is over (every cube handled, every bolt believed done, …).
    fn is_done(&self, kb: &KnowledgeBase) -> bool;

    /// The cell's metrics now.
    fn metrics(&self) -> Vec<Metric>;

    /// Moves the world's events since the last call into `out`.
    fn drain_events(&mut self, out: &mut Vec<CellEvent>) {
        out.append(&mut self.clock_mut().events);
    }

    /// The parts of the scene that never change (belts, tables, fixtures).
    fn static_scene(&self, scene: &mut Scene);

    /// The parts of the scene that change (robot, objects, humans) and extra signals.
    fn scene(&self, scene: &mut Scene);

    /// The ground action model of a Human Action Node whose node carries none (from the cell's
    /// PDDL domain); the runner waits for its effects before resuming a paused tree (eq 6.8).
    fn human_action_model(&self, call: &LeafCall) -> Option<ActionModel> {
        let _ = call;
        None
    }
}

/// Simulated time in fixed steps and the world's events: what every cell keeps the same way.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimClock {
    tick_period_secs: f64,
    steps: u64,
    events: Vec<CellEvent>,
}

impl SimClock {
    /// A clock at time 0 that advances by `tick_period_secs` per step.
    pub fn new(tick_period_secs: f64) -> Self {
        Self { tick_period_secs, steps: 0, events: Vec::new() }
    }

    /// The fixed step.
    pub fn tick_period_secs(&self) -> f64 {
        self.tick_period_secs
    }

    /// Steps taken since the start.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulated time since the start (steps × step, so it does not drift).
    pub fn now_secs(&self) -> f64 {
        self.steps as f64 * self.tick_period_secs
    }

    /// One step on.
    pub fn advance(&mut self) {
        self.steps = self.steps.saturating_add(1);
    }

    /// Records an event of the world at the current time.
    pub fn event(&mut self, level: EventLevel, message: String) {
        self.events.push(CellEvent { sim_time_secs: self.now_secs(), level, message });
    }
}

/// Parses a cell configuration from JSON (errors carry line and column).
pub fn parse_config<C: Cell>(text: &str) -> Result<C::Config, CellError> {
    serde_json::from_str(text).map_err(|error| CellError::Config { cell: C::info().name.to_owned(), message: error.to_string() })
}

/// Parses a shipped reference tree.
pub(crate) fn load_reference_tree(cell: &str, text: &str) -> Result<TreeDocument, CellError> {
    json::from_json(text).map_err(|source| CellError::ReferenceTree { cell: cell.to_owned(), source })
}
