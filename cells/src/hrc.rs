//! Several trees on one robot through the engine's dispatcher (thesis §6.3, Fig 6.7): the
//! world steps, perception writes the KB, the dispatcher fires the rules of paused Human Action
//! Nodes and ticks the robot's current tree — for the HRC evaluation and for running the
//! thesis's two-tree designs (Fig 6.10a).

use umbra_engine::dispatch::{DispatchEvent, Dispatcher, Policy, TreeList};
use umbra_engine::exec::Executor;
use umbra_engine::{Limits, TreeDocument};

use crate::cell::{Cell, CellError, Metric};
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

/// What an observer of a dispatched run sees after each tick (the rerun streamer, tests).
pub trait DispatchView {
    /// Ticks so far (1 after the first).
    fn tick(&self) -> u64;
    /// Simulated seconds.
    fn sim_time_secs(&self) -> f64;
    /// Every tree, in the order they were given.
    fn trees(&self) -> Vec<TreeRow>;
    /// The dispatcher's events of this tick.
    fn events(&self) -> &[DispatchEvent];
    /// The cell's metrics now.
    fn metrics(&self) -> Vec<Metric>;
    /// The unchanging part of the scene.
    fn static_scene(&self, scene: &mut Scene);
    /// The scene now.
    fn scene(&self, scene: &mut Scene);
}

struct Frame<'a, C: Cell> {
    tick: u64,
    world: &'a C,
    dispatcher: &'a Dispatcher<C>,
    events: &'a [DispatchEvent],
}

impl<C: Cell> DispatchView for Frame<'_, C> {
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

    fn events(&self) -> &[DispatchEvent] {
        self.events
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
/// is done or `max_ticks` passed, each tree compiled within `limits`. Finished trees stay
/// finished (the task is the trees').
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
    let (mut world, mut kb) = C::new(config, seed)?;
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
    let (mut waiting_ticks, mut resumes, mut takeovers) = (0, 0, 0);
    let mut done = false;
    for tick in 1..=max_ticks {
        world.step(&mut kb);
        let now_msec = crate::runner::milliseconds(world.sim_time_secs());
        if dispatcher.tick(&mut kb, &mut world, now_msec).is_none() {
            waiting_ticks += 1;
        }
        let events = dispatcher.take_events();
        observe(&Frame { tick, world: &world, dispatcher: &dispatcher, events: &events })?;
        for event in events {
            match event {
                DispatchEvent::Resumed { .. } => resumes += 1,
                DispatchEvent::RobotTakesOver { .. } => takeovers += 1,
                DispatchEvent::Paused { .. } | DispatchEvent::Finished { .. } => {}
            }
        }
        if world.is_done(&kb) {
            done = true;
            break;
        }
        if dispatcher.is_done() {
            break;
        }
    }
    Ok(DispatchedRun { done, makespan_secs: world.sim_time_secs(), waiting_ticks, resumes, takeovers, metrics: world.metrics() })
}
