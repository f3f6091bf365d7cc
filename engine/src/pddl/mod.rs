//! PDDL domains and problems (thesis §5.3.2): parser, pretty-printer, grounding and
//! sequential plan validation in VAL's plan format.
//!
//! ```
//! use umbra_engine::pddl;
//! let domain = pddl::parse_domain(
//!     "(define (domain lamp) (:requirements :strips :typing) (:types part location)
//!        (:predicates (free) (holding ?o - part) (at ?o - part ?l - location))
//!        (:action pick :parameters (?o - part ?l - location)
//!          :precondition (and (free) (at ?o ?l))
//!          :effect (and (holding ?o) (not (at ?o ?l)) (not (free)))))",
//! ).unwrap();
//! assert_eq!(domain.actions[0].name, "pick");
//! // Printing gives PDDL that parses back to an equal AST.
//! assert_eq!(pddl::parse_domain(&domain.to_string()).unwrap(), domain);
//! ```
//!
//! Supported: `:strips`, `:typing` (hierarchies, `either`), constants, negative, disjunctive,
//! existential and universal preconditions, `:equality`, conditional effects (`when`, `forall`),
//! `:adl`, numeric fluents (`assign`, `increase`, `decrease`, `scale-up`, `scale-down`,
//! comparisons), `:durative-actions` with `?duration` constraints (including inequalities),
//! timed initial literals and `:action-costs`. Rejected with an "unsupported: …" error: PDDL+
//! (`:process`, `:event`, `:time`, continuous effects `#t`), derived predicates (`:derived`),
//! PDDL 3 constraints and preferences, object fluents, `?duration` outside `:duration` and
//! conditional effects of durative actions. Requirements are recorded, not enforced: a domain
//! may use `not` without declaring `:negative-preconditions`, as most planners allow.

pub mod ast;
mod check;
pub mod ground;
mod kb;
mod parse;
pub mod plan;
mod print;
mod state;
mod strips;
mod types;

pub use ast::{
    Action, Domain, DurationConstraint, DurativeAction, Effect, FunctionDecl, InitElement, NumericOp, Optimization, PredicateDecl, Problem,
    Requirement, TimeSpecifier, TypedName,
};
pub use check::{CheckError, TOTAL_TIME, check_domain, check_problem};
pub use ground::{GroundAction, GroundDurationConstraint, GroundEffect, GroundError, GroundNumericEffect, GroundTask, ground_action};
pub use kb::initial_kb;
pub use parse::{PDDL_PLUS_UNSUPPORTED, parse_domain, parse_domain_syntax, parse_problem};
pub use plan::{Plan, PlanReport, PlanStep, StepFailure, StepFailureReason, parse_plan, validate_plan, validate_plan_in};
pub use state::{FluentKey, State, UndefinedFluent};
pub use strips::{NotStrips, schema_model};
pub use types::{TypeHierarchy, TypedObject, TypedObjects};
