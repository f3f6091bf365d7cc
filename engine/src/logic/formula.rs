//! The abstract syntax of first-order-logic conditions (PDDL goal descriptions plus built-ins).

use std::fmt;

use crate::span::Span;

/// A formula with the span of its source text.
///
/// `PartialEq` on the logic AST ([`Formula`], [`Atom`], [`Term`], [`TypedVariable`],
/// [`Expression`]) is structural and ignores spans.
#[derive(Clone, Debug)]
pub struct Formula {
    /// What the formula is.
    pub kind: FormulaKind,
    /// Where it was written (empty for constructed formulas).
    pub span: Span,
}

/// The formula constructors. Equality ignores spans (see [`Formula`]'s `PartialEq`).
#[derive(Clone, Debug, PartialEq)]
pub enum FormulaKind {
    /// Conjunction; `(and)` is true.
    And(Vec<Formula>),
    /// Disjunction; `(or)` is false.
    Or(Vec<Formula>),
    /// Negation.
    Not(Box<Formula>),
    /// Implication `(imply φ ψ)` ≡ `(or (not φ) ψ)`.
    Imply(Box<Formula>, Box<Formula>),
    /// Universal quantification over the KB's objects of the variables' types.
    Forall(Vec<TypedVariable>, Box<Formula>),
    /// Existential quantification over the KB's objects of the variables' types.
    Exists(Vec<TypedVariable>, Box<Formula>),
    /// A predicate atom `(p t…)`.
    Atom(Atom),
    /// Object equality `(= t₁ t₂)`.
    Equal(Term, Term),
    /// A numeric comparison `(< e₁ e₂)`, `(<= …)`, `(> …)`, `(>= …)`, `(= …)`.
    Compare(Comparison, Expression, Expression),
}

/// A predicate applied to terms: `(at ?o l1)`.
#[derive(Clone, Debug)]
pub struct Atom {
    /// The predicate name (lower-cased).
    pub predicate: String,
    /// Its arguments.
    pub args: Vec<Term>,
    /// Where.
    pub span: Span,
}

/// A variable (`?x`) or an object constant (`red`).
#[derive(Clone, Debug)]
pub struct Term {
    /// The name, lower-cased; variables keep their `?`.
    pub name: String,
    /// Where.
    pub span: Span,
}

impl Term {
    /// A term with no source span.
    pub fn new(name: impl Into<String>) -> Self {
        Self { name: name.into().to_lowercase(), span: Span::default() }
    }

    /// `true` for `?variables`.
    pub fn is_variable(&self) -> bool {
        self.name.starts_with('?')
    }
}

/// A quantified variable with its type(s): `?c - cube`, `?x - (either a b)`, or untyped.
#[derive(Clone, Debug)]
pub struct TypedVariable {
    /// The variable, with `?`.
    pub name: String,
    /// The types it ranges over (their union); empty means `object`.
    pub types: Vec<String>,
    /// Where the variable name is.
    pub span: Span,
}

/// Numeric comparison operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Comparison {
    /// `<`
    Less,
    /// `<=`
    LessOrEqual,
    /// `>`
    Greater,
    /// `>=`
    GreaterOrEqual,
    /// `=`
    Equal,
}

impl Comparison {
    /// The operator symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            Self::Less => "<",
            Self::LessOrEqual => "<=",
            Self::Greater => ">",
            Self::GreaterOrEqual => ">=",
            Self::Equal => "=",
        }
    }

    /// Applies the comparison; any NaN (an undefined fluent or pose) makes it false.
    pub fn apply(self, left: f64, right: f64) -> bool {
        match self {
            Self::Less => left < right,
            Self::LessOrEqual => left <= right,
            Self::Greater => left > right,
            Self::GreaterOrEqual => left >= right,
            // PDDL `=` on numbers is exact equality.
            #[allow(clippy::float_cmp)]
            Self::Equal => left == right,
        }
    }
}

/// Arithmetic operators of numeric expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arithmetic {
    /// `+`
    Add,
    /// `-`
    Subtract,
    /// `*`
    Multiply,
    /// `/`
    Divide,
}

impl Arithmetic {
    /// The operator symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            Self::Add => "+",
            Self::Subtract => "-",
            Self::Multiply => "*",
            Self::Divide => "/",
        }
    }

    /// Applies the operator.
    pub fn apply(self, left: f64, right: f64) -> f64 {
        match self {
            Self::Add => left + right,
            Self::Subtract => left - right,
            Self::Multiply => left * right,
            Self::Divide => left / right,
        }
    }
}

