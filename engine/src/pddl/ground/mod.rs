//! Grounding: action schemas instantiated with a problem's objects.
//!
//! [`GroundTask::new`] grounds only the actions reachable in the delete relaxation from the
//! initial state — a fixpoint over positive preconditions, joined atom by atom against the
//! reachable facts, optimistic about negative, numeric and disjunctive parts — and prunes by
//! static predicates and fluents (those no action changes, decided exactly from the initial
//! state), so IPC instances such as Depots or Logistics ground in milliseconds. [`ground_action`] grounds one action with given arguments, as tree leaves bound
//! to PDDL actions need.
//!
//! **Durative actions** are compressed into one sequential step, which is what validating a VAL
//! plan `t: (a args) [d]` sequentially needs: precondition = `at start` ∧ `over all` (the
//! latter regressed through the start effects, i.e. required right after the start), then the
//! `at start` effects, then the `at end` conditions ([`GroundAction::end_condition`]) checked in
//! that intermediate state, then the `at end` effects ([`GroundAction::end_effects`]).

mod instantiate;
mod reach;

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

use thiserror::Error;

use super::ast::{Domain, InitElement, NumericOp, Problem};
use super::check::{CheckError, check_problem, union_text};
use super::types::TypedObjects;
use crate::limits::{Limit, LimitExceeded, Limits};
use crate::logic::{Comparison, Expression, Formula};
use crate::model::ModelAtom;
use instantiate::{Bindings, Instantiator, Schema};

pub(crate) use reach::TOTAL_COST;

/// Why grounding (or grounding one action) failed. The action-call variants are what tree
/// leaves bound to PDDL actions turn into diagnostics.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum GroundError {
    /// The problem does not fit its domain (undeclared object, predicate, type …), at a span of
    /// the problem text.
    #[error(transparent)]
    Invalid(#[from] CheckError),
    /// No action of this name.
    #[error("unknown action `{name}`")]
    UnknownAction {
        /// The name used.
        name: String,
    },
    /// The number of arguments differs from the number of parameters.
    #[error("action `{action}` takes {expected} argument(s), found {found}")]
    WrongArity {
        /// The action.
        action: String,
        /// Its number of parameters.
        expected: usize,
        /// The number of arguments given.
        found: usize,
    },
    /// An argument is not a declared object.
    #[error("argument `{parameter}` of `{action}`: `{object}` is not a declared object")]
    UnknownObject {
        /// The action.
        action: String,
        /// The parameter (`?x`).
        parameter: String,
        /// The name given.
        object: String,
    },
    /// An argument's type does not fit the parameter's type.
    #[error("argument `{parameter}` of `{action}` must be of type {}; `{object}` is of type `{object_type}`", union_text(expected_types))]
    WrongType {
        /// The action.
        action: String,
        /// The parameter (`?x`).
        parameter: String,
        /// The parameter's type(s) (a union).
        expected_types: Vec<String>,
        /// The object given.
        object: String,
        /// The object's declared type (`(either a b)` for several).
        object_type: String,
    },
    /// More ground actions than [`Limits::max_ground_actions`].
    #[error("grounding produced more than {limit} reachable actions (max_ground_actions); raise the limit or simplify the problem")]
    TooManyActions {
        /// The limit.
        limit: usize,
    },
    /// More candidate bindings of one schema than [`Limits::max_ground_candidates`].
    #[error(
        "grounding `{action}` examined more than {limit} candidate bindings (max_ground_candidates; parameters not \
         constrained by positive preconditions); raise the limit or type the parameters"
    )]
    TooManyCandidates {
        /// The schema.
        action: String,
        /// The limit.
        limit: u64,
    },
    /// Quantifier expansion made a ground action larger than [`Limits::max_ground_formula_nodes`].
    #[error("the ground precondition/effect of `{action}` exceeds {limit} nodes after quantifier expansion (max_ground_formula_nodes)")]
    FormulaTooLarge {
        /// The schema.
        action: String,
        /// The limit.
        limit: usize,
    },
    /// The problem has more objects than [`Limits::max_pddl_objects`].
    #[error(transparent)]
    Limit(#[from] LimitExceeded),
}

/// A ground numeric effect `(op (function args…) value)`; `value` is ground and evaluated in the
/// state before the effect.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundNumericEffect {
    /// The operator.
    pub op: NumericOp,
    /// The function changed.
    pub function: String,
    /// Its (object) arguments.
    pub args: Vec<String>,
    /// The value.
    pub value: Expression,
}

