//! Instantiating an action schema with objects: parameters substituted, quantifiers expanded
//! over the typed objects, effects flattened into conditional STRIPS effects, durative actions
//! compressed into one sequential step.

use super::{GroundAction, GroundDurationConstraint, GroundEffect, GroundError, GroundNumericEffect};
use crate::logic::{Atom, Expression, Formula, FormulaKind, Term, TypedVariable};
use crate::model::ModelAtom;
use crate::pddl::ast::{Action, DurativeAction, Effect, TimeSpecifier};
use crate::pddl::types::TypedObjects;

/// An action schema of either kind.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Schema<'a> {
    /// `(:action …)`
    Instant(&'a Action),
    /// `(:durative-action …)`
    Durative(&'a DurativeAction),
}

impl<'a> Schema<'a> {
    pub(crate) fn name(self) -> &'a str {
        match self {
            Self::Instant(action) => &action.name,
            Self::Durative(action) => &action.name,
        }
    }

    pub(crate) fn parameters(self) -> &'a [TypedVariable] {
        match self {
            Self::Instant(action) => &action.parameters,
            Self::Durative(action) => &action.parameters,
        }
    }
}

/// Variable → object substitutions; later entries shadow earlier ones.
pub(crate) type Bindings = Vec<(String, String)>;

/// Substitutes and expands with a budget on the number of formula nodes produced.
pub(crate) struct Instantiator<'a> {
    pub(crate) objects: &'a TypedObjects,
    pub(crate) action: &'a str,
    pub(crate) budget: usize,
    pub(crate) limit: usize,
}

