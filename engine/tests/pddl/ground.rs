//! Grounding: counts checked by hand, static pruning, quantifier expansion, single-action
//! grounding errors, knowledge bases and STRIPS models.

use std::collections::BTreeMap;

use umbra_engine::ActionModel;
use umbra_engine::Limits;
use umbra_engine::logic::{Formula, FormulaKind};
use umbra_engine::model::ModelAtom;
use umbra_engine::pddl::{self, GroundError, GroundTask, TypedObjects};

use crate::{asset, domain, ipc, problem, read, shared_dir};

fn counts(task: &GroundTask) -> BTreeMap<&str, usize> {
    let mut counts = BTreeMap::new();
    for action in &task.actions {
        *counts.entry(action.name.as_str()).or_default() += 1;
    }
    counts
}

#[test]
fn gripper_instance_1_by_hand() {
    let Some(dir) = shared_dir() else { return };
    // 2 rooms, 4 balls, 2 grippers: move 2×2 (from = to is allowed), pick and drop 4×2×2 each.
    let expected = BTreeMap::from([("move", 4), ("pick", 16), ("drop", 16)]);
    for variant in ["ipc-1998/domains/gripper-round-1-strips", "ipc-1998/domains/gripper-round-1-adl"] {
        let (domain, problem) = ipc(&dir, variant);
        let task = GroundTask::new(&domain, &problem).unwrap();
        assert_eq!(counts(&task), expected, "{variant}");
    }
    // The untyped variant's type predicates are static: `(pick ball1 rooma left)` exists, but no
    // pick of a room.
    let (domain, problem) = ipc(&dir, "ipc-1998/domains/gripper-round-1-strips");
    let task = GroundTask::new(&domain, &problem).unwrap();
    assert!(task.static_predicates.contains("ball") && task.static_predicates.contains("room"));
    assert!(task.action("pick", &["ball1", "rooma", "left"]).is_some());
    assert!(task.action("pick", &["rooma", "rooma", "left"]).is_none());
}

#[test]
fn logistics_static_in_city_prunes_drives() {
    let Some(dir) = shared_dir() else { return };
    let (domain, problem) = ipc(&dir, "ipc-2000/domains/logistics-strips-typed");
    let task = GroundTask::new(&domain, &problem).unwrap();
    // Trucks drive within their city (2 places each: 2×2 per truck); the airplane flies between
    // 2 airports (2×2); packages reach all 4 places: (un)load-truck 6 packages × 2 trucks × 2
    // places, (un)load-airplane 6 × 1 × 2 airports.
    let expected = BTreeMap::from([
        ("drive-truck", 8),
        ("fly-airplane", 4),
        ("load-truck", 24),
        ("unload-truck", 24),
        ("load-airplane", 12),
        ("unload-airplane", 12),
    ]);
    assert_eq!(counts(&task), expected);
    assert!(task.action("drive-truck", &["tru1", "pos1", "apt1", "cit1"]).is_some());
    assert!(task.action("drive-truck", &["tru1", "pos1", "apt2", "cit1"]).is_none(), "apt2 is in cit2 (static)");
    assert_eq!(task.static_predicates.iter().collect::<Vec<_>>(), ["in-city"]);
}

