//! Grounding FOL formulas into propositional formulas over the finite KB (closed world, thesis
//! ch. 2.3: with finitely many objects, quantifiers expand to finite conjunctions/disjunctions
//! and satisfiability becomes decidable).

use std::collections::BTreeMap;

use rustc_hash::FxHashMap;

use super::numeric::{BoundPoint, Threshold, bound_literals, constant_value, flipped};
use crate::kb::KnowledgeBase;
use crate::logic::{Comparison, Expression, Formula, FormulaKind, Term, TypedVariable};
use crate::model::ModelAtom;

/// Index of a propositional variable.
pub type Var = u32;

/// A propositional formula.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Prop {
    /// ⊤.
    True,
    /// ⊥.
    False,
    /// A variable.
    Var(Var),
    /// ¬.
    Not(Box<Prop>),
    /// ∧.
    And(Vec<Prop>),
    /// ∨.
    Or(Vec<Prop>),
}

impl Prop {
    /// `¬self`, simplifying constants and double negation.
    #[must_use]
    pub fn negate(self) -> Prop {
        match self {
            Prop::True => Prop::False,
            Prop::False => Prop::True,
            Prop::Not(inner) => *inner,
            other => Prop::Not(Box::new(other)),
        }
    }

    /// Conjunction with constant folding.
    pub fn and(items: Vec<Prop>) -> Prop {
        let mut kept = Vec::with_capacity(items.len());
        for item in items {
            match item {
                Prop::True => {}
                Prop::False => return Prop::False,
                Prop::And(inner) => kept.extend(inner),
                other => kept.push(other),
            }
        }
        match kept.len() {
            0 => Prop::True,
            1 => kept.pop().unwrap_or(Prop::True),
            _ => Prop::And(kept),
        }
    }

    /// Disjunction with constant folding.
    pub fn or(items: Vec<Prop>) -> Prop {
        let mut kept = Vec::with_capacity(items.len());
        for item in items {
            match item {
                Prop::False => {}
                Prop::True => return Prop::True,
                Prop::Or(inner) => kept.extend(inner),
                other => kept.push(other),
            }
        }
        match kept.len() {
            0 => Prop::False,
            1 => kept.pop().unwrap_or(Prop::False),
            _ => Prop::Or(kept),
        }
    }

