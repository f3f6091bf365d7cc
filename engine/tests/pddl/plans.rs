//! Plan validation: the VAL Depots triple and its invalid variants, conditional effects,
//! durations, numeric fluents and timed initial literals.

use umbra_engine::model::ModelAtom;
use umbra_engine::pddl::{self, GroundError, PlanReport, StepFailureReason};

use crate::{asset, domain, ipc, problem, read, shared_dir};

fn depots() -> Option<(pddl::Domain, pddl::Problem, String)> {
    let dir = shared_dir()?;
    let base = dir.join("KCL-Planning+VAL/samples/IPC/Depots/Strips");
    Some((domain(&read(&base.join("Depots.pddl"))), problem(&read(&base.join("pfile1"))), read(&base.join("pfile1.plan"))))
}

fn validate(domain: &pddl::Domain, problem: &pddl::Problem, plan: &str) -> PlanReport {
    let plan = pddl::parse_plan(plan).unwrap_or_else(|e| panic!("{e}\n{plan}"));
    pddl::validate_plan(domain, problem, &plan).unwrap()
}

fn unsatisfied(report: &PlanReport) -> Vec<String> {
    match &report.failure.as_ref().expect("a failing step").reason {
        StepFailureReason::Precondition { unsatisfied } | StepFailureReason::EndCondition { unsatisfied } => {
            unsatisfied.iter().map(ToString::to_string).collect()
        }
        other => panic!("not a condition failure: {other:?}"),
    }
}

#[test]
fn val_depots_plan_is_valid() {
    let Some((domain, problem, plan)) = depots() else { return };
    let parsed = pddl::parse_plan(&plan).unwrap();
    assert_eq!(parsed.steps.len(), 11);
    assert_eq!(parsed.steps[3].time, Some(0.001));
    assert_eq!(parsed.steps[3].call_text(), "(load hoist0 crate1 truck1 depot0)");
    let report = validate(&domain, &problem, &plan);
    assert!(report.is_valid(), "{report:?}");
    assert_eq!((report.steps, report.executed), (11, 11));
    assert!(report.final_state.contains(&ModelAtom::new("on", &["crate0", "pallet2"])));
    assert!(report.final_state.contains(&ModelAtom::new("on", &["crate1", "pallet1"])));
    assert!(!report.final_state.contains(&ModelAtom::new("on", &["crate1", "pallet0"])));
    assert!(report.unsatisfied_goals.is_empty());
}

#[test]
fn depots_plan_with_a_step_dropped_fails_at_the_unload() {
    let Some((domain, problem, plan)) = depots() else { return };
    // Drop step 4: hoist0 never loads crate1 into truck1.
    let lines: Vec<&str> = plan.lines().filter(|line| !line.contains("(load hoist0 crate1 truck1 depot0)")).collect();
    let report = validate(&domain, &problem, &lines.join("\n"));
    assert!(!report.is_valid());
    let failure = report.failure.as_ref().unwrap();
    assert_eq!((failure.step, failure.line, failure.call.as_str()), (8, 8, "(unload hoist1 crate1 truck1 distributor0)"));
    assert_eq!(unsatisfied(&report), ["(in crate1 truck1)"]);
    assert_eq!(report.executed, 7);
    assert!(!report.goal_satisfied);
    assert_eq!(
        failure.to_string(),
        "step 8 (line 8) (unload hoist1 crate1 truck1 distributor0): precondition not satisfied: (in crate1 truck1)"
    );
}

#[test]
fn depots_plan_with_two_steps_swapped_fails_at_the_first() {
    let Some((domain, problem, plan)) = depots() else { return };
    // Swap the actions of steps 1 and 4 (timestamps stay with their lines): the load comes first.
    let mut lines: Vec<String> = plan.lines().map(str::to_owned).collect();
    let action = |line: &str| line[line.find('(').unwrap()..].to_owned();
    let (first, fourth) = (action(&lines[0]), action(&lines[3]));
    lines[0] = lines[0].replace(&first, &fourth);
    lines[3] = lines[3].replace(&fourth, &first);
    let report = validate(&domain, &problem, &lines.join("\n"));
    let failure = report.failure.as_ref().unwrap();
    assert_eq!((failure.step, failure.call.as_str()), (1, "(load hoist0 crate1 truck1 depot0)"));
    assert_eq!(unsatisfied(&report), ["(lifting hoist0 crate1)"]);
    assert_eq!(report.executed, 0);
}