#[test]
fn other_instances_by_hand() {
    let Some(dir) = shared_dir() else { return };
    // blocks (4 blocks): pick-up 4, put-down 4, stack 4×4, unstack 4×4.
    let (domain, problem) = ipc(&dir, "ipc-2000/domains/blocks-strips-typed");
    assert_eq!(GroundTask::new(&domain, &problem).unwrap().actions.len(), 40);
    // elevator (2 floors, f1 above f0): stop f0, stop f1, up f0 f1, down f1 f0.
    let (domain, problem) = ipc(&dir, "ipc-2000/domains/elevator-adl-simple-typed");
    let task = GroundTask::new(&domain, &problem).unwrap();
    let names: Vec<String> = task.actions.iter().map(ToString::to_string).collect();
    assert_eq!(names, ["(stop f0)", "(stop f1)", "(up f0 f1)", "(down f1 f0)"]);
    // maintenance: workat on the 10 days that are `today` × 3 airports (d11 never is).
    let (domain, problem) = ipc(&dir, "ipc-2014/domains/maintenance-sequential-optimal");
    assert_eq!(GroundTask::new(&domain, &problem).unwrap().actions.len(), 30);
    // zenotravel: board/debark 20×5×10, fly 5×10×10×6 next-pairs, zoom 5×10×10×5, refuel 5×10×6.
    let (domain, problem) = ipc(&dir, "ipc-2002/domains/zenotravel-strips-hand-coded");
    let task = GroundTask::new(&domain, &problem).unwrap();
    assert_eq!(counts(&task), BTreeMap::from([("board", 1000), ("debark", 1000), ("fly", 3000), ("zoom", 2500), ("refuel", 300)]));
    // mystery: `(not (= ?n1 ?n2))` of drink is decided exactly.
    let (domain, problem) = ipc(&dir, "ipc-1998/domains/mystery-prime-round-1-strips");
    let task = GroundTask::new(&domain, &problem).unwrap();
    assert!(task.actions.iter().filter(|a| a.name == "drink").all(|a| a.args[0] != a.args[1]));
}

#[test]
fn every_shared_instance_grounds() {
    let Some(dir) = shared_dir() else { return };
    let base = dir.join("potassco+pddl-instances");
    let mut grounded = 0;
    for year in ["ipc-1998", "ipc-2000", "ipc-2002", "ipc-2011", "ipc-2014"] {
        for entry in std::fs::read_dir(base.join(year).join("domains")).unwrap() {
            let name = entry.unwrap().file_name().to_string_lossy().into_owned();
            let (domain, problem) = ipc(&dir, &format!("{year}/domains/{name}"));
            let task = GroundTask::new(&domain, &problem).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(!task.actions.is_empty(), "{name}");
            // The relaxation over-approximates: the goal's atoms are reachable in every one.
            let goal = task.goal.as_ref().unwrap();
            for atom in goal.atoms() {
                let key = ModelAtom { predicate: atom.predicate.clone(), args: atom.args.iter().map(|a| a.name.clone()).collect() };
                assert!(task.relaxed_reachable.contains(&key), "{name}: {key}");
            }
            grounded += 1;
        }
    }
    assert_eq!(grounded, 13);
}

#[test]
fn depots_durative_actions_are_compressed() {
    let Some(dir) = shared_dir() else { return };
    let (domain, problem) = ipc(&dir, "ipc-2002/domains/depots-time-simple-automatic");
    let task = GroundTask::new(&domain, &problem).unwrap();
    assert_eq!(task.actions.len(), 90, "the same reachable actions as the STRIPS version");
    let drive = task.action("drive", &["truck0", "distributor1", "depot0"]).unwrap();
    assert_eq!(drive.fixed_duration(), Some(10.0));
    assert_eq!(drive.cost, Some(10.0));
    assert_eq!(drive.effects[0].del, [ModelAtom::new("at", &["truck0", "distributor1"])]);
    assert_eq!(drive.end_effects[0].add, [ModelAtom::new("at", &["truck0", "depot0"])]);
    let model = drive.strips_model().unwrap();
    assert_eq!(model, ActionModel::parse(&["(at truck0 distributor1)"], &["(at truck0 depot0)"], &["(at truck0 distributor1)"]).unwrap());
}

