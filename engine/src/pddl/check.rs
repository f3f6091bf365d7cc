//! Well-formedness of domains and of problems against their domain: every type, predicate,
//! function, constant and object used is declared, with the right arity and argument types,
//! and every variable is bound.

use std::collections::BTreeSet;

use thiserror::Error;

use super::ast::{Domain, DurativeAction, Effect, FunctionDecl, InitElement, PredicateDecl, Problem};
use super::types::{TypeHierarchy, TypedObjects};
use crate::kb::OBJECT_TYPE;
use crate::logic::{Atom, Expression, Formula, FormulaKind, Term, TypedVariable};
use crate::span::{SourceError, Span};

/// A well-formedness error at a span of the domain or problem text; [`CheckError::at`] makes it a
/// [`SourceError`] with line:col.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("expected {expected}")]
pub struct CheckError {
    /// Where, in the text the AST was parsed from.
    pub span: Span,
    /// What was expected (or what is wrong).
    pub expected: String,
}

impl CheckError {
    /// An error at `span`.
    pub fn new(span: Span, expected: impl Into<String>) -> Self {
        Self { span, expected: expected.into() }
    }

    /// The error positioned in `source` (the text the AST was parsed from).
    pub fn at(&self, source: &str) -> SourceError {
        SourceError::new(source, self.span, self.expected.clone())
    }
}

/// The function PDDL metrics may use without declaring it.
pub const TOTAL_TIME: &str = "total-time";

/// Checks a parsed domain (see the module docs).
pub fn check_domain(domain: &Domain) -> Result<(), CheckError> {
    let objects = TypedObjects::new(domain, None)?;
    let checker = Checker { domain, objects: &objects };
    checker.declarations()?;
    let mut names: BTreeSet<&str> = BTreeSet::new();
    for action in &domain.actions {
        if !names.insert(&action.name) {
            return Err(CheckError::new(action.span, format!("a unique action name (`{}` is declared twice)", action.name)));
        }
        let mut scope = checker.parameters(&action.parameters)?;
        if let Some(precondition) = &action.precondition {
            checker.formula(precondition, &mut scope)?;
        }
        if let Some(effect) = &action.effect {
            checker.effect(effect, &mut scope)?;
        }
    }
    for action in &domain.durative_actions {
        if !names.insert(&action.name) {
            return Err(CheckError::new(action.span, format!("a unique action name (`{}` is declared twice)", action.name)));
        }
        checker.durative_action(action)?;
    }
    Ok(())
}

/// Checks a problem against its domain: matching domain name, declared object types, initial
/// facts and goal over declared predicates, functions and objects.
pub fn check_problem(domain: &Domain, problem: &Problem) -> Result<(), CheckError> {
    if !problem.domain.eq_ignore_ascii_case(&domain.name) {
        return Err(CheckError::new(
            Span::new(problem.span.start, problem.span.start + 1),
            format!("a problem for domain `{}` (this one is for `{}`)", domain.name, problem.domain),
        ));
    }
    let objects = TypedObjects::new(domain, Some(problem))?;
    let checker = Checker { domain, objects: &objects };
    for element in &problem.init {
        match element {
            InitElement::Atom(atom) | InitElement::Timed { atom, .. } => checker.atom(atom, &mut Vec::new())?,
            InitElement::Fluent { function, args, span, .. } => {
                let decl = checker.function_decl(function, *span)?;
                checker.arguments(function, &decl.parameters, args, *span, &Vec::new())?;
            }
        }
    }
    if let Some(goal) = &problem.goal {
        checker.formula(goal, &mut Vec::new())?;
    }
    if let Some((_, metric)) = &problem.metric {
        checker.expression(metric, &mut Vec::new())?;
    }
    Ok(())
}

type Scope = Vec<(String, Vec<String>)>;

struct Checker<'a> {
    domain: &'a Domain,
    objects: &'a TypedObjects,
}

