//! FOL conditions (parsing, errors, closed-world evaluation, quantifiers, numbers, poses) and the
//! knowledge base (types, versions, files).

#![allow(clippy::unwrap_used)]

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use umbra_engine::kb::{KbError, KnowledgeBaseFile};
use umbra_engine::logic::{CompiledFormula, parse_formula};
use umbra_engine::{KnowledgeBase, SourceError};

fn lamp_kb() -> KnowledgeBase {
    let mut kb = KnowledgeBase::new();
    kb.add_type("part", None).unwrap();
    kb.add_type("location", None).unwrap();
    kb.add_type("screw", Some("part")).unwrap();
    for (object, ty) in [("p1", "part"), ("p2", "part"), ("s1", "screw"), ("l1", "location"), ("l2", "location")] {
        kb.add_object(object, Some(ty)).unwrap();
    }
    kb.assert_atom("at", &["p1", "l1"]);
    kb.assert_atom("at", &["p2", "l2"]);
    kb.assert_atom("at", &["s1", "l1"]);
    kb.assert_atom("free", &[]);
    kb
}

fn eval(kb: &mut KnowledgeBase, text: &str) -> bool {
    let formula = parse_formula(text).unwrap_or_else(|e| panic!("{text}: {e}"));
    let mut compiled = CompiledFormula::compile(&formula, text, kb).unwrap_or_else(|e| panic!("{text}: {e}"));
    compiled.evaluate(kb)
}

fn parse_error(text: &str) -> SourceError {
    parse_formula(text).err().unwrap_or_else(|| panic!("{text} should not parse"))
}

#[test]
fn atoms_are_closed_world_and_case_insensitive() {
    let mut kb = lamp_kb();
    assert!(eval(&mut kb, "(at p1 l1)"));
    assert!(eval(&mut kb, "(AT P1 L1)"));
    assert!(!eval(&mut kb, "(at p1 l2)"), "never asserted: false");
    assert!(!eval(&mut kb, "(holding p1)"), "unknown predicate: false");
    kb.retract_atom("at", &["p1", "l1"]);
    assert!(!eval(&mut kb, "(at p1 l1)"));
}

#[test]
fn connectives_follow_classical_logic() {
    let mut kb = lamp_kb();
    assert!(eval(&mut kb, "(and (free) (at p1 l1))"));
    assert!(!eval(&mut kb, "(and (free) (holding p1))"));
    assert!(eval(&mut kb, "(or (holding p1) (free))"));
    assert!(eval(&mut kb, "(not (holding p1))"));
    assert!(eval(&mut kb, "(imply (holding p1) (at p1 l2))"), "false antecedent");
    assert!(!eval(&mut kb, "(imply (free) (holding p1))"));
    assert!(eval(&mut kb, "(and)"), "empty conjunction is true");
    assert!(!eval(&mut kb, "(or)"), "empty disjunction is false");
    assert!(eval(&mut kb, "(= p1 p1)") && !eval(&mut kb, "(= p1 p2)"));
}

#[test]
fn quantifiers_range_over_the_kb_objects_of_the_type_and_its_subtypes() {
    let mut kb = lamp_kb();
    assert!(eval(&mut kb, "(exists (?p - part) (at ?p l2))"));
    assert!(eval(&mut kb, "(forall (?p - part) (exists (?l - location) (at ?p ?l)))"));
    assert!(!eval(&mut kb, "(forall (?p - part) (at ?p l1))"), "p2 is at l2");
    // s1 is a screw, a subtype of part: it is in the range of ?p - part.
    assert!(eval(&mut kb, "(exists (?p - part) (and (at ?p l1) (not (= ?p p1))))"));
    assert!(!eval(&mut kb, "(exists (?s - screw) (at ?s l2))"));
    // Several variables and `either`.
    assert!(eval(&mut kb, "(exists (?a ?b - part) (and (at ?a l1) (at ?b l2)))"));
    assert!(eval(&mut kb, "(forall (?x - (either screw location)) (not (at ?x l2)))"));
    // Untyped variables range over all objects; vacuous truth over an empty type.
    assert!(eval(&mut kb, "(exists (?x) (at ?x l2))"));
    kb.add_type("gripper", None).unwrap();
    assert!(eval(&mut kb, "(forall (?g - gripper) (holding ?g))"));
    assert!(!eval(&mut kb, "(exists (?g - gripper) (free))"));
    // Objects added after compilation are seen.
    let text = "(exists (?g - gripper) (open ?g))";
    let formula = parse_formula(text).unwrap();
    let mut compiled = CompiledFormula::compile(&formula, text, &mut kb).unwrap();
    assert!(!compiled.evaluate(&kb));
    kb.add_object("g1", Some("gripper")).unwrap();
    kb.assert_atom("open", &["g1"]);
    assert!(compiled.evaluate(&kb));
}

