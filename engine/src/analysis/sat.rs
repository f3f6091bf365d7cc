//! Satisfiability of propositional constraints: Tseitin (Plaisted–Greenbaum) encoding into CNF
//! and an incremental CDCL solver ([`batsat`], a pure-Rust MiniSat). Every constraint is a
//! *group* guarded by a selector literal, so one solver answers many queries ("is this guard
//! satisfiable in this context?") under assumptions, and the unsat core names the groups —
//! guards, effects, invariants — that together make a query unsatisfiable.
//!
//! [`BruteForce`] decides the same queries by enumerating every assignment; it is the oracle of
//! the property tests and the baseline of the analysis bench.

use batsat::{BasicSolver, Lit, SolverInterface, lbool};

use super::prop::{Prop, Var};

/// A constraint group: its selector literal (assume it to activate the group).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Group(pub u32);

/// The answer to a query.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Answer {
    /// Some state satisfies all active groups.
    Satisfiable,
    /// No state does; the groups of an unsat core (a subset of the assumed ones).
    Unsatisfiable(Vec<Group>),
}

impl Answer {
    /// `true` for [`Answer::Satisfiable`].
    pub fn is_sat(&self) -> bool {
        matches!(self, Self::Satisfiable)
    }
}

/// An incremental solver over state variables plus Tseitin auxiliaries and group selectors.
pub struct SatSolver {
    solver: BasicSolver,
    /// Solver variable of each state variable (allocated lazily).
    state_vars: Vec<Option<batsat::Var>>,
    /// Selector literal of each group.
    selectors: Vec<Lit>,
    clause: Vec<Lit>,
    clauses: usize,
}

impl Default for SatSolver {
    fn default() -> Self {
        Self::new()
    }
}

impl SatSolver {
    /// An empty solver.
    pub fn new() -> Self {
        Self { solver: BasicSolver::default(), state_vars: Vec::new(), selectors: Vec::new(), clause: Vec::new(), clauses: 0 }
    }

    fn state(&mut self, var: Var) -> Lit {
        let index = var as usize;
        if self.state_vars.len() <= index {
            self.state_vars.resize(index + 1, None);
        }
        let solver_var = if let Some(solver_var) = self.state_vars[index] {
            solver_var
        } else {
            let solver_var = self.solver.new_var_default();
            self.state_vars[index] = Some(solver_var);
            solver_var
        };
        Lit::new(solver_var, true)
    }

    fn fresh(&mut self) -> Lit {
        Lit::new(self.solver.new_var_default(), true)
    }

    /// Clauses added so far (the size the analysis budgets with `max_sat_clauses`).
    pub fn clause_count(&self) -> usize {
        self.clauses
    }

    fn add(&mut self, lits: &[Lit]) {
        self.clauses += 1;
        self.clause.clear();
        self.clause.extend_from_slice(lits);
        // `false` only means the permanent clauses are already unsatisfiable; queries then
        // answer "unsatisfiable" with an empty core, which is correct.
        let _ = self.solver.add_clause_reuse(&mut self.clause);
    }

    /// Adds `prop` as a new group: `selector → prop`.
    pub fn add_group(&mut self, prop: &Prop) -> Group {
        let selector = self.fresh();
        let nnf = to_nnf(prop, true);
        self.encode_under(selector, &nnf);
        self.selectors.push(selector);
        Group((self.selectors.len() - 1) as u32)
    }

    /// Plaisted–Greenbaum: clauses for `guard → nnf` (positive polarity only).
    fn encode_under(&mut self, guard: Lit, nnf: &Nnf) {
        match nnf {
            Nnf::True => {}
            Nnf::False => self.add(&[!guard]),
            Nnf::Lit(var, positive) => {
                let lit = self.state(*var);
                self.add(&[!guard, if *positive { lit } else { !lit }]);
            }
            Nnf::And(items) => {
                for item in items {
                    self.encode_under(guard, item);
                }
            }
            Nnf::Or(items) => {
                let mut disjuncts = Vec::with_capacity(items.len() + 1);
                disjuncts.push(!guard);
                for item in items {
                    match item {
                        Nnf::Lit(var, positive) => {
                            let lit = self.state(*var);
                            disjuncts.push(if *positive { lit } else { !lit });
                        }
                        Nnf::True => return,
                        Nnf::False => {}
                        compound => {
                            let auxiliary = self.fresh();
                            self.encode_under(auxiliary, compound);
                            disjuncts.push(auxiliary);
                        }
                    }
                }
                self.add(&disjuncts);
            }
        }
    }