/// One conditional STRIPS effect: if `condition` (ground; `None` = always) holds before the
/// action, the atoms in `del` become false, then those in `add` true, and the numeric effects
/// apply.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GroundEffect {
    /// The condition (from `when`), or `None`.
    pub condition: Option<Formula>,
    /// Atoms made true.
    pub add: Vec<ModelAtom>,
    /// Atoms made false (adds win over deletes of the same atom).
    pub del: Vec<ModelAtom>,
    /// Numeric effects.
    pub numeric: Vec<GroundNumericEffect>,
}

impl GroundEffect {
    /// `true` if the effect changes nothing.
    pub fn is_empty(&self) -> bool {
        self.add.is_empty() && self.del.is_empty() && self.numeric.is_empty()
    }
}

/// A ground `?duration` constraint `(op ?duration value)`.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundDurationConstraint {
    /// `=`, `<=` or `>=`.
    pub op: Comparison,
    /// The value, ground.
    pub value: Expression,
    /// The value, when it depends only on numbers and static fluents of the initial state.
    pub constant: Option<f64>,
}

/// A ground action. See the module docs for how durative actions are compressed.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundAction {
    /// The schema name.
    pub name: String,
    /// The objects bound to its parameters.
    pub args: Vec<String>,
    /// Ground precondition: parameters substituted, quantifiers expanded over typed objects.
    pub precondition: Formula,
    /// Effects (for a durative action: the `at start` effects).
    pub effects: Vec<GroundEffect>,
    /// Durative actions: the `at end` conditions, checked after `effects`.
    pub end_condition: Option<Formula>,
    /// Durative actions: the `at end` effects, applied after `end_condition`.
    pub end_effects: Vec<GroundEffect>,
    /// Durative actions: the `?duration` constraints.
    pub duration: Option<Vec<GroundDurationConstraint>>,
    /// The cost: the constant increase of `(total-cost)` if the action has one, else the fixed
    /// duration of a durative action (`(= ?duration c)`), else `None` (unit cost).
    pub cost: Option<f64>,
}

impl GroundAction {
    /// The fixed duration (`(= ?duration c)` with constant `c`), if any.
    pub fn fixed_duration(&self) -> Option<f64> {
        self.duration.as_ref()?.iter().find(|c| c.op == Comparison::Equal).and_then(|c| c.constant)
    }

    /// `true` for a compressed durative action.
    pub fn is_durative(&self) -> bool {
        self.duration.is_some()
    }
}

impl fmt::Display for GroundAction {
    /// `(name arg…)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.name)?;
        for arg in &self.args {
            write!(f, " {arg}")?;
        }
        f.write_str(")")
    }
}

/// A grounded planning task.
#[derive(Clone, Debug)]
pub struct GroundTask {
    /// Domain constants and problem objects with their types and all ancestor types.
    pub objects: TypedObjects,
    /// The true atoms of the initial state.
    pub init_atoms: BTreeSet<ModelAtom>,
    /// The numeric fluents of the initial state, keyed by `(function, args)`.
    pub init_fluents: BTreeMap<(String, Vec<String>), f64>,
    /// Timed initial literals `(time, atom, positive)`, by time.
    pub timed_literals: Vec<(f64, ModelAtom, bool)>,
    /// The goal, ground (quantifiers expanded).
    pub goal: Option<Formula>,
    /// The reachable ground actions, by schema (domain order) then arguments (objects in
    /// declaration order).
    pub actions: Vec<GroundAction>,
    /// Predicates no action changes.
    pub static_predicates: BTreeSet<String>,
    /// Atoms reachable in the delete relaxation (a superset of every reachable state's atoms).
    pub relaxed_reachable: BTreeSet<ModelAtom>,
}

impl GroundTask {
    /// Grounds `problem` over `domain` with the default [`Limits`].
    pub fn new(domain: &Domain, problem: &Problem) -> Result<Self, GroundError> {
        Self::with_limits(domain, problem, &Limits::default())
    }

    /// Grounds within `limits` (objects, ground actions, candidate bindings, ground formula
    /// size). The problem is checked against the domain first.
    pub fn with_limits(domain: &Domain, problem: &Problem, limits: &Limits) -> Result<Self, GroundError> {
        let mut task = Self::initial(domain, problem, limits)?;
        let result = reach::reachable_actions(domain, &task, limits)?;
        task.actions = result.actions;
        task.static_predicates = result.static_predicates;
        task.relaxed_reachable = result.reachable;
        Ok(task)
    }

