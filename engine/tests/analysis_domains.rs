//! The analysis bound to the thesis domains in `assets/domains` (lamp, Table 6.1; screwing,
//! Table 6.2) through `DomainContext`: grounding, h² invariants and PDDL action models.

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use umbra_engine::TreeDocument;
use umbra_engine::analysis::domain::DomainContext;
use umbra_engine::analysis::{Code, ExplanationSource, Severity, analyze};
use umbra_engine::pddl::{parse_domain, parse_problem};
use umbra_engine::tree::build::{action, condition, human_action, parallel, sequence};

fn asset(path: &str) -> String {
    let full: PathBuf = [env!("CARGO_MANIFEST_DIR"), "..", "assets", path].iter().collect();
    std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("{}: {e}", full.display()))
}

fn check(domain: &str, spec: umbra_engine::tree::build::NodeSpec) -> Vec<(Severity, Code, String)> {
    let domain = parse_domain(&asset(&format!("domains/{domain}.pddl"))).unwrap();
    let problem = parse_problem(&asset(&format!("domains/{}_problem.pddl", domain.name))).unwrap();
    let context = DomainContext::with_problem(std::sync::Arc::new(domain.clone()), &problem, &umbra_engine::Limits::default()).unwrap();
    let document = TreeDocument::single("T", spec.build());
    analyze(&context.input(&document)).diagnostics.into_iter().map(|d| (d.severity, d.code, d.message)).collect()
}

#[test]
fn lamp_h2_finds_gripper_and_location_mutexes() {
    let domain = parse_domain(&asset("domains/lamp.pddl")).unwrap();
    let problem = parse_problem(&asset("domains/lamp_problem.pddl")).unwrap();
    let context = DomainContext::with_problem(std::sync::Arc::new(domain.clone()), &problem, &umbra_engine::Limits::default()).unwrap();
    let invariants = context.invariants().unwrap();
    let atom = |text: &str| umbra_engine::model::ModelAtom::parse(text).unwrap();
    assert!(invariants.are_mutex(&atom("(free)"), &atom("(holding p3)")));
    assert!(invariants.are_mutex(&atom("(holding p1)"), &atom("(holding p4)")));
    assert!(invariants.are_mutex(&atom("(at p2 l2)"), &atom("(at p2 fixture)")));
    assert!(!invariants.are_mutex(&atom("(at p1 fixture)"), &atom("(at p2 fixture)")));
}

#[test]
fn lamp_holding_some_part_then_free_is_dead() {
    let found =
        check("lamp", sequence([condition("(exists (?x - part) (holding ?x))"), condition("(free)"), action("pick", &["p1", "l1"])]));
    assert_eq!(found.len(), 1, "{found:#?}");
    assert_eq!(found[0].1, Code::UnsatisfiableGuard);
    assert!(found[0].2.ends_with("so `pick(p1, l1)` #3 can never be ticked"), "{}", found[0].2);
}

#[test]
fn lamp_pddl_models_bind_to_leaves() {
    // Table 6.1: pick deletes (free); the second pick needs it.
    let found = check("lamp", sequence([action("pick", &["p1", "l1"]), action("pick", &["p2", "l2"])]));
    assert_eq!(
        found,
        [(
            Severity::Error,
            Code::PreconditionUndone,
            "`pick(p2, l2)` #2 needs (free), which `pick(p1, l1)` #1 deletes before it and nothing restores".to_owned()
        )]
    );
    // Bringing all parts to the fixture one by one is clean and keeps the goal.
    let mut steps = Vec::new();
    for i in 1..=4 {
        steps.push(action("pick", &[&format!("p{i}"), &format!("l{i}")]));
        steps.push(action("place", &[&format!("p{i}"), "fixture"]));
    }
    assert_eq!(check("lamp", sequence(steps.clone())), []);
    // Taking p1 away from the fixture again undoes what the goal needs (conflict (d)).
    steps.push(action("pick", &["p1", "fixture"]));
    let found = check("lamp", sequence(steps));
    let messages: Vec<&str> = found.iter().map(|f| f.2.as_str()).collect();
    assert_eq!(
        messages,
        [
            "`pick(p1, fixture)` #9 deletes (at p1 fixture), which `place(p1, fixture)` #2 achieved and the problem's goal needs",
            "`pick(p1, fixture)` #9 deletes (free), which `place(p4, fixture)` #8 achieved and the problem's goal needs",
        ],
        "{found:#?}"
    );
}

#[test]
fn screwing_fasten_needs_the_human_first() {
    // Fig 6.9: the robot fastens without knowing the human's task — nothing establishes in-place.
    let found = check("screwing", sequence([action("fasten", &["s1"])]));
    assert_eq!(found.iter().map(|f| f.1).collect::<Vec<_>>(), [Code::PreconditionUnestablished]);
    // Fig 6.10a: the HAN's effects establish it.
    let found = check(
        "screwing",
        sequence([human_action("place-screws", &["s1", "s2", "s3"]), action("fasten", &["s1"]), action("fasten", &["s2"])]),
    );
    assert_eq!(found, []);
    // fasten(bulb): the bulb is not a screw and nothing makes it one — h² says never.
    let found = check("screwing", sequence([human_action("place-screws", &["s1", "s2", "bulb"]), action("fasten", &["bulb"])]));
    assert_eq!(found.iter().map(|f| f.1).collect::<Vec<_>>(), [Code::PreconditionImpossible]);
}

#[test]
fn screwing_parallel_human_actions_interfere() {
    let found =
        check("screwing", sequence([parallel(2, [human_action("place-screws", &["s1", "s2", "s3"]), human_action("remove-lamp", &[])])]));
    let codes: Vec<Code> = found.iter().map(|f| f.1).collect();
    assert_eq!(codes, [Code::MissingModel, Code::ParallelInterference], "{found:#?}");
}

#[test]
fn explanations_name_the_invariant_source() {
    let domain = parse_domain(&asset("domains/lamp.pddl")).unwrap();
    let problem = parse_problem(&asset("domains/lamp_problem.pddl")).unwrap();
    let context = DomainContext::with_problem(std::sync::Arc::new(domain.clone()), &problem, &umbra_engine::Limits::default()).unwrap();
    let document = TreeDocument::single("T", sequence([condition("(holding p1)"), condition("(at p1 l1)")]).build());
    let report = analyze(&context.input(&document));
    let sources: Vec<ExplanationSource> = report.diagnostics[0].explanation.iter().map(|e| e.source).collect();
    assert!(sources.contains(&ExplanationSource::InferredInvariant), "{report:#?}");
}
