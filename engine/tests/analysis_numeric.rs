//! Guards comparing numeric quantities with constants (order encoding, `analysis::numeric`):
//! contradictory bounds are dead, touching bounds and undefined fluents are not, a numeric
//! effect in between forgets what was known; and the encoding agrees with evaluating the
//! comparisons on every value that matters.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;

use proptest::prelude::*;
use umbra_engine::TreeDocument;
use umbra_engine::analysis::domain::DomainContext;
use umbra_engine::analysis::prop::{AtomTable, Universe, ground};
use umbra_engine::analysis::{AnalysisInput, Code, ExplanationSource, Report, Severity, analyze};
use umbra_engine::logic::{Comparison, parse_formula};
use umbra_engine::pddl::{parse_domain, parse_problem};
use umbra_engine::tree::build::{NodeSpec, action, condition, fallback, sequence};

fn analyze_tree(spec: NodeSpec) -> Report {
    let document = TreeDocument::single("Main", spec.build());
    analyze(&AnalysisInput::new(&document))
}

fn codes(report: &Report) -> Vec<(Severity, Code)> {
    report.diagnostics.iter().map(|d| (d.severity, d.code)).collect()
}

#[test]
fn contradictory_bounds_make_a_guard_dead() {
    let report = analyze_tree(sequence([condition("(> (fuel t1) 5)"), condition("(< (fuel t1) 3)"), action("drive", &["t1"])]));
    assert_eq!(codes(&report), [(Severity::Error, Code::UnsatisfiableGuard)], "{report:#?}");
    let diagnostic = &report.diagnostics[0];
    assert_eq!(diagnostic.node.as_ref().unwrap().node.0, 2, "the second condition");
    assert!(diagnostic.message.ends_with("so `drive(t1)` #3 can never be ticked"), "{}", diagnostic.message);
    let order: Vec<&str> =
        diagnostic.explanation.iter().filter(|e| e.source == ExplanationSource::NumericOrder).map(|e| e.text.as_str()).collect();
    assert_eq!(order, ["(> (fuel t1) 5) implies (>= (fuel t1) 3) (order of numbers)"], "{:#?}", diagnostic.explanation);
}

#[test]
fn constants_on_either_side_and_equalities() {
    // 2 > q is q < 2; q = 2 then contradicts q > 2 …
    let report = analyze_tree(sequence([condition("(= (level) 2)"), condition("(or (> (level) 2) (> 2 (level)))")]));
    assert_eq!(codes(&report), [(Severity::Error, Code::UnsatisfiableGuard)], "{report:#?}");
    // … and makes q ≥ 2 redundant (it always succeeds there); q ≥ 3 ∧ q ≤ 3 holds at 3.
    let report = analyze_tree(sequence([condition("(= (level) 2)"), condition("(>= (level) (* 4 0.5))")]));
    assert_eq!(codes(&report), [(Severity::Warning, Code::TautologicalGuard)], "{report:#?}");
    let report = analyze_tree(sequence([condition("(>= (level) 3)"), condition("(<= (level) 3)")]));
    assert_eq!(codes(&report), [], "{report:#?}");
}

#[test]
fn failed_fallback_bounds_constrain_later_children() {
    // The second child runs only when (> q 5) failed: q ≤ 5 or undefined, so (> q 7) is dead.
    let report = analyze_tree(fallback([
        condition("(> (distance tcp nut) 5)"),
        sequence([condition("(> (distance tcp nut) 7)"), action("retreat", &[])]),
    ]));
    assert_eq!(codes(&report), [(Severity::Error, Code::UnsatisfiableGuard), (Severity::Warning, Code::NeverSucceeds)], "{report:#?}");
    assert!(report.diagnostics[0].explanation.iter().any(|e| e.source == ExplanationSource::GuardFailed));
}

#[test]
fn an_undefined_fluent_fails_every_comparison() {
    // After (< q 3) failed, (>= q 3) may still fail (q undefined): neither dead nor a tautology.
    let report = analyze_tree(fallback([condition("(< (fuel t1) 3)"), condition("(>= (fuel t1) 3)"), action("refuel", &["t1"])]));
    assert_eq!(codes(&report), [], "{report:#?}");
}

#[test]
fn different_quantities_are_independent() {
    let report = analyze_tree(sequence([condition("(> (fuel t1) 5)"), condition("(< (fuel t2) 3)"), condition("(< (+ (fuel t1) 1) 3)")]));
    assert_eq!(codes(&report), [], "{report:#?}");
}

const FUEL_DOMAIN: &str = "(define (domain trucks)
  (:requirements :typing :numeric-fluents)
  (:types truck)
  (:functions (fuel ?t - truck))
  (:action refuel :parameters (?t - truck) :precondition (< (fuel ?t) 3) :effect (increase (fuel ?t) 10))
  (:action drive :parameters (?t - truck) :precondition (> (fuel ?t) 1) :effect (decrease (fuel ?t) 1)))";

const FUEL_PROBLEM: &str = "(define (problem one) (:domain trucks) (:objects t1 - truck) (:init (= (fuel t1) 2)) (:goal (and)))";

