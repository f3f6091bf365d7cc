//! States of a ground task and the evaluation of ground formulas and effects in them.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

use thiserror::Error;

use super::ground::{GroundEffect, GroundTask};
use crate::logic::{Expression, Formula, FormulaKind, Term};
use crate::model::ModelAtom;

/// A fluent `(function args…)` as a key.
pub type FluentKey = (String, Vec<String>);

/// A numeric effect changed a fluent that has no value.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("the fluent {fluent} is undefined")]
pub struct UndefinedFluent {
    /// The fluent, as `(f a b)`.
    pub fluent: String,
}

/// A state: the true atoms (closed world) and the defined fluents.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct State {
    /// True atoms.
    pub atoms: BTreeSet<ModelAtom>,
    /// Fluent values.
    pub fluents: BTreeMap<FluentKey, f64>,
}

impl State {
    /// The initial state of a task.
    pub fn initial(task: &GroundTask) -> Self {
        Self { atoms: task.init_atoms.clone(), fluents: task.init_fluents.clone() }
    }

    /// `true` if the atom holds.
    pub fn contains(&self, atom: &ModelAtom) -> bool {
        self.atoms.contains(atom)
    }

    /// Evaluates a ground, quantifier-free formula (as grounding produces). A comparison with an
    /// undefined fluent is false; a leftover quantifier is false.
    pub fn holds(&self, formula: &Formula) -> bool {
        match &formula.kind {
            FormulaKind::And(items) => items.iter().all(|item| self.holds(item)),
            FormulaKind::Or(items) => items.iter().any(|item| self.holds(item)),
            FormulaKind::Not(inner) => !self.holds(inner),
            FormulaKind::Imply(a, b) => !self.holds(a) || self.holds(b),
            FormulaKind::Atom(atom) => self
                .atoms
                .contains(&ModelAtom { predicate: atom.predicate.clone(), args: atom.args.iter().map(|a| a.name.clone()).collect() }),
            FormulaKind::Equal(a, b) => a.name == b.name,
            FormulaKind::Compare(op, a, b) => match (self.value(a), self.value(b)) {
                (Some(x), Some(y)) => op.apply(x, y),
                _ => false,
            },
            FormulaKind::Forall(..) | FormulaKind::Exists(..) => false,
        }
    }

    /// The value of a ground numeric expression; `None` if a fluent is undefined.
    pub fn value(&self, expression: &Expression) -> Option<f64> {
        match expression {
            Expression::Number(value, _) => Some(*value),
            Expression::Fluent { function, args, .. } => self.fluent(function, args),
            Expression::Distance(a, b, _) => self.fluent("distance", &[a.clone(), b.clone()]),
            Expression::Binary(op, a, b, _) => Some(op.apply(self.value(a)?, self.value(b)?)),
            Expression::Negate(inner, _) => Some(-self.value(inner)?),
        }
    }

    fn fluent(&self, function: &str, args: &[Term]) -> Option<f64> {
        self.fluents.get(&(function.to_owned(), args.iter().map(|a| a.name.clone()).collect())).copied()
    }

    /// The conjuncts of `formula` that are false here (nested conjunctions flattened); for a
    /// formula that is not a conjunction, the formula itself if false.
    pub fn unsatisfied(&self, formula: &Formula) -> Vec<Formula> {
        let mut out = Vec::new();
        let mut stack = vec![formula];
        while let Some(current) = stack.pop() {
            match &current.kind {
                FormulaKind::And(items) => stack.extend(items.iter().rev()),
                _ if !self.holds(current) => out.push(current.clone()),
                _ => {}
            }
        }
        out
    }

    /// The successor state under `effects` (full ADL): conditions and values are evaluated in
    /// this state, then deletes are applied before adds (an atom both added and deleted ends up
    /// true), then numeric effects in order.
    pub fn apply(&self, effects: &[GroundEffect]) -> Result<State, UndefinedFluent> {
        let active: Vec<&GroundEffect> = effects.iter().filter(|e| e.condition.as_ref().is_none_or(|c| self.holds(c))).collect();
        let mut updates = Vec::new();
        for effect in &active {
            for numeric in &effect.numeric {
                let key: FluentKey = (numeric.function.clone(), numeric.args.clone());
                let value = self.value(&numeric.value).ok_or_else(|| UndefinedFluent { fluent: undefined_in(&numeric.value, self) })?;
                updates.push((key, numeric.op, value));
            }
        }
        let mut next = self.clone();
        for effect in &active {
            for atom in &effect.del {
                next.atoms.remove(atom);
            }
        }
        for effect in &active {
            next.atoms.extend(effect.add.iter().cloned());
        }
        for (key, op, value) in updates {
            let current = next.fluents.get(&key).copied();
            let new_value = match (op, current) {
                (super::NumericOp::Assign, _) => value,
                (_, Some(current)) => op.apply(current, value),
                (_, None) => return Err(UndefinedFluent { fluent: fluent_text(&key) }),
            };
            next.fluents.insert(key, new_value);
        }
        Ok(next)
    }
}

/// `(f a b)`.
pub(crate) fn fluent_text((function, args): &FluentKey) -> String {
    if args.is_empty() { format!("({function})") } else { format!("({function} {})", args.join(" ")) }
}

/// The first undefined fluent of an expression, as text.
fn undefined_in(expression: &Expression, state: &State) -> String {
    match expression {
        Expression::Fluent { function, args, .. } => fluent_text(&(function.clone(), args.iter().map(|a| a.name.clone()).collect())),
        Expression::Distance(a, b, _) => format!("(distance {a} {b})"),
        Expression::Binary(_, a, b, _) => {
            if state.value(a).is_none() {
                undefined_in(a, state)
            } else {
                undefined_in(b, state)
            }
        }
        Expression::Negate(inner, _) => undefined_in(inner, state),
        Expression::Number(..) => String::new(),
    }
}

impl fmt::Display for State {
    /// One fact per line, sorted: atoms, then `(= (f a) v)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for atom in &self.atoms {
            writeln!(f, "{atom}")?;
        }
        for (key, value) in &self.fluents {
            writeln!(f, "(= {} {value})", fluent_text(key))?;
        }
        Ok(())
    }
}