    /// The variables occurring in the formula (sorted, unique).
    pub fn variables(&self) -> Vec<Var> {
        let mut out = Vec::new();
        let mut stack = vec![self];
        while let Some(prop) = stack.pop() {
            match prop {
                Prop::Var(v) => out.push(*v),
                Prop::Not(inner) => stack.push(inner),
                Prop::And(items) | Prop::Or(items) => stack.extend(items.iter()),
                Prop::True | Prop::False => {}
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Evaluates under an assignment (`assignment(v)` is the value of variable `v`).
    pub fn evaluate(&self, assignment: &dyn Fn(Var) -> bool) -> bool {
        match self {
            Prop::True => true,
            Prop::False => false,
            Prop::Var(v) => assignment(*v),
            Prop::Not(inner) => !inner.evaluate(assignment),
            Prop::And(items) => items.iter().all(|item| item.evaluate(assignment)),
            Prop::Or(items) => items.iter().any(|item| item.evaluate(assignment)),
        }
    }
}

/// What a propositional variable stands for.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum StateKey {
    /// A ground atom of the state.
    Atom(ModelAtom),
    /// A point of a numeric quantity's order chain, `quantity ≥ c` or `quantity > c`
    /// ([`super::numeric`]).
    Bound {
        /// The quantity's canonical text, e.g. `(fuel truck1)` or `(distance tcp nut)`.
        quantity: String,
        /// The point.
        point: BoundPoint,
    },
    /// The quantity has a value (none of the fluents it reads is undefined).
    Defined {
        /// The quantity's canonical text.
        quantity: String,
    },
    /// A numeric comparison or other test the encoder cannot decide, by its canonical text
    /// (what it reads is kept in [`AtomTable::reads`]).
    Opaque {
        /// Canonical text.
        text: String,
    },
}

/// The table of propositional variables: ground atoms and opaque tests.
#[derive(Clone, Debug, Default)]
pub struct AtomTable {
    keys: Vec<StateKey>,
    index: FxHashMap<StateKey, Var>,
    /// For opaque and numeric variables: the fluent terms (as atoms named `(f args)`) they read.
    reads: BTreeMap<Var, Vec<ModelAtom>>,
}

impl AtomTable {
    /// The variable of a ground atom (allocated on first use).
    pub fn atom(&mut self, atom: &ModelAtom) -> Var {
        self.intern(StateKey::Atom(atom.clone()))
    }

    /// An opaque variable for a test the encoder cannot decide (numeric comparisons,
    /// quantifiers over unknown types); `reads` lists the fluents it depends on.
    pub fn opaque(&mut self, text: String, reads: Vec<ModelAtom>) -> Var {
        let var = self.intern(StateKey::Opaque { text });
        self.reads.entry(var).or_insert(reads);
        var
    }

    /// The variable of the bound point `quantity ≥ c` / `quantity > c`; `reads` lists the
    /// fluents the quantity depends on.
    pub fn bound(&mut self, quantity: &str, point: BoundPoint, reads: Vec<ModelAtom>) -> Var {
        let var = self.intern(StateKey::Bound { quantity: quantity.to_owned(), point });
        self.reads.entry(var).or_insert(reads);
        var
    }

    /// The variable of "`quantity` is defined".
    pub fn defined(&mut self, quantity: &str, reads: Vec<ModelAtom>) -> Var {
        let var = self.intern(StateKey::Defined { quantity: quantity.to_owned() });
        self.reads.entry(var).or_insert(reads);
        var
    }

    /// What `var` stands for.
    pub fn key(&self, var: Var) -> Option<&StateKey> {
        self.keys.get(var as usize)
    }

    /// The fluents an opaque or numeric variable reads (empty for atoms).
    pub fn reads(&self, var: Var) -> &[ModelAtom] {
        self.reads.get(&var).map_or(&[], Vec::as_slice)
    }

    /// Number of variables.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// `true` if no variable was allocated.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// The text of a variable: `(at p1 l1)` or the opaque test.
    pub fn describe(&self, var: Var) -> String {
        match self.key(var) {
            Some(StateKey::Atom(atom)) => atom.to_string(),
            Some(StateKey::Bound { quantity, point }) => format!("({} {quantity} {})", point.symbol(), point.threshold),
            Some(StateKey::Defined { quantity }) => format!("{quantity} is defined"),
            Some(StateKey::Opaque { text }) => text.clone(),
            None => format!("v{var}"),
        }
    }

    fn intern(&mut self, key: StateKey) -> Var {
        if let Some(&var) = self.index.get(&key) {
            return var;
        }
        let var = self.keys.len() as Var;
        self.keys.push(key.clone());
        self.index.insert(key, var);
        var
    }
}

/// The finite universe quantifiers range over: objects by type (including subtypes).
#[derive(Clone, Debug, Default, Hash)]
pub struct Universe {
    by_type: BTreeMap<String, Vec<String>>,
}

impl Universe {
    /// The objects and types of a knowledge base.
    pub fn from_kb(kb: &KnowledgeBase) -> Self {
        let mut by_type: BTreeMap<String, Vec<String>> = BTreeMap::new();
        let types: Vec<String> = kb.types().map(|(ty, _)| ty.to_owned()).collect();
        for ty in types {
            let Ok(symbol) = kb.type_symbol(&ty) else { continue };
            let objects = kb.objects_of_type_ids(symbol).iter().map(|&o| kb.name(o).to_owned()).collect();
            by_type.insert(ty, objects);
        }
        Self { by_type }
    }

    /// Adds `object` to the objects of `ty` (once).
    pub fn insert(&mut self, ty: &str, object: &str) {
        let objects = self.by_type.entry(ty.to_lowercase()).or_default();
        let object = object.to_lowercase();
        if !objects.contains(&object) {
            objects.push(object);
        }
    }

    /// Objects of `ty` (and subtypes); `None` if the type is unknown.
    pub fn objects(&self, ty: &str) -> Option<&[String]> {
        self.by_type.get(ty).map(Vec::as_slice)
    }

    /// `true` if the object belongs to `ty`.
    pub fn has(&self, ty: &str, object: &str) -> bool {
        self.by_type.get(ty).is_some_and(|objects| objects.iter().any(|o| o == object))
    }

    /// `true` if there are no types at all (no KB was given).
    pub fn is_empty(&self) -> bool {
        self.by_type.is_empty()
    }
}

/// Grounds `formula` into a propositional formula. Free variables take their values from
/// `bindings`; comparisons of a quantity with a constant become bound points
/// ([`super::numeric`]); unbound variables, unknown types and other numeric tests become
/// opaque variables (an over-approximation: a result of "unsatisfiable" stays sound).
///
/// At most `max_atoms` atom occurrences are produced (quantifiers over many objects multiply
/// them); beyond that grounding stops and `Err` gives the count reached.
pub fn ground(
    formula: &Formula,
    universe: &Universe,
    atoms: &mut AtomTable,
    bindings: &BTreeMap<String, String>,
    max_atoms: usize,
) -> Result<Prop, u64> {
    let mut grounder = Grounder { universe, atoms, bindings: bindings.clone(), produced: 0, max_atoms };
    let prop = grounder.formula(formula);
    if grounder.produced > max_atoms { Err(grounder.produced as u64) } else { Ok(prop) }
}

struct Grounder<'a> {
    universe: &'a Universe,
    atoms: &'a mut AtomTable,
    bindings: BTreeMap<String, String>,
    /// Atom occurrences produced so far; once over `max_atoms` nothing more is expanded.
    produced: usize,
    max_atoms: usize,
}

impl Grounder<'_> {
    fn term(&self, term: &Term) -> Option<String> {
        if term.is_variable() { self.bindings.get(&term.name).cloned() } else { Some(term.name.clone()) }
    }