#[test]
fn match_cellar_over_all_is_regressed_through_start_effects() {
    let Some(dir) = shared_dir() else { return };
    let (domain, problem) = ipc(&dir, "ipc-2011/domains/match-cellar-temporal-satisficing");
    let task = GroundTask::new(&domain, &problem).unwrap();
    // light_match ×3 and mend_fuse 6 fuses × 3 matches.
    assert_eq!(counts(&task), BTreeMap::from([("light_match", 3), ("mend_fuse", 18)]));
    let light = task.action("light_match", &["match0"]).unwrap();
    assert_eq!(light.precondition.to_string(), "(unused match0)");
    // `light` is added at start and deleted at end: the composition deletes it.
    assert_eq!(
        light.strips_model().unwrap(),
        ActionModel::parse(&["(unused match0)"], &[], &["(unused match0)", "(light match0)"]).unwrap()
    );
}

#[test]
fn end_conditions_may_rely_on_start_effects() {
    // `b`'s end condition (q) holds only thanks to its own start effect: it must not be pruned.
    let domain = domain(
        "(define (domain s) (:requirements :durative-actions) (:predicates (p) (q) (r))
           (:durative-action b :parameters () :duration (= ?duration 1)
             :condition (and (at start (p)) (at end (q))) :effect (and (at start (q)) (at end (r)))))",
    );
    let problem = problem("(define (problem x) (:domain s) (:init (p)) (:goal (r)))");
    let task = GroundTask::new(&domain, &problem).unwrap();
    assert_eq!(task.actions.len(), 1);
    assert!(task.relaxed_reachable.contains(&ModelAtom::new("r", &[])));
}

#[test]
fn conditional_effects_are_expanded_per_object() {
    let Some(dir) = shared_dir() else { return };
    let (domain, problem) = ipc(&dir, "ipc-2014/domains/maintenance-sequential-optimal");
    let task = GroundTask::new(&domain, &problem).unwrap();
    let workat = task.action("workat", &["d4", "ber"]).unwrap();
    assert_eq!(workat.effects[0].condition, None);
    assert_eq!(workat.effects[0].del, [ModelAtom::new("today", &["d4"])]);
    let conditional: Vec<String> =
        workat.effects[1..].iter().map(|e| format!("{} => {}", e.condition.as_ref().unwrap(), e.add[0])).collect();
    assert_eq!(conditional.len(), 10, "one `when` per plane");
    assert_eq!(conditional[0], "(at ap1 d4 ber) => (done ap1)");
    assert!(workat.strips_model().is_err());
}

#[test]
fn quantified_preconditions_expand_over_typed_objects() {
    let domain = domain(
        "(define (domain q) (:requirements :adl) (:types room box)
           (:predicates (in ?b - box ?r - room) (clean ?r - room) (sealed))
           (:action seal :parameters (?r - room)
             :precondition (and (forall (?b - box) (in ?b ?r)) (exists (?s - room) (clean ?s)))
             :effect (sealed)))",
    );
    let problem = problem("(define (problem p) (:domain q) (:objects r1 r2 - room b1 b2 - box) (:init (in b1 r1) (in b2 r1) (clean r2)))");
    let task = GroundTask::new(&domain, &problem).unwrap();
    // r2 holds no box: static pruning removes (seal r2).
    let names: Vec<String> = task.actions.iter().map(ToString::to_string).collect();
    assert_eq!(names, ["(seal r1)"]);
    assert_eq!(task.actions[0].precondition.to_string(), "(and (and (in b1 r1) (in b2 r1)) (or (clean r1) (clean r2)))");
}

#[test]
fn either_types_in_hierarchy_and_parameters() {
    let domain = domain(
        "(define (domain e) (:requirements :typing) (:types vehicle person - object robot - (either vehicle person))
           (:predicates (at ?x - (either vehicle person) ?y - object) (charged ?v - vehicle))
           (:action go :parameters (?r - robot ?from ?to - object) :precondition (at ?r ?from) :effect (and (not (at ?r ?from)) (at ?r ?to))))",
    );
    let problem = problem("(define (problem p) (:domain e) (:objects r - robot a b - object) (:init (at r a)))");
    let objects = TypedObjects::new(&domain, Some(&problem)).unwrap();
    let r = objects.get("r").unwrap();
    assert!(r.types.contains("vehicle") && r.types.contains("person") && r.types.contains("object"));
    let task = GroundTask::new(&domain, &problem).unwrap();
    assert_eq!(task.actions.len(), 9, "r × 3 × 3 once r can be anywhere");
    let kb = task.initial_kb();
    assert_eq!(kb.object_type("r"), Some("robot"));
    assert!(kb.holds("at", &["r", "a"]));
}