    /// Is the conjunction of the `active` groups satisfiable?
    pub fn solve(&mut self, active: &[Group]) -> Answer {
        let assumptions: Vec<Lit> = active.iter().map(|group| self.selectors[group.0 as usize]).collect();
        if self.solver.solve_limited(&assumptions) == lbool::FALSE {
            let core = self.solver.unsat_core();
            let mut groups: Vec<Group> = active
                .iter()
                .copied()
                .filter(|group| {
                    let selector = self.selectors[group.0 as usize];
                    core.contains(&selector) || core.contains(&!selector)
                })
                .collect();
            groups.sort_unstable();
            groups.dedup();
            Answer::Unsatisfiable(groups)
        } else {
            Answer::Satisfiable
        }
    }

    /// Like [`SatSolver::solve`], then shrinks the core by deletion so every group in it is
    /// needed (a minimal unsat core for a readable explanation).
    pub fn solve_minimal(&mut self, active: &[Group]) -> Answer {
        let Answer::Unsatisfiable(mut core) = self.solve(active) else { return Answer::Satisfiable };
        let mut index = 0;
        while index < core.len() {
            let mut without = core.clone();
            without.remove(index);
            match self.solve(&without) {
                Answer::Unsatisfiable(smaller) => core = smaller.into_iter().filter(|g| without.contains(g)).collect(),
                Answer::Satisfiable => index += 1,
            }
        }
        Answer::Unsatisfiable(core)
    }
}

/// Negation normal form.
#[derive(Clone, Debug)]
enum Nnf {
    True,
    False,
    Lit(Var, bool),
    And(Vec<Nnf>),
    Or(Vec<Nnf>),
}

fn to_nnf(prop: &Prop, positive: bool) -> Nnf {
    match (prop, positive) {
        (Prop::True, true) | (Prop::False, false) => Nnf::True,
        (Prop::False, true) | (Prop::True, false) => Nnf::False,
        (Prop::Var(var), sign) => Nnf::Lit(*var, sign),
        (Prop::Not(inner), sign) => to_nnf(inner, !sign),
        (Prop::And(items), true) | (Prop::Or(items), false) => Nnf::And(items.iter().map(|item| to_nnf(item, positive)).collect()),
        (Prop::Or(items), true) | (Prop::And(items), false) => Nnf::Or(items.iter().map(|item| to_nnf(item, positive)).collect()),
    }
}

/// Decides queries by enumerating all assignments of the variables that occur (the oracle for
/// tests and the bench baseline). Refuses more than 24 variables.
#[derive(Clone, Debug, Default)]
pub struct BruteForce {
    groups: Vec<Prop>,
}

/// The largest number of variables [`BruteForce`] enumerates.
pub const BRUTE_FORCE_MAX_VARIABLES: usize = 24;

impl BruteForce {
    /// Adds a group.
    pub fn add_group(&mut self, prop: &Prop) -> Group {
        self.groups.push(prop.clone());
        Group((self.groups.len() - 1) as u32)
    }

    /// Is the conjunction of the active groups satisfiable? `None` if there are too many
    /// variables to enumerate.
    pub fn solve(&self, active: &[Group]) -> Option<bool> {
        let props: Vec<&Prop> = active.iter().filter_map(|group| self.groups.get(group.0 as usize)).collect();
        let mut variables: Vec<Var> = props.iter().flat_map(|prop| prop.variables()).collect();
        variables.sort_unstable();
        variables.dedup();
        if variables.len() > BRUTE_FORCE_MAX_VARIABLES {
            return None;
        }
        let count = 1_u64 << variables.len();
        Some((0..count).any(|bits| {
            let assignment = |var: Var| variables.binary_search(&var).is_ok_and(|position| bits >> position & 1 == 1);
            props.iter().all(|prop| prop.evaluate(&assignment))
        }))
    }
}
