//! Several trees on one robot through the engine's dispatcher (thesis §6.3, Fig 6.7): the
//! world steps, perception writes the KB, the dispatcher fires the rules of paused Human Action
//! Nodes and ticks the robot's current tree — for the HRC evaluation and for running the
//! thesis's two-tree designs (Fig 6.10a).

use umbra_engine::dispatch::{DISPATCH_KEY, DispatchEvent, Dispatcher, Policy, TreeList, dispatch_list};
use umbra_engine::exec::Executor;
use umbra_engine::{KnowledgeBase, Limits, NodeId, Status, TreeDocument};

use crate::cell::{Cell, CellError, Metric};
use crate::runner::Outcome;
use crate::scene::Scene;

/// A dispatched tree as a viewer shows it after a tick.
#[derive(Clone, Debug, PartialEq)]
pub struct TreeRow {
    /// Its name.
    pub name: String,
    /// Ready, paused or finished.
    pub list: TreeList,
    /// The robot works on it.
    pub current: bool,
    /// Each HAN it waits for (its call) with the literals of its rule that do not hold.
    pub waiting: Vec<(String, Vec<String>)>,
}

/// One executor instance of a dispatched tree, as a viewer colours it.
#[derive(Clone, Debug, PartialEq)]
pub struct InstanceRow {
    /// Which dispatched tree (its position in the order given).
    pub dispatched: usize,
    /// The document tree the instance's node is in (the dispatched tree or one of its subtrees).
    pub tree: String,
    /// The node.
    pub node: NodeId,
    /// Its status (`None`: idle).
    pub status: Option<Status>,
    /// The dispatcher ticked its tree this tick and the tick reached the node.
    pub ticked_this_tick: bool,
}

/// What an observer of a dispatched run sees after each tick (the rerun streamer, tests).
pub trait DispatchView {
    /// Ticks so far (1 after the first).
    fn tick(&self) -> u64;
    /// Simulated seconds.
    fn sim_time_secs(&self) -> f64;
    /// Every tree, in the order they were given.
    fn trees(&self) -> Vec<TreeRow>;
    /// The tree ticked this tick and its root's status; `None` when no tree was ready (the robot
    /// waited for the human).
    fn ticked(&self) -> Option<(usize, Status)>;
    /// Every executor instance of every tree (tree by tree, each in tick order), for viewers
    /// that colour the trees' nodes.
    fn instances(&self) -> Vec<InstanceRow>;
    /// The robot's knowledge now.
    fn kb(&self) -> &KnowledgeBase;
    /// The dispatcher's events of this tick.
    fn events(&self) -> &[DispatchEvent];
    /// The cell's metrics now.
    fn metrics(&self) -> Vec<Metric>;
    /// The unchanging part of the scene.
    fn static_scene(&self, scene: &mut Scene);
    /// The scene now.
    fn scene(&self, scene: &mut Scene);
}

/// Several trees on cell `C`'s robot, stepped one tick at a time (for viewers that show the run
/// as it goes, such as the studio); [`run_dispatched_observed`] runs one to the end.
pub struct DispatchedSimulation<C: Cell> {
    world: C,
    kb: KnowledgeBase,
    dispatcher: Dispatcher<C>,
    tick: u64,
    max_ticks: u64,
    events: Vec<DispatchEvent>,
    ticked: Option<(usize, Status)>,
    waiting_ticks: u64,
    resumes: u64,
    takeovers: u64,
    outcome: Option<Outcome>,
}

impl<C: Cell> DispatchedSimulation<C> {
    /// Sets up `trees` on cell `C` (seeded), each compiled within `limits`, to run for at most
    /// `max_ticks` with the dispatcher's default policy.
    pub fn new(config: &C::Config, seed: u64, trees: &[DispatchedTree], max_ticks: u64, limits: &Limits) -> Result<Self, CellError> {
        let (world, mut kb) = C::new(config, seed)?;
        let registry = C::registry();
        let mut dispatcher = Dispatcher::new(Policy::PriorityThenRoundRobin);
        for tree in trees {
            let executor = Executor::with_limits(&tree.document, &registry, &mut kb, limits)?;
            let han_model = |call: &umbra_engine::tree::LeafCall| world.human_action_model(call);
            dispatcher.add_tree(&tree.name, &tree.document, executor, tree.priority, &mut kb, &han_model).map_err(|message| {
                CellError::Compile(umbra_engine::exec::CompileError {
                    problems: vec![umbra_engine::exec::CompileProblem { tree: tree.name.clone(), node: None, message }],
                })
            })?;
        }
        Ok(Self {
            world,
            kb,
            dispatcher,
            tick: 0,
            max_ticks,
            events: Vec::new(),
            ticked: None,
            waiting_ticks: 0,
            resumes: 0,
            takeovers: 0,
            outcome: None,
        })
    }

