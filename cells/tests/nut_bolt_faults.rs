//! The CBFBT of thesis Fig 4.11 recovers from a dropped nut and stops on a collision; the naive
//! tree of Fig 4.10 places nothing and pushes on blindly.
#![allow(clippy::unwrap_used)]
// Metrics that are counts are integral f64 values: exact comparison is meant.
#![allow(clippy::float_cmp)]

use umbra_cells::cells::nut_bolt::{Fault, NutBoltCell, NutBoltConfig};
use umbra_cells::{Cell, NoObserver, Outcome, RunOptions, Simulation, SimulationReport};
use umbra_engine::format::json::from_json;

const NAIVE: &str = include_str!("../../assets/trees/cells/nut_bolt_naive.json");

fn run(faults: Vec<Fault>, naive: bool) -> SimulationReport {
    let config = NutBoltConfig { faults, ..NutBoltConfig::default() };
    let tree = naive.then(|| from_json(NAIVE).unwrap());
    let mut simulation = Simulation::<NutBoltCell>::new(&config, tree, RunOptions::default()).unwrap();
    simulation.run(&mut NoObserver).unwrap()
}

fn metric(report: &SimulationReport, name: &str) -> f64 {
    report.metric(name).unwrap_or_else(|| panic!("no metric {name}"))
}

#[test]
fn without_faults_both_trees_fill_every_bolt() {
    for naive in [false, true] {
        let report = run(Vec::new(), naive);
        assert_eq!(report.outcome, Outcome::TaskComplete);
        assert_eq!(metric(&report, "bolts_with_nut"), 4.0, "naive = {naive}");
        assert_eq!(metric(&report, "nuts_picked"), 4.0);
        assert_eq!(metric(&report, "empty_placements"), 0.0);
    }
}

#[test]
fn cbfbt_picks_a_new_nut_after_a_drop() {
    let report = run(vec![Fault::NutSlip { at_secs: 2.0 }], false);
    assert_eq!(report.outcome, Outcome::TaskComplete);
    assert_eq!(metric(&report, "nuts_dropped"), 1.0);
    assert_eq!(metric(&report, "nuts_picked"), 5.0, "one extra nut for the dropped one");
    assert_eq!(metric(&report, "bolts_with_nut"), 4.0);
    assert_eq!(metric(&report, "empty_placements"), 0.0);
    assert!(report.tree_runs >= 5, "the inverter failed the branch and the tree restarted: {}", report.tree_runs);
}

#[test]
fn naive_tree_places_nothing_after_a_drop() {
    let report = run(vec![Fault::NutSlip { at_secs: 2.0 }], true);
    assert_eq!(metric(&report, "nuts_dropped"), 1.0);
    assert_eq!(metric(&report, "empty_placements"), 1.0, "it placed the nut it no longer had");
    assert_eq!(metric(&report, "bolts_with_nut"), 3.0, "one bolt stays empty although the robot believes it done");
    assert_eq!(report.outcome, Outcome::TaskComplete, "the naive robot believes it finished");
}

fn obstacle() -> Vec<Fault> {
    vec![Fault::Obstacle { at_secs: 1.0, center_m: [0.45, -0.05, 0.2], half_size_m: [0.04, 0.03, 0.06] }]
}

#[test]
fn cbfbt_stops_on_a_collision_and_routes_around() {
    let report = run(obstacle(), false);
    assert_eq!(report.outcome, Outcome::TaskComplete);
    assert_eq!(metric(&report, "collisions"), 1.0, "after the new route there is no second contact");
    assert!(metric(&report, "ticks_pushing_obstacle") <= 2.0, "stopped at once: {}", metric(&report, "ticks_pushing_obstacle"));
    assert!(metric(&report, "obstacle_displacement_m") < 0.002);
    assert_eq!(metric(&report, "bolts_with_nut"), 4.0);
}

#[test]
fn naive_tree_pushes_the_obstacle_along() {
    let report = run(obstacle(), true);
    assert!(metric(&report, "ticks_pushing_obstacle") > 20.0, "{}", metric(&report, "ticks_pushing_obstacle"));
    assert!(metric(&report, "obstacle_displacement_m") > 0.05, "{}", metric(&report, "obstacle_displacement_m"));
}

#[test]
fn the_separation_guard_holds_the_robot_while_a_hand_is_near() {
    let hand = vec![Fault::HandEnters { at_secs: 5.0, duration_secs: 3.0, reach_to_m: [0.45, 0.1, 0.2] }];
    let guarded = run(hand.clone(), false);
    let naive = run(hand, true);
    assert_eq!(guarded.outcome, Outcome::TaskComplete);
    assert_eq!(metric(&guarded, "ticks_moving_near_hand"), 0.0);
    assert!(metric(&naive, "ticks_moving_near_hand") > 0.0);
    assert!(metric(&guarded, "min_separation_m") > metric(&naive, "min_separation_m"));
}

#[test]
fn seeded_random_slips_are_recovered_too() {
    let config = NutBoltConfig { faults: Vec::new(), slip_probability_per_carry: 0.5, ..NutBoltConfig::default() };
    let mut simulation = Simulation::<NutBoltCell>::new(&config, None, RunOptions { seed: 3, ..RunOptions::default() }).unwrap();
    let report = simulation.run(&mut NoObserver).unwrap();
    assert!(metric(&report, "nuts_dropped") >= 1.0);
    assert_eq!(metric(&report, "bolts_with_nut"), 4.0);
    assert_eq!(metric(&report, "nuts_picked"), 4.0 + metric(&report, "nuts_dropped"));
    assert_eq!(NutBoltCell::info().name, "nut_bolt");
}
