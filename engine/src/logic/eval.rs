//! Compiling formulas against a knowledge base's symbols, and evaluating them without allocating.

use super::formula::{Arithmetic, Comparison, Expression, Formula, FormulaKind, POSE_FUNCTION, Term, TypedVariable};
use crate::kb::{KnowledgeBase, Symbol};
use crate::span::{SourceError, Span};

/// A formula compiled for fast, allocation-free evaluation over a [`KnowledgeBase`].
///
/// Names are interned in the KB's symbol table at compile time; objects, atoms and fluents the
/// KB gains later are seen by later evaluations. Quantifiers read the KB's object lists of their
/// types at evaluation time.
#[derive(Clone, Debug)]
pub struct CompiledFormula {
    ops: Vec<Op>,
    /// Operand lists: children of `and`/`or`, and the `[head, args…]` terms of atoms/fluents.
    children: Vec<u32>,
    terms: Vec<TermRef>,
    types: Vec<Symbol>,
    exprs: Vec<ExprOp>,
    root: u32,
    parameter_count: usize,
    bindings: Vec<Symbol>,
    key: Vec<Symbol>,
    pose_function: Symbol,
}

#[derive(Clone, Copy, Debug)]
enum TermRef {
    Constant(Symbol),
    Variable(u16),
}

#[derive(Clone, Copy, Debug)]
struct Range {
    start: u32,
    len: u32,
}

impl Range {
    fn of(start: usize, end: usize) -> Self {
        Self { start: start as u32, len: (end - start) as u32 }
    }

    fn indices(self) -> std::ops::Range<usize> {
        self.start as usize..(self.start + self.len) as usize
    }
}

#[derive(Clone, Copy, Debug)]
enum Op {
    /// `terms[range]` = `[predicate, args…]`.
    Atom(Range),
    Equal(TermRef, TermRef),
    Not(u32),
    And(Range),
    Or(Range),
    Imply(u32, u32),
    Quantifier {
        universal: bool,
        slot: u16,
        types: Range,
        body: u32,
    },
    Compare(Comparison, u32, u32),
}

#[derive(Clone, Copy, Debug)]
enum ExprOp {
    Number(f64),
    /// `terms[range]` = `[function, args…]`.
    Fluent(Range),
    Distance(TermRef, TermRef),
    Binary(Arithmetic, u32, u32),
    Negate(u32),
}

impl CompiledFormula {
    /// Compiles `formula` (parsed from `source`, used for error messages) against `kb`.
    /// Every variable must be bound by a quantifier; every quantifier type must be declared.
    pub fn compile(formula: &Formula, source: &str, kb: &mut KnowledgeBase) -> Result<Self, SourceError> {
        Self::compile_with_parameters(formula, source, kb, &[])
    }

    /// Compiles with free `parameters` (e.g. `?o` of a PDDL action), bound at evaluation by
    /// [`CompiledFormula::evaluate_with`] in the given order.
    pub fn compile_with_parameters(
        formula: &Formula,
        source: &str,
        kb: &mut KnowledgeBase,
        parameters: &[&str],
    ) -> Result<Self, SourceError> {
        let pose_function = kb.intern(POSE_FUNCTION);
        let mut compiler = Compiler {
            source,
            kb,
            scope: parameters.iter().enumerate().map(|(slot, name)| (name.to_lowercase(), slot as u16)).collect(),
            max_slots: parameters.len(),
            max_key: 1,
            program: CompiledFormula {
                ops: Vec::new(),
                children: Vec::new(),
                terms: Vec::new(),
                types: Vec::new(),
                exprs: Vec::new(),
                root: 0,
                parameter_count: parameters.len(),
                bindings: Vec::new(),
                key: Vec::new(),
                pose_function,
            },
        };
        let root = compiler.formula(formula)?;
        let (max_slots, max_key) = (compiler.max_slots, compiler.max_key);
        let mut program = compiler.program;
        program.root = root;
        program.bindings = vec![Symbol(0); max_slots];
        program.key = Vec::with_capacity(max_key);
        Ok(program)
    }

    /// Evaluates a formula without parameters. Does not allocate.
    pub fn evaluate(&mut self, kb: &KnowledgeBase) -> bool {
        self.evaluate_with(kb, &[])
    }

