//! Property tests: printing then parsing generated domains and problems gives them back, and no
//! input — arbitrary or a mutated real file — makes the parser, grounder or validator panic.

use proptest::prelude::*;
use umbra_engine::logic::{Atom, Comparison, Expression, Formula, FormulaKind, Term, TypedVariable};
use umbra_engine::pddl::{
    self, Action, Domain, DurationConstraint, DurativeAction, Effect, FunctionDecl, InitElement, NumericOp, Optimization, PredicateDecl,
    Problem, Requirement, TimeSpecifier, TypedName,
};
use umbra_engine::span::Span;

const PREDICATES: usize = 3;
const VARIABLES: [&str; 3] = ["?x0", "?x1", "?x2"];
const CONSTANTS: [&str; 2] = ["c0", "c1"];

fn term(name: &str) -> Term {
    Term::new(name)
}

fn variable(name: &str, ty: &str) -> TypedVariable {
    TypedVariable { name: name.to_owned(), types: vec![ty.to_owned()], span: Span::default() }
}

/// Predicate `p{i}` has arity `i` (all parameters `object`, so any argument fits).
fn predicate_decls() -> Vec<PredicateDecl> {
    (0..PREDICATES)
        .map(|i| PredicateDecl {
            name: format!("p{i}"),
            parameters: (0..i).map(|j| variable(&format!("?a{j}"), "object")).collect(),
            span: Span::default(),
        })
        .collect()
}

fn arg() -> BoxedStrategy<Term> {
    prop_oneof![3 => proptest::sample::select(&VARIABLES[..]).prop_map(term), 1 => proptest::sample::select(&CONSTANTS[..]).prop_map(term)]
        .boxed()
}

fn ground_arg() -> BoxedStrategy<Term> {
    proptest::sample::select(&["o0", "o1", "c0"][..]).prop_map(term).boxed()
}

fn atom_over(args: fn() -> BoxedStrategy<Term>) -> impl Strategy<Value = Atom> {
    (0..PREDICATES).prop_flat_map(move |i| {
        proptest::collection::vec(args(), i).prop_map(move |args| Atom { predicate: format!("p{i}"), args, span: Span::default() })
    })
}

fn atom() -> impl Strategy<Value = Atom> {
    atom_over(arg)
}

fn number() -> impl Strategy<Value = f64> {
    (-40i32..40).prop_map(|n| f64::from(n) / 4.0)
}

fn expression() -> impl Strategy<Value = Expression> {
    expression_over(arg)
}

fn expression_over(args: fn() -> BoxedStrategy<Term>) -> impl Strategy<Value = Expression> {
    let leaf = prop_oneof![
        number().prop_map(|n| Expression::Number(n, Span::default())),
        args().prop_map(|a| Expression::Fluent { function: "f".into(), args: vec![a], span: Span::default() }),
        Just(Expression::Fluent { function: "total-cost".into(), args: vec![], span: Span::default() }),
    ];
    leaf.prop_recursive(2, 6, 2, |inner| {
        prop_oneof![
            (
                proptest::sample::select(&[umbra_engine::logic::Arithmetic::Add, umbra_engine::logic::Arithmetic::Multiply][..]),
                inner.clone(),
                inner.clone()
            )
                .prop_map(|(op, a, b)| Expression::Binary(op, Box::new(a), Box::new(b), Span::default())),
            inner.prop_map(|e| Expression::Negate(Box::new(e), Span::default())),
        ]
    })
}

fn formula() -> impl Strategy<Value = Formula> {
    formula_over(arg)
}

fn formula_over(args: fn() -> BoxedStrategy<Term>) -> impl Strategy<Value = Formula> {
    let leaf = prop_oneof![
        4 => atom_over(args).prop_map(|a| Formula::new(FormulaKind::Atom(a))),
        1 => (args(), args()).prop_map(|(a, b)| Formula::new(FormulaKind::Equal(a, b))),
        1 => (proptest::sample::select(&[Comparison::Less, Comparison::GreaterOrEqual, Comparison::Equal][..]), expression_over(args), expression_over(args))
            .prop_map(|(op, a, b)| Formula::new(FormulaKind::Compare(op, a, b))),
    ];
    leaf.prop_recursive(3, 16, 3, |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..3).prop_map(|items| Formula::new(FormulaKind::And(items))),
            proptest::collection::vec(inner.clone(), 0..3).prop_map(|items| Formula::new(FormulaKind::Or(items))),
            inner.clone().prop_map(|f| Formula::new(FormulaKind::Not(Box::new(f)))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Formula::new(FormulaKind::Imply(Box::new(a), Box::new(b)))),
            (proptest::sample::select(&VARIABLES[..]), inner.clone())
                .prop_map(|(v, f)| Formula::new(FormulaKind::Forall(vec![variable(v, "t0")], Box::new(f)))),
            (proptest::sample::select(&VARIABLES[..]), inner)
                .prop_map(|(v, f)| Formula::new(FormulaKind::Exists(vec![variable(v, "t1")], Box::new(f)))),
        ]
    })
}

