//! The screwing task through the engine's dispatcher (thesis §6.3.5): the sequential tree of
//! Fig 6.9, the two HAN trees of Fig 6.10a and the parallel tree of Fig 6.10b all finish, and
//! dispatching the two trees keeps the robot busier than the sequential tree.

#![allow(clippy::unwrap_used)]

use umbra_cells::cells::screwing::{ScrewingCell, ScrewingConfig};
use umbra_cells::cells::screwing_designs::{han_trees, parallel, sequential};
use umbra_cells::hrc::{DispatchedTree, run_dispatched};

fn single(name: &str, document: umbra_engine::TreeDocument) -> Vec<DispatchedTree> {
    vec![DispatchedTree { name: name.to_owned(), document, priority: 0 }]
}

#[test]
fn the_three_designs_finish_and_dispatching_two_trees_idles_the_robot_less() {
    let config = ScrewingConfig::default();
    for seed in [1, 2, 3] {
        let sequential = run_dispatched::<ScrewingCell>(
            &config,
            seed,
            &single("sequential", sequential().unwrap()),
            20_000,
            &umbra_engine::Limits::default(),
        )
        .unwrap();
        let dispatched =
            run_dispatched::<ScrewingCell>(&config, seed, &han_trees().unwrap(), 20_000, &umbra_engine::Limits::default()).unwrap();
        let parallel = run_dispatched::<ScrewingCell>(
            &config,
            seed,
            &single("parallel", parallel().unwrap()),
            20_000,
            &umbra_engine::Limits::default(),
        )
        .unwrap();
        for run in [&sequential, &dispatched, &parallel] {
            assert!(run.done, "seed {seed}: {run:?}");
            assert_eq!(run.metric("screws_fastened"), Some(6.0));
        }
        assert!(dispatched.resumes >= 3, "each HAN resumed its tree: {dispatched:?}");
        let idle = |run: &umbra_cells::hrc::DispatchedRun| run.metric("robot_idle_s").unwrap();
        assert!(idle(&dispatched) < idle(&sequential), "seed {seed}: {} vs {}", idle(&dispatched), idle(&sequential));
        assert!(dispatched.makespan_secs < sequential.makespan_secs);
    }
}

#[test]
fn a_dispatched_run_is_deterministic() {
    let config = ScrewingConfig::default().with_human_pace(1.5);
    let first = run_dispatched::<ScrewingCell>(&config, 7, &han_trees().unwrap(), 20_000, &umbra_engine::Limits::default()).unwrap();
    let second = run_dispatched::<ScrewingCell>(&config, 7, &han_trees().unwrap(), 20_000, &umbra_engine::Limits::default()).unwrap();
    assert_eq!(first, second);
}

/// The studio steps a dispatched run tick by tick through the cell list; that gives the same
/// run as running it to the end, and a tick limit stops it.
#[test]
fn a_dispatched_run_stepped_through_the_cell_list_equals_the_run_to_the_end() {
    use umbra_cells::Outcome;
    let limits = umbra_engine::Limits::default();
    let trees = han_trees().unwrap();
    assert_eq!(trees.iter().map(|tree| (tree.name.as_str(), tree.priority)).collect::<Vec<_>>(), [("Lamp", 2), ("Gearbox", 1)]);
    let whole = run_dispatched::<ScrewingCell>(&ScrewingConfig::default(), 3, &trees, 20_000, &limits).unwrap();
    let entry = umbra_cells::find_cell("screwing").unwrap();
    let mut stepped = entry.start_dispatch(None, 3, &trees, Some(20_000), &limits).unwrap();
    let instances = stepped.view().instances();
    assert!(instances.iter().any(|row| row.dispatched == 0 && row.tree == "Lamp"));
    assert!(instances.iter().any(|row| row.dispatched == 1 && row.tree == "Gearbox"));
    let mut ticks = 0;
    let mut saw_waiting = false;
    let outcome = loop {
        ticks += 1;
        if let Some(outcome) = stepped.step() {
            break outcome;
        }
        saw_waiting |=
            stepped.view().trees().iter().any(|row| row.list == umbra_engine::dispatch::TreeList::Paused && !row.waiting.is_empty());
        assert_eq!(stepped.view().tick(), ticks);
    };
    assert_eq!(outcome, Outcome::TaskComplete);
    assert!(saw_waiting, "a paused tree tells what it waits for");
    assert_eq!(stepped.report(), whole);
    assert_eq!(stepped.step(), Some(Outcome::TaskComplete), "a stopped run stays stopped");
    assert_eq!(stepped.view().tick(), ticks);

    let mut short = entry.start_dispatch(None, 3, &trees, Some(10), &limits).unwrap();
    let outcomes: Vec<_> = (0..10).map(|_| short.step()).collect();
    assert_eq!(outcomes.last(), Some(&Some(Outcome::TickLimit)));
    assert!(outcomes[..9].iter().all(Option::is_none));
    assert!(!short.report().done);
}

#[test]
fn a_dsn_fastens_the_screws_a_human_places_in_any_order() {
    use umbra_cells::cells::screwing_designs::{any_order_dsn, any_order_fixed};
    use umbra_cells::{NoObserver, Outcome, RunOptions, Simulation};
    let config = ScrewingConfig { human_in_any_order: true, ..ScrewingConfig::default() };
    for seed in [1, 2, 3] {
        let options = RunOptions { seed, max_ticks: Some(20_000), ..RunOptions::default() };
        let mut dsn = Simulation::<ScrewingCell>::new(&config, Some(any_order_dsn()), options.clone()).unwrap();
        let mut waited = false;
        while dsn.step().is_none() {
            assert_ne!(dsn.executor().root_status(), Some(umbra_engine::Status::Failure), "seed {seed}: the DSN waits, it does not fail");
            let state = dsn.executor().dsn_states().next().unwrap();
            waited |= state.failure.is_some_and(|reason| reason.contains("needs (in-place"));
        }
        assert!(waited, "seed {seed}: the DSN waited for the human's screws");
        let report = dsn.report();
        assert_eq!(report.outcome, Outcome::TaskComplete, "seed {seed}: {report:?}");
        assert_eq!(report.metric("screws_fastened"), Some(6.0));
        let mut fixed = Simulation::<ScrewingCell>::new(&config, Some(any_order_fixed()), options).unwrap();
        let baseline = fixed.run(&mut NoObserver).unwrap();
        assert_eq!(baseline.outcome, Outcome::TaskComplete, "seed {seed}: {baseline:?}");
        let makespan = |report: &umbra_cells::SimulationReport| report.metric("makespan_s").unwrap();
        assert!(makespan(&report) <= makespan(&baseline) + 1e-9, "seed {seed}: {} vs {}", makespan(&report), makespan(&baseline));
    }
}

#[test]
fn a_paused_reference_run_says_which_literals_it_waits_for() {
    use umbra_cells::{RunOptions, Simulation, SimulationView as _};
    let mut simulation = Simulation::<ScrewingCell>::new(&ScrewingConfig::default(), None, RunOptions::default()).unwrap();
    let mut seen = Vec::new();
    for _ in 0..200 {
        simulation.step();
        for wait in simulation.waiting_for_humans() {
            if !seen.contains(&wait.unmet) {
                seen.push(wait.unmet.clone());
            }
        }
    }
    let lamp = ["(in-place s1)", "(in-place s2)", "(in-place s3)"].map(str::to_owned).to_vec();
    assert!(seen.contains(&lamp), "the lamp's screws are awaited: {seen:?}");
    assert!(seen.iter().any(|unmet| unmet.len() < 3 && !unmet.is_empty()), "the list shrinks as screws are placed: {seen:?}");
}
