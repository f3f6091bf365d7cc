//! The cheapest order of a DSN's remaining units whose STRIPS simulation from the current
//! state succeeds (thesis Alg 7, corrected: pairwise feasibility is necessary, not sufficient).
//!
//! The cheapest Hamiltonian path over the feasibility graph comes first: exact
//! ([`HeldKarp`]) up to [`MAX_EXACT_CHILDREN`] units, [`heuristic`] beyond. If simulating the
//! units' models along it fails — a unit's precondition deleted two steps earlier, say — a
//! branch and bound over orders takes over: depth first, cheapest edge first, a prefix pruned
//! as soon as its simulated state makes the next unit inapplicable or its cost plus the
//! cheapest way into every remaining unit reaches the best complete order. Its search is
//! bounded ([`BRANCH_AND_BOUND_BUDGET`] prefixes); the best order found is used.

use super::{AtomSet, DsnModel};
use crate::kb::KnowledgeBase;
use crate::order::{CostMatrix, HeldKarp, MAX_EXACT_CHILDREN, heuristic};

/// The most prefixes the branch and bound extends before it settles for the best order found.
pub const BRANCH_AND_BOUND_BUDGET: u64 = 1 << 20;

/// How an order was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrderMethod {
    /// Held–Karp's optimum, which the STRIPS simulation accepted.
    Exact,
    /// The heuristic's order (more than [`MAX_EXACT_CHILDREN`] units), which the simulation
    /// accepted.
    Heuristic,
    /// The cheapest order the branch and bound found after the simulation rejected the first.
    BranchAndBound,
}

impl OrderMethod {
    /// A short name for the inspector and reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Exact => "exact (Held–Karp)",
            Self::Heuristic => "heuristic",
            Self::BranchAndBound => "branch and bound (STRIPS-checked)",
        }
    }
}

/// Working memory for ordering, allocated once per executor for its largest DSN.
#[derive(Clone, Debug)]
pub struct OrderSearch {
    held_karp: HeldKarp,
    candidate: Vec<usize>,
    states: Vec<AtomSet>,
    unknowns: Vec<AtomSet>,
    prefix: Vec<usize>,
    best: Vec<usize>,
    used: Vec<bool>,
    min_in: Vec<f64>,
    options: Vec<(f64, usize)>,
}

struct Bound {
    best_cost: f64,
    found: bool,
    expansions: u64,
}

impl OrderSearch {
    /// Memory for DSNs of up to `units` units over up to `words` atom words.
    pub fn new(units: usize, words: usize) -> Self {
        let set = AtomSet::with_words(words.max(1));
        Self {
            held_karp: HeldKarp::with_capacity(units),
            candidate: Vec::with_capacity(units),
            states: vec![set.clone(); units + 1],
            unknowns: vec![set; units + 1],
            prefix: Vec::with_capacity(units),
            best: Vec::with_capacity(units),
            used: vec![false; units + 1],
            min_in: vec![0.0; units + 1],
            options: vec![(0.0, 0); (units + 1) * (units + 1)],
        }
    }

    /// Orders `remaining` (units of `model`, weighed into `matrix` by [`DsnModel::weigh`] from
    /// the state `now`): the units in order into `order`, with the order's cost and how it was
    /// found; or why no order works.
    pub fn order(
        &mut self,
        model: &DsnModel,
        remaining: &[usize],
        matrix: &CostMatrix,
        now: &AtomSet,
        kb: &KnowledgeBase,
        order: &mut Vec<usize>,
    ) -> Result<(f64, OrderMethod), String> {
        order.clear();
        let m = remaining.len();
        if m == 0 {
            return Ok((0.0, OrderMethod::Exact));
        }
        let first = if m <= MAX_EXACT_CHILDREN && m <= self.held_karp.capacity() {
            self.held_karp.solve(matrix, &mut self.candidate).map(|cost| (cost, OrderMethod::Exact))
        } else {
            heuristic(matrix).map(|(cost, found)| {
                self.candidate.clear();
                self.candidate.extend(found);
                (cost, OrderMethod::Heuristic)
            })
        };
        if let Some((cost, method)) = first
            && self.simulates(model, remaining, now)
        {
            order.extend(self.candidate.iter().map(|&node| remaining[node - 1]));
            return Ok((cost, method));
        }
        if let Some(cost) = self.branch_and_bound(model, remaining, matrix, now) {
            order.extend(self.best.iter().map(|&node| remaining[node - 1]));
            return Ok((cost, OrderMethod::BranchAndBound));
        }
        Err(no_order_reason(model, remaining, now, kb))
    }

    /// Whether the units of `self.candidate` (matrix nodes) run one after the other from `now`.
    fn simulates(&mut self, model: &DsnModel, remaining: &[usize], now: &AtomSet) -> bool {
        let (state, unknown) = (&mut self.states[0], &mut self.unknowns[0]);
        state.copy_from(now);
        unknown.clear();
        self.candidate.iter().enumerate().all(|(step, &node)| {
            let masks = &model.masks[remaining[node - 1]];
            let applicable = masks.applicable(state, unknown);
            apply(model, masks, step, state, unknown);
            applicable
        })
    }