#[test]
fn numeric_comparisons_over_fluents_and_distance_between_poses() {
    let mut kb = lamp_kb();
    kb.set_fluent("minerals", &[], 150.0).unwrap();
    kb.set_fluent("battery", &["r1"], 0.25).unwrap();
    assert!(eval(&mut kb, "(>= (minerals) 150)"));
    assert!(!eval(&mut kb, "(> (minerals) 150)"));
    assert!(eval(&mut kb, "(= (minerals) 150)"));
    assert!(eval(&mut kb, "(< (* 2 (battery r1)) (- 1 0.4))"));
    assert!(eval(&mut kb, "(= (- (battery r1)) -0.25)"));
    assert!(!eval(&mut kb, "(> (gas) 0)"), "an undefined fluent makes comparisons false");
    assert!(!eval(&mut kb, "(<= (gas) 0)"));
    kb.set_pose("pose", &["hand"], Isometry3::from_parts(Translation3::new(0.3, 0.4, 0.0), UnitQuaternion::identity()));
    kb.set_pose("pose", &["tcp"], Isometry3::identity());
    assert!(eval(&mut kb, "(>= (distance hand tcp) 0.5)"));
    assert!(!eval(&mut kb, "(> (distance hand tcp) 0.5000001)"));
    assert!(!eval(&mut kb, "(< (distance hand nowhere) 100)"), "undefined pose");
    assert!(eval(&mut kb, "(forall (?p - part) (> (distance hand tcp) 0.1))"));
}

#[test]
fn parse_errors_give_line_column_expectation_and_offending_text() {
    let error = parse_error("(and (free)\n     (at ?p l1)");
    assert_eq!(error.to_string(), "1:1: expected `)` to close this `(`, found `(`");
    let error = parse_error("(and (free) (forall ?p (at ?p l1)))");
    assert_eq!(error.to_string(), "1:21: expected a parenthesised variable list like `(?x - type)`, found `?p`");
    let error = parse_error("(not (free) (busy))");
    assert_eq!(error.to_string(), "1:1: expected `(not φ)` with exactly one formula, found `(not (free) (busy))`");
    let error = parse_error("(and (free)\n  (< (battery r1) high))");
    assert_eq!(error.location.line, 2);
    assert_eq!(error.location.col, 19);
    assert!(error.expected.starts_with("a number"), "{error}");
    assert_eq!(error.found, "high");
    let error = parse_error("free");
    assert!(error.to_string().starts_with("1:1: expected a formula"), "{error}");
    let error = parse_error("(forall (?p - ) (free))");
    assert!(error.to_string().contains("a type name after `-`"), "{error}");
    let error = parse_error("(free)) extra");
    assert_eq!(error.to_string(), "1:7: expected end of input after one expression, found `)`");
    let error = parse_error("");
    assert_eq!(error.to_string(), "1:1: expected an expression, found end of input");
    let error = parse_error("(?x a)");
    assert!(error.to_string().contains("a predicate name (not a variable or number)"), "{error}");
}

#[test]
fn compile_errors_report_unbound_variables_and_unknown_types() {
    let mut kb = lamp_kb();
    let text = "(exists (?p - part) (at ?p ?l))";
    let error = CompiledFormula::compile(&parse_formula(text).unwrap(), text, &mut kb).err().unwrap();
    assert_eq!(error.to_string(), "1:28: expected a variable bound by `forall`/`exists` (`?l` is unbound), found `?l`");
    let text = "(forall (?c - cube) (free))";
    let error = CompiledFormula::compile(&parse_formula(text).unwrap(), text, &mut kb).err().unwrap();
    assert_eq!(error.to_string(), "1:10: expected a declared type (`cube` is unknown), found `?c`");
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let text = format!("{}(free){}", "(not ".repeat(100_000), ")".repeat(100_000));
    let error = parse_error(&text);
    assert!(error.to_string().contains("at most 512 nested parentheses"), "{error}");
}

