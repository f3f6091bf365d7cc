//! Parsing PDDL domains and problems from text (syntax), followed by the well-formedness checks
//! of [`super::check`] for domains.
//!
//! Keywords are case-insensitive and names are lower-cased. Sections may come in any order.
//! Errors carry line:col, what was expected and what was found.

mod action;
mod problem;

use super::ast::{Domain, FunctionDecl, PredicateDecl, Requirement, TypedName};
use crate::logic::typed_variables;
use crate::sexpr::{self, SExpr};
use crate::span::{SourceError, Span};

pub use problem::parse_problem;

/// The message of every PDDL+ construct this crate rejects.
pub const PDDL_PLUS_UNSUPPORTED: &str = "unsupported: PDDL+ processes/events";

/// Parses a domain and checks it is well formed (declared types, predicates, functions,
/// constants; arities; argument types; bound variables).
pub fn parse_domain(text: &str) -> Result<Domain, SourceError> {
    let domain = parse_domain_syntax(text)?;
    super::check::check_domain(&domain).map_err(|error| error.at(text))?;
    Ok(domain)
}

/// Parses a domain without the well-formedness checks (syntax only).
pub fn parse_domain_syntax(text: &str) -> Result<Domain, SourceError> {
    let expr = sexpr::read_one(text)?;
    let ctx = Ctx { source: text };
    let items = ctx.define(&expr, "domain")?;
    let name = ctx.header_name(&items[1], "domain")?;
    let mut domain = Domain {
        name,
        requirements: Vec::new(),
        types: Vec::new(),
        constants: Vec::new(),
        predicates: Vec::new(),
        functions: Vec::new(),
        actions: Vec::new(),
        durative_actions: Vec::new(),
        span: expr.span(),
    };
    let mut seen: Vec<String> = Vec::new();
    for section in &items[2..] {
        let (keyword, body) = ctx.section(section)?;
        let repeatable = matches!(keyword.as_str(), ":action" | ":durative-action");
        if !repeatable && seen.contains(&keyword) {
            return Err(ctx.error(section.span(), format!("at most one `({keyword} …)` section")));
        }
        seen.push(keyword.clone());
        match keyword.as_str() {
            ":requirements" => domain.requirements = ctx.requirements(body)?,
            ":types" => domain.types = ctx.typed_names(body, "a type name")?,
            ":constants" => domain.constants = ctx.typed_names(body, "a constant name")?,
            ":predicates" => domain.predicates = ctx.predicates(body)?,
            ":functions" => domain.functions = ctx.functions(body)?,
            ":action" => domain.actions.push(ctx.action(section, body)?),
            ":durative-action" => domain.durative_actions.push(ctx.durative_action(section, body)?),
            ":process" | ":event" => {
                return Err(ctx.error(section_head_span(section), format!("a PDDL 2.1 domain; {PDDL_PLUS_UNSUPPORTED} (`{keyword}`)")));
            }
            ":derived" => {
                return Err(ctx.error(section_head_span(section), "no derived predicates; unsupported: derived predicates (`:derived`)"));
            }
            ":constraints" => {
                return Err(ctx.error(section_head_span(section), "no state-trajectory constraints; unsupported: PDDL 3 `:constraints`"));
            }
            _ => {
                return Err(ctx.error(
                    section_head_span(section),
                    "a domain section: `:requirements`, `:types`, `:constants`, `:predicates`, `:functions`, `:action` or \
                     `:durative-action`",
                ));
            }
        }
    }
    Ok(domain)
}

fn section_head_span(section: &SExpr) -> Span {
    section.as_list().and_then(<[SExpr]>::first).map_or(section.span(), SExpr::span)
}

/// Shared parsing context: the source text, for error messages.
#[derive(Clone, Copy)]
pub(crate) struct Ctx<'a> {
    pub(crate) source: &'a str,
}