    /// Counts one atom occurrence; `false` once the budget is spent.
    fn spend(&mut self) -> bool {
        self.produced = self.produced.saturating_add(1);
        self.produced <= self.max_atoms
    }

    fn formula(&mut self, formula: &Formula) -> Prop {
        if self.produced > self.max_atoms {
            return Prop::True;
        }
        match &formula.kind {
            FormulaKind::And(items) => Prop::and(items.iter().map(|item| self.formula(item)).collect()),
            FormulaKind::Or(items) => Prop::or(items.iter().map(|item| self.formula(item)).collect()),
            FormulaKind::Not(inner) => self.formula(inner).negate(),
            FormulaKind::Imply(a, b) => {
                let a = self.formula(a).negate();
                let b = self.formula(b);
                Prop::or(vec![a, b])
            }
            FormulaKind::Forall(variables, body) => self.quantifier(true, variables, body),
            FormulaKind::Exists(variables, body) => self.quantifier(false, variables, body),
            FormulaKind::Atom(_) | FormulaKind::Equal(..) | FormulaKind::Compare(..) if !self.spend() => Prop::True,
            FormulaKind::Atom(atom) => {
                let args: Option<Vec<String>> = atom.args.iter().map(|term| self.term(term)).collect();
                match args {
                    Some(args) => Prop::Var(self.atoms.atom(&ModelAtom { predicate: atom.predicate.clone(), args })),
                    None => self.opaque(formula, Vec::new()),
                }
            }
            FormulaKind::Equal(a, b) => match (self.term(a), self.term(b)) {
                (Some(a), Some(b)) => {
                    if a == b {
                        Prop::True
                    } else {
                        Prop::False
                    }
                }
                _ => self.opaque(formula, Vec::new()),
            },
            FormulaKind::Compare(op, left, right) => match (constant_value(left), constant_value(right)) {
                (Some(a), Some(b)) => {
                    if op.apply(a, b) {
                        Prop::True
                    } else {
                        Prop::False
                    }
                }
                (None, Some(c)) if self.is_ground(left) => self.comparison(*op, left, c),
                (Some(c), None) if self.is_ground(right) => self.comparison(flipped(*op), right, c),
                _ => {
                    let mut reads = Vec::new();
                    self.fluents(left, &mut reads);
                    self.fluents(right, &mut reads);
                    self.opaque(formula, reads)
                }
            },
        }
    }

