//! The symbolic state of a tree walk: constraints known to hold when a node is ticked (guards
//! that succeeded or failed, effects and preconditions of earlier actions), the invariants, and
//! the SAT queries over them.
//!
//! A constraint is forgotten as soon as a later node may change an atom it reads ("havoc"),
//! so every constraint in a context speaks about the state at the ticked node. Forgetting only
//! ever enlarges the set of states considered: an "unsatisfiable" answer stays sound.
//!
//! Every query is decided on its own, in a fresh solver holding only its constraints and the
//! invariants over the atoms they mention (unit facts, mutexes between those atoms, the order
//! of their numeric bound points, and the declared invariants that share an atom with them):
//! a query's answer and its explanation depend on what it asks, never on what was asked
//! before or on the order of the walk. So answers can be kept across analyses of successive
//! versions of a document ([`super::AnalysisCache`]), and an analysis that reuses them reports
//! exactly what one from scratch reports.

use std::collections::{BTreeMap, BTreeSet};

use rustc_hash::FxHashMap;

use super::invariants::InferredInvariants;
use super::prop::{AtomTable, Prop, StateKey, Universe, Var, ground};
use super::report::{Explanation, ExplanationSource, NodeRef};
use super::sat::{Answer, Group, SatSolver};
use crate::limits::{Limit, LimitExceeded, Limits};
use crate::logic::Formula;
use crate::model::{Literal, ModelAtom};

/// Index of a constraint.
pub type ConstraintId = u32;

/// Why a constraint holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ConstraintKind {
    /// A condition (or pure-condition subtree) succeeded.
    GuardSucceeded,
    /// A condition (or pure-condition subtree) failed.
    GuardFailed,
    /// An action's precondition held before it ran (and the action did not change it).
    Precondition,
    /// An action's effect.
    Effect,
    /// The node under test (its success or failure is queried).
    Query,
}

/// A constraint: a propositional formula over the state with its origin.
#[derive(Clone, Debug)]
pub struct Constraint {
    prop: Prop,
    reads: Vec<ModelAtom>,
    /// The node it comes from.
    pub origin: NodeRef,
    /// Why it holds.
    pub kind: ConstraintKind,
    /// Readable text.
    pub text: String,
}

/// What a subtree may change.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Touched {
    /// Atoms and fluents it may change.
    pub atoms: BTreeSet<ModelAtom>,
    /// Predicates (or functions) all of whose atoms it may change, e.g. `pose` for a SCAN.
    pub predicates: BTreeSet<String>,
    /// It may change anything (an action without a model).
    pub everything: bool,
}

impl Touched {
    /// What a node that may change anything touches.
    pub const EVERYTHING: Touched = Touched { atoms: BTreeSet::new(), predicates: BTreeSet::new(), everything: true };

    /// Adds everything `other` touches.
    pub fn extend(&mut self, other: &Touched) {
        self.everything |= other.everything;
        self.atoms.extend(other.atoms.iter().cloned());
        self.predicates.extend(other.predicates.iter().cloned());
    }

    /// `true` if nothing is touched.
    pub fn is_empty(&self) -> bool {
        !self.everything && self.atoms.is_empty() && self.predicates.is_empty()
    }

    /// `true` if `atom` may change. The read marker [`ANY_STATE`] is changed by anything.
    pub fn changes(&self, atom: &ModelAtom) -> bool {
        self.everything
            || self.atoms.contains(atom)
            || self.predicates.contains(&atom.predicate)
            || (atom.predicate == ANY_STATE && !self.is_empty())
    }
}

/// The read marker of tests that depend on unmodelled world state (named conditions, CBFs):
/// any change invalidates them.
pub const ANY_STATE: &str = "*";

/// A context: the constraints holding when a node is ticked.
pub type Context = Vec<ConstraintId>;

/// An invariant of a query: its proposition and how it is explained.
struct Invariant {
    prop: Prop,
    explanation: Explanation,
}

/// A declared invariant, grounded once.
struct Declared {
    prop: Prop,
    variables: Vec<Var>,
    explanation: Explanation,
}