impl Instantiator<'_> {
    fn spend(&mut self) -> Result<(), GroundError> {
        if self.budget == 0 {
            return Err(GroundError::FormulaTooLarge { action: self.action.to_owned(), limit: self.limit });
        }
        self.budget -= 1;
        Ok(())
    }

    /// The ground action of `schema` with parameters bound by `bindings`.
    ///
    /// A durative action becomes one sequential step (see [`GroundAction`]): its precondition is
    /// the `at start` conditions and the `over all` conditions regressed through the `at start`
    /// effects (so they are required right after the start); `end_condition` is the `at end`
    /// conditions, checked after the start effects; `effects` are the start effects and
    /// `end_effects` the end effects.
    pub(crate) fn action(&mut self, schema: Schema<'_>, bindings: &Bindings) -> Result<GroundAction, GroundError> {
        let args: Vec<String> = schema.parameters().iter().map(|p| lookup(bindings, &p.name).to_owned()).collect();
        let mut ground = GroundAction {
            name: schema.name().to_owned(),
            args,
            precondition: Formula::new(FormulaKind::And(Vec::new())),
            effects: Vec::new(),
            end_condition: None,
            end_effects: Vec::new(),
            duration: None,
            cost: None,
        };
        match schema {
            Schema::Instant(action) => {
                if let Some(precondition) = &action.precondition {
                    ground.precondition = self.formula(precondition, &mut bindings.clone())?;
                }
                if let Some(effect) = &action.effect {
                    ground.effects = self.effects(effect, &mut bindings.clone())?;
                }
            }
            Schema::Durative(action) => self.durative(action, bindings, &mut ground)?,
        }
        Ok(ground)
    }

    fn durative(&mut self, action: &DurativeAction, bindings: &Bindings, ground: &mut GroundAction) -> Result<(), GroundError> {
        let mut bindings = bindings.clone();
        let (mut start, mut end) = (Vec::new(), Vec::new());
        for (time, effect) in &action.effect {
            let target = if *time == TimeSpecifier::AtStart { &mut start } else { &mut end };
            target.extend(self.effects(effect, &mut bindings)?);
        }
        let mut precondition = Vec::new();
        let mut end_condition = Vec::new();
        for (time, condition) in &action.condition {
            let condition = self.formula(condition, &mut bindings)?;
            match time {
                TimeSpecifier::AtStart => precondition.push(condition),
                TimeSpecifier::OverAll => precondition.push(regress(&condition, &start)),
                TimeSpecifier::AtEnd => end_condition.push(condition),
            }
        }
        ground.precondition = conjunction(precondition);
        ground.end_condition = (!end_condition.is_empty()).then(|| conjunction(end_condition));
        ground.effects = start;
        ground.end_effects = end;
        ground.duration = Some(
            action
                .duration
                .iter()
                .map(|constraint| GroundDurationConstraint {
                    op: constraint.op,
                    value: expression(&constraint.value, &bindings),
                    constant: None,
                })
                .collect(),
        );
        Ok(())
    }

    /// The formula with variables substituted and quantifiers expanded (`forall` → `and`,
    /// `exists` → `or` over the objects of the variables' types).
    pub(crate) fn formula(&mut self, formula: &Formula, bindings: &mut Bindings) -> Result<Formula, GroundError> {
        self.spend()?;
        let kind = match &formula.kind {
            FormulaKind::And(items) => FormulaKind::And(self.formulas(items, bindings)?),
            FormulaKind::Or(items) => FormulaKind::Or(self.formulas(items, bindings)?),
            FormulaKind::Not(inner) => FormulaKind::Not(Box::new(self.formula(inner, bindings)?)),
            FormulaKind::Imply(a, b) => FormulaKind::Imply(Box::new(self.formula(a, bindings)?), Box::new(self.formula(b, bindings)?)),
            FormulaKind::Forall(variables, body) | FormulaKind::Exists(variables, body) => {
                let mut instances = Vec::new();
                self.for_each_binding(variables, bindings, &mut |this, bindings| {
                    instances.push(this.formula(body, bindings)?);
                    Ok(())
                })?;
                if matches!(formula.kind, FormulaKind::Forall(..)) { FormulaKind::And(instances) } else { FormulaKind::Or(instances) }
            }
            FormulaKind::Atom(atom) => FormulaKind::Atom(substitute_atom(atom, bindings)),
            FormulaKind::Equal(a, b) => FormulaKind::Equal(term(a, bindings), term(b, bindings)),
            FormulaKind::Compare(op, a, b) => FormulaKind::Compare(*op, expression(a, bindings), expression(b, bindings)),
        };
        Ok(Formula { kind, span: formula.span })
    }

    fn formulas(&mut self, items: &[Formula], bindings: &mut Bindings) -> Result<Vec<Formula>, GroundError> {
        items.iter().map(|item| self.formula(item, bindings)).collect()
    }

    /// Calls `visit` once per combination of objects for `variables` (pushed onto `bindings`).
    fn for_each_binding(
        &mut self,
        variables: &[TypedVariable],
        bindings: &mut Bindings,
        visit: &mut dyn FnMut(&mut Self, &mut Bindings) -> Result<(), GroundError>,
    ) -> Result<(), GroundError> {
        let Some((first, rest)) = variables.split_first() else {
            return visit(self, bindings);
        };
        let candidates: Vec<String> = self.objects.of_types(&first.types).map(|object| object.name.clone()).collect();
        for object in candidates {
            bindings.push((first.name.clone(), object));
            let result = self.for_each_binding(rest, bindings, visit);
            bindings.pop();
            result?;
        }
        Ok(())
    }

    /// The effect flattened into ground effects: the unconditional part first (if any), then
    /// one entry per instance of a `when`.
    pub(crate) fn effects(&mut self, effect: &Effect, bindings: &mut Bindings) -> Result<Vec<GroundEffect>, GroundError> {
        let mut out = vec![GroundEffect::default()];
        self.collect(effect, bindings, 0, &mut out)?;
        out.retain(|effect| !effect.is_empty());
        Ok(out)
    }

    fn collect(&mut self, effect: &Effect, bindings: &mut Bindings, target: usize, out: &mut Vec<GroundEffect>) -> Result<(), GroundError> {
        self.spend()?;
        match effect {
            Effect::And(items) => items.iter().try_for_each(|item| self.collect(item, bindings, target, out)),
            Effect::Add(atom) => {
                out[target].add.push(model_atom(atom, bindings));
                Ok(())
            }
            Effect::Delete(atom) => {
                out[target].del.push(model_atom(atom, bindings));
                Ok(())
            }
            Effect::Forall(variables, body) => {
                self.for_each_binding(variables, bindings, &mut |this, bindings| this.collect(body, bindings, target, out))
            }
            Effect::When(condition, body) => {
                let condition = self.formula(condition, bindings)?;
                let condition = match out[target].condition.clone() {
                    Some(outer) => conjunction(vec![outer, condition]),
                    None => condition,
                };
                out.push(GroundEffect { condition: Some(condition), ..GroundEffect::default() });
                let index = out.len() - 1;
                self.collect(body, bindings, index, out)
            }
            Effect::Numeric { op, function, args, value, .. } => {
                out[target].numeric.push(GroundNumericEffect {
                    op: *op,
                    function: function.clone(),
                    args: args.iter().map(|arg| lookup(bindings, &arg.name).to_owned()).collect(),
                    value: expression(value, bindings),
                });
                Ok(())
            }
        }
    }
}

/// The object bound to `name`, or `name` itself (a constant or an unbound variable).
pub(crate) fn lookup<'b>(bindings: &'b Bindings, name: &'b str) -> &'b str {
    bindings.iter().rev().find(|(variable, _)| variable == name).map_or(name, |(_, object)| object.as_str())
}

fn term(term: &Term, bindings: &Bindings) -> Term {
    Term { name: lookup(bindings, &term.name).to_owned(), span: term.span }
}