#[test]
fn depots_prefix_executes_but_misses_the_goal() {
    let Some((domain, problem, plan)) = depots() else { return };
    let prefix: Vec<&str> = plan.lines().take(3).collect();
    let report = validate(&domain, &problem, &prefix.join("\n"));
    assert!(report.failure.is_none());
    assert!(!report.goal_satisfied && !report.is_valid());
    let goals: Vec<String> = report.unsatisfied_goals.iter().map(ToString::to_string).collect();
    assert_eq!(goals, ["(on crate0 pallet2)", "(on crate1 pallet1)"]);
}

#[test]
fn unknown_actions_and_wrong_arity_fail_at_their_step() {
    let Some((domain, problem, _)) = depots() else { return };
    let report = validate(&domain, &problem, "; two steps\n(drive truck0 distributor1 distributor0)\n(teleport crate0 pallet2)\n");
    let failure = report.failure.unwrap();
    assert_eq!((failure.step, failure.line), (2, 3));
    assert_eq!(failure.reason, StepFailureReason::Action(GroundError::UnknownAction { name: "teleport".into() }));
    let report = validate(&domain, &problem, "(drive truck0 distributor1)");
    assert!(matches!(report.failure.unwrap().reason, StepFailureReason::Action(GroundError::WrongArity { expected: 3, found: 2, .. })));
}

#[test]
fn conditional_effects_of_maintenance() {
    let Some(dir) = shared_dir() else { return };
    let (domain, problem) = ipc(&dir, "ipc-2014/domains/maintenance-sequential-optimal");
    let report = validate(&domain, &problem, "(workat d4 ber)\n");
    let done: Vec<String> = report.final_state.atoms.iter().filter(|a| a.predicate == "done").map(ToString::to_string).collect();
    // Planes at BER on day 4: ap1, ap2, ap4, ap10 (not ap2's FRA visit on d7).
    assert_eq!(done, ["(done ap1)", "(done ap10)", "(done ap2)", "(done ap4)"]);
    assert!(!report.final_state.contains(&ModelAtom::new("today", &["d4"])));
    // The same day cannot be worked twice.
    let report = validate(&domain, &problem, "(workat d4 ber)\n(workat d4 fra)\n");
    assert_eq!(unsatisfied(&report), ["(today d4)"]);
    // A full schedule: every plane maintained.
    let plan = "(workat d4 ber)\n(workat d3 ber)\n(workat d1 fra)\n(workat d2 ham)\n(workat d10 fra)\n(workat d8 fra)\n";
    let report = validate(&domain, &problem, plan);
    assert!(report.is_valid(), "{:?}", report.unsatisfied_goals.iter().map(ToString::to_string).collect::<Vec<_>>());
}

#[test]
fn elevator_conditional_effects_with_negative_conditions() {
    let Some(dir) = shared_dir() else { return };
    let (domain, problem) = ipc(&dir, "ipc-2000/domains/elevator-adl-simple-typed");
    let report = validate(&domain, &problem, "(up f0 f1)\n(stop f1)\n(down f1 f0)\n(stop f0)\n");
    assert!(report.is_valid(), "{report:?}");
    // Stopping at f0 first boards nobody.
    let report = validate(&domain, &problem, "(stop f0)\n");
    assert!(report.final_state.atoms.iter().all(|a| a.predicate != "boarded"));
}

#[test]
fn durations_are_checked_against_constraints() {
    let Some(dir) = shared_dir() else { return };
    let (domain, problem) = ipc(&dir, "ipc-2002/domains/depots-time-simple-automatic");
    let report = validate(&domain, &problem, "0: (drive truck1 depot0 distributor0) [10]\n10.01: (drive truck1 distributor0 depot0)\n");
    assert!(report.failure.is_none(), "{report:?}");
    let report = validate(&domain, &problem, "0: (drive truck1 depot0 distributor0) [5]\n");
    let failure = report.failure.unwrap();
    assert_eq!(failure.reason, StepFailureReason::Duration { duration: Some(5.0), violated: vec!["(= ?duration 10)".into()] });
    assert_eq!(failure.to_string(), "step 1 (line 1) (drive truck1 depot0 distributor0): duration 5 violates (= ?duration 10)");
}

#[test]
fn compressed_durative_actions_lose_concurrency() {
    let Some(dir) = shared_dir() else { return };
    // Match cellar needs a fuse mended while the match burns; run sequentially, the match's end
    // effect (not (light match0)) comes first, and mend_fuse's `over all` fails — precisely reported.
    let (domain, problem) = ipc(&dir, "ipc-2011/domains/match-cellar-temporal-satisficing");
    let report = validate(&domain, &problem, "0: (light_match match0) [5]\n0.01: (mend_fuse fuse0 match0) [2]\n");
    assert_eq!(report.failure.as_ref().unwrap().step, 2);
    assert_eq!(unsatisfied(&report), ["(light match0)"]);
}

