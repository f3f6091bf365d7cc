//! Sequential plan validation (VAL-style) with full ADL semantics.

use std::fmt;

use super::{Plan, PlanStep};
use crate::limits::Limits;
use crate::logic::{Comparison, Formula};
use crate::pddl::ast::{Domain, Problem};
use crate::pddl::check::TOTAL_TIME;
use crate::pddl::ground::{GroundAction, GroundError, GroundTask, ground_action};
use crate::pddl::state::{State, UndefinedFluent};
use crate::span::Span;

/// How close a `[d]` must be to a `(= ?duration v)` (relative to `max(1, |v|)`).
const DURATION_TOLERANCE: f64 = 1e-6;

/// The outcome of validating a plan.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanReport {
    /// Number of steps in the plan.
    pub steps: usize,
    /// Number of steps applied before the first failure (all of them on success).
    pub executed: usize,
    /// The first step that could not be applied.
    pub failure: Option<StepFailure>,
    /// The state after the last applied step.
    pub final_state: State,
    /// `true` if no step failed and the goal holds in the final state (a problem without goal
    /// counts as satisfied).
    pub goal_satisfied: bool,
    /// The goal conjuncts false in the final state.
    pub unsatisfied_goals: Vec<Formula>,
    /// The problem's metric in the final state (`(total-time)`: the end of the last step for a
    /// timed plan, the number of steps otherwise), when defined.
    pub metric_value: Option<f64>,
}

impl PlanReport {
    /// `true` if every step applied and the goal holds.
    pub fn is_valid(&self) -> bool {
        self.failure.is_none() && self.goal_satisfied
    }
}

/// The first step of a plan that could not be applied.
#[derive(Clone, Debug, PartialEq)]
pub struct StepFailure {
    /// 1-based step number, in execution order.
    pub step: usize,
    /// 1-based line of the plan file.
    pub line: usize,
    /// The step as written: `(action args…)`.
    pub call: String,
    /// The step's span in the plan text.
    pub span: Span,
    /// Why it failed.
    pub reason: StepFailureReason,
}

/// Why a plan step failed.
#[derive(Clone, Debug, PartialEq)]
pub enum StepFailureReason {
    /// Unknown action, wrong arity, unknown object or wrong argument type.
    Action(GroundError),
    /// The precondition is false: its false conjuncts (or the whole formula).
    Precondition {
        /// The false conjuncts.
        unsatisfied: Vec<Formula>,
    },
    /// A durative action's `at end` condition is false after its start effects.
    EndCondition {
        /// The false conjuncts.
        unsatisfied: Vec<Formula>,
    },
    /// The duration is missing or violates a `?duration` constraint.
    Duration {
        /// The duration used (`[d]`, else the fixed duration), if any.
        duration: Option<f64>,
        /// The violated constraints, as `(op ?duration value)` with the value evaluated.
        violated: Vec<String>,
    },
    /// A numeric effect or duration read an undefined fluent.
    UndefinedFluent(UndefinedFluent),
}

impl fmt::Display for StepFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "step {} (line {}) {}: ", self.step, self.line, self.call)?;
        match &self.reason {
            StepFailureReason::Action(error) => write!(f, "{error}"),
            StepFailureReason::Precondition { unsatisfied } => write!(f, "precondition not satisfied: {}", join(unsatisfied)),
            StepFailureReason::EndCondition { unsatisfied } => write!(f, "`at end` condition not satisfied: {}", join(unsatisfied)),
            StepFailureReason::Duration { duration: None, .. } => f.write_str("no duration: write `[d]` after the step"),
            StepFailureReason::Duration { duration: Some(d), violated } => write!(f, "duration {d} violates {}", violated.join(", ")),
            StepFailureReason::UndefinedFluent(error) => write!(f, "{error}"),
        }
    }
}

fn join(formulas: &[Formula]) -> String {
    formulas.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ")
}

/// Validates `plan` for `problem` over `domain` (the problem is checked against the domain
/// first; that is the only error). See [`validate_plan_in`].
pub fn validate_plan(domain: &Domain, problem: &Problem, plan: &Plan) -> Result<PlanReport, GroundError> {
    let task = GroundTask::initial(domain, problem, &Limits::default())?;
    let mut report = validate_plan_in(domain, &task, plan);
    if let Some((_, metric)) = &problem.metric {
        let mut state = report.final_state.clone();
        state.fluents.insert((TOTAL_TIME.to_owned(), Vec::new()), total_time(plan, report.executed));
        report.metric_value = state.value(metric);
    }
    Ok(report)
}