#[test]
fn a_numeric_effect_in_between_forgets_the_bound() {
    let domain = parse_domain(FUEL_DOMAIN).unwrap();
    let problem = parse_problem(FUEL_PROBLEM).unwrap();
    let context = DomainContext::with_problem(std::sync::Arc::new(domain.clone()), &problem, &umbra_engine::Limits::default()).unwrap();
    let check = |spec: NodeSpec| {
        let document = TreeDocument::single("T", spec.build());
        analyze(&context.input(&document)).diagnostics.into_iter().map(|d| (d.severity, d.code, d.message)).collect::<Vec<_>>()
    };
    let refuelled = check(sequence([condition("(< (fuel t1) 3)"), action("refuel", &["t1"]), condition("(> (fuel t1) 5)")]));
    assert_eq!(refuelled, [], "refuel changes the fuel");
    let dead = check(sequence([condition("(< (fuel t1) 3)"), condition("(> (fuel ?t) 5)")]));
    // An unbound ?t is not t1: no unsatisfiable guard, only the unbound variable is reported.
    assert_eq!(dead.iter().map(|d| d.1).collect::<Vec<_>>(), [Code::UnboundVariable], "{dead:#?}");
    let dead = check(sequence([condition("(< (fuel t1) 3)"), condition("(forall (?t - truck) (> (fuel ?t) 5))")]));
    assert_eq!(dead.iter().map(|d| d.1).collect::<Vec<_>>(), [Code::UnsatisfiableGuard], "{dead:#?}");
}

/// Comparisons of two quantities against a few integer thresholds.
fn random_comparison() -> impl Strategy<Value = String> {
    let op = prop_oneof![Just("<"), Just("<="), Just(">"), Just(">="), Just("=")];
    (op, 0_usize..2, -2_i32..3, any::<bool>()).prop_map(|(op, quantity, threshold, constant_first)| {
        let quantity = ["(fuel t1)", "(distance a b)"][quantity];
        if constant_first { format!("({op} {threshold} {quantity})") } else { format!("({op} {quantity} {threshold})") }
    })
}

/// A random formula over comparisons (and, or, not).
fn random_formula() -> impl Strategy<Value = String> {
    random_comparison().prop_recursive(3, 12, 3, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 1..4).prop_map(|items| format!("(and {})", items.join(" "))),
            prop::collection::vec(inner.clone(), 1..4).prop_map(|items| format!("(or {})", items.join(" "))),
            inner.prop_map(|item| format!("(not {item})")),
        ]
    })
}

/// The values that decide every comparison with thresholds in −2..=2: each threshold, points
/// between and beyond them, and undefined (NaN).
const WITNESSES: [f64; 12] = [-3.0, -2.0, -1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0, 3.0, f64::NAN];

fn holds(formula: &umbra_engine::logic::Formula, fuel: f64, distance: f64) -> bool {
    use umbra_engine::logic::{Expression, FormulaKind};
    let value = |expression: &Expression| match expression {
        Expression::Number(value, _) => *value,
        Expression::Fluent { .. } => fuel,
        Expression::Distance(..) => distance,
        other => panic!("unexpected {other}"),
    };
    match &formula.kind {
        FormulaKind::And(items) => items.iter().all(|item| holds(item, fuel, distance)),
        FormulaKind::Or(items) => items.iter().any(|item| holds(item, fuel, distance)),
        FormulaKind::Not(inner) => !holds(inner, fuel, distance),
        FormulaKind::Compare(op, left, right) => Comparison::apply(*op, value(left), value(right)),
        other => panic!("unexpected {other:?}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    /// The analysis' verdicts on `Sequence(Cond φ, Cond ψ)` (ψ dead, ψ always true) agree with
    /// evaluating φ ∧ ψ and φ ∧ ¬ψ on every witness value of the two quantities.
    #[test]
    fn order_encoding_agrees_with_evaluation(first in random_formula(), second in random_formula()) {
        let both = parse_formula(&format!("(and {first} {second})")).unwrap();
        let satisfiable = WITNESSES.iter().any(|&fuel| WITNESSES.iter().any(|&distance| holds(&both, fuel, distance)));
        let first_satisfiable = WITNESSES.iter().any(|&fuel| WITNESSES.iter().any(|&distance| holds(&parse_formula(&first).unwrap(), fuel, distance)));
        let report = analyze_tree(sequence([condition(&first), condition(&second)]));
        let dead_second = report.diagnostics.iter().any(|d| d.code == Code::UnsatisfiableGuard && d.node.as_ref().unwrap().node.0 == 2);
        let dead_first = report.diagnostics.iter().any(|d| d.code == Code::UnsatisfiableGuard && d.node.as_ref().unwrap().node.0 == 1);
        prop_assert_eq!(dead_first, !first_satisfiable, "{}", first);
        if first_satisfiable {
            prop_assert_eq!(dead_second, !satisfiable, "{} then {}: {:#?}", first, second, report);
            let refuted = parse_formula(&format!("(and {first} (not {second}))")).unwrap();
            let can_fail = WITNESSES.iter().any(|&fuel| WITNESSES.iter().any(|&distance| holds(&refuted, fuel, distance)));
            let always_second = report.diagnostics.iter().any(|d| d.code == Code::TautologicalGuard && d.node.as_ref().unwrap().node.0 == 2);
            prop_assert_eq!(always_second, !can_fail, "{} then {}: {:#?}", first, second, report);
        }
    }
}

#[test]
fn grounding_shares_points_between_formulas() {
    let mut atoms = AtomTable::default();
    let universe = Universe::default();
    let bindings = BTreeMap::new();
    ground(&parse_formula("(> (fuel t1) 5)").unwrap(), &universe, &mut atoms, &bindings, usize::MAX).unwrap();
    ground(&parse_formula("(<= 5 (fuel t1))").unwrap(), &universe, &mut atoms, &bindings, usize::MAX).unwrap();
    ground(&parse_formula("(< (fuel t1) (fuel t2))").unwrap(), &universe, &mut atoms, &bindings, usize::MAX).unwrap();
    let described: Vec<String> = (0..atoms.len() as u32).map(|var| atoms.describe(var)).collect();
    assert_eq!(described, ["(fuel t1) is defined", "(> (fuel t1) 5)", "(>= (fuel t1) 5)", "(< (fuel t1) (fuel t2))"]);
}
