//! The abstract syntax of PDDL domains and problems.
//!
//! Goal descriptions, preconditions and numeric expressions reuse the FOL AST of
//! [`crate::logic`] ([`Formula`], [`Atom`], [`Term`], [`Expression`], [`TypedVariable`]).
//! Names are lower-cased. `PartialEq` is structural and ignores spans, so
//! `parse(print(ast)) == ast` is a meaningful test.

use std::fmt;

use crate::logic::{Atom, Comparison, Expression, Formula, Term, TypedVariable};
use crate::span::Span;

/// A `:requirements` flag this parser supports.
///
/// Requirements are recorded as written; the parser accepts every supported construct whether
/// or not its requirement is declared (as most planners do), and rejects unknown flags.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Requirement {
    /// `:strips`
    Strips,
    /// `:typing`
    Typing,
    /// `:negative-preconditions`
    NegativePreconditions,
    /// `:disjunctive-preconditions`
    DisjunctivePreconditions,
    /// `:equality`
    Equality,
    /// `:existential-preconditions`
    ExistentialPreconditions,
    /// `:universal-preconditions`
    UniversalPreconditions,
    /// `:quantified-preconditions`
    QuantifiedPreconditions,
    /// `:conditional-effects`
    ConditionalEffects,
    /// `:fluents`
    Fluents,
    /// `:numeric-fluents`
    NumericFluents,
    /// `:adl`
    Adl,
    /// `:durative-actions`
    DurativeActions,
    /// `:duration-inequalities`
    DurationInequalities,
    /// `:timed-initial-literals`
    TimedInitialLiterals,
    /// `:action-costs`
    ActionCosts,
}

impl Requirement {
    /// Every supported requirement.
    pub const ALL: [Requirement; 16] = [
        Self::Strips,
        Self::Typing,
        Self::NegativePreconditions,
        Self::DisjunctivePreconditions,
        Self::Equality,
        Self::ExistentialPreconditions,
        Self::UniversalPreconditions,
        Self::QuantifiedPreconditions,
        Self::ConditionalEffects,
        Self::Fluents,
        Self::NumericFluents,
        Self::Adl,
        Self::DurativeActions,
        Self::DurationInequalities,
        Self::TimedInitialLiterals,
        Self::ActionCosts,
    ];

    /// The flag as written in PDDL, with its colon.
    pub fn keyword(self) -> &'static str {
        match self {
            Self::Strips => ":strips",
            Self::Typing => ":typing",
            Self::NegativePreconditions => ":negative-preconditions",
            Self::DisjunctivePreconditions => ":disjunctive-preconditions",
            Self::Equality => ":equality",
            Self::ExistentialPreconditions => ":existential-preconditions",
            Self::UniversalPreconditions => ":universal-preconditions",
            Self::QuantifiedPreconditions => ":quantified-preconditions",
            Self::ConditionalEffects => ":conditional-effects",
            Self::Fluents => ":fluents",
            Self::NumericFluents => ":numeric-fluents",
            Self::Adl => ":adl",
            Self::DurativeActions => ":durative-actions",
            Self::DurationInequalities => ":duration-inequalities",
            Self::TimedInitialLiterals => ":timed-initial-literals",
            Self::ActionCosts => ":action-costs",
        }
    }

    /// The requirement of a (case-insensitive) flag, if supported.
    pub fn from_keyword(keyword: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|requirement| requirement.keyword().eq_ignore_ascii_case(keyword))
    }
}

impl fmt::Display for Requirement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.keyword())
    }
}

/// A name with its declared type(s): a type declaration `crate - surface`, a constant or an
/// object `left - gripper`. Several types mean `(either …)`; none means `object`.
#[derive(Clone, Debug)]
pub struct TypedName {
    /// The name (lower-cased).
    pub name: String,
    /// Its type(s) — for a type declaration, its parent type(s).
    pub types: Vec<String>,
    /// Where the name is.
    pub span: Span,
}

impl TypedName {
    /// A typed name without a source span.
    pub fn new(name: &str, types: &[&str]) -> Self {
        Self { name: name.to_lowercase(), types: types.iter().map(|t| t.to_lowercase()).collect(), span: Span::default() }
    }
}