/// A numeric expression.
#[derive(Clone, Debug)]
pub enum Expression {
    /// A literal.
    Number(f64, Span),
    /// A fluent `(f t…)` of the KB; undefined fluents are NaN.
    Fluent {
        /// Function name (lower-cased).
        function: String,
        /// Arguments.
        args: Vec<Term>,
        /// Where.
        span: Span,
    },
    /// Built-in `(distance a b)`: the Euclidean distance in metres between the translations of
    /// `(pose a)` and `(pose b)`; NaN if either pose is undefined.
    Distance(Term, Term, Span),
    /// `(op e₁ e₂)`.
    Binary(Arithmetic, Box<Expression>, Box<Expression>, Span),
    /// Unary minus `(- e)`.
    Negate(Box<Expression>, Span),
}

/// The name of the pose-valued function that `(distance a b)` reads.
pub const POSE_FUNCTION: &str = "pose";

impl fmt::Display for Term {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name)
    }
}

impl fmt::Display for Atom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.predicate)?;
        for arg in &self.args {
            write!(f, " {arg}")?;
        }
        f.write_str(")")
    }
}

impl fmt::Display for Expression {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Number(value, _) => write!(f, "{value}"),
            Self::Fluent { function, args, .. } => {
                write!(f, "({function}")?;
                for arg in args {
                    write!(f, " {arg}")?;
                }
                f.write_str(")")
            }
            Self::Distance(a, b, _) => write!(f, "(distance {a} {b})"),
            Self::Binary(op, left, right, _) => write!(f, "({} {left} {right})", op.symbol()),
            Self::Negate(inner, _) => write!(f, "(- {inner})"),
        }
    }
}

fn write_variables(f: &mut fmt::Formatter<'_>, variables: &[TypedVariable]) -> fmt::Result {
    f.write_str("(")?;
    for (index, variable) in variables.iter().enumerate() {
        if index > 0 {
            f.write_str(" ")?;
        }
        f.write_str(&variable.name)?;
        // Write the type after the last variable of a run of equally typed ones: `?a ?b - t`.
        let last_of_group = variables.get(index + 1).is_none_or(|next| next.types != variable.types);
        if last_of_group {
            match variable.types.as_slice() {
                // Untyped variables may only trail a list; earlier ones need an explicit type.
                [] if variables[index + 1..].iter().any(|later| !later.types.is_empty()) => f.write_str(" - object")?,
                [] => {}
                [ty] => write!(f, " - {ty}")?,
                types => write!(f, " - (either {})", types.join(" "))?,
            }
        }
    }
    f.write_str(")")
}

impl fmt::Display for Formula {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.kind {
            FormulaKind::And(items) | FormulaKind::Or(items) => {
                f.write_str(if matches!(self.kind, FormulaKind::And(_)) { "(and" } else { "(or" })?;
                for item in items {
                    write!(f, " {item}")?;
                }
                f.write_str(")")
            }
            FormulaKind::Not(inner) => write!(f, "(not {inner})"),
            FormulaKind::Imply(a, b) => write!(f, "(imply {a} {b})"),
            FormulaKind::Forall(variables, body) | FormulaKind::Exists(variables, body) => {
                f.write_str(if matches!(self.kind, FormulaKind::Forall(..)) { "(forall " } else { "(exists " })?;
                write_variables(f, variables)?;
                write!(f, " {body})")
            }
            FormulaKind::Atom(atom) => write!(f, "{atom}"),
            FormulaKind::Equal(a, b) => write!(f, "(= {a} {b})"),
            FormulaKind::Compare(op, a, b) => write!(f, "({} {a} {b})", op.symbol()),
        }
    }
}

// Structural equality: everything but spans (so `parse(print(ast)) == ast` can be tested).

impl PartialEq for Formula {
    fn eq(&self, other: &Self) -> bool {
        self.kind == other.kind
    }
}

impl PartialEq for Atom {
    fn eq(&self, other: &Self) -> bool {
        self.predicate == other.predicate && self.args == other.args
    }
}

impl PartialEq for Term {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

impl PartialEq for TypedVariable {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name && self.types == other.types
    }
}

impl PartialEq for Expression {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            // Numbers as parsed: exact equality is the structural comparison wanted here.
            #[allow(clippy::float_cmp)]
            (Self::Number(a, _), Self::Number(b, _)) => a == b,
            (Self::Fluent { function: f, args: a, .. }, Self::Fluent { function: g, args: b, .. }) => f == g && a == b,
            (Self::Distance(a1, b1, _), Self::Distance(a2, b2, _)) => a1 == a2 && b1 == b2,
            (Self::Binary(op1, l1, r1, _), Self::Binary(op2, l2, r2, _)) => op1 == op2 && l1 == l2 && r1 == r2,
            (Self::Negate(a, _), Self::Negate(b, _)) => a == b,
            _ => false,
        }
    }
}