/// Validates `plan` from `task`'s initial state with sequential semantics: each step's action
/// is grounded with [`ground_action`] (so actions pruned as unreachable are still reported
/// precisely), its precondition checked, and its effects applied (conditional effects evaluated
/// in the state before the step, deletes before adds, numeric effects). Durative actions are
/// compressed as described in [`crate::pddl::GroundAction`]; their `[d]` must satisfy the
/// `?duration` constraints. Timed initial literals apply before the first step at or after
/// their time (timed plans only). Stops at the first failing step.
pub fn validate_plan_in(domain: &Domain, task: &GroundTask, plan: &Plan) -> PlanReport {
    let mut state = State::initial(task);
    let mut literals = task.timed_literals.iter().peekable();
    let mut failure = None;
    let mut executed = 0;
    for (index, step) in plan.steps.iter().enumerate() {
        if let Some(time) = step.time {
            while let Some((_, atom, positive)) = literals.next_if(|(at, _, _)| *at <= time) {
                if *positive {
                    state.atoms.insert(atom.clone());
                } else {
                    state.atoms.remove(atom);
                }
            }
        }
        match apply_step(domain, task, &state, step) {
            Ok(next) => {
                state = next;
                executed += 1;
            }
            Err(reason) => {
                failure = Some(StepFailure { step: index + 1, line: step.line, call: step.call_text(), span: step.span, reason });
                break;
            }
        }
    }
    let unsatisfied_goals = task.goal.as_ref().map(|goal| state.unsatisfied(goal)).unwrap_or_default();
    PlanReport {
        steps: plan.steps.len(),
        executed,
        goal_satisfied: failure.is_none() && unsatisfied_goals.is_empty(),
        failure,
        final_state: state,
        unsatisfied_goals,
        metric_value: None,
    }
}

fn apply_step(domain: &Domain, task: &GroundTask, state: &State, step: &PlanStep) -> Result<State, StepFailureReason> {
    let args: Vec<&str> = step.args.iter().map(String::as_str).collect();
    let action = ground_action(domain, &task.objects, &step.action, &args).map_err(StepFailureReason::Action)?;
    let unsatisfied = state.unsatisfied(&action.precondition);
    if !unsatisfied.is_empty() {
        return Err(StepFailureReason::Precondition { unsatisfied });
    }
    check_duration(&action, state, step)?;
    let middle = state.apply(&action.effects).map_err(StepFailureReason::UndefinedFluent)?;
    if let Some(end_condition) = &action.end_condition {
        let unsatisfied = middle.unsatisfied(end_condition);
        if !unsatisfied.is_empty() {
            return Err(StepFailureReason::EndCondition { unsatisfied });
        }
    }
    if action.end_effects.is_empty() {
        return Ok(middle);
    }
    middle.apply(&action.end_effects).map_err(StepFailureReason::UndefinedFluent)
}

fn check_duration(action: &GroundAction, state: &State, step: &PlanStep) -> Result<(), StepFailureReason> {
    let Some(constraints) = &action.duration else { return Ok(()) };
    let mut values = Vec::with_capacity(constraints.len());
    for constraint in constraints {
        let value = state.value(&constraint.value).ok_or_else(|| {
            StepFailureReason::UndefinedFluent(UndefinedFluent { fluent: format!("in the duration {}", constraint.value) })
        })?;
        values.push((constraint.op, value));
    }
    let fixed = values.iter().find(|(op, _)| *op == Comparison::Equal).map(|(_, v)| *v);
    let Some(duration) = step.duration.or(fixed) else {
        if constraints.is_empty() {
            return Ok(());
        }
        return Err(StepFailureReason::Duration { duration: None, violated: Vec::new() });
    };
    let violated: Vec<String> = values
        .iter()
        .filter(|(op, value)| {
            let tolerance = DURATION_TOLERANCE * value.abs().max(1.0);
            match op {
                Comparison::Equal => (duration - value).abs() > tolerance,
                Comparison::LessOrEqual | Comparison::Less => duration > value + tolerance,
                Comparison::GreaterOrEqual | Comparison::Greater => duration < value - tolerance,
            }
        })
        .map(|(op, value)| format!("({} ?duration {value})", op.symbol()))
        .collect();
    if violated.is_empty() { Ok(()) } else { Err(StepFailureReason::Duration { duration: Some(duration), violated }) }
}

/// The end of the last executed step (timed plans) or the number of executed steps.
fn total_time(plan: &Plan, executed: usize) -> f64 {
    let steps = &plan.steps[..executed.min(plan.steps.len())];
    if steps.iter().any(|s| s.time.is_some()) {
        steps.iter().map(|s| s.time.unwrap_or(0.0) + s.duration.unwrap_or(0.0)).fold(0.0, f64::max)
    } else {
        executed as f64
    }
}