#[test]
fn end_conditions_are_checked_after_start_effects() {
    let domain = domain(
        "(define (domain t) (:requirements :durative-actions) (:predicates (p) (q) (r))
           (:durative-action a :parameters () :duration (and (>= ?duration 1) (<= ?duration 4))
             :condition (and (at start (p)) (at end (q))) :effect (and (at start (not (q))) (at end (r)))))",
    );
    let problem = problem("(define (problem x) (:domain t) (:init (p) (q)) (:goal (r)))");
    let report = validate(&domain, &problem, "0: (a) [2]\n");
    let failure = report.failure.as_ref().unwrap();
    assert!(matches!(failure.reason, StepFailureReason::EndCondition { .. }), "{failure}");
    assert_eq!(unsatisfied(&report), ["(q)"]);
    let report = validate(&domain, &problem, "0: (a)\n");
    assert_eq!(report.failure.unwrap().reason, StepFailureReason::Duration { duration: None, violated: vec![] });
    let report = validate(&domain, &problem, "0: (a) [5]\n");
    assert_eq!(
        report.failure.unwrap().reason,
        StepFailureReason::Duration { duration: Some(5.0), violated: vec!["(<= ?duration 4)".into()] }
    );
}

#[test]
fn numeric_fluents_and_costs() {
    let domain = super::ground::domain_with_fuel();
    let problem = problem(
        "(define (problem p) (:domain fuel) (:objects t - truck a b - place)
           (:init (at t a) (= (fuel t) 25) (= (road a b) 7) (= (road b a) 7) (= (total-cost) 0))
           (:goal (at t b)) (:metric minimize (total-cost)))",
    );
    let report = validate(&domain, &problem, "(drive t a b)\n");
    assert!(report.is_valid());
    assert_eq!(report.final_state.fluents[&("fuel".to_owned(), vec!["t".to_owned()])].to_bits(), 15.0f64.to_bits());
    assert_eq!(report.metric_value, Some(7.0));
    let report = validate(&domain, &problem, "(drive t a b)\n(drive t b a)\n(drive t a b)\n");
    let failure = report.failure.as_ref().unwrap();
    assert_eq!(failure.step, 3);
    assert_eq!(unsatisfied(&report), ["(>= (fuel t) 10)"]);
    assert_eq!(report.final_state.fluents[&("total-cost".to_owned(), vec![])].to_bits(), 14.0f64.to_bits());
    // A problem that forgets `(= (total-cost) 0)`: the increase reads an undefined fluent.
    let problem = problem_without_cost();
    let report = validate(&domain, &problem, "(drive t a b)\n");
    assert!(matches!(&report.failure.unwrap().reason, StepFailureReason::UndefinedFluent(e) if e.fluent == "(total-cost)"));
}

fn problem_without_cost() -> pddl::Problem {
    problem("(define (problem p) (:domain fuel) (:objects t - truck a b - place) (:init (at t a) (= (fuel t) 25) (= (road a b) 7)))")
}

#[test]
fn timed_initial_literals_apply_at_their_time() {
    let domain = domain(&asset("lamp.pddl"));
    let problem = problem(
        "(define (problem tl) (:domain lamp) (:objects p1 - part l1 l2 - location)
           (:init (at p1 l1) (at 5 (free))) (:goal (at p1 l2)))",
    );
    let report = validate(&domain, &problem, "1: (pick p1 l1)\n");
    assert_eq!(unsatisfied(&report), ["(free)"]);
    let report = validate(&domain, &problem, "5: (pick p1 l1)\n6: (place p1 l2)\n");
    assert!(report.is_valid());
    let printed = problem.to_string();
    assert!(printed.contains("(at 5 (free))"), "{printed}");
    assert_eq!(pddl::parse_problem(&printed).unwrap(), problem);
}

#[test]
fn lamp_plan_and_table_6_1_conflict() {
    let domain = domain(&asset("lamp.pddl"));
    let problem = problem(&asset("lamp_problem.pddl"));
    let plan = (1..=4).map(|part| format!("(pick p{part} l{part})\n(place p{part} fixture)\n")).collect::<Vec<_>>().concat();
    assert!(validate(&domain, &problem, &plan).is_valid());
    // Picking twice in a row: the first pick deleted `free`.
    let report = validate(&domain, &problem, "(pick p1 l1)\n(pick p2 l2)\n");
    assert_eq!(unsatisfied(&report), ["(free)"]);
}