impl Formula {
    /// A formula without a source span.
    pub fn new(kind: FormulaKind) -> Self {
        Self { kind, span: Span::default() }
    }

    /// The atoms occurring in the formula, in order of appearance.
    pub fn atoms(&self) -> Vec<&Atom> {
        let mut atoms = Vec::new();
        let mut stack = vec![self];
        while let Some(formula) = stack.pop() {
            match &formula.kind {
                FormulaKind::And(items) | FormulaKind::Or(items) => stack.extend(items.iter().rev()),
                FormulaKind::Not(inner) | FormulaKind::Forall(_, inner) | FormulaKind::Exists(_, inner) => stack.push(inner),
                FormulaKind::Imply(a, b) => {
                    stack.push(b);
                    stack.push(a);
                }
                FormulaKind::Atom(atom) => atoms.push(atom),
                FormulaKind::Equal(..) | FormulaKind::Compare(..) => {}
            }
        }
        atoms
    }

    /// The variables used outside every quantifier that binds them, each once, in order of
    /// appearance (a condition with one cannot be evaluated).
    pub fn unbound_variables(&self) -> Vec<&Term> {
        let mut found: Vec<&Term> = Vec::new();
        let mut bound: Vec<&str> = Vec::new();
        self.collect_unbound(&mut bound, &mut found);
        found
    }

    fn collect_unbound<'a>(&'a self, bound: &mut Vec<&'a str>, found: &mut Vec<&'a Term>) {
        let mut term = |term: &'a Term, bound: &[&str]| {
            if term.is_variable() && !bound.contains(&term.name.as_str()) && !found.iter().any(|seen| seen.name == term.name) {
                found.push(term);
            }
        };
        match &self.kind {
            FormulaKind::And(items) | FormulaKind::Or(items) => items.iter().for_each(|item| item.collect_unbound(bound, found)),
            FormulaKind::Not(inner) => inner.collect_unbound(bound, found),
            FormulaKind::Imply(a, b) => {
                a.collect_unbound(bound, found);
                b.collect_unbound(bound, found);
            }
            FormulaKind::Forall(variables, body) | FormulaKind::Exists(variables, body) => {
                let before = bound.len();
                bound.extend(variables.iter().map(|variable| variable.name.as_str()));
                body.collect_unbound(bound, found);
                bound.truncate(before);
            }
            FormulaKind::Atom(atom) => atom.args.iter().for_each(|arg| term(arg, bound)),
            FormulaKind::Equal(a, b) => {
                term(a, bound);
                term(b, bound);
            }
            FormulaKind::Compare(_, left, right) => {
                let mut terms = Vec::new();
                left.terms(&mut terms);
                right.terms(&mut terms);
                for arg in terms {
                    term(arg, bound);
                }
            }
        }
    }

    /// The types the quantifiers range over, with the variable declaring each.
    pub fn quantified_types(&self) -> Vec<(&str, &TypedVariable)> {
        let mut types = Vec::new();
        let mut stack = vec![self];
        while let Some(formula) = stack.pop() {
            match &formula.kind {
                FormulaKind::And(items) | FormulaKind::Or(items) => stack.extend(items.iter().rev()),
                FormulaKind::Not(inner) => stack.push(inner),
                FormulaKind::Imply(a, b) => {
                    stack.push(b);
                    stack.push(a);
                }
                FormulaKind::Forall(variables, body) | FormulaKind::Exists(variables, body) => {
                    types.extend(variables.iter().flat_map(|variable| variable.types.iter().map(move |ty| (ty.as_str(), variable))));
                    stack.push(body);
                }
                FormulaKind::Atom(_) | FormulaKind::Equal(..) | FormulaKind::Compare(..) => {}
            }
        }
        types
    }
}

impl Expression {
    /// The terms an expression reads (fluent arguments, `distance` operands).
    fn terms<'a>(&'a self, out: &mut Vec<&'a Term>) {
        match self {
            Self::Number(..) => {}
            Self::Fluent { args, .. } => out.extend(args),
            Self::Distance(a, b, _) => out.extend([a, b]),
            Self::Binary(_, a, b, _) => {
                a.terms(out);
                b.terms(out);
            }
            Self::Negate(inner, _) => inner.terms(out),
        }
    }
}