    /// One tick: the world steps, then the dispatcher fires rules and ticks the robot's tree.
    /// Returns why the run stopped once it has (then and after: no more ticks).
    pub fn step(&mut self) -> Option<Outcome> {
        if self.outcome.is_some() || self.tick >= self.max_ticks {
            // No tick: nothing happened (the last tick's events are not repeated).
            self.events.clear();
            self.ticked = None;
            self.outcome = self.outcome.or(Some(Outcome::TickLimit));
            return self.outcome;
        }
        self.tick += 1;
        self.world.step(&mut self.kb);
        let now_msec = crate::runner::milliseconds(self.world.sim_time_secs());
        self.ticked = self.dispatcher.tick(&mut self.kb, &mut self.world, now_msec);
        if self.ticked.is_none() {
            self.waiting_ticks += 1;
        }
        self.events = self.dispatcher.take_events();
        for event in &self.events {
            match event {
                DispatchEvent::Resumed { .. } => self.resumes += 1,
                DispatchEvent::RobotTakesOver { .. } => self.takeovers += 1,
                DispatchEvent::Paused { .. } | DispatchEvent::Finished { .. } => {}
            }
        }
        self.outcome = if self.world.is_done(&self.kb) {
            Some(Outcome::TaskComplete)
        } else if self.dispatcher.is_done() {
            Some(Outcome::TreeFinished)
        } else if self.tick >= self.max_ticks {
            Some(Outcome::TickLimit)
        } else {
            None
        };
        self.outcome
    }

    /// What the run produced so far.
    pub fn report(&self) -> DispatchedRun {
        DispatchedRun {
            done: self.outcome == Some(Outcome::TaskComplete),
            makespan_secs: self.world.sim_time_secs(),
            waiting_ticks: self.waiting_ticks,
            resumes: self.resumes,
            takeovers: self.takeovers,
            metrics: self.world.metrics(),
        }
    }
}

impl<C: Cell> DispatchView for DispatchedSimulation<C> {
    fn tick(&self) -> u64 {
        self.tick
    }

    fn sim_time_secs(&self) -> f64 {
        self.world.sim_time_secs()
    }

    fn trees(&self) -> Vec<TreeRow> {
        self.dispatcher
            .lists()
            .enumerate()
            .map(|(tree, (name, list))| TreeRow {
                name: name.to_owned(),
                list,
                current: self.dispatcher.current() == Some(tree),
                waiting: self
                    .dispatcher
                    .waiting(tree)
                    .into_iter()
                    .map(|wait| (wait.task.to_owned(), wait.unmet.iter().map(|literal| literal.text.clone()).collect()))
                    .collect(),
            })
            .collect()
    }

    fn ticked(&self) -> Option<(usize, Status)> {
        self.ticked
    }

    fn instances(&self) -> Vec<InstanceRow> {
        (0..)
            .map_while(|tree| self.dispatcher.executor(tree).map(|executor| (tree, executor)))
            .flat_map(|(tree, executor)| {
                // Each executor counts its own ticks; only the tree ticked now is fresh.
                let ticked_now = self.ticked.is_some_and(|(ticked, _)| ticked == tree) && self.tick > 0;
                let own_tick = executor.tick_count();
                executor.instances().map(move |instance| InstanceRow {
                    dispatched: tree,
                    tree: instance.tree.to_owned(),
                    node: instance.node,
                    status: instance.status,
                    ticked_this_tick: ticked_now && instance.ticked_at == own_tick,
                })
            })
            .collect()
    }

    fn kb(&self) -> &KnowledgeBase {
        &self.kb
    }

    fn events(&self) -> &[DispatchEvent] {
        &self.events
    }

    fn metrics(&self) -> Vec<Metric> {
        self.world.metrics()
    }

    fn static_scene(&self, scene: &mut Scene) {
        self.world.static_scene(scene);
    }

    fn scene(&self, scene: &mut Scene) {
        self.world.scene(scene);
    }
}

/// Several trees on a cell's robot through the dispatcher, stepped one tick at a time, behind a
/// trait object ([`DispatchedSimulation`]).
pub trait AnyDispatch {
    /// Advances one tick; returns why the run stopped once it has.
    fn step(&mut self) -> Option<Outcome>;
    /// Read access for observers.
    fn view(&self) -> &dyn DispatchView;
    /// What the run produced so far.
    fn report(&self) -> DispatchedRun;
}

impl<C: Cell> AnyDispatch for DispatchedSimulation<C> {
    fn step(&mut self) -> Option<Outcome> {
        DispatchedSimulation::step(self)
    }

    fn view(&self) -> &dyn DispatchView {
        self
    }

    fn report(&self) -> DispatchedRun {
        DispatchedSimulation::report(self)
    }
}

