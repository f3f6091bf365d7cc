//! Parsing `(:action …)` and `(:durative-action …)` sections and effects.

use super::super::ast::{Action, DurationConstraint, DurativeAction, Effect, NumericOp, TimeSpecifier};
use super::{Ctx, is_empty_list};
use crate::logic::{Comparison, Formula, FormulaKind, atom_from_sexpr, expression_from_sexpr, formula_from_sexpr};
use crate::sexpr::SExpr;
use crate::span::SourceError;

const EFFECT_EXPECTED: &str = "an effect: `(and …)`, `(not (p …))`, `(forall (?x - t) …)`, `(when φ …)`, `(increase (f …) e)` or `(p …)`";

impl Ctx<'_> {
    /// `(:action name :parameters (…) :precondition φ :effect e)`.
    pub(crate) fn action(self, section: &SExpr, body: &[SExpr]) -> Result<Action, SourceError> {
        let Some((name_expr, rest)) = body.split_first() else {
            return Err(self.error(section.span(), "an action name after `:action`"));
        };
        let name = self.name(name_expr, "an action name")?;
        let mut action = Action { name, parameters: Vec::new(), precondition: None, effect: None, span: section.span() };
        for (key, value) in self.key_values(rest, &[":parameters", ":precondition", ":effect"])? {
            match key.as_str() {
                ":parameters" => action.parameters = self.parameters(value)?,
                ":precondition" => action.precondition = self.goal(value)?,
                _ => action.effect = if is_empty_list(value) { None } else { Some(self.effect(value)?) },
            }
        }
        Ok(action)
    }

    /// A goal description; `()` is none.
    pub(crate) fn goal(self, expr: &SExpr) -> Result<Option<Formula>, SourceError> {
        if is_empty_list(expr) {
            return Ok(None);
        }
        self.reject_special_atoms(expr, "conditions")?;
        formula_from_sexpr(self.source, expr).map(Some)
    }

    /// An (untimed) effect.
    pub(crate) fn effect(self, expr: &SExpr) -> Result<Effect, SourceError> {
        let items = expr.as_list().ok_or_else(|| self.error(expr.span(), EFFECT_EXPECTED))?;
        let Some((head_expr, args)) = items.split_first() else {
            return Err(self.error(expr.span(), EFFECT_EXPECTED));
        };
        let Some(head) = head_expr.as_atom() else {
            return Err(self.error(head_expr.span(), EFFECT_EXPECTED));
        };
        let head = head.to_ascii_lowercase();
        match head.as_str() {
            "and" => Ok(Effect::And(args.iter().map(|arg| self.effect(arg)).collect::<Result<_, _>>()?)),
            "not" => {
                let [inner] = args else { return Err(self.error(expr.span(), "`(not (predicate args…))` with one atom")) };
                Ok(Effect::Delete(atom_from_sexpr(self.source, inner)?))
            }
            "forall" => {
                let [variables, body] = args else { return Err(self.error(expr.span(), "`(forall (?x - type …) effect)`")) };
                let variables = self.parameters(variables)?;
                if variables.is_empty() {
                    return Err(self.error(expr.span(), "at least one variable after `forall`"));
                }
                Ok(Effect::Forall(variables, Box::new(self.effect(body)?)))
            }
            "when" => {
                let [condition, body] = args else { return Err(self.error(expr.span(), "`(when condition effect)`")) };
                let condition = self.goal(condition)?.unwrap_or_else(|| Formula::new(FormulaKind::And(Vec::new())));
                Ok(Effect::When(condition, Box::new(self.effect(body)?)))
            }
            _ => {
                if let Some(op) = NumericOp::from_keyword(&head) {
                    let [target, value] = args else {
                        return Err(self.error(expr.span(), format!("`({} (function args…) value)`", op.keyword())));
                    };
                    let target = atom_from_sexpr(self.source, target)
                        .map_err(|_| self.error(target.span(), "a function term `(function args…)`"))?;
                    self.reject_special_atoms(value, "effect values")?;
                    let value = expression_from_sexpr(self.source, value)?;
                    return Ok(Effect::Numeric { op, function: target.predicate, args: target.args, value, span: expr.span() });
                }
                Ok(Effect::Add(atom_from_sexpr(self.source, expr)?))
            }
        }
    }

    /// `(:durative-action name :parameters (…) :duration c :condition φ :effect e)`.
    pub(crate) fn durative_action(self, section: &SExpr, body: &[SExpr]) -> Result<DurativeAction, SourceError> {
        let Some((name_expr, rest)) = body.split_first() else {
            return Err(self.error(section.span(), "an action name after `:durative-action`"));
        };
        let name = self.name(name_expr, "an action name")?;
        let mut action = DurativeAction {
            name,
            parameters: Vec::new(),
            duration: Vec::new(),
            condition: Vec::new(),
            effect: Vec::new(),
            span: section.span(),
        };
        for (key, value) in self.key_values(rest, &[":parameters", ":duration", ":condition", ":effect"])? {
            match key.as_str() {
                ":parameters" => action.parameters = self.parameters(value)?,
                ":duration" => self.duration_constraints(value, &mut action.duration)?,
                ":condition" => self.timed_conditions(value, &mut Vec::new(), &mut action.condition)?,
                _ => self.timed_effects(value, &mut Vec::new(), &mut action.effect)?,
            }
        }
        Ok(action)
    }

    fn duration_constraints(self, expr: &SExpr, out: &mut Vec<DurationConstraint>) -> Result<(), SourceError> {
        let expected = "a duration constraint `(= ?duration value)`, `(<= ?duration value)`, `(>= ?duration value)` or `(and …)`";
        let items = expr.as_list().ok_or_else(|| self.error(expr.span(), expected))?;
        let Some((head_expr, args)) = items.split_first() else { return Ok(()) };
        let head = head_expr.as_atom().map(str::to_ascii_lowercase).unwrap_or_default();
        let op = match head.as_str() {
            "and" => {
                for arg in args {
                    self.duration_constraints(arg, out)?;
                }
                return Ok(());
            }
            "=" => Comparison::Equal,
            "<=" => Comparison::LessOrEqual,
            ">=" => Comparison::GreaterOrEqual,
            "at" => {
                return Err(
                    self.error(expr.span(), "an untimed duration constraint; unsupported: `at start`/`at end` duration constraints")
                );
            }
            _ => return Err(self.error(head_expr.span(), expected)),
        };
        let [variable, value] = args else { return Err(self.error(expr.span(), expected)) };
        if !variable.as_atom().is_some_and(|v| v.eq_ignore_ascii_case("?duration")) {
            return Err(self.error(variable.span(), "`?duration`"));
        }
        self.reject_special_atoms(value, "duration values")?;
        out.push(DurationConstraint { op, value: expression_from_sexpr(self.source, value)? });
        Ok(())
    }

    /// Timed conditions; `forall` quantifiers around them (collected in `scope`) move inside.
    fn timed_conditions(
        self,
        expr: &SExpr,
        scope: &mut Vec<Vec<crate::logic::TypedVariable>>,
        out: &mut Vec<(TimeSpecifier, Formula)>,
    ) -> Result<(), SourceError> {
        let expected = "a timed condition `(at start φ)`, `(over all φ)`, `(at end φ)` or `(and …)` of them";
        let items = expr.as_list().ok_or_else(|| self.error(expr.span(), expected))?;
        let Some((head_expr, args)) = items.split_first() else { return Ok(()) };
        let head = head_expr.as_atom().map(str::to_ascii_lowercase).unwrap_or_default();
        match (head.as_str(), args) {
            ("and", _) => {
                for arg in args {
                    self.timed_conditions(arg, scope, out)?;
                }
                Ok(())
            }
            ("forall", [variables, body]) => {
                scope.push(self.parameters(variables)?);
                let result = self.timed_conditions(body, scope, out);
                scope.pop();
                result
            }
            _ => {
                let (time, inner) = self.time_specifier(expr, expected)?;
                let mut formula = self.goal(inner)?.unwrap_or_else(|| Formula::new(FormulaKind::And(Vec::new())));
                for variables in scope.iter().rev() {
                    formula = Formula { span: formula.span, kind: FormulaKind::Forall(variables.clone(), Box::new(formula)) };
                }
                out.push((time, formula));
                Ok(())
            }
        }
    }

    /// Timed effects; `forall` around them (collected in `scope`) moves inside.
    fn timed_effects(
        self,
        expr: &SExpr,
        scope: &mut Vec<Vec<crate::logic::TypedVariable>>,
        out: &mut Vec<(TimeSpecifier, Effect)>,
    ) -> Result<(), SourceError> {
        let expected = "a timed effect `(at start e)`, `(at end e)` or `(and …)` of them";
        let items = expr.as_list().ok_or_else(|| self.error(expr.span(), expected))?;
        let Some((head_expr, args)) = items.split_first() else { return Ok(()) };
        let head = head_expr.as_atom().map(str::to_ascii_lowercase).unwrap_or_default();
        match (head.as_str(), args) {
            ("and", _) => {
                for arg in args {
                    self.timed_effects(arg, scope, out)?;
                }
                Ok(())
            }
            ("forall", [variables, body]) => {
                scope.push(self.parameters(variables)?);
                let result = self.timed_effects(body, scope, out);
                scope.pop();
                result
            }
            ("when", _) => Err(self.error(
                head_expr.span(),
                "a timed effect; unsupported: conditional effects (`when`) in durative actions — write `(at end (when φ e))`",
            )),
            (op, _) if NumericOp::from_keyword(op).is_some() => Err(self.error(
                expr.span(),
                format!("a timed effect `(at start …)`/`(at end …)`; {} (continuous effects)", super::PDDL_PLUS_UNSUPPORTED),
            )),
            _ => {
                let (time, inner) = self.time_specifier(expr, expected)?;
                if time == TimeSpecifier::OverAll {
                    return Err(self.error(expr.span(), "`at start` or `at end` (effects cannot be `over all`)"));
                }
                let mut effect = self.effect(inner)?;
                for variables in scope.iter().rev() {
                    effect = Effect::Forall(variables.clone(), Box::new(effect));
                }
                out.push((time, effect));
                Ok(())
            }
        }
    }

    /// `(at start x)`, `(over all x)`, `(at end x)`: the specifier and `x`.
    fn time_specifier<'e>(self, expr: &'e SExpr, expected: &str) -> Result<(TimeSpecifier, &'e SExpr), SourceError> {
        let items = expr.as_list().unwrap_or(&[]);
        let [first, second, inner] = items else { return Err(self.error(expr.span(), expected.to_owned())) };
        let words = (first.as_atom().map(str::to_ascii_lowercase), second.as_atom().map(str::to_ascii_lowercase));
        let time = match (words.0.as_deref(), words.1.as_deref()) {
            (Some("at"), Some("start")) => TimeSpecifier::AtStart,
            (Some("at"), Some("end")) => TimeSpecifier::AtEnd,
            (Some("over"), Some("all")) => TimeSpecifier::OverAll,
            _ => return Err(self.error(expr.span(), expected.to_owned())),
        };
        Ok((time, inner))
    }

    /// Rejects `?duration` and `#t` where this parser does not support them, with a clear error.
    fn reject_special_atoms(self, expr: &SExpr, place: &str) -> Result<(), SourceError> {
        let mut stack = vec![expr];
        while let Some(expr) = stack.pop() {
            match expr {
                SExpr::Atom { text, span } => {
                    if text.eq_ignore_ascii_case("?duration") {
                        return Err(self.error(*span, format!("no `?duration` in {place}; unsupported: `?duration` outside `:duration`")));
                    }
                    if text.eq_ignore_ascii_case("#t") {
                        return Err(self.error(*span, format!("no `#t` in {place}; {} (continuous effects)", super::PDDL_PLUS_UNSUPPORTED)));
                    }
                }
                SExpr::List { items, .. } => stack.extend(items),
            }
        }
        Ok(())
    }
}