    /// Evaluates with parameter values (symbols of `kb`), in the order given at compile time.
    /// Missing parameters are treated as an unknown object. Does not allocate.
    pub fn evaluate_with(&mut self, kb: &KnowledgeBase, parameters: &[Symbol]) -> bool {
        for (slot, value) in self.bindings.iter_mut().take(self.parameter_count).enumerate() {
            *value = parameters.get(slot).copied().unwrap_or(Symbol(u32::MAX));
        }
        let mut state = EvalState { bindings: std::mem::take(&mut self.bindings), key: std::mem::take(&mut self.key) };
        let result = self.eval(self.root, kb, &mut state);
        self.bindings = state.bindings;
        self.key = state.key;
        result
    }

    fn eval(&self, op: u32, kb: &KnowledgeBase, state: &mut EvalState) -> bool {
        match self.ops[op as usize] {
            Op::Atom(range) => {
                state.key.clear();
                for &term in &self.terms[range.indices()] {
                    state.key.push(resolve(term, &state.bindings));
                }
                kb.holds_ids(&state.key)
            }
            Op::Equal(a, b) => resolve(a, &state.bindings) == resolve(b, &state.bindings),
            Op::Not(inner) => !self.eval(inner, kb, state),
            Op::And(range) => self.children[range.indices()].iter().all(|&child| self.eval(child, kb, state)),
            Op::Or(range) => self.children[range.indices()].iter().any(|&child| self.eval(child, kb, state)),
            Op::Imply(a, b) => !self.eval(a, kb, state) || self.eval(b, kb, state),
            Op::Quantifier { universal, slot, types, body } => {
                for &ty in &self.types[types.indices()] {
                    for &object in kb.objects_of_type_ids(ty) {
                        state.bindings[slot as usize] = object;
                        if self.eval(body, kb, state) != universal {
                            return !universal;
                        }
                    }
                }
                universal
            }
            Op::Compare(comparison, a, b) => {
                let left = self.number(a, kb, state);
                let right = self.number(b, kb, state);
                comparison.apply(left, right)
            }
        }
    }

    fn number(&self, expr: u32, kb: &KnowledgeBase, state: &mut EvalState) -> f64 {
        match self.exprs[expr as usize] {
            ExprOp::Number(value) => value,
            ExprOp::Fluent(range) => {
                state.key.clear();
                for &term in &self.terms[range.indices()] {
                    state.key.push(resolve(term, &state.bindings));
                }
                kb.fluent_ids(&state.key).unwrap_or(f64::NAN)
            }
            ExprOp::Distance(a, b) => {
                let pose_a = self.pose_of(resolve(a, &state.bindings), kb, state);
                let pose_b = self.pose_of(resolve(b, &state.bindings), kb, state);
                match (pose_a, pose_b) {
                    (Some(a), Some(b)) => (a.translation.vector - b.translation.vector).norm(),
                    _ => f64::NAN,
                }
            }
            ExprOp::Binary(op, a, b) => {
                let left = self.number(a, kb, state);
                let right = self.number(b, kb, state);
                op.apply(left, right)
            }
            ExprOp::Negate(inner) => -self.number(inner, kb, state),
        }
    }

    fn pose_of(&self, object: Symbol, kb: &KnowledgeBase, state: &mut EvalState) -> Option<nalgebra::Isometry3<f64>> {
        state.key.clear();
        state.key.push(self.pose_function);
        state.key.push(object);
        kb.pose_ids(&state.key)
    }
}

struct EvalState {
    bindings: Vec<Symbol>,
    key: Vec<Symbol>,
}

fn resolve(term: TermRef, bindings: &[Symbol]) -> Symbol {
    match term {
        TermRef::Constant(symbol) => symbol,
        TermRef::Variable(slot) => bindings[slot as usize],
    }
}

struct Compiler<'a> {
    source: &'a str,
    kb: &'a mut KnowledgeBase,
    scope: Vec<(String, u16)>,
    max_slots: usize,
    max_key: usize,
    program: CompiledFormula,
}