/// What `event` means, in a sentence naming its tree from `trees` (for logs and viewers).
pub fn describe_event(event: &DispatchEvent, trees: &[TreeRow]) -> String {
    let name = |tree: usize| trees.get(tree).map_or("?", |row| row.name.as_str());
    match event {
        DispatchEvent::Paused { tree } => format!("{} paused at a human action", name(*tree)),
        DispatchEvent::Resumed { tree, .. } => format!("{} resumed: its rule fired", name(*tree)),
        DispatchEvent::RobotTakesOver { tree, task, waited_msec, .. } => {
            format!("{}: the robot takes over {task} after {:.1} s", name(*tree), seconds(*waited_msec))
        }
        DispatchEvent::Finished { tree, status } => format!("{} finished: {status:?}", name(*tree)),
    }
}

#[allow(clippy::cast_precision_loss)] // milliseconds of a simulated run, far below 2^52
fn seconds(msec: u64) -> f64 {
    msec as f64 / 1000.0
}

/// One tree given to the dispatcher.
#[derive(Clone, Debug)]
pub struct DispatchedTree {
    /// Its name in reports.
    pub name: String,
    /// The tree.
    pub document: TreeDocument,
    /// Higher runs first when several are ready.
    pub priority: i32,
}

/// What a dispatched run produced.
#[derive(Clone, Debug, PartialEq)]
pub struct DispatchedRun {
    /// The cell's task was done before the time limit.
    pub done: bool,
    /// Simulated seconds until done (or the limit).
    pub makespan_secs: f64,
    /// Ticks at which no tree was ready (the robot waited for the human).
    pub waiting_ticks: u64,
    /// How often a rule fired and resumed a tree.
    pub resumes: u64,
    /// How often the robot took over from a late human.
    pub takeovers: u64,
    /// The cell's metrics at the end.
    pub metrics: Vec<Metric>,
}

impl DispatchedRun {
    /// The value of metric `name`.
    pub fn metric(&self, name: &str) -> Option<f64> {
        self.metrics.iter().find(|metric| metric.name == name).map(|metric| metric.value)
    }
}

/// Runs `trees` on cell `C` (seeded) with the dispatcher's default policy until the cell's task
/// is done, every tree finished or `max_ticks` passed, each tree compiled within `limits`.
/// Finished trees stay finished (the task is the trees').
pub fn run_dispatched<C: Cell>(
    config: &C::Config,
    seed: u64,
    trees: &[DispatchedTree],
    max_ticks: u64,
    limits: &Limits,
) -> Result<DispatchedRun, CellError> {
    run_dispatched_observed::<C>(config, seed, trees, max_ticks, limits, &mut |_| Ok(()))
}

/// [`run_dispatched`], calling `observe` after every tick.
pub fn run_dispatched_observed<C: Cell>(
    config: &C::Config,
    seed: u64,
    trees: &[DispatchedTree],
    max_ticks: u64,
    limits: &Limits,
    observe: &mut dyn FnMut(&dyn DispatchView) -> Result<(), CellError>,
) -> Result<DispatchedRun, CellError> {
    let mut simulation = DispatchedSimulation::<C>::new(config, seed, trees, max_ticks, limits)?;
    run_to_end(&mut simulation, observe)
}

/// Steps `simulation` until it stops, calling `observe` after every tick.
pub fn run_to_end(
    simulation: &mut dyn AnyDispatch,
    observe: &mut dyn FnMut(&dyn DispatchView) -> Result<(), CellError>,
) -> Result<DispatchedRun, CellError> {
    loop {
        let before = simulation.view().tick();
        let outcome = simulation.step();
        // Observers see ticks; a step that stopped without ticking (a limit of 0, a run already
        // over) shows them nothing new.
        if simulation.view().tick() > before {
            observe(simulation.view())?;
        }
        if outcome.is_some() {
            return Ok(simulation.report());
        }
    }
}

/// The trees `document` names for the dispatcher (its [`DISPATCH_KEY`] metadata), each as the
/// document with that tree as its main tree, the first named with the highest priority; empty
/// when the document names none.
pub fn dispatched_trees(document: &TreeDocument) -> Result<Vec<DispatchedTree>, umbra_engine::dispatch::DispatchListError> {
    let names = dispatch_list(document)?;
    let count = names.len();
    Ok(names
        .into_iter()
        .enumerate()
        .map(|(position, name)| {
            let mut single = document.clone();
            single.main_tree = Some(name.to_owned());
            single.metadata.remove(DISPATCH_KEY);
            // The first named has the highest priority.
            let priority = i32::try_from(count - position).unwrap_or(i32::MAX);
            DispatchedTree { name: name.to_owned(), document: single, priority }
        })
        .collect())
}
