//! Parsing FOL conditions from s-expressions (PDDL goal-description syntax).
//!
//! Keywords (`and`, `or`, `not`, `imply`, `forall`, `exists`, `either`, `distance`) and names are
//! case-insensitive. `(= a b)` compares objects when both sides are names or variables and numbers
//! otherwise.

use super::formula::{Arithmetic, Atom, Comparison, Expression, Formula, FormulaKind, Term, TypedVariable};
use crate::sexpr::{self, SExpr};
use crate::span::{SourceError, Span};

/// Parses one formula from `source`.
pub fn parse_formula(source: &str) -> Result<Formula, SourceError> {
    let expr = sexpr::read_one(source)?;
    Parser { source }.formula(&expr)
}

/// Parses a formula from an already-read s-expression of `source` (used by the PDDL parser).
pub fn formula_from_sexpr(source: &str, expr: &SExpr) -> Result<Formula, SourceError> {
    Parser { source }.formula(expr)
}

/// Parses a numeric expression from an already-read s-expression of `source`.
pub fn expression_from_sexpr(source: &str, expr: &SExpr) -> Result<Expression, SourceError> {
    Parser { source }.expression(expr)
}

/// Parses an atom `(predicate term…)` from an already-read s-expression of `source`.
pub fn atom_from_sexpr(source: &str, expr: &SExpr) -> Result<Atom, SourceError> {
    Parser { source }.atom(expr)
}

/// Parses a typed variable list `(?a ?b - t ?c)` (PDDL), from its items.
pub fn typed_variables(source: &str, items: &[SExpr]) -> Result<Vec<TypedVariable>, SourceError> {
    Parser { source }.typed_variables(items)
}

const FORMULA_EXPECTED: &str =
    "a formula: `(and …)`, `(or …)`, `(not …)`, `(imply …)`, `(forall …)`, `(exists …)`, a comparison or `(predicate args…)`";

struct Parser<'a> {
    source: &'a str,
}

