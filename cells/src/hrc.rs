//! Several trees on one robot through the engine's dispatcher (thesis §6.3, Fig 6.7): the
//! world steps, perception writes the KB, the dispatcher fires the rules of paused Human Action
//! Nodes and ticks the robot's current tree — for the HRC evaluation and for running the
//! thesis's two-tree designs (Fig 6.10a).

use umbra_engine::TreeDocument;
use umbra_engine::dispatch::{DispatchEvent, Dispatcher, Policy};
use umbra_engine::exec::Executor;

use crate::cell::{Cell, CellError, Metric};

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
/// is done or `max_ticks` passed. Finished trees stay finished (the task is the trees').
pub fn run_dispatched<C: Cell>(
    config: &C::Config,
    seed: u64,
    trees: &[DispatchedTree],
    max_ticks: u64,
) -> Result<DispatchedRun, CellError> {
    let (mut world, mut kb) = C::new(config, seed)?;
    let registry = C::registry();
    let mut dispatcher = Dispatcher::new(Policy::PriorityThenRoundRobin);
    for tree in trees {
        let executor = Executor::new(&tree.document, &registry, &mut kb)?;
        let han_model = |call: &umbra_engine::tree::LeafCall| world.human_action_model(call);
        dispatcher.add_tree(&tree.name, &tree.document, executor, tree.priority, &mut kb, &han_model).map_err(|message| {
            CellError::Compile(umbra_engine::exec::CompileError {
                problems: vec![umbra_engine::exec::CompileProblem { tree: tree.name.clone(), node: None, message }],
            })
        })?;
    }
    let (mut waiting_ticks, mut resumes, mut takeovers) = (0, 0, 0);
    let mut done = false;
    for _ in 0..max_ticks {
        world.step(&mut kb);
        let now_msec = crate::runner::milliseconds(world.sim_time_secs());
        if dispatcher.tick(&mut kb, &mut world, now_msec).is_none() {
            waiting_ticks += 1;
        }
        for event in dispatcher.take_events() {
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
