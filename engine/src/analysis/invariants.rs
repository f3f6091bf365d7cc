//! State invariants inferred from an action model and an initial state by a sound reachability
//! analysis: h² (Haslum & Geffner 2000) over the STRIPS relaxation of the task.
//!
//! - Two reachable atoms that h² finds never true together are **mutex** — e.g. `(free)` and
//!   `(holding p1)` in the lamp domain of thesis Table 6.1, or `(at p1 l1)` and `(at p1 l2)`
//!   ("an object is at most at one location").
//! - Atoms h² finds unreachable are always false.
//! - Atoms true initially that no action deletes (even conditionally) are always true.
//!
//! Soundness: the relaxation drops negative and numeric preconditions and conditional deletes
//! and treats conditional adds as adds, which only makes more states reachable; so every
//! reported invariant holds in every reachable state.

use std::collections::{BTreeMap, BTreeSet};

use crate::model::ModelAtom;

/// An action of the STRIPS relaxation.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StripsAction {
    /// Name with arguments, for explanations: `pick(p1, l1)`.
    pub name: String,
    /// Positive preconditions.
    pub pre: Vec<ModelAtom>,
    /// Atoms the action adds (conditional adds included).
    pub add: Vec<ModelAtom>,
    /// Atoms the action certainly deletes.
    pub del: Vec<ModelAtom>,
    /// Atoms the action may delete (conditional deletes): they are not "always true".
    pub may_del: Vec<ModelAtom>,
}

/// A task: initial atoms and actions.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StripsTask {
    /// Atoms true in the initial state.
    pub init: BTreeSet<ModelAtom>,
    /// The actions.
    pub actions: Vec<StripsAction>,
    /// Predicates whose atoms are all accounted for by `init` and `actions` (e.g. every
    /// predicate of the domain when `actions` are all relaxed-reachable ground actions): an atom
    /// of such a predicate that occurs nowhere is never true. Predicates of the task's atoms are
    /// always included.
    pub vocabulary: BTreeSet<String>,
}

/// What the analysis found to hold in every reachable state.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct InferredInvariants {
    /// Pairs of reachable atoms never true together (each pair once, in sorted order).
    pub mutexes: BTreeSet<(ModelAtom, ModelAtom)>,
    /// Atoms that are never true.
    pub unreachable: BTreeSet<ModelAtom>,
    /// Atoms that are always true.
    pub always_true: BTreeSet<ModelAtom>,
    reachable: BTreeSet<ModelAtom>,
    known: BTreeSet<ModelAtom>,
    vocabulary: BTreeSet<String>,
}

impl InferredInvariants {
    /// `true` if h² found `atom` reachable.
    pub fn is_reachable(&self, atom: &ModelAtom) -> bool {
        self.reachable.contains(atom)
    }

    /// `true` if `atom` is never true: h² found it unreachable, or its predicate belongs to the
    /// task's vocabulary and no initial fact or action mentions it.
    pub fn never_true(&self, atom: &ModelAtom) -> bool {
        self.unreachable.contains(atom) || (self.vocabulary.contains(&atom.predicate) && !self.known.contains(atom))
    }

    /// `true` if `a` and `b` are mutex.
    pub fn are_mutex(&self, a: &ModelAtom, b: &ModelAtom) -> bool {
        let pair = if a <= b { (a.clone(), b.clone()) } else { (b.clone(), a.clone()) };
        self.mutexes.contains(&pair)
    }
}

/// Runs h² to a fixpoint and collects the invariants.
#[allow(clippy::too_many_lines)] // one algorithm: index, fixpoint, collection; splitting obscures it
pub fn infer_invariants(task: &StripsTask) -> InferredInvariants {
    // Index atoms.
    let mut index: BTreeMap<&ModelAtom, usize> = BTreeMap::new();
    for atom in task.init.iter().chain(task.actions.iter().flat_map(|a| a.pre.iter().chain(&a.add).chain(&a.del).chain(&a.may_del))) {
        let next = index.len();
        index.entry(atom).or_insert(next);
    }
    let atoms: Vec<&ModelAtom> = {
        let mut atoms = vec![None; index.len()];
        for (&atom, &i) in &index {
            atoms[i] = Some(atom);
        }
        atoms.into_iter().flatten().collect()
    };
    let n = atoms.len();
    let ids = |list: &[ModelAtom]| -> Vec<usize> {
        let mut out: Vec<usize> = list.iter().filter_map(|atom| index.get(atom).copied()).collect();
        out.sort_unstable();
        out.dedup();
        out
    };
    let actions: Vec<(Vec<usize>, Vec<usize>, Vec<bool>)> = task
        .actions
        .iter()
        .map(|action| {
            let mut deleted = vec![false; n];
            for d in ids(&action.del) {
                deleted[d] = true;
            }
            (ids(&action.pre), ids(&action.add), deleted)
        })
        .collect();

    let mut single = vec![false; n];
    let mut pair = vec![false; n * n];
    let init: Vec<usize> = task.init.iter().filter_map(|atom| index.get(atom).copied()).collect();
    for &p in &init {
        single[p] = true;
        for &q in &init {
            pair[p * n + q] = true;
        }
    }
    let mut changed = true;
    while changed {
        changed = false;
        for (pre, add, deleted) in &actions {
            let applicable = pre.iter().all(|&p| single[p]) && pre.iter().all(|&p| pre.iter().all(|&q| pair[p * n + q]));
            if !applicable {
                continue;
            }
            for &p in add {
                if !single[p] {
                    single[p] = true;
                    changed = true;
                }
                for &q in add {
                    if !pair[p * n + q] {
                        pair[p * n + q] = true;
                        pair[q * n + p] = true;
                        changed = true;
                    }
                }
            }
            // A reachable atom r that the action does not delete and that can hold together
            // with all its preconditions persists next to every added atom.
            for r in 0..n {
                if !single[r] || deleted[r] || add.binary_search(&r).is_ok() {
                    continue;
                }
                if !pre.iter().all(|&s| pair[r * n + s]) {
                    continue;
                }
                for &p in add {
                    if !pair[p * n + r] {
                        pair[p * n + r] = true;
                        pair[r * n + p] = true;
                        changed = true;
                    }
                }
            }
        }
    }

    let mut result = InferredInvariants {
        known: atoms.iter().map(|atom| (*atom).clone()).collect(),
        vocabulary: task.vocabulary.iter().cloned().chain(atoms.iter().map(|atom| atom.predicate.clone())).collect(),
        ..InferredInvariants::default()
    };
    let mut may_delete = vec![false; n];
    for action in &task.actions {
        for d in ids(&action.del).into_iter().chain(ids(&action.may_del)) {
            may_delete[d] = true;
        }
    }
    for (i, atom) in atoms.iter().enumerate() {
        if !single[i] {
            result.unreachable.insert((*atom).clone());
            continue;
        }
        result.reachable.insert((*atom).clone());
        if task.init.contains(*atom) && !may_delete[i] {
            result.always_true.insert((*atom).clone());
        }
        for (j, other) in atoms.iter().enumerate().skip(i + 1) {
            if single[j] && !pair[i * n + j] {
                let (a, b) = if atom <= other { ((*atom).clone(), (*other).clone()) } else { ((*other).clone(), (*atom).clone()) };
                result.mutexes.insert((a, b));
            }
        }
    }
    result
}