    fn branch_and_bound(&mut self, model: &DsnModel, remaining: &[usize], matrix: &CostMatrix, now: &AtomSet) -> Option<f64> {
        let m = remaining.len();
        self.states[0].copy_from(now);
        self.unknowns[0].clear();
        self.used[..=m].fill(false);
        self.prefix.clear();
        self.best.clear();
        let mut rest_bound = 0.0;
        for to in 1..=m {
            let cheapest = (0..=m).filter(|&from| from != to).filter_map(|from| matrix.cost(from, to)).fold(f64::INFINITY, f64::min);
            if !cheapest.is_finite() {
                return None;
            }
            self.min_in[to] = cheapest;
            rest_bound += cheapest;
        }
        let mut bound = Bound { best_cost: f64::INFINITY, found: false, expansions: 0 };
        self.extend(model, remaining, matrix, 0, 0.0, rest_bound, &mut bound);
        bound.found.then_some(bound.best_cost)
    }

    #[allow(clippy::too_many_arguments)] // the search's state, kept on the stack of the recursion
    fn extend(
        &mut self,
        model: &DsnModel,
        remaining: &[usize],
        matrix: &CostMatrix,
        last: usize,
        cost: f64,
        rest_bound: f64,
        bound: &mut Bound,
    ) {
        let m = remaining.len();
        let depth = self.prefix.len();
        if depth == m {
            if cost < bound.best_cost {
                bound.best_cost = cost;
                bound.found = true;
                self.best.clear();
                self.best.extend_from_slice(&self.prefix);
            }
            return;
        }
        if bound.expansions >= BRANCH_AND_BOUND_BUDGET || cost + rest_bound >= bound.best_cost {
            return;
        }
        bound.expansions += 1;
        let row = depth * (m + 1);
        let mut count = 0;
        for to in 1..=m {
            if self.used[to] {
                continue;
            }
            if let Some(step) = matrix.cost(last, to) {
                self.options[row + count] = (step, to);
                count += 1;
            }
        }
        self.options[row..row + count].sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for option in 0..count {
            let (step, to) = self.options[row + option];
            let masks = &model.masks[remaining[to - 1]];
            let (before, after) = self.states.split_at_mut(depth + 1);
            let (unknown_before, unknown_after) = self.unknowns.split_at_mut(depth + 1);
            if !masks.applicable(&before[depth], &unknown_before[depth]) {
                continue;
            }
            after[0].copy_from(&before[depth]);
            unknown_after[0].copy_from(&unknown_before[depth]);
            apply(model, masks, depth, &mut after[0], &mut unknown_after[0]);
            self.used[to] = true;
            self.prefix.push(to);
            self.extend(model, remaining, matrix, to, cost + step, rest_bound - self.min_in[to], bound);
            self.prefix.pop();
            self.used[to] = false;
        }
    }
}

/// Applies the unit at position `step` of an order; after the first unit, a DSN that waits for
/// the world treats its exogenous atoms as unknown (they may come true meanwhile).
fn apply(model: &DsnModel, masks: &super::UnitMasks, step: usize, state: &mut AtomSet, unknown: &mut AtomSet) {
    masks.apply(state, unknown);
    if step == 0
        && let Some(exogenous) = &model.exogenous
    {
        unknown.insert_all(exogenous);
    }
}

/// Why no order of `remaining` runs from `now`: the units whose preconditions fail right now,
/// or that every order undoes one.
fn no_order_reason(model: &DsnModel, remaining: &[usize], now: &AtomSet, kb: &KnowledgeBase) -> String {
    let names: Vec<&str> = remaining.iter().map(|&unit| model.units[unit].name.as_str()).collect();
    let mut blocked = Vec::new();
    for &unit in remaining {
        let masks = &model.masks[unit];
        let unknown = model.empty_set();
        if masks.applicable(now, &unknown) {
            continue;
        }
        let mut missing = Vec::new();
        for (index, key) in model.universe.keys().iter().enumerate() {
            if masks.pre_true.contains(index) && !now.contains(index) {
                missing.push(render_atom(key, kb));
            } else if masks.pre_false.contains(index) && now.contains(index) {
                missing.push(format!("(not {})", render_atom(key, kb)));
            }
        }
        blocked.push(format!("`{}` needs {}", model.units[unit].name, missing.join(", ")));
    }
    let detail = if blocked.len() == remaining.len() {
        format!("none can start now: {}", blocked.join("; "))
    } else if blocked.is_empty() {
        "each order has a child that undoes a later child's precondition".to_owned()
    } else {
        format!("{}, and no order of the others makes that true", blocked.join("; "))
    };
    format!("no order of the remaining children ({}) is feasible from the current state: {detail}", names.join(", "))
}

fn render_atom(key: &[crate::kb::Symbol], kb: &KnowledgeBase) -> String {
    let parts: Vec<&str> = key.iter().map(|&symbol| kb.name(symbol)).collect();
    format!("({})", parts.join(" "))
}
