//! Error messages with positions for malformed PDDL.

use umbra_engine::pddl;

/// The error of parsing `text` as a domain: `(line, col, message)`.
fn domain_error(text: &str) -> (usize, usize, String) {
    let error = pddl::parse_domain(text).expect_err("the domain should be rejected");
    (error.location.line, error.location.col, error.to_string())
}

const HEADER: &str = "(define (domain d) (:requirements :strips :typing)\n";

#[test]
fn missing_paren_points_at_the_unclosed_one() {
    let (line, col, message) = domain_error("(define (domain d)\n  (:predicates (p ?x))\n  (:action a :parameters (?x) :effect (p ?x)");
    assert_eq!((line, col), (3, 3), "{message}");
    assert!(message.contains("`)` to close this `(`"), "{message}");
    // A section left open swallows the next one: the error names the missing `)`.
    let (line, col, message) = domain_error("(define (domain d)\n  (:predicates (p ?x)\n  (:action a :parameters (?x) :effect (p ?x))))");
    assert_eq!((line, col), (3, 4), "{message}");
    assert!(message.contains("a `)` closing the section before `:action`"), "{message}");
}

#[test]
fn unknown_section_keyword() {
    let (line, col, message) = domain_error("(define (domain d)\n  (:predicates (p))\n  (:actoin a :effect (p)))");
    assert_eq!((line, col), (3, 4), "{message}");
    assert!(message.contains("a domain section"), "{message}");
    assert!(message.contains("found `:actoin`"), "{message}");
}

#[test]
fn unknown_action_keyword() {
    let (line, col, message) = domain_error("(define (domain d) (:predicates (p))\n (:action a :pre (p)))");
    assert_eq!((line, col), (2, 13), "{message}");
    assert!(message.contains("one of `:parameters`, `:precondition`, `:effect`"), "{message}");
}

#[test]
fn unknown_requirement_is_an_error() {
    let (line, col, message) = domain_error("(define (domain d)\n (:requirements :strips :teleportation))");
    assert_eq!((line, col), (2, 25), "{message}");
    assert!(message.contains("a requirement: one of :strips"), "{message}");
}

#[test]
fn derived_predicates_are_unsupported() {
    let (_, _, message) = domain_error("(define (domain d) (:requirements :derived-predicates))");
    assert!(message.contains("unsupported: derived predicates"), "{message}");
    let (line, _, message) = domain_error("(define (domain d) (:predicates (p) (q))\n (:derived (p) (q)))");
    assert_eq!(line, 2, "{message}");
    assert!(message.contains("unsupported: derived predicates (`:derived`)"), "{message}");
}

#[test]
fn bad_type_lists() {
    let (line, col, message) = domain_error(&format!("{HEADER}(:types a b -))"));
    assert_eq!((line, col), (2, 13), "{message}");
    assert!(message.contains("a type name after `-`"), "{message}");
    let (_, _, message) = domain_error(&format!("{HEADER}(:types - a))"));
    assert!(message.contains("a type name before `- type`"), "{message}");
    let (_, _, message) = domain_error(&format!("{HEADER}(:types a - (either)))"));
    assert!(message.contains("a type name or `(either type…)`"), "{message}");
    let (_, _, message) = domain_error(&format!("{HEADER}(:types a - b))"));
    assert!(message.contains("`b` is not declared"), "{message}");
    let (_, _, message) = domain_error(&format!("{HEADER}(:types a - b b - a))"));
    assert!(message.contains("an acyclic type hierarchy"), "{message}");
}

#[test]
fn undeclared_type_predicate_constant_and_variable_in_actions() {
    let base = format!("{HEADER}(:types block)\n(:predicates (on ?x ?y - block) (clear ?x - block))\n");
    let (line, col, message) = domain_error(&format!("{base}(:action a :parameters (?x - brick) :effect (clear ?x)))"));
    assert_eq!((line, col), (4, 25), "{message}");
    assert!(message.contains("a declared type (`brick` is not declared in `:types`)"), "{message}");
    let (line, col, message) =
        domain_error(&format!("{base}(:action a :parameters (?x - block) :precondition (clr ?x) :effect (clear ?x)))"));
    assert_eq!((line, col), (4, 51), "{message}");
    assert!(message.contains("a declared predicate (`clr` is not in `:predicates`)"), "{message}");
    let (_, _, message) = domain_error(&format!("{base}(:action a :parameters (?x - block) :effect (on ?x)))"));
    assert!(message.contains("2 argument(s) for `on` (found 1)"), "{message}");
    let (_, _, message) = domain_error(&format!("{base}(:action a :parameters (?x - block) :effect (on ?x ?z)))"));
    assert!(message.contains("`?z` is unbound"), "{message}");
    let (_, _, message) = domain_error(&format!("{base}(:action a :parameters (?x - block) :effect (on ?x table)))"));
    assert!(message.contains("`table` is not declared"), "{message}");
    let (_, _, message) = domain_error(&format!("{base}(:action a :parameters (?x) :effect (clear ?x)))"));
    assert!(message.contains("an argument of type `block` for `?x` of `clear` (`?x` is `object`)"), "{message}");
    let (_, _, message) = domain_error(&format!("{base}(:action a :parameters (?x ?x - block) :effect (clear ?x)))"));
    assert!(message.contains("distinct parameter names"), "{message}");
    let (_, _, message) = domain_error(&format!("{base}(:action a :effect (increase (fuel) 1)))"));
    assert!(message.contains("a declared function (`fuel` is not in `:functions`)"), "{message}");
}