fn effect() -> impl Strategy<Value = Effect> {
    let leaf = prop_oneof![
        atom().prop_map(Effect::Add),
        atom().prop_map(Effect::Delete),
        (proptest::sample::select(&NumericOp::ALL[..]), arg(), expression()).prop_map(|(op, a, value)| Effect::Numeric {
            op,
            function: "f".into(),
            args: vec![a],
            value,
            span: Span::default()
        }),
    ];
    leaf.prop_recursive(3, 12, 3, |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..3).prop_map(Effect::And),
            (proptest::sample::select(&VARIABLES[..]), inner.clone())
                .prop_map(|(v, e)| Effect::Forall(vec![variable(v, "t0")], Box::new(e))),
            (formula(), inner).prop_map(|(c, e)| Effect::When(c, Box::new(e))),
        ]
    })
}

fn parameters() -> impl Strategy<Value = Vec<TypedVariable>> {
    proptest::collection::vec(proptest::sample::select(&["t0", "t1", "t2", "object"][..]), 3)
        .prop_map(|types| VARIABLES.iter().zip(types).map(|(v, t)| variable(v, t)).collect())
}

fn action(index: usize) -> impl Strategy<Value = Action> {
    (parameters(), proptest::option::of(formula()), proptest::option::of(effect())).prop_map(move |(parameters, precondition, effect)| {
        Action { name: format!("a{index}"), parameters, precondition, effect, span: Span::default() }
    })
}

fn durative_action() -> impl Strategy<Value = DurativeAction> {
    let time = proptest::sample::select(&[TimeSpecifier::AtStart, TimeSpecifier::OverAll, TimeSpecifier::AtEnd][..]);
    let effect_time = proptest::sample::select(&[TimeSpecifier::AtStart, TimeSpecifier::AtEnd][..]);
    let constraint =
        (proptest::sample::select(&[Comparison::Equal, Comparison::LessOrEqual, Comparison::GreaterOrEqual][..]), expression())
            .prop_map(|(op, value)| DurationConstraint { op, value });
    (
        parameters(),
        proptest::collection::vec(constraint, 0..3),
        proptest::collection::vec((time, formula()), 0..3),
        proptest::collection::vec((effect_time, effect()), 0..3),
    )
        .prop_map(|(parameters, duration, condition, effect)| DurativeAction {
            name: "d0".into(),
            parameters,
            duration,
            condition,
            effect,
            span: Span::default(),
        })
}

fn domain_strategy() -> impl Strategy<Value = Domain> {
    let type_parents = proptest::collection::vec(proptest::option::of(0usize..3), 3);
    (
        type_parents,
        action(0),
        action(1),
        proptest::option::of(durative_action()),
        proptest::collection::vec(proptest::sample::select(&Requirement::ALL[..]), 0..4),
    )
        .prop_map(|(parents, a0, a1, durative, mut requirements)| {
            requirements.dedup();
            let mut seen = Vec::new();
            requirements.retain(|r| {
                if seen.contains(r) {
                    false
                } else {
                    seen.push(*r);
                    true
                }
            });
            // Type i may have parent j < i (acyclic); t0 is always top-level.
            let types = parents
                .iter()
                .enumerate()
                .map(|(i, parent)| {
                    let parent = parent.filter(|&j| j < i).map(|j| format!("t{j}"));
                    TypedName { name: format!("t{i}"), types: vec![parent.unwrap_or_else(|| "object".into())], span: Span::default() }
                })
                .collect();
            Domain {
                name: "generated".into(),
                requirements,
                types,
                constants: CONSTANTS.iter().map(|c| TypedName::new(c, &["t2"])).collect(),
                predicates: predicate_decls(),
                functions: vec![
                    FunctionDecl {
                        name: "f".into(),
                        parameters: vec![variable("?a", "object")],
                        result: Some("number".into()),
                        span: Span::default(),
                    },
                    FunctionDecl { name: "total-cost".into(), parameters: vec![], result: None, span: Span::default() },
                ],
                actions: vec![a0, a1],
                durative_actions: durative.into_iter().collect(),
                span: Span::default(),
            }
        })
}

fn ground_atom() -> impl Strategy<Value = Atom> {
    atom_over(ground_arg)
}