/// A predicate declaration `(at ?x - locatable ?y - place)`.
#[derive(Clone, Debug)]
pub struct PredicateDecl {
    /// The predicate name.
    pub name: String,
    /// Its typed parameters.
    pub parameters: Vec<TypedVariable>,
    /// Where the declaration is.
    pub span: Span,
}

/// A function (numeric fluent) declaration `(fuel ?t - truck) - number`.
#[derive(Clone, Debug)]
pub struct FunctionDecl {
    /// The function name.
    pub name: String,
    /// Its typed parameters.
    pub parameters: Vec<TypedVariable>,
    /// The declared result type (`number`), when written.
    pub result: Option<String>,
    /// Where the declaration is.
    pub span: Span,
}

/// A PDDL domain.
#[derive(Clone, Debug)]
pub struct Domain {
    /// The domain name.
    pub name: String,
    /// The declared requirements, in written order.
    pub requirements: Vec<Requirement>,
    /// Type declarations: each type with its parent type(s) (empty: `object`).
    pub types: Vec<TypedName>,
    /// Typed constants.
    pub constants: Vec<TypedName>,
    /// Predicate declarations.
    pub predicates: Vec<PredicateDecl>,
    /// Function (numeric fluent) declarations.
    pub functions: Vec<FunctionDecl>,
    /// Instantaneous actions.
    pub actions: Vec<Action>,
    /// Durative actions.
    pub durative_actions: Vec<DurativeAction>,
    /// The whole `(define …)`.
    pub span: Span,
}

impl Domain {
    /// The instantaneous action named `name`.
    pub fn action(&self, name: &str) -> Option<&Action> {
        self.actions.iter().find(|action| action.name.eq_ignore_ascii_case(name))
    }

    /// The durative action named `name`.
    pub fn durative_action(&self, name: &str) -> Option<&DurativeAction> {
        self.durative_actions.iter().find(|action| action.name.eq_ignore_ascii_case(name))
    }

    /// The predicate declaration of `name`.
    pub fn predicate(&self, name: &str) -> Option<&PredicateDecl> {
        self.predicates.iter().find(|predicate| predicate.name.eq_ignore_ascii_case(name))
    }

    /// The function declaration of `name`.
    pub fn function(&self, name: &str) -> Option<&FunctionDecl> {
        self.functions.iter().find(|function| function.name.eq_ignore_ascii_case(name))
    }

    /// `true` if the domain declares `requirement`.
    pub fn requires(&self, requirement: Requirement) -> bool {
        self.requirements.contains(&requirement)
    }

    /// Number of actions of both kinds.
    pub fn action_count(&self) -> usize {
        self.actions.len() + self.durative_actions.len()
    }
}

/// An instantaneous action schema.
#[derive(Clone, Debug)]
pub struct Action {
    /// The action name.
    pub name: String,
    /// Its typed parameters.
    pub parameters: Vec<TypedVariable>,
    /// The precondition (`None` when absent or `()`).
    pub precondition: Option<Formula>,
    /// The effect (`None` when absent or `()`).
    pub effect: Option<Effect>,
    /// The whole `(:action …)`.
    pub span: Span,
}

/// When a condition or effect of a durative action applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TimeSpecifier {
    /// `at start`
    AtStart,
    /// `over all`
    OverAll,
    /// `at end`
    AtEnd,
}

impl TimeSpecifier {
    /// The specifier as written: `at start`, `over all`, `at end`.
    pub fn keyword(self) -> &'static str {
        match self {
            Self::AtStart => "at start",
            Self::OverAll => "over all",
            Self::AtEnd => "at end",
        }
    }
}

/// A constraint `(op ?duration value)` of a durative action; `op` is `=`, `<=` or `>=`.
#[derive(Clone, Debug, PartialEq)]
pub struct DurationConstraint {
    /// The comparison of `?duration` with the value.
    pub op: Comparison,
    /// The value `?duration` is compared with.
    pub value: Expression,
}

