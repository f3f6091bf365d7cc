//! The symbolic state of a tree walk: constraints known to hold when a node is ticked (guards
//! that succeeded or failed, effects and preconditions of earlier actions), the invariants, and
//! the SAT queries over them.
//!
//! A constraint is forgotten as soon as a later node may change an atom it reads ("havoc"),
//! so every constraint in a context speaks about the state at the ticked node. Forgetting only
//! ever enlarges the set of states considered: an "unsatisfiable" answer stays sound.

use std::collections::BTreeMap;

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
#[derive(Clone, Debug, PartialEq, Eq)]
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
    group: Group,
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
    pub atoms: std::collections::BTreeSet<ModelAtom>,
    /// Predicates (or functions) all of whose atoms it may change, e.g. `pose` for a SCAN.
    pub predicates: std::collections::BTreeSet<String>,
    /// It may change anything (an action without a model).
    pub everything: bool,
}

impl Touched {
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

/// The solver, the atoms, the constraints and the invariants of one analysis.
pub struct SymbolicState<'a> {
    universe: Universe,
    atoms: AtomTable,
    solver: SatSolver,
    constraints: Vec<Constraint>,
    inferred: Option<&'a InferredInvariants>,
    /// Invariant groups (always assumed) and their explanations.
    invariant_groups: Vec<(Group, Explanation)>,
    synced_atoms: usize,
    group_owner: BTreeMap<Group, Owner>,
    /// [`Limits::max_ground_atoms`] and [`Limits::max_sat_clauses`].
    max_ground_atoms: usize,
    max_sat_clauses: usize,
    /// Set once the encoding is over [`Limits::max_sat_clauses`]: nothing more is encoded and
    /// every query answers "satisfiable" (nothing is reported on what was not checked).
    exhausted: bool,
    /// Budgets hit, with the node concerned (`None`: a declared invariant).
    limit_notes: Vec<(Option<NodeRef>, LimitExceeded)>,
}

/// The group of constraints that were not encoded because the budget was spent (never assumed:
/// queries answer before reaching the solver).
const UNENCODED: Group = Group(u32::MAX);

#[derive(Clone, Copy, Debug)]
enum Owner {
    Constraint(ConstraintId),
    Invariant(usize),
}

impl<'a> SymbolicState<'a> {
    /// A state over `universe` with inferred and declared invariants, within the grounding and
    /// SAT budgets of `limits`.
    pub fn new(universe: Universe, inferred: Option<&'a InferredInvariants>, declared: &[(Formula, String)], limits: &Limits) -> Self {
        let mut state = Self {
            universe,
            atoms: AtomTable::default(),
            solver: SatSolver::new(),
            constraints: Vec::new(),
            inferred,
            invariant_groups: Vec::new(),
            synced_atoms: 0,
            group_owner: BTreeMap::new(),
            max_ground_atoms: limits.max_ground_atoms,
            max_sat_clauses: limits.max_sat_clauses,
            exhausted: false,
            limit_notes: Vec::new(),
        };
        for (formula, text) in declared {
            let Some(prop) = state.ground_within_budget(formula, &BTreeMap::new(), None, text) else { continue };
            let group = state.add_group(&prop);
            let index = state.invariant_groups.len();
            state
                .invariant_groups
                .push((group, Explanation { text: text.clone(), node: None, source: ExplanationSource::DeclaredInvariant }));
            state.group_owner.insert(group, Owner::Invariant(index));
        }
        state.sync_invariants();
        state
    }

