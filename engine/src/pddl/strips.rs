//! STRIPS views of PDDL actions: the [`ActionModel`]s (pre / add / del) that model inference
//! and conflict analysis (thesis §6.2.3) work with.

use std::collections::BTreeSet;

use thiserror::Error;

use super::ast::{Domain, DurativeAction, Effect, TimeSpecifier};
use super::ground::{GroundAction, GroundEffect};
use crate::logic::{Atom, Formula, FormulaKind};
use crate::model::{ActionModel, Literal, ModelAtom};

/// An action that has no STRIPS model: its precondition is not a conjunction of literals, or its
/// effects are conditional, quantified or numeric (increases of `total-cost` are allowed: they
/// are its cost).
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("`{action}` has no STRIPS model: {reason}")]
pub struct NotStrips {
    /// The action (schema name, or `(name args…)` when ground).
    pub action: String,
    /// What is not STRIPS.
    pub reason: String,
}

impl GroundAction {
    /// The ground STRIPS model. A durative action's model is the sequential composition of its
    /// start and end parts: pre = start pre ∪ (end pre not established by the start effects),
    /// add = (add₁ \ del₂) ∪ add₂, del = (del₁ \ add₂) ∪ del₂ (the corrected composition of
    /// thesis Alg 3).
    pub fn strips_model(&self) -> Result<ActionModel, NotStrips> {
        let name = self.to_string();
        let mut pre = BTreeSet::new();
        literals(&self.precondition, &name, &mut pre)?;
        let (add1, del1) = unconditional(&self.effects, &name)?;
        let (add2, del2) = unconditional(&self.end_effects, &name)?;
        if let Some(end_condition) = &self.end_condition {
            let mut end = BTreeSet::new();
            literals(end_condition, &name, &mut end)?;
            add_end_preconditions(end, &add1, &del1, &name, &mut pre)?;
        }
        Ok(compose(pre, add1, del1, add2, del2))
    }
}

/// The lifted STRIPS model of the action schema `name` (arguments are its `?parameters`).
/// Durative actions compose as in [`GroundAction::strips_model`]; their `over all` conditions
/// are preconditions.
pub fn schema_model(domain: &Domain, name: &str) -> Result<ActionModel, NotStrips> {
    if let Some(action) = domain.action(name) {
        let mut pre = BTreeSet::new();
        if let Some(precondition) = &action.precondition {
            literals(precondition, &action.name, &mut pre)?;
        }
        let (mut add, mut del) = (BTreeSet::new(), BTreeSet::new());
        if let Some(effect) = &action.effect {
            lifted_effect(effect, &action.name, &mut add, &mut del)?;
        }
        return Ok(compose(pre, add, del, BTreeSet::new(), BTreeSet::new()));
    }
    match domain.durative_action(name) {
        Some(action) => durative_model(action),
        None => Err(NotStrips { action: name.to_lowercase(), reason: "no such action in the domain".to_owned() }),
    }
}

fn durative_model(action: &DurativeAction) -> Result<ActionModel, NotStrips> {
    let name = &action.name;
    let (mut pre, mut end) = (BTreeSet::new(), BTreeSet::new());
    for (time, condition) in &action.condition {
        literals(condition, name, if *time == TimeSpecifier::AtEnd { &mut end } else { &mut pre })?;
    }
    let (mut add1, mut del1, mut add2, mut del2) = (BTreeSet::new(), BTreeSet::new(), BTreeSet::new(), BTreeSet::new());
    for (time, effect) in &action.effect {
        if *time == TimeSpecifier::AtStart {
            lifted_effect(effect, name, &mut add1, &mut del1)?;
        } else {
            lifted_effect(effect, name, &mut add2, &mut del2)?;
        }
    }
    del1.retain(|atom| !add1.contains(atom));
    add_end_preconditions(end, &add1, &del1, name, &mut pre)?;
    Ok(compose(pre, add1, del1, add2, del2))
}

