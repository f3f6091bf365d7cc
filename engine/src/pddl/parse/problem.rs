//! Parsing `(define (problem …) …)`.

use super::super::ast::{InitElement, Optimization, Problem};
use super::{Ctx, looks_numeric};
use crate::logic::{Atom, Expression, atom_from_sexpr, expression_from_sexpr};
use crate::sexpr::{self, SExpr};
use crate::span::{SourceError, Span};

/// Parses a problem (syntax only; [`super::super::check_problem`] checks it against its domain).
///
/// Negative literals `(not (p …))` in `:init` are accepted and dropped: the initial state is
/// closed-world, so they say nothing.
pub fn parse_problem(text: &str) -> Result<Problem, SourceError> {
    let expr = sexpr::read_one(text)?;
    let ctx = Ctx { source: text };
    let items = ctx.define(&expr, "problem")?;
    let name = ctx.header_name(&items[1], "problem")?;
    let mut problem = Problem {
        name,
        domain: String::new(),
        requirements: Vec::new(),
        objects: Vec::new(),
        init: Vec::new(),
        goal: None,
        metric: None,
        span: expr.span(),
    };
    let mut seen: Vec<String> = Vec::new();
    for section in &items[2..] {
        let (keyword, body) = ctx.section(section)?;
        if seen.contains(&keyword) {
            return Err(ctx.error(section.span(), format!("at most one `({keyword} …)` section")));
        }
        seen.push(keyword.clone());
        match keyword.as_str() {
            ":domain" => {
                let [name] = body else { return Err(ctx.error(section.span(), "`(:domain name)`")) };
                problem.domain = ctx.name(name, "a domain name")?;
            }
            ":requirements" => problem.requirements = ctx.requirements(body)?,
            ":objects" => problem.objects = ctx.typed_names(body, "an object name")?,
            ":init" => {
                for item in body {
                    if let Some(element) = ctx.init_element(item)? {
                        problem.init.push(element);
                    }
                }
            }
            ":goal" => {
                let [goal] = body else { return Err(ctx.error(section.span(), "`(:goal φ)` with one formula")) };
                problem.goal = ctx.goal(goal)?;
            }
            ":metric" => problem.metric = Some(ctx.metric(section, body)?),
            ":constraints" => {
                return Err(ctx.error(section.span(), "no state-trajectory constraints; unsupported: PDDL 3 `:constraints`"));
            }
            _ => {
                return Err(ctx.error(
                    section.as_list().and_then(<[SExpr]>::first).map_or(section.span(), SExpr::span),
                    "a problem section: `:domain`, `:requirements`, `:objects`, `:init`, `:goal` or `:metric`",
                ));
            }
        }
    }
    if !seen.iter().any(|keyword| keyword == ":domain") {
        return Err(ctx.error(Span::new(items[1].span().end, items[1].span().end), "a `(:domain name)` section"));
    }
    Ok(problem)
}

impl Ctx<'_> {
    /// One `:init` element; `None` for a (closed-world, meaningless) negative literal.
    fn init_element(self, item: &SExpr) -> Result<Option<InitElement>, SourceError> {
        let expected = "an initial fact `(p objects…)`, `(= (f objects…) number)` or `(at time (p objects…))`";
        let items = item.as_list().ok_or_else(|| self.error(item.span(), expected))?;
        let head = item.head().unwrap_or_default();
        match (head.as_str(), items) {
            ("=", [_, term, value]) => {
                let target = self.ground_atom(term, "a ground function term `(f objects…)`")?;
                let value = self.number(value)?;
                Ok(Some(InitElement::Fluent { function: target.predicate, args: target.args, value, span: item.span() }))
            }
            ("=", _) => Err(self.error(item.span(), "`(= (function objects…) number)`")),
            ("not", [_, inner]) => {
                self.ground_atom(inner, "a ground atom `(p objects…)`")?;
                Ok(None)
            }
            ("at", [_, time, literal]) if time.as_atom().is_some_and(looks_numeric) && literal.as_list().is_some() => {
                let time = self.number(time)?;
                let (atom, positive) = if literal.head().as_deref() == Some("not") {
                    let [_, inner] = literal.as_list().unwrap_or(&[]) else {
                        return Err(self.error(literal.span(), "`(not (p objects…))`"));
                    };
                    (self.ground_atom(inner, "a ground atom `(p objects…)`")?, false)
                } else {
                    (self.ground_atom(literal, "a ground atom `(p objects…)`")?, true)
                };
                Ok(Some(InitElement::Timed { time, atom, positive, span: item.span() }))
            }
            _ => Ok(Some(InitElement::Atom(self.ground_atom(item, expected)?))),
        }
    }

    /// An atom whose arguments are object names.
    fn ground_atom(self, expr: &SExpr, expected: &str) -> Result<Atom, SourceError> {
        if expr.as_list().is_none() {
            return Err(self.error(expr.span(), expected.to_owned()));
        }
        let atom = atom_from_sexpr(self.source, expr)?;
        if let Some(variable) = atom.args.iter().find(|arg| arg.is_variable()) {
            return Err(self.error(variable.span, "an object name (initial facts are ground)"));
        }
        Ok(atom)
    }

    fn number(self, expr: &SExpr) -> Result<f64, SourceError> {
        expr.as_atom()
            .filter(|text| looks_numeric(text))
            .and_then(|text| text.parse::<f64>().ok())
            .filter(|value| value.is_finite())
            .ok_or_else(|| self.error(expr.span(), "a finite number"))
    }

    /// `(:metric minimize|maximize expression)`; a bare `total-time` means `(total-time)`.
    fn metric(self, section: &SExpr, body: &[SExpr]) -> Result<(Optimization, Expression), SourceError> {
        let [direction, expression] = body else {
            return Err(self.error(section.span(), "`(:metric minimize|maximize expression)`"));
        };
        let optimization = match direction.as_atom().map(str::to_ascii_lowercase).as_deref() {
            Some("minimize") => Optimization::Minimize,
            Some("maximize") => Optimization::Maximize,
            _ => return Err(self.error(direction.span(), "`minimize` or `maximize`")),
        };
        let expression = match expression.as_atom() {
            Some(text) if text.eq_ignore_ascii_case("total-time") => {
                Expression::Fluent { function: "total-time".to_owned(), args: Vec::new(), span: expression.span() }
            }
            _ => expression_from_sexpr(self.source, expression)?,
        };
        Ok((optimization, expression))
    }
}