#[test]
fn printing_a_parsed_formula_gives_canonical_text_that_parses_to_the_same() {
    for text in [
        "(and (free) (exists (?p ?q - part) (at ?p ?q)))",
        "(forall (?x - (either screw location)) (imply (at ?x l1) (not (= ?x p2))))",
        "(or (< (* 2 (battery r1)) 0.5) (>= (distance hand tcp) 0.3) (= (- (minerals)) 4))",
    ] {
        let printed = parse_formula(text).unwrap().to_string();
        assert_eq!(printed, text);
        assert_eq!(parse_formula(&printed).unwrap().to_string(), printed);
    }
    assert_eq!(parse_formula("(AND (Free)  (AT P1 l1))").unwrap().to_string(), "(and (free) (at p1 l1))");
}

#[test]
fn kb_versions_count_changes_per_entry() {
    let mut kb = lamp_kb();
    let before = kb.version();
    kb.assert_atom("at", &["p1", "l1"]);
    assert_eq!(kb.version(), before, "re-asserting a true atom is not a change");
    kb.assert_atom("holding", &["p1"]);
    kb.retract_atom("free", &[]);
    assert_eq!(kb.version(), before + 2);
    let changed: Vec<(String, bool)> = kb
        .atoms_changed_since(before)
        .into_iter()
        .map(|(key, value)| (key.iter().map(|&s| kb.name(s).to_owned()).collect::<Vec<_>>().join(" "), value))
        .collect();
    assert_eq!(changed.len(), 2);
    assert!(changed.contains(&("holding p1".to_owned(), true)));
    assert!(changed.contains(&("free".to_owned(), false)));
}

#[test]
fn kb_type_errors_are_reported() {
    let mut kb = lamp_kb();
    assert_eq!(kb.add_object("x", Some("cube")), Err(KbError::UnknownType("cube".to_owned())));
    assert!(matches!(kb.add_object("p1", Some("location")), Err(KbError::ObjectTypeConflict { .. })));
    assert!(matches!(kb.add_type("part", Some("screw")), Err(KbError::TypeCycle { .. })));
    assert!(matches!(kb.set_fluent("x", &[], f64::NAN), Err(KbError::NotFinite(_))));
    // An object first seen in an atom is an `object` and may be refined later.
    kb.assert_atom("at", &["p3", "l1"]);
    assert_eq!(kb.object_type("p3"), Some("object"));
    kb.add_object("p3", Some("part")).unwrap();
    assert_eq!(kb.object_type("p3"), Some("part"));
    assert!(eval(&mut kb, "(exists (?p - part) (and (at ?p l1) (= ?p p3)))"));
}

#[test]
fn kb_file_round_trips_and_reports_bad_facts() {
    let mut kb = lamp_kb();
    kb.set_fluent("battery", &["r1"], 0.5).unwrap();
    kb.set_pose(
        "pose",
        &["cup"],
        Isometry3::from_parts(Translation3::new(0.1, 0.2, 0.3), UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0)),
    );
    let json = serde_json::to_string_pretty(&kb).unwrap();
    let back: KnowledgeBase = serde_json::from_str(&json).unwrap();
    assert_eq!(back.to_file(), kb.to_file());
    assert!(back.holds("at", &["s1", "l1"]));
    assert_eq!(back.object_type("s1"), Some("screw"));
    assert_eq!(back.fluent("battery", &["r1"]), Some(0.5));
    assert!((back.pose("pose", &["cup"]).unwrap().translation.vector.z - 0.3).abs() < 1e-12);

    let file: KnowledgeBaseFile = serde_json::from_str(r#"{"facts": ["(free)", "(at p1 (l1))"]}"#).unwrap();
    let error = KnowledgeBase::from_file(&file).err().unwrap().to_string();
    assert_eq!(error, "facts[1]:1:8: expected an object name (facts are ground: no variables or nesting), found `(l1)`");
    let file: KnowledgeBaseFile = serde_json::from_str(r#"{"types": {"a": "b", "b": "a"}}"#).unwrap();
    assert!(matches!(KnowledgeBase::from_file(&file), Err(KbError::TypeCycle { .. })));
    let unknown: Result<KnowledgeBaseFile, _> = serde_json::from_str(r#"{"fact": []}"#);
    assert!(unknown.err().unwrap().to_string().contains("unknown field `fact`"));
}