/// A durative action schema (PDDL 2.1 level 3).
#[derive(Clone, Debug)]
pub struct DurativeAction {
    /// The action name.
    pub name: String,
    /// Its typed parameters.
    pub parameters: Vec<TypedVariable>,
    /// The `?duration` constraints (a conjunction).
    pub duration: Vec<DurationConstraint>,
    /// Timed conditions. A quantifier around a timed condition is moved inside it.
    pub condition: Vec<(TimeSpecifier, Formula)>,
    /// Timed effects (`at start` / `at end`). A `forall` around a timed effect is moved inside it.
    pub effect: Vec<(TimeSpecifier, Effect)>,
    /// The whole `(:durative-action …)`.
    pub span: Span,
}

/// The assignment operator of a numeric effect.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NumericOp {
    /// `assign`
    Assign,
    /// `increase`
    Increase,
    /// `decrease`
    Decrease,
    /// `scale-up`
    ScaleUp,
    /// `scale-down`
    ScaleDown,
}

impl NumericOp {
    /// Every operator.
    pub const ALL: [NumericOp; 5] = [Self::Assign, Self::Increase, Self::Decrease, Self::ScaleUp, Self::ScaleDown];

    /// The keyword as written.
    pub fn keyword(self) -> &'static str {
        match self {
            Self::Assign => "assign",
            Self::Increase => "increase",
            Self::Decrease => "decrease",
            Self::ScaleUp => "scale-up",
            Self::ScaleDown => "scale-down",
        }
    }

    /// The operator of a (case-insensitive) keyword.
    pub fn from_keyword(keyword: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|op| op.keyword().eq_ignore_ascii_case(keyword))
    }

    /// The new value of a fluent whose value was `current`.
    pub fn apply(self, current: f64, value: f64) -> f64 {
        match self {
            Self::Assign => value,
            Self::Increase => current + value,
            Self::Decrease => current - value,
            Self::ScaleUp => current * value,
            Self::ScaleDown => current / value,
        }
    }
}

/// An effect.
#[derive(Clone, Debug)]
pub enum Effect {
    /// All of the effects; `(and)` does nothing.
    And(Vec<Effect>),
    /// Makes the atom true.
    Add(Atom),
    /// `(not atom)`: makes the atom false.
    Delete(Atom),
    /// The effect for every binding of the variables.
    Forall(Vec<TypedVariable>, Box<Effect>),
    /// The effect, if the condition holds in the state before the action.
    When(Formula, Box<Effect>),
    /// `(op (function args…) value)`.
    Numeric {
        /// The operator.
        op: NumericOp,
        /// The function (fluent) changed.
        function: String,
        /// Its arguments.
        args: Vec<Term>,
        /// The value (evaluated before the action).
        value: Expression,
        /// The whole `(op …)`.
        span: Span,
    },
}

impl Effect {
    /// Every effect atom with whether it is added, in order of appearance.
    pub fn atoms(&self) -> Vec<(&Atom, bool)> {
        let mut atoms = Vec::new();
        let mut stack = vec![self];
        while let Some(effect) = stack.pop() {
            match effect {
                Self::And(items) => stack.extend(items.iter().rev()),
                Self::Add(atom) => atoms.push((atom, true)),
                Self::Delete(atom) => atoms.push((atom, false)),
                Self::Forall(_, inner) | Self::When(_, inner) => stack.push(inner),
                Self::Numeric { .. } => {}
            }
        }
        atoms
    }

    /// The names of the functions this effect changes.
    pub fn changed_functions(&self) -> Vec<&str> {
        let mut functions = Vec::new();
        let mut stack = vec![self];
        while let Some(effect) = stack.pop() {
            match effect {
                Self::And(items) => stack.extend(items.iter().rev()),
                Self::Forall(_, inner) | Self::When(_, inner) => stack.push(inner),
                Self::Numeric { function, .. } => functions.push(function.as_str()),
                Self::Add(_) | Self::Delete(_) => {}
            }
        }
        functions
    }
}