impl Checker<'_> {
    fn hierarchy(&self) -> &TypeHierarchy {
        self.objects.hierarchy()
    }

    fn declarations(&self) -> Result<(), CheckError> {
        let mut names: BTreeSet<&str> = BTreeSet::new();
        for predicate in &self.domain.predicates {
            if !names.insert(&predicate.name) {
                return Err(CheckError::new(predicate.span, format!("a unique predicate name (`{}` is declared twice)", predicate.name)));
            }
            self.parameters(&predicate.parameters)?;
        }
        names.clear();
        for function in &self.domain.functions {
            if !names.insert(&function.name) {
                return Err(CheckError::new(function.span, format!("a unique function name (`{}` is declared twice)", function.name)));
            }
            self.parameters(&function.parameters)?;
            if let Some(result) = function.result.as_deref().filter(|r| *r != "number") {
                return Err(CheckError::new(
                    function.span,
                    format!("a numeric function (`- number`); unsupported: object fluents (`- {result}`)"),
                ));
            }
        }
        Ok(())
    }

    /// Checks typed variables (declared types, distinct names) and returns them as a scope.
    fn parameters(&self, variables: &[TypedVariable]) -> Result<Scope, CheckError> {
        let mut scope: Scope = Vec::new();
        for variable in variables {
            if scope.iter().any(|(name, _)| *name == variable.name) {
                return Err(CheckError::new(variable.span, format!("distinct parameter names (`{}` appears twice)", variable.name)));
            }
            self.declared_types(&variable.types, variable.span)?;
            scope.push((variable.name.clone(), variable.types.clone()));
        }
        Ok(scope)
    }

    fn declared_types(&self, types: &[String], span: Span) -> Result<(), CheckError> {
        match types.iter().find(|ty| !self.hierarchy().is_declared(ty)) {
            Some(ty) => Err(CheckError::new(span, format!("a declared type (`{ty}` is not declared in `:types`)"))),
            None => Ok(()),
        }
    }

    fn durative_action(&self, action: &DurativeAction) -> Result<(), CheckError> {
        let mut scope = self.parameters(&action.parameters)?;
        for constraint in &action.duration {
            self.expression(&constraint.value, &mut scope)?;
        }
        for (_, condition) in &action.condition {
            self.formula(condition, &mut scope)?;
        }
        for (_, effect) in &action.effect {
            self.effect(effect, &mut scope)?;
        }
        Ok(())
    }

    fn formula(&self, formula: &Formula, scope: &mut Scope) -> Result<(), CheckError> {
        match &formula.kind {
            FormulaKind::And(items) | FormulaKind::Or(items) => items.iter().try_for_each(|item| self.formula(item, scope)),
            FormulaKind::Not(inner) => self.formula(inner, scope),
            FormulaKind::Imply(a, b) => {
                self.formula(a, scope)?;
                self.formula(b, scope)
            }
            FormulaKind::Forall(variables, body) | FormulaKind::Exists(variables, body) => {
                let added = self.quantified(variables, scope)?;
                let result = self.formula(body, scope);
                scope.truncate(scope.len() - added);
                result
            }
            FormulaKind::Atom(atom) => self.atom(atom, scope),
            FormulaKind::Equal(a, b) => {
                self.term_types(a, scope)?;
                self.term_types(b, scope).map(drop)
            }
            FormulaKind::Compare(_, a, b) => {
                self.expression(a, scope)?;
                self.expression(b, scope)
            }
        }
    }

    fn quantified(&self, variables: &[TypedVariable], scope: &mut Scope) -> Result<usize, CheckError> {
        for variable in variables {
            self.declared_types(&variable.types, variable.span)?;
            scope.push((variable.name.clone(), variable.types.clone()));
        }
        Ok(variables.len())
    }

    fn effect(&self, effect: &Effect, scope: &mut Scope) -> Result<(), CheckError> {
        match effect {
            Effect::And(items) => items.iter().try_for_each(|item| self.effect(item, scope)),
            Effect::Add(atom) | Effect::Delete(atom) => self.atom(atom, scope),
            Effect::Forall(variables, body) => {
                let added = self.quantified(variables, scope)?;
                let result = self.effect(body, scope);
                scope.truncate(scope.len() - added);
                result
            }
            Effect::When(condition, body) => {
                self.formula(condition, scope)?;
                self.effect(body, scope)
            }
            Effect::Numeric { function, args, value, span, .. } => {
                let decl = self.function_decl(function, *span)?;
                self.arguments(function, &decl.parameters, args, *span, scope)?;
                self.expression(value, scope)
            }
        }
    }

    fn atom(&self, atom: &Atom, scope: &mut Scope) -> Result<(), CheckError> {
        let decl = self.predicate_decl(atom)?;
        self.arguments(&atom.predicate, &decl.parameters, &atom.args, atom.span, scope)
    }

    fn predicate_decl(&self, atom: &Atom) -> Result<&PredicateDecl, CheckError> {
        self.domain
            .predicate(&atom.predicate)
            .ok_or_else(|| CheckError::new(atom.span, format!("a declared predicate (`{}` is not in `:predicates`)", atom.predicate)))
    }

    fn function_decl(&self, function: &str, span: Span) -> Result<&FunctionDecl, CheckError> {
        self.domain
            .function(function)
            .ok_or_else(|| CheckError::new(span, format!("a declared function (`{function}` is not in `:functions`)")))
    }

    fn arguments(&self, name: &str, parameters: &[TypedVariable], args: &[Term], span: Span, scope: &Scope) -> Result<(), CheckError> {
        if parameters.len() != args.len() {
            return Err(CheckError::new(span, format!("{} argument(s) for `{name}` (found {})", parameters.len(), args.len())));
        }
        for (parameter, arg) in parameters.iter().zip(args) {
            let types = self.term_types(arg, scope)?;
            if !self.hierarchy().conforms(&types, &parameter.types) {
                return Err(CheckError::new(
                    arg.span,
                    format!(
                        "an argument of type {} for `{}` of `{name}` (`{}` is {})",
                        union_text(&parameter.types),
                        parameter.name,
                        arg.name,
                        union_text(&types)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The declared types of a term: a bound variable or a declared constant/object.
    fn term_types(&self, term: &Term, scope: &Scope) -> Result<Vec<String>, CheckError> {
        if term.is_variable() {
            return scope
                .iter()
                .rev()
                .find(|(name, _)| *name == term.name)
                .map(|(_, types)| types.clone())
                .ok_or_else(|| CheckError::new(term.span, format!("a parameter or quantified variable (`{}` is unbound)", term.name)));
        }
        self.objects
            .get(&term.name)
            .map(|object| object.declared.clone())
            .ok_or_else(|| CheckError::new(term.span, format!("a declared constant or object (`{}` is not declared)", term.name)))
    }

    fn expression(&self, expression: &Expression, scope: &mut Scope) -> Result<(), CheckError> {
        match expression {
            Expression::Number(..) => Ok(()),
            Expression::Fluent { function, args, span } => {
                if function == TOTAL_TIME && args.is_empty() && self.domain.function(TOTAL_TIME).is_none() {
                    return Ok(());
                }
                let decl = self.function_decl(function, *span)?;
                self.arguments(function, &decl.parameters, args, *span, scope)
            }
            // The logic parser reads `(distance a b)` as its pose built-in; in PDDL it is a
            // function of the domain like any other.
            Expression::Distance(a, b, span) => {
                let decl = self.function_decl("distance", *span)?;
                self.arguments("distance", &decl.parameters, &[a.clone(), b.clone()], *span, scope)
            }
            Expression::Binary(_, a, b, _) => {
                self.expression(a, scope)?;
                self.expression(b, scope)
            }
            Expression::Negate(inner, _) => self.expression(inner, scope),
        }
    }
}

/// `t` or `(either t u)`; `object` for none.
pub(crate) fn union_text(types: &[String]) -> String {
    match types {
        [] => format!("`{OBJECT_TYPE}`"),
        [single] => format!("`{single}`"),
        many => format!("`(either {})`", many.join(" ")),
    }
}