/// The atoms, the constraints, the invariants and the answers of the queries over them. It
/// outlives one analysis when kept in an [`super::AnalysisCache`]: constraints are interned by
/// what they say, answers by the constraints they are about.
pub struct SymbolicState {
    universe: Universe,
    atoms: AtomTable,
    constraints: Vec<Constraint>,
    interned: FxHashMap<(Prop, NodeRef, ConstraintKind, String), ConstraintId>,
    inferred: Option<InferredInvariants>,
    declared: Vec<Declared>,
    /// Satisfiability of each query asked, by its sorted constraints.
    answers: FxHashMap<Vec<ConstraintId>, bool>,
    /// [`Limits::max_ground_atoms`] and [`Limits::max_sat_clauses`].
    max_ground_atoms: usize,
    max_sat_clauses: usize,
    /// Budgets hit in the current analysis, with the node concerned.
    limit_notes: Vec<(Option<NodeRef>, LimitExceeded)>,
    /// Budgets the declared invariants hit (reported by every analysis).
    declared_notes: Vec<(Option<NodeRef>, LimitExceeded)>,
    /// Ground formulas by their text and bindings.
    grounded: FxHashMap<(String, BTreeMap<String, String>), Prop>,
}

impl SymbolicState {
    /// A state over `universe` with inferred and declared invariants, within the grounding and
    /// SAT budgets of `limits`.
    pub fn new(universe: Universe, inferred: Option<InferredInvariants>, declared: &[(Formula, String)], limits: &Limits) -> Self {
        let mut state = Self {
            universe,
            atoms: AtomTable::default(),
            constraints: Vec::new(),
            interned: FxHashMap::default(),
            inferred,
            declared: Vec::new(),
            answers: FxHashMap::default(),
            max_ground_atoms: limits.max_ground_atoms,
            max_sat_clauses: limits.max_sat_clauses,
            limit_notes: Vec::new(),
            declared_notes: Vec::new(),
            grounded: FxHashMap::default(),
        };
        for (formula, text) in declared {
            let Some(prop) = state.ground_within_budget(formula, &BTreeMap::new(), None, text) else { continue };
            let variables = prop.variables();
            let explanation = Explanation { text: text.clone(), node: None, source: ExplanationSource::DeclaredInvariant };
            state.declared.push(Declared { prop, variables, explanation });
        }
        state.declared_notes = std::mem::take(&mut state.limit_notes);
        state
    }

    /// How many constraints the state holds (kept states are dropped when this grows large).
    pub fn size(&self) -> usize {
        self.constraints.len() + self.atoms.len()
    }

    /// Grounds a formula of node `origin` (free variables from `bindings`). A formula over
    /// [`Limits::max_ground_atoms`] becomes one opaque test (an over-approximation: nothing is
    /// concluded from it) and is reported.
    pub fn ground(&mut self, formula: &Formula, bindings: &BTreeMap<String, String>, origin: &NodeRef) -> Prop {
        let text = formula.to_string();
        let key = (text, bindings.clone());
        if let Some(prop) = self.grounded.get(&key) {
            return prop.clone();
        }
        match self.ground_within_budget(formula, bindings, Some(origin), &key.0) {
            Some(prop) => {
                self.grounded.insert(key, prop.clone());
                prop
            }
            None => Prop::Var(self.atoms.opaque(key.0, vec![ModelAtom { predicate: ANY_STATE.to_owned(), args: Vec::new() }])),
        }
    }

    fn ground_within_budget(
        &mut self,
        formula: &Formula,
        bindings: &BTreeMap<String, String>,
        origin: Option<&NodeRef>,
        text: &str,
    ) -> Option<Prop> {
        match ground(formula, &self.universe, &mut self.atoms, bindings, self.max_ground_atoms) {
            Ok(prop) => Some(prop),
            Err(found) => {
                let shown: String = text.chars().take(80).collect();
                let exceeded = LimitExceeded {
                    limit: Limit::GroundAtoms,
                    what: format!("the formula {shown} grounded over the objects"),
                    found,
                    maximum: self.max_ground_atoms as u64,
                    chain: Vec::new(),
                };
                self.limit_notes.push((origin.cloned(), exceeded));
                None
            }
        }
    }

    /// The budgets hit since the last call, and those of the declared invariants, with the
    /// node concerned (`None`: not about a node).
    pub fn take_limit_notes(&mut self) -> Vec<(Option<NodeRef>, LimitExceeded)> {
        let mut notes = self.declared_notes.clone();
        notes.append(&mut self.limit_notes);
        notes
    }

    /// The variable of a ground atom.
    pub fn atom(&mut self, atom: &ModelAtom) -> Var {
        self.atoms.atom(atom)
    }

    /// A variable for a test the encoder cannot decide, invalidated when `reads` change.
    pub fn opaque(&mut self, text: String, reads: Vec<ModelAtom>) -> Var {
        self.atoms.opaque(text, reads)
    }

    /// The propositional form of a literal.
    pub fn literal(&mut self, literal: &Literal) -> Prop {
        let var = Prop::Var(self.atom(&literal.atom));
        if literal.positive { var } else { var.negate() }
    }