impl Parser<'_> {
    fn error(&self, span: Span, expected: impl Into<String>) -> SourceError {
        SourceError::new(self.source, span, expected)
    }

    fn formula(&self, expr: &SExpr) -> Result<Formula, SourceError> {
        let span = expr.span();
        let Some(items) = expr.as_list() else {
            return Err(self.error(span, format!("{FORMULA_EXPECTED} in parentheses")));
        };
        let Some(head_expr) = items.first() else {
            return Err(self.error(span, FORMULA_EXPECTED));
        };
        let Some(head) = head_expr.as_atom() else {
            return Err(self.error(head_expr.span(), "a keyword or predicate name after `(`"));
        };
        let args = &items[1..];
        let kind = match head.to_ascii_lowercase().as_str() {
            "and" => FormulaKind::And(args.iter().map(|a| self.formula(a)).collect::<Result<_, _>>()?),
            "or" => FormulaKind::Or(args.iter().map(|a| self.formula(a)).collect::<Result<_, _>>()?),
            "not" => {
                let [inner] = args else { return Err(self.error(span, "`(not φ)` with exactly one formula")) };
                FormulaKind::Not(Box::new(self.formula(inner)?))
            }
            "imply" => {
                let [a, b] = args else { return Err(self.error(span, "`(imply φ ψ)` with exactly two formulas")) };
                FormulaKind::Imply(Box::new(self.formula(a)?), Box::new(self.formula(b)?))
            }
            keyword @ ("forall" | "exists") => {
                let [variables, body] = args else {
                    return Err(self.error(span, format!("`({keyword} (?x - type …) φ)`")));
                };
                let Some(variable_items) = variables.as_list() else {
                    return Err(self.error(variables.span(), "a parenthesised variable list like `(?x - type)`"));
                };
                let variables = self.typed_variables(variable_items)?;
                if variables.is_empty() {
                    return Err(self.error(span, "at least one quantified variable"));
                }
                let body = Box::new(self.formula(body)?);
                if keyword == "forall" { FormulaKind::Forall(variables, body) } else { FormulaKind::Exists(variables, body) }
            }
            "=" => self.equality(span, args)?,
            op @ ("<" | "<=" | ">" | ">=") => {
                let [a, b] = args else { return Err(self.error(span, format!("`({op} e₁ e₂)` with two numeric expressions"))) };
                let comparison = match op {
                    "<" => Comparison::Less,
                    "<=" => Comparison::LessOrEqual,
                    ">" => Comparison::Greater,
                    _ => Comparison::GreaterOrEqual,
                };
                FormulaKind::Compare(comparison, self.expression(a)?, self.expression(b)?)
            }
            "when" | "either" | "distance" | "+" | "-" | "*" | "/" => {
                return Err(self.error(head_expr.span(), FORMULA_EXPECTED));
            }
            _ => FormulaKind::Atom(self.atom(expr)?),
        };
        Ok(Formula { kind, span })
    }

    fn equality(&self, span: Span, args: &[SExpr]) -> Result<FormulaKind, SourceError> {
        let [a, b] = args else { return Err(self.error(span, "`(= a b)` with exactly two operands")) };
        let is_name = |e: &SExpr| e.as_atom().is_some_and(|text| text.parse::<f64>().is_err());
        if is_name(a) && is_name(b) {
            Ok(FormulaKind::Equal(self.term(a)?, self.term(b)?))
        } else {
            Ok(FormulaKind::Compare(Comparison::Equal, self.expression(a)?, self.expression(b)?))
        }
    }

    fn atom(&self, expr: &SExpr) -> Result<Atom, SourceError> {
        let items = expr.as_list().ok_or_else(|| self.error(expr.span(), "an atom `(predicate args…)`"))?;
        let Some((head, args)) = items.split_first() else {
            return Err(self.error(expr.span(), "an atom `(predicate args…)`"));
        };
        let predicate = head.as_atom().ok_or_else(|| self.error(head.span(), "a predicate name"))?;
        if predicate.starts_with('?') || predicate.parse::<f64>().is_ok() {
            return Err(self.error(head.span(), "a predicate name (not a variable or number)"));
        }
        let args = args.iter().map(|arg| self.term(arg)).collect::<Result<_, _>>()?;
        Ok(Atom { predicate: predicate.to_lowercase(), args, span: expr.span() })
    }

    fn term(&self, expr: &SExpr) -> Result<Term, SourceError> {
        match expr.as_atom() {
            Some(name) if name != "-" => Ok(Term { name: name.to_lowercase(), span: expr.span() }),
            _ => Err(self.error(expr.span(), "an object name or a `?variable`")),
        }
    }

    fn typed_variables(&self, items: &[SExpr]) -> Result<Vec<TypedVariable>, SourceError> {
        let mut variables: Vec<TypedVariable> = Vec::new();
        let mut untyped_from = 0;
        let mut index = 0;
        while index < items.len() {
            let item = &items[index];
            match item.as_atom() {
                Some("-") => {
                    let Some(type_expr) = items.get(index + 1) else {
                        return Err(self.error(item.span(), "a type name after `-`"));
                    };
                    if untyped_from == variables.len() {
                        return Err(self.error(item.span(), "a `?variable` before `- type`"));
                    }
                    let types = self.type_spec(type_expr)?;
                    for variable in &mut variables[untyped_from..] {
                        variable.types.clone_from(&types);
                    }
                    untyped_from = variables.len();
                    index += 2;
                }
                Some(name) if name.starts_with('?') && name.len() > 1 => {
                    variables.push(TypedVariable { name: name.to_lowercase(), types: Vec::new(), span: item.span() });
                    index += 1;
                }
                _ => return Err(self.error(item.span(), "a `?variable` or `- type`")),
            }
        }
        Ok(variables)
    }

    fn type_spec(&self, expr: &SExpr) -> Result<Vec<String>, SourceError> {
        if let Some(name) = expr.as_atom() {
            return Ok(vec![name.to_lowercase()]);
        }
        let items = expr.as_list().unwrap_or(&[]);
        match items.split_first() {
            Some((head, types)) if head.as_atom().is_some_and(|h| h.eq_ignore_ascii_case("either")) && !types.is_empty() => {
                types.iter().map(|ty| ty.as_atom().map(str::to_lowercase).ok_or_else(|| self.error(ty.span(), "a type name"))).collect()
            }
            _ => Err(self.error(expr.span(), "a type name or `(either type…)`")),
        }
    }

    fn expression(&self, expr: &SExpr) -> Result<Expression, SourceError> {
        let span = expr.span();
        if let Some(text) = expr.as_atom() {
            return match text.parse::<f64>() {
                Ok(value) if value.is_finite() => Ok(Expression::Number(value, span)),
                _ => Err(self.error(span, "a number or a parenthesised numeric expression like `(battery r1)`")),
            };
        }
        let items = expr.as_list().unwrap_or(&[]);
        let Some((head_expr, args)) = items.split_first() else {
            return Err(self.error(span, "a numeric expression"));
        };
        let Some(head) = head_expr.as_atom() else {
            return Err(self.error(head_expr.span(), "a function name or arithmetic operator"));
        };
        let op = match head {
            "+" => Some(Arithmetic::Add),
            "-" => Some(Arithmetic::Subtract),
            "*" => Some(Arithmetic::Multiply),
            "/" => Some(Arithmetic::Divide),
            _ => None,
        };
        if let Some(op) = op {
            return match args {
                [inner] if op == Arithmetic::Subtract => Ok(Expression::Negate(Box::new(self.expression(inner)?), span)),
                [a, b] => Ok(Expression::Binary(op, Box::new(self.expression(a)?), Box::new(self.expression(b)?), span)),
                _ => Err(self.error(span, format!("`({} e₁ e₂)` with two operands", op.symbol()))),
            };
        }
        if head.eq_ignore_ascii_case("distance") {
            let [a, b] = args else { return Err(self.error(span, "`(distance a b)` with two objects")) };
            return Ok(Expression::Distance(self.term(a)?, self.term(b)?, span));
        }
        if head.starts_with('?') || head.parse::<f64>().is_ok() {
            return Err(self.error(head_expr.span(), "a function name"));
        }
        let args = args.iter().map(|arg| self.term(arg)).collect::<Result<_, _>>()?;
        Ok(Expression::Fluent { function: head.to_lowercase(), args, span })
    }
}