#[test]
fn ground_action_errors_for_tree_bindings() {
    let Some(dir) = shared_dir() else { return };
    let base = dir.join("KCL-Planning+VAL/samples/IPC/Depots/Strips");
    let domain = domain(&read(&base.join("Depots.pddl")));
    let problem = problem(&read(&base.join("pfile1")));
    let objects = TypedObjects::new(&domain, Some(&problem)).unwrap();
    assert_eq!(pddl::ground_action(&domain, &objects, "fly", &[]), Err(GroundError::UnknownAction { name: "fly".into() }));
    assert_eq!(
        pddl::ground_action(&domain, &objects, "Drive", &["truck0"]),
        Err(GroundError::WrongArity { action: "drive".into(), expected: 3, found: 1 })
    );
    let error = pddl::ground_action(&domain, &objects, "drive", &["hoist0", "depot0", "distributor0"]).unwrap_err();
    assert_eq!(
        error,
        GroundError::WrongType {
            action: "drive".into(),
            parameter: "?x".into(),
            expected_types: vec!["truck".into()],
            object: "hoist0".into(),
            object_type: "hoist".into()
        }
    );
    assert_eq!(error.to_string(), "argument `?x` of `drive` must be of type `truck`; `hoist0` is of type `hoist`");
    assert!(matches!(
        pddl::ground_action(&domain, &objects, "drive", &["truck9", "depot0", "distributor0"]),
        Err(GroundError::UnknownObject { object, .. }) if object == "truck9"
    ));
    // Subtypes conform (depot0 is a place); tree parameters stay variables.
    let lift = pddl::ground_action(&domain, &objects, "lift", &["hoist0", "crate1", "?s", "depot0"]).unwrap();
    assert_eq!(
        lift.precondition.to_string(),
        "(and (at hoist0 depot0) (available hoist0) (at crate1 depot0) (on crate1 ?s) (clear crate1))"
    );
    assert_eq!(lift.effects[0].add, [ModelAtom::new("lifting", &["hoist0", "crate1"]), ModelAtom::new("clear", &["?s"])]);
}

#[test]
fn caps_give_clear_errors() {
    let domain = domain(&asset("lamp.pddl"));
    let problem = problem(&asset("lamp_problem.pddl"));
    let limits = Limits { max_ground_actions: 10, ..Limits::default() };
    let error = GroundTask::with_limits(&domain, &problem, &limits).unwrap_err();
    assert_eq!(error, GroundError::TooManyActions { limit: 10 });
    assert!(error.to_string().contains("more than 10 reachable actions"));
    let limits = Limits { max_ground_candidates: 5, ..Limits::default() };
    assert!(matches!(GroundTask::with_limits(&domain, &problem, &limits), Err(GroundError::TooManyCandidates { .. })));
    let limits = Limits { max_ground_formula_nodes: 2, ..Limits::default() };
    assert!(matches!(GroundTask::with_limits(&domain, &problem, &limits), Err(GroundError::FormulaTooLarge { .. })));
}