    /// The constraint saying `prop` (from `origin`, for `kind`, explained by `text`); the same
    /// constraint asked for again is the same id.
    pub fn constrain(&mut self, prop: &Prop, origin: NodeRef, kind: ConstraintKind, text: String) -> ConstraintId {
        let key = (prop.clone(), origin, kind, text);
        if let Some(&id) = self.interned.get(&key) {
            return id;
        }
        let reads = self.reads_of(prop);
        let id = self.constraints.len() as ConstraintId;
        let (prop, origin, kind, text) = key.clone();
        self.constraints.push(Constraint { prop, reads, origin, kind, text });
        self.interned.insert(key, id);
        id
    }

    /// `context` without the constraints that read something `touched` may change.
    pub fn havoc(&self, context: &Context, touched: &Touched) -> Context {
        if touched.everything {
            return Context::new();
        }
        if touched.is_empty() {
            return context.clone();
        }
        context.iter().copied().filter(|&id| !self.constraints[id as usize].reads.iter().any(|atom| touched.changes(atom))).collect()
    }

    /// Is `context` plus the extra constraints satisfiable, with the invariants over their
    /// atoms? Answers are kept: the same question is decided once. A question whose encoding
    /// is over [`Limits::max_sat_clauses`] answers "satisfiable" (nothing is concluded) and
    /// is reported once, at `at`.
    pub fn check(&mut self, context: &Context, extra: &[ConstraintId], at: &NodeRef) -> Answer {
        let mut key: Vec<ConstraintId> = context.iter().chain(extra).copied().collect();
        key.sort_unstable();
        key.dedup();
        if let Some(&satisfiable) = self.answers.get(&key) {
            return if satisfiable { Answer::Satisfiable } else { Answer::Unsatisfiable(Vec::new()) };
        }
        let ordered: Vec<ConstraintId> = context.iter().chain(extra).copied().collect();
        let (mut solver, groups, _) = match self.encode(&ordered) {
            Ok(encoded) => encoded,
            Err(clauses) => {
                self.note_sat_budget(clauses, at);
                return Answer::Satisfiable;
            }
        };
        let answer = solver.solve(&groups);
        self.answers.insert(key, answer.is_sat());
        answer
    }

    /// Explains an unsatisfiable question: the constraints and invariants of a minimal core,
    /// found by deletion in the order of the context, then the invariants by their text — so
    /// the explanation is a function of the question.
    pub fn explain(&mut self, context: &Context, extra: &[ConstraintId]) -> Vec<Explanation> {
        let mut ordered: Vec<ConstraintId> = Vec::with_capacity(context.len() + extra.len());
        for &id in context.iter().chain(extra) {
            if !ordered.contains(&id) {
                ordered.push(id);
            }
        }
        let Ok((mut solver, groups, invariants)) = self.encode(&ordered) else { return Vec::new() };
        let Answer::Unsatisfiable(core) = solver.solve_minimal(&groups) else { return Vec::new() };
        core.iter()
            .filter_map(|group| {
                let index = groups.iter().position(|g| g == group)?;
                match ordered.get(index) {
                    Some(&id) => {
                        let constraint = &self.constraints[id as usize];
                        let source = match constraint.kind {
                            ConstraintKind::GuardSucceeded => ExplanationSource::GuardSucceeded,
                            ConstraintKind::GuardFailed => ExplanationSource::GuardFailed,
                            ConstraintKind::Precondition => ExplanationSource::Precondition,
                            ConstraintKind::Effect => ExplanationSource::Effect,
                            ConstraintKind::Query => ExplanationSource::Query,
                        };
                        Some(Explanation { text: constraint.text.clone(), node: Some(constraint.origin.clone()), source })
                    }
                    None => Some(invariants[index - ordered.len()].explanation.clone()),
                }
            })
            .collect()
    }

    /// A fresh solver holding `ordered` then the invariants over their atoms, one group each
    /// (in that order), with those invariants; or the clause count if it is over
    /// [`Limits::max_sat_clauses`].
    fn encode(&mut self, ordered: &[ConstraintId]) -> Result<(SatSolver, Vec<Group>, Vec<Invariant>), usize> {
        let invariants = self.invariants_of(ordered);
        let mut solver = SatSolver::new();
        let mut groups: Vec<Group> = Vec::with_capacity(ordered.len() + invariants.len());
        for prop in ordered.iter().map(|&id| &self.constraints[id as usize].prop).chain(invariants.iter().map(|invariant| &invariant.prop))
        {
            groups.push(solver.add_group(prop));
        }
        if solver.clause_count() > self.max_sat_clauses {
            return Err(solver.clause_count());
        }
        Ok((solver, groups, invariants))
    }