    /// `quantity op c` in the order encoding: defined, and the bound points it needs.
    fn comparison(&mut self, op: Comparison, quantity: &Expression, c: f64) -> Prop {
        let Some(threshold) = Threshold::new(c) else { return Prop::False };
        let text = self.substituted(&quantity.to_string());
        let mut reads = Vec::new();
        self.fluents(quantity, &mut reads);
        reads.sort();
        reads.dedup();
        let literals = bound_literals(op, threshold);
        let mut parts = vec![Prop::Var(self.atoms.defined(&text, reads.clone()))];
        for point in literals.holds {
            parts.push(Prop::Var(self.atoms.bound(&text, point, reads.clone())));
        }
        for point in literals.fails {
            parts.push(Prop::Var(self.atoms.bound(&text, point, reads.clone())).negate());
        }
        Prop::and(parts)
    }

    /// `true` if every variable in the expression is bound (the quantity is one ground term).
    fn is_ground(&self, expression: &Expression) -> bool {
        let bound = |term: &Term| !term.is_variable() || self.bindings.contains_key(&term.name);
        match expression {
            Expression::Number(..) => true,
            Expression::Fluent { args, .. } => args.iter().all(bound),
            Expression::Distance(a, b, _) => bound(a) && bound(b),
            Expression::Binary(_, a, b, _) => self.is_ground(a) && self.is_ground(b),
            Expression::Negate(inner, _) => self.is_ground(inner),
        }
    }

    fn quantifier(&mut self, universal: bool, variables: &[TypedVariable], body: &Formula) -> Prop {
        let Some((first, rest)) = variables.split_first() else { return self.formula(body) };
        let types = if first.types.is_empty() { vec![crate::kb::OBJECT_TYPE.to_owned()] } else { first.types.clone() };
        let mut objects: Vec<String> = Vec::new();
        for ty in &types {
            if let Some(list) = self.universe.objects(ty) {
                objects.extend(list.iter().cloned());
            } else {
                let text = format!("({} ({} - {ty}) {body})", if universal { "forall" } else { "exists" }, first.name);
                return Prop::Var(self.atoms.opaque(self.substituted(&text), Vec::new()));
            }
        }
        objects.sort();
        objects.dedup();
        let previous = self.bindings.get(&first.name).cloned();
        let mut parts = Vec::with_capacity(objects.len());
        for object in objects {
            if self.produced > self.max_atoms {
                break;
            }
            self.bindings.insert(first.name.clone(), object);
            parts.push(self.quantifier(universal, rest, body));
        }
        match previous {
            Some(value) => self.bindings.insert(first.name.clone(), value),
            None => self.bindings.remove(&first.name),
        };
        if universal { Prop::and(parts) } else { Prop::or(parts) }
    }

    fn fluents(&self, expression: &Expression, out: &mut Vec<ModelAtom>) {
        match expression {
            Expression::Number(..) => {}
            Expression::Fluent { function, args, .. } => {
                let args = args.iter().map(|term| self.term(term).unwrap_or_else(|| term.name.clone())).collect();
                out.push(ModelAtom { predicate: function.clone(), args });
            }
            Expression::Distance(a, b, _) => {
                for term in [a, b] {
                    let object = self.term(term).unwrap_or_else(|| term.name.clone());
                    out.push(ModelAtom { predicate: crate::logic::POSE_FUNCTION.to_owned(), args: vec![object] });
                }
            }
            Expression::Binary(_, a, b, _) => {
                self.fluents(a, out);
                self.fluents(b, out);
            }
            Expression::Negate(inner, _) => self.fluents(inner, out),
        }
    }

    /// An opaque variable keyed by the formula text with bound variables substituted.
    fn opaque(&mut self, formula: &Formula, reads: Vec<ModelAtom>) -> Prop {
        let text = self.substituted(&formula.to_string());
        Prop::Var(self.atoms.opaque(text, reads))
    }

    fn substituted(&self, text: &str) -> String {
        let mut out = String::with_capacity(text.len());
        for (index, token) in text.split(' ').enumerate() {
            if index > 0 {
                out.push(' ');
            }
            let trimmed = token.trim_end_matches(')');
            let closing = &token[trimmed.len()..];
            match self.bindings.get(trimmed) {
                Some(value) => {
                    out.push_str(value);
                    out.push_str(closing);
                }
                None => out.push_str(token),
            }
        }
        out
    }
}