impl Ctx<'_> {
    pub(crate) fn error(self, span: Span, expected: impl Into<String>) -> SourceError {
        SourceError::new(self.source, span, expected)
    }

    /// Checks `(define (kind name) …)` and returns its items.
    pub(crate) fn define<'e>(self, expr: &'e SExpr, kind: &str) -> Result<&'e [SExpr], SourceError> {
        let expected = format!("`(define ({kind} name) …)`");
        let items = expr.as_list().ok_or_else(|| self.error(expr.span(), expected.clone()))?;
        match items.first().and_then(SExpr::as_atom) {
            Some(head) if head.eq_ignore_ascii_case("define") => {}
            _ => return Err(self.error(items.first().map_or(expr.span(), SExpr::span), expected)),
        }
        if items.len() < 2 {
            return Err(self.error(expr.span(), format!("`({kind} name)` after `define`")));
        }
        Ok(items)
    }

    /// The name of `(kind name)`.
    pub(crate) fn header_name(self, expr: &SExpr, kind: &str) -> Result<String, SourceError> {
        let expected = format!("`({kind} name)`");
        match expr.as_list() {
            Some([head, name]) if head.as_atom().is_some_and(|h| h.eq_ignore_ascii_case(kind)) => self.name(name, "a name"),
            Some([head, ..]) if head.as_atom().is_some_and(|h| h.eq_ignore_ascii_case(kind)) => Err(self.error(expr.span(), expected)),
            _ => Err(self.error(expr.span(), expected)),
        }
    }

    /// A section `(:keyword body…)`: its lower-cased keyword and body.
    pub(crate) fn section(self, expr: &SExpr) -> Result<(String, &[SExpr]), SourceError> {
        let items = expr.as_list().ok_or_else(|| self.error(expr.span(), "a section `(:keyword …)`"))?;
        let Some((head, body)) = items.split_first() else {
            return Err(self.error(expr.span(), "a section `(:keyword …)`"));
        };
        match head.as_atom() {
            Some(keyword) if keyword.starts_with(':') => Ok((keyword.to_ascii_lowercase(), body)),
            _ => Err(self.error(head.span(), "a section keyword such as `:predicates` or `:action`")),
        }
    }

    /// A (lower-cased) name: an atom that is not a variable, number, keyword or `-`.
    pub(crate) fn name(self, expr: &SExpr, expected: &str) -> Result<String, SourceError> {
        match expr.as_atom() {
            Some(text) if is_name(text) => Ok(text.to_lowercase()),
            _ => Err(self.error(expr.span(), expected.to_owned())),
        }
    }

    pub(crate) fn requirements(self, body: &[SExpr]) -> Result<Vec<Requirement>, SourceError> {
        let mut requirements = Vec::new();
        for item in body {
            let Some(text) = item.as_atom() else {
                return Err(self.error(item.span(), "a requirement flag such as `:strips`"));
            };
            let lower = text.to_ascii_lowercase();
            if let Some(requirement) = Requirement::from_keyword(&lower) {
                if !requirements.contains(&requirement) {
                    requirements.push(requirement);
                }
                continue;
            }
            let expected = match lower.as_str() {
                ":time" | ":continuous-effects" | ":processes" | ":events" => {
                    format!("a PDDL 2.1 requirement; {PDDL_PLUS_UNSUPPORTED} (requirement `{lower}`)")
                }
                ":derived-predicates" => "a supported requirement; unsupported: derived predicates (`:derived-predicates`)".to_owned(),
                ":preferences" | ":constraints" | ":object-fluents" => format!("a supported requirement; unsupported: `{lower}`"),
                _ => {
                    let known: Vec<&str> = Requirement::ALL.iter().map(|r| r.keyword()).collect();
                    format!("a requirement: one of {}", known.join(" "))
                }
            };
            return Err(self.error(item.span(), expected));
        }
        Ok(requirements)
    }

    /// A typed list of names: `a b - t c - (either t u) d`.
    pub(crate) fn typed_names(self, items: &[SExpr], what: &str) -> Result<Vec<TypedName>, SourceError> {
        let mut names: Vec<TypedName> = Vec::new();
        let mut untyped_from = 0;
        let mut index = 0;
        while index < items.len() {
            let item = &items[index];
            if item.as_atom() == Some("-") {
                let Some(type_expr) = items.get(index + 1) else {
                    return Err(self.error(item.span(), "a type name after `-`"));
                };
                if untyped_from == names.len() {
                    return Err(self.error(item.span(), format!("{what} before `- type`")));
                }
                let types = self.type_spec(type_expr)?;
                for name in &mut names[untyped_from..] {
                    name.types.clone_from(&types);
                }
                untyped_from = names.len();
                index += 2;
                continue;
            }
            let name = self.name(item, &format!("{what} or `- type`"))?;
            names.push(TypedName { name, types: Vec::new(), span: item.span() });
            index += 1;
        }
        Ok(names)
    }

    /// `t` or `(either t u …)`.
    pub(crate) fn type_spec(self, expr: &SExpr) -> Result<Vec<String>, SourceError> {
        if expr.as_atom().is_some() {
            return Ok(vec![self.name(expr, "a type name")?]);
        }
        let items = expr.as_list().unwrap_or(&[]);
        match items.split_first() {
            Some((head, types)) if head.as_atom().is_some_and(|h| h.eq_ignore_ascii_case("either")) && !types.is_empty() => {
                types.iter().map(|ty| self.name(ty, "a type name")).collect()
            }
            _ => Err(self.error(expr.span(), "a type name or `(either type…)`")),
        }
    }

    /// `(name ?x - t …)` items of `:predicates`.
    fn predicates(self, body: &[SExpr]) -> Result<Vec<PredicateDecl>, SourceError> {
        body.iter()
            .map(|item| {
                let (name, parameters) = self.signature(item, "a predicate declaration `(name ?x - type …)`")?;
                Ok(PredicateDecl { name, parameters, span: item.span() })
            })
            .collect()
    }

    /// `(name ?x …) - number (other …)` items of `:functions`.
    fn functions(self, body: &[SExpr]) -> Result<Vec<FunctionDecl>, SourceError> {
        let mut functions: Vec<FunctionDecl> = Vec::new();
        let mut untyped_from = 0;
        let mut index = 0;
        while index < body.len() {
            let item = &body[index];
            if item.as_atom() == Some("-") {
                let result = body.get(index + 1).ok_or_else(|| self.error(item.span(), "a result type (`number`) after `-`"))?;
                let result = self.name(result, "a result type such as `number`")?;
                if untyped_from == functions.len() {
                    return Err(self.error(item.span(), "a function declaration before `- number`"));
                }
                for function in &mut functions[untyped_from..] {
                    function.result = Some(result.clone());
                }
                untyped_from = functions.len();
                index += 2;
                continue;
            }
            let (name, parameters) = self.signature(item, "a function declaration `(name ?x - type …)` or `- number`")?;
            functions.push(FunctionDecl { name, parameters, result: None, span: item.span() });
            index += 1;
        }
        Ok(functions)
    }

    fn signature(self, item: &SExpr, expected: &str) -> Result<(String, Vec<crate::logic::TypedVariable>), SourceError> {
        let items = item.as_list().ok_or_else(|| self.error(item.span(), expected.to_owned()))?;
        let Some((head, parameters)) = items.split_first() else {
            return Err(self.error(item.span(), expected.to_owned()));
        };
        if let Some(keyword) = head.as_atom().filter(|h| h.starts_with(':')) {
            return Err(self.error(head.span(), format!("a `)` closing the section before `{keyword}`")));
        }
        let name = self.name(head, "a name")?;
        Ok((name, typed_variables(self.source, parameters)?))
    }

    /// A parenthesised typed variable list `(?a ?b - t)`.
    pub(crate) fn parameters(self, expr: &SExpr) -> Result<Vec<crate::logic::TypedVariable>, SourceError> {
        let items = expr.as_list().ok_or_else(|| self.error(expr.span(), "a parenthesised parameter list like `(?x - type)`"))?;
        typed_variables(self.source, items)
    }

    /// Reads `:key value` pairs of an action body; each key at most once.
    pub(crate) fn key_values<'e>(self, body: &'e [SExpr], keys: &[&str]) -> Result<Vec<(String, &'e SExpr)>, SourceError> {
        let mut pairs: Vec<(String, &SExpr)> = Vec::new();
        let mut index = 0;
        let expected = || keys.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
        while index < body.len() {
            let key_expr = &body[index];
            let key = match key_expr.as_atom() {
                Some(key) if keys.iter().any(|k| k.eq_ignore_ascii_case(key)) => key.to_ascii_lowercase(),
                _ => return Err(self.error(key_expr.span(), format!("one of {}", expected()))),
            };
            if pairs.iter().any(|(k, _)| *k == key) {
                return Err(self.error(key_expr.span(), format!("`{key}` only once")));
            }
            let Some(value) = body.get(index + 1) else {
                return Err(self.error(key_expr.span(), format!("a value after `{key}`")));
            };
            if value.as_atom().is_some_and(|v| v.starts_with(':')) {
                return Err(self.error(value.span(), format!("a value after `{key}`")));
            }
            pairs.push((key, value));
            index += 2;
        }
        Ok(pairs)
    }
}

/// `true` for text usable as a PDDL name (not a variable, number, keyword or `-`).
pub(crate) fn is_name(text: &str) -> bool {
    !text.is_empty() && !text.starts_with('?') && !text.starts_with(':') && text != "-" && !looks_numeric(text)
}

/// `true` for text that starts like a number (`3`, `-2.5`, `.5`); `inf` and `nan` are names.
pub(crate) fn looks_numeric(text: &str) -> bool {
    let mut chars = text.chars();
    match chars.next() {
        Some(c) if c.is_ascii_digit() => true,
        Some('+' | '-' | '.') => chars.next().is_some_and(|c| c.is_ascii_digit() || c == '.'),
        _ => false,
    }
}

/// `true` if `expr` is the empty list `()`.
pub(crate) fn is_empty_list(expr: &SExpr) -> bool {
    expr.as_list().is_some_and(<[SExpr]>::is_empty)
}