/// A fact of a problem's initial state.
#[derive(Clone, Debug)]
pub enum InitElement {
    /// A true ground atom.
    Atom(Atom),
    /// `(= (function args…) value)`.
    Fluent {
        /// The function.
        function: String,
        /// Its (object) arguments.
        args: Vec<Term>,
        /// Its initial value.
        value: f64,
        /// The whole `(= …)`.
        span: Span,
    },
    /// A timed initial literal `(at time atom)` or `(at time (not atom))`.
    Timed {
        /// When it becomes true / false.
        time: f64,
        /// The atom.
        atom: Atom,
        /// `false` for `(not atom)`.
        positive: bool,
        /// The whole `(at …)`.
        span: Span,
    },
}

/// Whether a metric is minimised or maximised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Optimization {
    /// `minimize`
    Minimize,
    /// `maximize`
    Maximize,
}

impl Optimization {
    /// The keyword as written.
    pub fn keyword(self) -> &'static str {
        match self {
            Self::Minimize => "minimize",
            Self::Maximize => "maximize",
        }
    }
}

/// A PDDL problem.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The problem name.
    pub name: String,
    /// The name of its domain.
    pub domain: String,
    /// The problem's own requirements.
    pub requirements: Vec<Requirement>,
    /// Typed objects.
    pub objects: Vec<TypedName>,
    /// The initial state.
    pub init: Vec<InitElement>,
    /// The goal.
    pub goal: Option<Formula>,
    /// The metric; `(total-time)` is a fluent named `total-time` without arguments.
    pub metric: Option<(Optimization, Expression)>,
    /// The whole `(define …)`.
    pub span: Span,
}

// ---- structural equality (spans ignored) ------------------------------------------------------

impl PartialEq for TypedName {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name && self.types == other.types
    }
}

impl PartialEq for PredicateDecl {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name && self.parameters == other.parameters
    }
}

impl PartialEq for FunctionDecl {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name && self.parameters == other.parameters && self.result == other.result
    }
}

impl PartialEq for Domain {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
            && self.requirements == other.requirements
            && self.types == other.types
            && self.constants == other.constants
            && self.predicates == other.predicates
            && self.functions == other.functions
            && self.actions == other.actions
            && self.durative_actions == other.durative_actions
    }
}

impl PartialEq for Action {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
            && self.parameters == other.parameters
            && self.precondition == other.precondition
            && self.effect == other.effect
    }
}

impl PartialEq for DurativeAction {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
            && self.parameters == other.parameters
            && self.duration == other.duration
            && self.condition == other.condition
            && self.effect == other.effect
    }
}

impl PartialEq for Effect {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Self::And(a), Self::And(b)) => a == b,
            (Self::Add(a), Self::Add(b)) | (Self::Delete(a), Self::Delete(b)) => a == b,
            (Self::Forall(v1, e1), Self::Forall(v2, e2)) => v1 == v2 && e1 == e2,
            (Self::When(c1, e1), Self::When(c2, e2)) => c1 == c2 && e1 == e2,
            (
                Self::Numeric { op: o1, function: f1, args: a1, value: v1, .. },
                Self::Numeric { op: o2, function: f2, args: a2, value: v2, .. },
            ) => o1 == o2 && f1 == f2 && a1 == a2 && v1 == v2,
            _ => false,
        }
    }
}

impl PartialEq for InitElement {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Self::Atom(a), Self::Atom(b)) => a == b,
            // Values as parsed: exact equality is the structural comparison wanted here.
            #[allow(clippy::float_cmp)]
            (Self::Fluent { function: f1, args: a1, value: v1, .. }, Self::Fluent { function: f2, args: a2, value: v2, .. }) => {
                f1 == f2 && a1 == a2 && v1 == v2
            }
            #[allow(clippy::float_cmp)]
            (Self::Timed { time: t1, atom: a1, positive: p1, .. }, Self::Timed { time: t2, atom: a2, positive: p2, .. }) => {
                t1 == t2 && a1 == a2 && p1 == p2
            }
            _ => false,
        }
    }
}

impl PartialEq for Problem {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
            && self.domain == other.domain
            && self.requirements == other.requirements
            && self.objects == other.objects
            && self.init == other.init
            && self.goal == other.goal
            && self.metric == other.metric
    }
}