#[test]
fn durative_specific_errors() {
    let base = "(define (domain d) (:requirements :durative-actions) (:predicates (p) (q)) (:functions (f) - number)\n";
    let (_, _, message) =
        domain_error(&format!("{base}(:durative-action a :duration (< ?duration 3) :condition (at start (p)) :effect (at end (q))))"));
    assert!(message.contains("a duration constraint"), "{message}");
    let (_, _, message) =
        domain_error(&format!("{base}(:durative-action a :duration (= ?duration 3) :condition (at begin (p)) :effect (at end (q))))"));
    assert!(message.contains("a timed condition `(at start φ)`"), "{message}");
    let (_, _, message) =
        domain_error(&format!("{base}(:durative-action a :duration (= ?duration 3) :effect (at end (increase (f) ?duration))))"));
    assert!(message.contains("unsupported: `?duration` outside `:duration`"), "{message}");
    let (_, _, message) = domain_error(&format!("{base}(:durative-action a :duration (= ?duration 3) :effect (increase (f) (* #t 2))))"));
    assert!(message.contains("unsupported: PDDL+ processes/events (continuous effects)"), "{message}");
    let (_, _, message) = domain_error(&format!("{base}(:durative-action a :duration (= ?duration 3) :effect (over all (q))))"));
    assert!(message.contains("effects cannot be `over all`"), "{message}");
}

#[test]
fn problem_errors_are_positioned_in_the_problem() {
    let domain = pddl::parse_domain(&crate::asset("lamp.pddl")).unwrap();
    let check = |text: &str| {
        let problem = pddl::parse_problem(text).unwrap_or_else(|e| panic!("{e}"));
        let error = pddl::check_problem(&domain, &problem).unwrap_err().at(text);
        (error.location.line, error.location.col, error.to_string())
    };
    let (line, col, message) = check("(define (problem p) (:domain lamp)\n (:objects p1 - part l1 - location)\n (:init (at p1 l2)))");
    assert_eq!((line, col), (3, 16), "{message}");
    assert!(message.contains("`l2` is not declared"), "{message}");
    let (_, _, message) = check("(define (problem p) (:domain lamp) (:objects p1 - part) (:init (holding p1)) (:goal (hold p1)))");
    assert!(message.contains("`hold` is not in `:predicates`"), "{message}");
    let (_, _, message) = check("(define (problem p) (:domain lamp) (:objects p1 - part l1 - location) (:init (at l1 p1)))");
    assert!(message.contains("an argument of type `part` for `?o` of `at` (`l1` is `location`)"), "{message}");
    let (_, _, message) = check("(define (problem p) (:domain lamb) (:init))");
    assert!(message.contains("a problem for domain `lamp` (this one is for `lamb`)"), "{message}");
    let (_, _, message) = check("(define (problem p) (:domain lamp) (:objects x - widget))");
    assert!(message.contains("`widget` is not declared"), "{message}");
}

#[test]
fn problem_syntax_errors() {
    let error = |text: &str| pddl::parse_problem(text).unwrap_err().to_string();
    assert!(error("(define (problem p) (:objects a))").contains("a `(:domain name)` section"));
    assert!(error("(define (problem p) (:domain d) (:init (at ?x l1)))").contains("initial facts are ground"));
    assert!(error("(define (problem p) (:domain d) (:init (= (f a) high)))").contains("a finite number"));
    assert!(error("(define (problem p) (:domain d) (:metric fastest (total-time)))").contains("`minimize` or `maximize`"));
    assert!(error("(define (problem p) (:domain d) (:situation s))").contains("a problem section"));
    assert!(error("(define (domain p))").contains("`(problem name)`"));
}

#[test]
fn keywords_are_case_insensitive_and_names_lower_cased() {
    let text = "(DEFINE (DOMAIN Lamp) (:REQUIREMENTS :STRIPS :Typing) (:TYPES Part)\n\
                (:PREDICATES (Holding ?O - PART) (FREE))\n\
                (:ACTION Grab :PARAMETERS (?O - Part) :PRECONDITION (AND (FREE) (NOT (Holding ?O))) :EFFECT (AND (HOLDING ?o) (NOT (Free)))))";
    let domain = pddl::parse_domain(text).unwrap();
    assert_eq!(domain.name, "lamp");
    assert_eq!(domain.types[0].name, "part");
    assert_eq!(domain.actions[0].name, "grab");
    assert_eq!(domain.actions[0].parameters[0].name, "?o");
    assert_eq!(domain.predicates[0].name, "holding");
}

#[test]
fn plan_syntax_errors_have_positions() {
    let error = |text: &str| {
        let error = pddl::parse_plan(text).unwrap_err();
        (error.location.line, error.location.col, error.to_string())
    };
    let (line, col, message) = error("(a x)\nabc: (b y)\n");
    assert_eq!((line, col), (2, 1), "{message}");
    assert!(message.contains("a timestamp like `0.001:`"), "{message}");
    let (line, col, message) = error("0: (a x)\n1: (b y\n");
    assert_eq!((line, col), (2, 4), "{message}");
    assert!(message.contains("`)` to close this `(`"), "{message}");
    let (_, _, message) = error("(a x) [ten]\n");
    assert!(message.contains("an optional duration like `[10]`"), "{message}");
    let (_, _, message) = error("0: (a x)\n(b y)\n");
    assert!(message.contains("timestamps on every step or on none"), "{message}");
    let (_, _, message) = error("(a ?x)\n");
    assert!(message.contains("plan steps are ground"), "{message}");
    let (line, _, message) = error("; header\n\n(a (b))\n");
    assert_eq!(line, 3, "{message}");
}