#[test]
fn initial_kb_holds_types_objects_facts_and_fluents() {
    let Some(dir) = shared_dir() else { return };
    let base = dir.join("KCL-Planning+VAL/samples/IPC/Depots/Strips");
    let domain = domain(&read(&base.join("Depots.pddl")));
    let problem = problem(&read(&base.join("pfile1")));
    let mut kb = pddl::initial_kb(&domain, &problem).unwrap();
    assert_eq!(kb.object_type("crate0"), Some("crate"));
    assert!(kb.holds("on", &["crate0", "pallet1"]));
    assert!(!kb.holds("on", &["crate0", "pallet2"]));
    // Quantifiers over `surface` see pallets and crates (the hierarchy made it to the KB).
    let source = "(forall (?s - surface) (exists (?p - place) (at ?s ?p)))";
    let formula = umbra_engine::logic::parse_formula(source).unwrap();
    let mut compiled = umbra_engine::logic::CompiledFormula::compile(&formula, source, &mut kb).unwrap();
    assert!(compiled.evaluate(&kb));
    let surface = kb.type_symbol("surface").unwrap();
    assert_eq!(kb.objects_of_type_ids(surface).len(), 5);

    let numeric = domain_with_fuel();
    let problem = crate::problem(
        "(define (problem p) (:domain fuel) (:objects t - truck a b - place) (:init (at t a) (= (fuel t) 25) (= (road a b) 7) (= (road b a) 7) (= (total-cost) 0)))",
    );
    let kb = pddl::initial_kb(&numeric, &problem).unwrap();
    assert_eq!(kb.fluent("fuel", &["t"]), Some(25.0));
}

/// A numeric domain: trucks burn fuel and pay the static road length as cost.
pub fn domain_with_fuel() -> umbra_engine::pddl::Domain {
    domain(
        "(define (domain fuel) (:requirements :typing :numeric-fluents :action-costs) (:types truck place)
           (:predicates (at ?t - truck ?p - place))
           (:functions (fuel ?t - truck) - number (road ?a ?b - place) - number (total-cost) - number)
           (:action drive :parameters (?t - truck ?a ?b - place)
             :precondition (and (at ?t ?a) (>= (fuel ?t) 10) (> (road ?a ?b) 0))
             :effect (and (not (at ?t ?a)) (at ?t ?b) (decrease (fuel ?t) 10) (increase (total-cost) (road ?a ?b)))))",
    )
}

#[test]
fn static_fluents_prune_and_give_costs() {
    let domain = domain_with_fuel();
    let problem = problem(
        "(define (problem p) (:domain fuel) (:objects t - truck a b c - place)
           (:init (at t a) (= (fuel t) 25) (= (road a b) 7) (= (road b a) 7) (= (road b c) 0) (= (total-cost) 0))
           (:metric minimize (total-cost)))",
    );
    let task = GroundTask::new(&domain, &problem).unwrap();
    // `road` is static: only a→b and b→a have positive length (b→c is 0, others undefined).
    let names: Vec<String> = task.actions.iter().map(ToString::to_string).collect();
    assert_eq!(names, ["(drive t a b)", "(drive t b a)"]);
    assert_eq!(task.actions[0].cost, Some(7.0));
    assert!(task.actions[0].strips_model().is_err(), "fuel is a numeric effect");
}

#[test]
fn true_and_false_ground_formulas_print_as_pddl() {
    // Grounding an empty quantifier domain gives `(and)` (true) and `(or)` (false).
    let domain = domain(
        "(define (domain z) (:types t) (:predicates (p ?x - t) (q))
           (:action a :parameters () :precondition (and (forall (?x - t) (p ?x)) (not (exists (?x - t) (p ?x)))) :effect (q)))",
    );
    let objects = TypedObjects::new(&domain, None).unwrap();
    let action = pddl::ground_action(&domain, &objects, "a", &[]).unwrap();
    assert_eq!(
        action.precondition,
        Formula::new(FormulaKind::And(vec![
            Formula::new(FormulaKind::And(vec![])),
            Formula::new(FormulaKind::Not(Box::new(Formula::new(FormulaKind::Or(vec![]))))),
        ]))
    );
    assert_eq!(action.precondition.to_string(), "(and (and) (not (or)))");
}