fn substitute_atom(atom: &Atom, bindings: &Bindings) -> Atom {
    Atom { predicate: atom.predicate.clone(), args: atom.args.iter().map(|arg| term(arg, bindings)).collect(), span: atom.span }
}

fn model_atom(atom: &Atom, bindings: &Bindings) -> ModelAtom {
    ModelAtom { predicate: atom.predicate.clone(), args: atom.args.iter().map(|arg| lookup(bindings, &arg.name).to_owned()).collect() }
}

/// The expression with variables substituted.
pub(crate) fn expression(expression_in: &Expression, bindings: &Bindings) -> Expression {
    match expression_in {
        Expression::Number(value, span) => Expression::Number(*value, *span),
        Expression::Fluent { function, args, span } => {
            Expression::Fluent { function: function.clone(), args: args.iter().map(|arg| term(arg, bindings)).collect(), span: *span }
        }
        Expression::Distance(a, b, span) => Expression::Distance(term(a, bindings), term(b, bindings), *span),
        Expression::Binary(op, a, b, span) => {
            Expression::Binary(*op, Box::new(expression(a, bindings)), Box::new(expression(b, bindings)), *span)
        }
        Expression::Negate(inner, span) => Expression::Negate(Box::new(expression(inner, bindings)), *span),
    }
}

/// `(and …)` of the formulas, or the formula itself when there is one.
pub(crate) fn conjunction(mut formulas: Vec<Formula>) -> Formula {
    if formulas.len() == 1 {
        return formulas.remove(0);
    }
    Formula::new(FormulaKind::And(formulas))
}

fn disjunction(mut formulas: Vec<Formula>) -> Formula {
    if formulas.len() == 1 {
        return formulas.remove(0);
    }
    Formula::new(FormulaKind::Or(formulas))
}

/// The ground formula `condition` regressed through `effects`: it holds before the effects iff
/// `condition` holds after them (numeric comparisons are not regressed). An atom `p` becomes
/// `add(p) ∨ (p ∧ ¬del(p))` where `add(p)`/`del(p)` are the conditions under which the effects
/// add/delete it (adds win over deletes); untouched atoms stay as they are.
pub(crate) fn regress(condition: &Formula, effects: &[GroundEffect]) -> Formula {
    let kind = match &condition.kind {
        FormulaKind::And(items) => FormulaKind::And(items.iter().map(|item| regress(item, effects)).collect()),
        FormulaKind::Or(items) => FormulaKind::Or(items.iter().map(|item| regress(item, effects)).collect()),
        FormulaKind::Not(inner) => FormulaKind::Not(Box::new(regress(inner, effects))),
        FormulaKind::Imply(a, b) => FormulaKind::Imply(Box::new(regress(a, effects)), Box::new(regress(b, effects))),
        FormulaKind::Forall(variables, body) => FormulaKind::Forall(variables.clone(), Box::new(regress(body, effects))),
        FormulaKind::Exists(variables, body) => FormulaKind::Exists(variables.clone(), Box::new(regress(body, effects))),
        FormulaKind::Atom(atom) => return regress_atom(condition, atom, effects),
        FormulaKind::Equal(..) | FormulaKind::Compare(..) => return condition.clone(),
    };
    Formula { kind, span: condition.span }
}

fn regress_atom(original: &Formula, atom: &Atom, effects: &[GroundEffect]) -> Formula {
    let key = ModelAtom { predicate: atom.predicate.clone(), args: atom.args.iter().map(|arg| arg.name.clone()).collect() };
    let mut add_conditions = Vec::new();
    let mut del_conditions = Vec::new();
    for effect in effects {
        let condition = effect.condition.clone().unwrap_or_else(|| Formula::new(FormulaKind::And(Vec::new())));
        if effect.add.contains(&key) {
            add_conditions.push(condition.clone());
        }
        if effect.del.contains(&key) {
            del_conditions.push(condition);
        }
    }
    if add_conditions.is_empty() && del_conditions.is_empty() {
        return original.clone();
    }
    if add_conditions.iter().any(|c| c.kind == FormulaKind::And(Vec::new())) {
        return Formula { kind: FormulaKind::And(Vec::new()), span: original.span };
    }
    let kept = if del_conditions.is_empty() {
        original.clone()
    } else if del_conditions.iter().any(|c| c.kind == FormulaKind::And(Vec::new())) {
        Formula { kind: FormulaKind::Or(Vec::new()), span: original.span }
    } else {
        conjunction(vec![original.clone(), Formula::new(FormulaKind::Not(Box::new(disjunction(del_conditions))))])
    };
    add_conditions.push(kept);
    let mut result = disjunction(add_conditions);
    result.span = original.span;
    result
}