    /// The task without actions: objects, initial state and goal (problem checked).
    pub(crate) fn initial(domain: &Domain, problem: &Problem, limits: &Limits) -> Result<Self, GroundError> {
        check_problem(domain, problem)?;
        let declared = problem.objects.len() + domain.constants.len();
        limits.check(Limit::PddlObjects, || format!("problem `{}`", problem.name), declared as u64)?;
        let objects = TypedObjects::new(domain, Some(problem))?;
        let mut init_atoms = BTreeSet::new();
        let mut init_fluents = BTreeMap::new();
        let mut timed_literals = Vec::new();
        for element in &problem.init {
            match element {
                InitElement::Atom(atom) => {
                    init_atoms
                        .insert(ModelAtom { predicate: atom.predicate.clone(), args: atom.args.iter().map(|a| a.name.clone()).collect() });
                }
                InitElement::Fluent { function, args, value, .. } => {
                    init_fluents.insert((function.clone(), args.iter().map(|a| a.name.clone()).collect()), *value);
                }
                InitElement::Timed { time, atom, positive, .. } => {
                    let atom = ModelAtom { predicate: atom.predicate.clone(), args: atom.args.iter().map(|a| a.name.clone()).collect() };
                    timed_literals.push((*time, atom, *positive));
                }
            }
        }
        timed_literals.sort_by(|a, b| a.0.total_cmp(&b.0));
        let goal = match &problem.goal {
            Some(goal) => {
                let mut instantiator = Instantiator {
                    objects: &objects,
                    action: "the goal",
                    budget: limits.max_ground_formula_nodes,
                    limit: limits.max_ground_formula_nodes,
                };
                Some(instantiator.formula(goal, &mut Vec::new())?)
            }
            None => None,
        };
        Ok(Self {
            objects,
            init_atoms,
            init_fluents,
            timed_literals,
            goal,
            actions: Vec::new(),
            static_predicates: BTreeSet::new(),
            relaxed_reachable: BTreeSet::new(),
        })
    }

    /// The reachable ground action `(name args…)`, if grounding kept it.
    pub fn action(&self, name: &str, args: &[&str]) -> Option<&GroundAction> {
        self.actions.iter().find(|a| {
            a.name.eq_ignore_ascii_case(name)
                && a.args.len() == args.len()
                && a.args.iter().zip(args).all(|(x, y)| x.eq_ignore_ascii_case(y))
        })
    }
}

/// Grounds the action `name` of `domain` with `args` over `objects` (see [`TypedObjects::new`]
/// or [`TypedObjects::from_kb`]). An argument starting with `?` is kept as a variable (a tree
/// parameter) and not type-checked.
pub fn ground_action(domain: &Domain, objects: &TypedObjects, name: &str, args: &[&str]) -> Result<GroundAction, GroundError> {
    let schema = schema(domain, name).ok_or_else(|| GroundError::UnknownAction { name: name.to_lowercase() })?;
    let parameters = schema.parameters();
    if parameters.len() != args.len() {
        return Err(GroundError::WrongArity { action: schema.name().to_owned(), expected: parameters.len(), found: args.len() });
    }
    let mut bindings: Bindings = Vec::with_capacity(args.len());
    for (parameter, arg) in parameters.iter().zip(args) {
        let arg = arg.to_lowercase();
        if !arg.starts_with('?') {
            let Some(object) = objects.get(&arg) else {
                return Err(GroundError::UnknownObject {
                    action: schema.name().to_owned(),
                    parameter: parameter.name.clone(),
                    object: arg,
                });
            };
            if !object.conforms(&parameter.types) {
                return Err(GroundError::WrongType {
                    action: schema.name().to_owned(),
                    parameter: parameter.name.clone(),
                    expected_types: parameter.types.clone(),
                    object: arg,
                    object_type: object.declared_text(),
                });
            }
        }
        bindings.push((parameter.name.clone(), arg));
    }
    let limits = Limits::default();
    let mut instantiator =
        Instantiator { objects, action: schema.name(), budget: limits.max_ground_formula_nodes, limit: limits.max_ground_formula_nodes };
    let mut action = instantiator.action(schema, &bindings)?;
    reach::annotate(domain, &mut action, &BTreeMap::new());
    Ok(action)
}

/// The schema (instantaneous or durative) named `name`.
pub(crate) fn schema<'d>(domain: &'d Domain, name: &str) -> Option<Schema<'d>> {
    domain.action(name).map(Schema::Instant).or_else(|| domain.durative_action(name).map(Schema::Durative))
}