fn problem_strategy() -> impl Strategy<Value = Problem> {
    let init = prop_oneof![
        3 => ground_atom().prop_map(InitElement::Atom),
        1 => (proptest::sample::select(&["o0", "o1"][..]), number())
            .prop_map(|(o, value)| InitElement::Fluent { function: "f".into(), args: vec![term(o)], value, span: Span::default() }),
        1 => (0u32..20, ground_atom(), any::<bool>())
            .prop_map(|(t, atom, positive)| InitElement::Timed { time: f64::from(t), atom, positive, span: Span::default() }),
    ];
    let goal = formula_over(ground_arg);
    (proptest::collection::vec(init, 0..6), proptest::option::of(goal), any::<bool>()).prop_map(|(init, goal, metric)| Problem {
        name: "generated-problem".into(),
        domain: "generated".into(),
        requirements: vec![],
        objects: vec![TypedName::new("o0", &["t0"]), TypedName::new("o1", &["t1"])],
        init,
        goal,
        metric: metric
            .then(|| (Optimization::Minimize, Expression::Fluent { function: "total-cost".into(), args: vec![], span: Span::default() })),
        span: Span::default(),
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn generated_domains_round_trip(domain in domain_strategy()) {
        let printed = domain.to_string();
        let parsed = pddl::parse_domain(&printed).map_err(|e| TestCaseError::fail(format!("{e}\n{printed}")))?;
        prop_assert_eq!(&parsed, &domain, "{}", printed);
        prop_assert_eq!(parsed.to_string(), printed);
    }

    #[test]
    fn generated_problems_round_trip_and_ground(domain in domain_strategy(), problem in problem_strategy()) {
        let printed = problem.to_string();
        let parsed = pddl::parse_problem(&printed).map_err(|e| TestCaseError::fail(format!("{e}\n{printed}")))?;
        prop_assert_eq!(&parsed, &problem, "{}", printed);
        // Whatever the generated actions do, grounding and validating must not panic.
        let limits = umbra_engine::Limits { max_ground_actions: 5_000, max_ground_candidates: 100_000, max_ground_formula_nodes: 20_000, ..umbra_engine::Limits::default() };
        if let Ok(task) = pddl::GroundTask::with_limits(&domain, &problem, &limits) {
            let plan: String = task.actions.iter().take(3).map(|a| a.to_string() + "\n").collect();
            let plan = pddl::parse_plan(&plan).unwrap();
            let _ = pddl::validate_plan_in(&domain, &task, &plan);
            let _ = task.initial_kb();
            for action in &task.actions {
                let _ = action.strips_model();
            }
        }
    }

    #[test]
    fn arbitrary_text_never_panics(text in "[()a-z?:;= \n0-9.-]{0,300}") {
        let _ = pddl::parse_domain(&text);
        let _ = pddl::parse_problem(&text);
        let _ = pddl::parse_plan(&text);
    }

    #[test]
    fn mutated_files_never_panic(
        which in 0usize..3,
        edits in proptest::collection::vec((any::<proptest::sample::Index>(), 0usize..8, proptest::sample::select(&["(", ")", "?x", " - ", "and ", "not", ":effect", "0.5", "", "\n"][..])), 1..6),
    ) {
        let (domain_text, problem_text, plan_text) = SAMPLES[which];
        let mutate = |text: &str| {
            let mut text = text.to_owned();
            for (index, delete, insert) in &edits {
                let mut at = index.index(text.len() + 1);
                while !text.is_char_boundary(at) { at -= 1; }
                let mut end = (at + delete).min(text.len());
                while !text.is_char_boundary(end) { end += 1; }
                text.replace_range(at..end, insert);
            }
            text
        };
        let domain = pddl::parse_domain(&mutate(domain_text));
        let problem = pddl::parse_problem(&mutate(problem_text));
        let plan = pddl::parse_plan(&mutate(plan_text));
        let limits = umbra_engine::Limits { max_ground_actions: 5_000, max_ground_candidates: 200_000, max_ground_formula_nodes: 20_000, ..umbra_engine::Limits::default() };
        let original_domain = pddl::parse_domain(domain_text).unwrap();
        let original_problem = pddl::parse_problem(problem_text).unwrap();
        let domain = domain.unwrap_or(original_domain);
        let problem = problem.unwrap_or(original_problem);
        if let (Ok(task), Ok(plan)) = (pddl::GroundTask::with_limits(&domain, &problem, &limits), plan) {
            let _ = pddl::validate_plan_in(&domain, &task, &plan);
        }
    }
}

const SAMPLES: [(&str, &str, &str); 3] = [
    (
        include_str!("../../../assets/domains/lamp.pddl"),
        include_str!("../../../assets/domains/lamp_problem.pddl"),
        "(pick p1 l1)\n(place p1 fixture)\n(pick p2 l2) ; comment\n",
    ),
    (
        include_str!("../../../assets/domains/screwing.pddl"),
        include_str!("../../../assets/domains/screwing_problem.pddl"),
        "0: (place-screws s1 s2 s3)\n1: (fasten s1) [2]\n2: (remove-lamp)\n",
    ),
    (
        "(define (domain n) (:requirements :adl :fluents :durative-actions) (:types r)
           (:predicates (p ?x - r) (q))
           (:functions (f ?x - r) - number)
           (:action a :parameters (?x - r) :precondition (and (p ?x) (>= (f ?x) 1) (forall (?y - r) (or (p ?y) (q))))
             :effect (and (decrease (f ?x) 1) (when (q) (not (p ?x))) (forall (?y - r) (p ?y))))
           (:durative-action d :parameters (?x - r) :duration (<= ?duration (f ?x))
             :condition (and (at start (q)) (over all (p ?x))) :effect (and (at start (not (q))) (at end (q)))))",
        "(define (problem m) (:domain n) (:objects r1 r2 - r) (:init (p r1) (q) (= (f r1) 3) (at 2 (not (q)))) (:goal (forall (?y - r) (p ?y))))",
        "0: (a r1)\n1: (d r1) [2]\n3: (a r1)\n",
    ),
];