    /// Grounds a formula of node `origin` (free variables from `bindings`). A formula over
    /// [`Limits::max_ground_atoms`] becomes one opaque test (an over-approximation: nothing is
    /// concluded from it) and is reported.
    pub fn ground(&mut self, formula: &Formula, bindings: &BTreeMap<String, String>, origin: &NodeRef) -> Prop {
        let text = formula.to_string();
        let prop = match self.ground_within_budget(formula, bindings, Some(origin), &text) {
            Some(prop) => prop,
            None => Prop::Var(self.atoms.opaque(text, vec![ModelAtom { predicate: ANY_STATE.to_owned(), args: Vec::new() }])),
        };
        self.sync_invariants();
        prop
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

    /// The budgets hit so far, as diagnostics (`None` node: not about a node).
    pub fn take_limit_notes(&mut self) -> Vec<(Option<NodeRef>, LimitExceeded)> {
        std::mem::take(&mut self.limit_notes)
    }

    /// Encodes `prop` as a group, unless the clause budget is spent.
    fn add_group(&mut self, prop: &Prop) -> Group {
        if self.exhausted {
            return UNENCODED;
        }
        let group = self.solver.add_group(prop);
        let clauses = self.solver.clause_count();
        if clauses > self.max_sat_clauses {
            self.exhausted = true;
            let exceeded = LimitExceeded {
                limit: Limit::SatClauses,
                what: "the SAT encoding of the guard checks".to_owned(),
                found: clauses as u64,
                maximum: self.max_sat_clauses as u64,
                chain: Vec::new(),
            };
            self.limit_notes.push((None, exceeded));
        }
        group
    }

    /// The variable of a ground atom.
    pub fn atom(&mut self, atom: &ModelAtom) -> Var {
        let var = self.atoms.atom(atom);
        self.sync_invariants();
        var
    }

    /// A variable for a test the encoder cannot decide, invalidated when `reads` change.
    pub fn opaque(&mut self, text: String, reads: Vec<ModelAtom>) -> Var {
        let var = self.atoms.opaque(text, reads);
        self.sync_invariants();
        var
    }

    /// The propositional form of a literal.
    pub fn literal(&mut self, literal: &Literal) -> Prop {
        let var = Prop::Var(self.atom(&literal.atom));
        if literal.positive { var } else { var.negate() }
    }

    /// Adds a constraint and returns its id.
    pub fn constrain(&mut self, prop: &Prop, origin: NodeRef, kind: ConstraintKind, text: String) -> ConstraintId {
        let reads = self.reads_of(prop);
        let was_exhausted = self.exhausted;
        let group = self.add_group(prop);
        let id = self.constraints.len() as ConstraintId;
        if self.exhausted
            && !was_exhausted
            && let Some((node @ None, _)) = self.limit_notes.last_mut()
        {
            *node = Some(origin.clone());
        }
        self.constraints.push(Constraint { group, reads, origin, kind, text });
        self.group_owner.insert(group, Owner::Constraint(id));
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

    /// Is `context` plus the extra constraints satisfiable (with all invariants)? Once the
    /// clause budget is spent, always "satisfiable" (nothing is concluded).
    pub fn check(&mut self, context: &Context, extra: &[ConstraintId]) -> Answer {
        if self.exhausted {
            return Answer::Satisfiable;
        }
        let mut groups: Vec<Group> = self.invariant_groups.iter().map(|(group, _)| *group).collect();
        groups.extend(context.iter().chain(extra).map(|&id| self.constraints[id as usize].group));
        self.solver.solve(&groups)
    }

    /// Explains an unsatisfiable answer: the constraints and invariants of a minimal core.
    pub fn explain(&mut self, context: &Context, extra: &[ConstraintId]) -> Vec<Explanation> {
        if self.exhausted {
            return Vec::new();
        }
        let mut groups: Vec<Group> = self.invariant_groups.iter().map(|(group, _)| *group).collect();
        groups.extend(context.iter().chain(extra).map(|&id| self.constraints[id as usize].group));
        let Answer::Unsatisfiable(core) = self.solver.solve_minimal(&groups) else { return Vec::new() };
        core.iter()
            .filter_map(|group| match self.group_owner.get(group)? {
                Owner::Constraint(id) => {
                    let constraint = &self.constraints[*id as usize];
                    let source = match constraint.kind {
                        ConstraintKind::GuardSucceeded => ExplanationSource::GuardSucceeded,
                        ConstraintKind::GuardFailed => ExplanationSource::GuardFailed,
                        ConstraintKind::Precondition => ExplanationSource::Precondition,
                        ConstraintKind::Effect => ExplanationSource::Effect,
                        ConstraintKind::Query => ExplanationSource::Query,
                    };
                    Some(Explanation { text: constraint.text.clone(), node: Some(constraint.origin.clone()), source })
                }
                Owner::Invariant(index) => Some(self.invariant_groups[*index].1.clone()),
            })
            .collect()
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

    /// Adds invariant groups for variables allocated since the last call: for atoms, fixed
    /// values and mutexes with every atom known so far; for numeric bound points, their links
    /// in the quantity's order chain ([`super::numeric`]).
    fn sync_invariants(&mut self) {
        while self.synced_atoms < self.atoms.len() {
            let var = self.synced_atoms as Var;
            self.synced_atoms += 1;
            match self.atoms.key(var).cloned() {
                Some(StateKey::Atom(atom)) => {
                    if let Some(inferred) = self.inferred {
                        self.add_atom_invariants(inferred, var, &atom);
                    }
                }
                Some(StateKey::Bound { .. }) => self.add_order_links(var),
                _ => {}
            }
        }
    }

    /// Order-chain links of a new bound point with its nearest lower and upper neighbours:
    /// a higher point implies a lower one.
    fn add_order_links(&mut self, var: Var) {
        let (lower, upper) = self.atoms.bound_neighbours(var);
        for (higher, lower) in [(Some(var), lower), (upper, Some(var))] {
            let (Some(higher), Some(lower)) = (higher, lower) else { continue };
            let clause = Prop::or(vec![Prop::Var(higher).negate(), Prop::Var(lower)]);
            let text = format!("{} implies {} (order of numbers)", self.atoms.describe(higher), self.atoms.describe(lower));
            self.add_invariant(&clause, text, ExplanationSource::NumericOrder);
        }
    }

    fn add_atom_invariants(&mut self, inferred: &InferredInvariants, var: Var, atom: &ModelAtom) {
        if inferred.never_true(atom) {
            self.add_invariant(
                &Prop::Var(var).negate(),
                format!("{atom} is never true (unreachable, h²)"),
                ExplanationSource::InferredInvariant,
            );
        } else if inferred.always_true.contains(atom) {
            self.add_invariant(
                &Prop::Var(var),
                format!("{atom} is always true (no action deletes it)"),
                ExplanationSource::InferredInvariant,
            );
        }
        let partners: Vec<ModelAtom> = inferred.mutex_partners(atom).cloned().collect();
        for partner in partners {
            let Some(other) = self.atoms.lookup_atom(&partner) else { continue };
            if other >= var {
                continue;
            }
            let clause = Prop::or(vec![Prop::Var(var).negate(), Prop::Var(other).negate()]);
            let (first, second) = if *atom <= partner { (atom, &partner) } else { (&partner, atom) };
            self.add_invariant(
                &clause,
                format!("not both {first} and {second} (inferred mutex, h²)"),
                ExplanationSource::InferredInvariant,
            );
        }
    }

    fn add_invariant(&mut self, prop: &Prop, text: String, source: ExplanationSource) {
        let group = self.add_group(prop);
        let index = self.invariant_groups.len();
        self.invariant_groups.push((group, Explanation { text, node: None, source }));
        self.group_owner.insert(group, Owner::Invariant(index));
    }
}