    fn note_sat_budget(&mut self, clauses: usize, at: &NodeRef) {
        if self.limit_notes.iter().any(|(_, note)| note.limit == Limit::SatClauses) {
            return;
        }
        let exceeded = LimitExceeded {
            limit: Limit::SatClauses,
            what: "the SAT encoding of a guard check".to_owned(),
            found: clauses as u64,
            maximum: self.max_sat_clauses as u64,
            chain: Vec::new(),
        };
        self.limit_notes.push((Some(at.clone()), exceeded));
    }

    /// The invariants over the atoms the constraints mention, in a canonical order (by their
    /// text): whether each atom is never or always true, the mutexes between them, the order of
    /// the bound points of each numeric quantity they compare, and the declared invariants
    /// sharing an atom with them (whose atoms then count too).
    fn invariants_of(&mut self, constraints: &[ConstraintId]) -> Vec<Invariant> {
        let mut variables: BTreeSet<Var> = constraints.iter().flat_map(|&id| self.constraints[id as usize].prop.variables()).collect();
        let mut invariants: Vec<Invariant> = Vec::new();
        let mut taken = vec![false; self.declared.len()];
        loop {
            let mut grew = false;
            for (index, declared) in self.declared.iter().enumerate() {
                if !taken[index] && declared.variables.iter().any(|var| variables.contains(var)) {
                    taken[index] = true;
                    variables.extend(declared.variables.iter().copied());
                    invariants.push(Invariant { prop: declared.prop.clone(), explanation: declared.explanation.clone() });
                    grew = true;
                }
            }
            if !grew {
                break;
            }
        }
        let inferred = |source: ExplanationSource, text: String| Explanation { text, node: None, source };
        let mut atoms: Vec<(Var, &ModelAtom)> = Vec::new();
        let mut points: BTreeMap<&str, BTreeMap<super::numeric::BoundPoint, Var>> = BTreeMap::new();
        for &var in &variables {
            match self.atoms.key(var) {
                Some(StateKey::Atom(atom)) => atoms.push((var, atom)),
                Some(StateKey::Bound { quantity, point }) => {
                    points.entry(quantity.as_str()).or_default().insert(*point, var);
                }
                _ => {}
            }
        }
        if let Some(facts) = &self.inferred {
            for &(var, atom) in &atoms {
                if facts.never_true(atom) {
                    let text = format!("{atom} is never true (unreachable, h²)");
                    invariants.push(Invariant {
                        prop: Prop::Var(var).negate(),
                        explanation: inferred(ExplanationSource::InferredInvariant, text),
                    });
                } else if facts.always_true.contains(atom) {
                    let text = format!("{atom} is always true (no action deletes it)");
                    invariants.push(Invariant { prop: Prop::Var(var), explanation: inferred(ExplanationSource::InferredInvariant, text) });
                }
            }
            for (position, &(var, atom)) in atoms.iter().enumerate() {
                for &(other, partner) in &atoms[position + 1..] {
                    if facts.are_mutex(atom, partner) {
                        let (first, second) = if atom <= partner { (atom, partner) } else { (partner, atom) };
                        let text = format!("not both {first} and {second} (inferred mutex, h²)");
                        let prop = Prop::or(vec![Prop::Var(var).negate(), Prop::Var(other).negate()]);
                        invariants.push(Invariant { prop, explanation: inferred(ExplanationSource::InferredInvariant, text) });
                    }
                }
            }
        }
        // A higher bound point of a quantity implies the next lower one present.
        for chain in points.values() {
            let ordered: Vec<Var> = chain.values().copied().collect();
            for pair in ordered.windows(2) {
                let (lower, higher) = (pair[0], pair[1]);
                let text = format!("{} implies {} (order of numbers)", self.atoms.describe(higher), self.atoms.describe(lower));
                let prop = Prop::or(vec![Prop::Var(higher).negate(), Prop::Var(lower)]);
                invariants.push(Invariant { prop, explanation: inferred(ExplanationSource::NumericOrder, text) });
            }
        }
        invariants.sort_by(|a, b| a.explanation.text.cmp(&b.explanation.text));
        invariants
    }

    fn reads_of(&self, prop: &Prop) -> Vec<ModelAtom> {
        let mut reads = Vec::new();
        for var in prop.variables() {
            match self.atoms.key(var) {
                Some(StateKey::Atom(atom)) => reads.push(atom.clone()),
                Some(StateKey::Opaque { .. } | StateKey::Bound { .. } | StateKey::Defined { .. }) => {
                    reads.extend(self.atoms.reads(var).iter().cloned());
                }
                None => {}
            }
        }
        reads.sort();
        reads.dedup();
        reads
    }
}