impl Compiler<'_> {
    fn push_op(&mut self, op: Op) -> u32 {
        self.program.ops.push(op);
        (self.program.ops.len() - 1) as u32
    }

    fn push_expr(&mut self, expr: ExprOp) -> u32 {
        self.program.exprs.push(expr);
        (self.program.exprs.len() - 1) as u32
    }

    fn formula(&mut self, formula: &Formula) -> Result<u32, SourceError> {
        let op = match &formula.kind {
            FormulaKind::Atom(atom) => {
                let range = self.key(&atom.predicate, &atom.args)?;
                Op::Atom(range)
            }
            FormulaKind::Equal(a, b) => Op::Equal(self.term(a)?, self.term(b)?),
            FormulaKind::Not(inner) => Op::Not(self.formula(inner)?),
            FormulaKind::And(items) | FormulaKind::Or(items) => {
                let compiled = items.iter().map(|item| self.formula(item)).collect::<Result<Vec<_>, _>>()?;
                let start = self.program.children.len();
                self.program.children.extend(compiled);
                let range = Range::of(start, self.program.children.len());
                if matches!(formula.kind, FormulaKind::And(_)) { Op::And(range) } else { Op::Or(range) }
            }
            FormulaKind::Imply(a, b) => Op::Imply(self.formula(a)?, self.formula(b)?),
            FormulaKind::Forall(variables, body) => return self.quantifier(true, variables, body),
            FormulaKind::Exists(variables, body) => return self.quantifier(false, variables, body),
            FormulaKind::Compare(comparison, a, b) => Op::Compare(*comparison, self.expression(a)?, self.expression(b)?),
        };
        Ok(self.push_op(op))
    }

    /// `(forall (?a ?b) φ)` compiles to nested single-variable quantifiers.
    fn quantifier(&mut self, universal: bool, variables: &[TypedVariable], body: &Formula) -> Result<u32, SourceError> {
        let scope_len = self.scope.len();
        let mut headers = Vec::with_capacity(variables.len());
        for variable in variables {
            let types = if variable.types.is_empty() { vec![crate::kb::OBJECT_TYPE.to_owned()] } else { variable.types.clone() };
            let start = self.program.types.len();
            for ty in &types {
                let symbol = self
                    .kb
                    .type_symbol(ty)
                    .map_err(|_| SourceError::new(self.source, variable.span, format!("a declared type (`{ty}` is unknown)")))?;
                self.program.types.push(symbol);
            }
            let slot = self.scope.len() as u16;
            self.scope.push((variable.name.clone(), slot));
            self.max_slots = self.max_slots.max(self.scope.len());
            headers.push((slot, Range::of(start, self.program.types.len())));
        }
        let mut inner = self.formula(body)?;
        for (slot, types) in headers.into_iter().rev() {
            inner = self.push_op(Op::Quantifier { universal, slot, types, body: inner });
        }
        self.scope.truncate(scope_len);
        Ok(inner)
    }

    fn key(&mut self, head: &str, args: &[Term]) -> Result<Range, SourceError> {
        let mut refs = Vec::with_capacity(args.len() + 1);
        refs.push(TermRef::Constant(self.kb.intern(head)));
        for arg in args {
            refs.push(self.term(arg)?);
        }
        self.max_key = self.max_key.max(refs.len()).max(2);
        let start = self.program.terms.len();
        self.program.terms.extend(refs);
        Ok(Range::of(start, self.program.terms.len()))
    }

    fn term(&mut self, term: &Term) -> Result<TermRef, SourceError> {
        if term.is_variable() {
            return self
                .scope
                .iter()
                .rev()
                .find(|(name, _)| *name == term.name)
                .map(|&(_, slot)| TermRef::Variable(slot))
                .ok_or_else(|| self.unbound(term.span, &term.name));
        }
        Ok(TermRef::Constant(self.kb.intern(&term.name)))
    }

    fn unbound(&self, span: Span, name: &str) -> SourceError {
        SourceError::new(self.source, span, format!("a variable bound by `forall`/`exists` (`{name}` is unbound)"))
    }

    fn expression(&mut self, expr: &Expression) -> Result<u32, SourceError> {
        let op = match expr {
            Expression::Number(value, _) => ExprOp::Number(*value),
            Expression::Fluent { function, args, .. } => ExprOp::Fluent(self.key(function, args)?),
            Expression::Distance(a, b, _) => ExprOp::Distance(self.term(a)?, self.term(b)?),
            Expression::Binary(op, a, b, _) => ExprOp::Binary(*op, self.expression(a)?, self.expression(b)?),
            Expression::Negate(inner, _) => ExprOp::Negate(self.expression(inner)?),
        };
        Ok(self.push_expr(op))
    }
}