/// Adds the end conditions the start effects do not establish; a contradicted one is an error.
fn add_end_preconditions(
    end: BTreeSet<Literal>,
    add1: &BTreeSet<ModelAtom>,
    del1: &BTreeSet<ModelAtom>,
    name: &str,
    pre: &mut BTreeSet<Literal>,
) -> Result<(), NotStrips> {
    for literal in end {
        let (made, broken) = if literal.positive { (add1, del1) } else { (del1, add1) };
        if broken.contains(&literal.atom) {
            return Err(NotStrips { action: name.to_owned(), reason: format!("its start effects falsify its end condition {literal}") });
        }
        if !made.contains(&literal.atom) {
            pre.insert(literal);
        }
    }
    Ok(())
}

/// pre, (add₁ \ del₂) ∪ add₂, (del₁ \ add₂) ∪ del₂ — deletes of a phase lose to its adds.
fn compose(
    pre: BTreeSet<Literal>,
    add1: BTreeSet<ModelAtom>,
    mut del1: BTreeSet<ModelAtom>,
    add2: BTreeSet<ModelAtom>,
    mut del2: BTreeSet<ModelAtom>,
) -> ActionModel {
    del1.retain(|atom| !add1.contains(atom));
    del2.retain(|atom| !add2.contains(atom));
    let mut del: BTreeSet<ModelAtom> = del1.into_iter().filter(|atom| !add2.contains(atom)).collect();
    let mut add: BTreeSet<ModelAtom> = add1.into_iter().filter(|atom| !del2.contains(atom)).collect();
    add.extend(add2);
    del.extend(del2);
    ActionModel { pre, add, del }
}

fn model_atom(atom: &Atom) -> ModelAtom {
    ModelAtom { predicate: atom.predicate.clone(), args: atom.args.iter().map(|a| a.name.clone()).collect() }
}

/// The literals of a conjunction of literals. Ground equalities between equal names are true and
/// dropped.
fn literals(formula: &Formula, name: &str, out: &mut BTreeSet<Literal>) -> Result<(), NotStrips> {
    let not_strips = |what: &Formula| NotStrips { action: name.to_owned(), reason: format!("its precondition has {what}, not a literal") };
    match &formula.kind {
        FormulaKind::And(items) => items.iter().try_for_each(|item| literals(item, name, out)),
        FormulaKind::Atom(atom) => {
            out.insert(Literal::pos(model_atom(atom)));
            Ok(())
        }
        FormulaKind::Not(inner) => match &inner.kind {
            FormulaKind::Atom(atom) => {
                out.insert(Literal::neg(model_atom(atom)));
                Ok(())
            }
            _ => Err(not_strips(formula)),
        },
        FormulaKind::Equal(a, b) if a.name == b.name && !a.is_variable() => Ok(()),
        _ => Err(not_strips(formula)),
    }
}

fn unconditional(effects: &[GroundEffect], name: &str) -> Result<(BTreeSet<ModelAtom>, BTreeSet<ModelAtom>), NotStrips> {
    let (mut add, mut del) = (BTreeSet::new(), BTreeSet::new());
    for effect in effects {
        if let Some(condition) = &effect.condition {
            return Err(NotStrips { action: name.to_owned(), reason: format!("its effect is conditional on {condition}") });
        }
        if let Some(numeric) = effect.numeric.iter().find(|n| n.function != super::ground::TOTAL_COST) {
            return Err(NotStrips { action: name.to_owned(), reason: format!("it changes the fluent `{}`", numeric.function) });
        }
        add.extend(effect.add.iter().cloned());
        del.extend(effect.del.iter().cloned());
    }
    Ok((add, del))
}

fn lifted_effect(effect: &Effect, name: &str, add: &mut BTreeSet<ModelAtom>, del: &mut BTreeSet<ModelAtom>) -> Result<(), NotStrips> {
    match effect {
        Effect::And(items) => items.iter().try_for_each(|item| lifted_effect(item, name, add, del)),
        Effect::Add(atom) => {
            add.insert(model_atom(atom));
            Ok(())
        }
        Effect::Delete(atom) => {
            del.insert(model_atom(atom));
            Ok(())
        }
        Effect::Numeric { function, .. } if function == super::ground::TOTAL_COST => Ok(()),
        Effect::Numeric { function, .. } => {
            Err(NotStrips { action: name.to_owned(), reason: format!("it changes the fluent `{function}`") })
        }
        Effect::Forall(..) | Effect::When(..) => {
            Err(NotStrips { action: name.to_owned(), reason: format!("its effect {effect} is quantified or conditional") })
        }
    }
}
