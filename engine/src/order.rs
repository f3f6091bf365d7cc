//! Ordering the children of a Dynamic Sequence Node (thesis §6.2.4, Alg 7 as corrected): the
//! cheapest path that starts at the end-effector and visits every child once, over the
//! feasibility graph — a shortest Hamiltonian path, not the shortest path Alg 7's line 12
//! names.
//!
//! The problem is a [`CostMatrix`] over the path's nodes: node 0 is the end-effector, nodes
//! 1..=n the children; `cost(a, b)` is the cost of doing `b` right after `a`, or `None` where
//! the edge is infeasible (`del(a) ∩ pre(b) ≠ ∅`). Costs may be negative (eq 6.2's `D/R − I·Q`
//! is, for an action that enables many others): a Hamiltonian path visits each node once, so
//! that is well defined, and no solver here assumes non-negative costs.
//!
//! [`HeldKarp`] is exact (bitset dynamic programming, O(2ⁿ·n²)) up to [`MAX_EXACT_CHILDREN`]
//! children, with its table allocated once for the largest problem it is given
//! ([`HeldKarp::with_capacity`]) so that solving does not allocate; [`heuristic`] (nearest
//! neighbour, then 2-opt and or-opt moves until none improves) takes any size;
//! [`brute_force`] tries every permutation and is the tests' and the evaluation's reference.

/// The most children [`HeldKarp`] solves exactly: its table for 16 children holds 2¹⁶ · 16
/// entries (about 9.4 MB).
pub const MAX_EXACT_CHILDREN: usize = 16;

/// Costs between the end-effector (node 0) and the children (nodes 1..=n).
#[derive(Clone, Debug, PartialEq)]
pub struct CostMatrix {
    size: usize,
    /// Row-major; `f64::INFINITY` marks an infeasible edge.
    costs: Vec<f64>,
}

impl CostMatrix {
    /// A matrix for `children` children where every edge is infeasible.
    pub fn new(children: usize) -> Self {
        let size = children + 1;
        Self { size, costs: vec![f64::INFINITY; size * size] }
    }

    /// Makes this an all-infeasible matrix for `children` children, reusing its memory (no
    /// allocation once it has held as many).
    pub fn reset(&mut self, children: usize) {
        self.size = children + 1;
        self.costs.clear();
        self.costs.resize(self.size * self.size, f64::INFINITY);
    }

    /// A matrix with `cost(from, to)` for every pair of distinct nodes.
    pub fn from_fn(children: usize, mut cost: impl FnMut(usize, usize) -> Option<f64>) -> Self {
        let mut matrix = Self::new(children);
        for from in 0..matrix.size {
            for to in 1..matrix.size {
                if from != to {
                    matrix.set(from, to, cost(from, to));
                }
            }
        }
        matrix
    }

    /// The number of children.
    pub fn children(&self) -> usize {
        self.size - 1
    }

    /// Sets the cost of doing `to` right after `from` (`None`: infeasible). A non-finite cost
    /// is infeasible too.
    pub fn set(&mut self, from: usize, to: usize, cost: Option<f64>) {
        self.costs[from * self.size + to] = cost.filter(|cost| cost.is_finite()).unwrap_or(f64::INFINITY);
    }

    /// The cost of doing `to` right after `from`, if feasible.
    pub fn cost(&self, from: usize, to: usize) -> Option<f64> {
        let cost = self.raw(from, to);
        cost.is_finite().then_some(cost)
    }

    fn raw(&self, from: usize, to: usize) -> f64 {
        self.costs[from * self.size + to]
    }

    /// The cost of visiting the children in `order` (each 1..=n once) from the end-effector,
    /// if every step is feasible.
    pub fn path_cost(&self, order: &[usize]) -> Option<f64> {
        let mut total = 0.0;
        let mut at = 0;
        for &next in order {
            total += self.cost(at, next)?;
            at = next;
        }
        Some(total)
    }
}

/// The exact solver, with its table allocated once.
#[derive(Clone, Debug)]
pub struct HeldKarp {
    capacity: usize,
    /// `best[mask * capacity + last]`: the cheapest path from the end-effector through the
    /// children in `mask`, ending at child `last` (0-based).
    best: Vec<f64>,
    /// The child before `last` on that path (`u8::MAX`: the end-effector).
    before: Vec<u8>,
}

impl HeldKarp {
    /// A solver for up to `children` children (at most [`MAX_EXACT_CHILDREN`]).
    pub fn with_capacity(children: usize) -> Self {
        let capacity = children.min(MAX_EXACT_CHILDREN);
        let entries = (1_usize << capacity) * capacity.max(1);
        Self { capacity, best: vec![f64::INFINITY; entries], before: vec![u8::MAX; entries] }
    }

    /// The most children this solver takes.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The cheapest feasible order of `matrix`'s children, written into `order` (children
    /// 1..=n), and its cost; `None` if no order is feasible or the matrix has more children
    /// than [`Self::capacity`]. Ties go to the order found first, so the answer is
    /// deterministic.
    pub fn solve(&mut self, matrix: &CostMatrix, order: &mut Vec<usize>) -> Option<f64> {
        let n = matrix.children();
        order.clear();
        if n == 0 {
            return Some(0.0);
        }
        if n > self.capacity {
            return None;
        }
        // Indexed by `mask * n + last`: the table is as compact as this problem allows.
        let stride = n;
        let full = (1_usize << n) - 1;
        self.best[..(full + 1) * stride].fill(f64::INFINITY);
        for child in 0..n {
            self.best[(1 << child) * stride + child] = matrix.raw(0, child + 1);
            self.before[(1 << child) * stride + child] = u8::MAX;
        }
        for mask in 1..=full {
            // The children in `mask` are where a path may end; the others where it may go next.
            let mut ends = mask;
            while ends != 0 {
                let last = ends.trailing_zeros() as usize;
                ends &= ends - 1;
                let here = self.best[mask * stride + last];
                if !here.is_finite() {
                    continue;
                }
                let row = &matrix.costs[(last + 1) * matrix.size + 1..(last + 2) * matrix.size];
                let mut nexts = full & !mask;
                while nexts != 0 {
                    let next = nexts.trailing_zeros() as usize;
                    nexts &= nexts - 1;
                    let through = here + row[next];
                    let to = (mask | (1 << next)) * stride + next;
                    // An infeasible step is +∞ and never lower.
                    if through < self.best[to] {
                        self.best[to] = through;
                        self.before[to] = u8::try_from(last).unwrap_or(u8::MAX);
                    }
                }
            }
        }
        let (mut last, cost) = (0..n).map(|last| (last, self.best[full * stride + last])).filter(|(_, cost)| cost.is_finite()).fold(
            None,
            |best: Option<(usize, f64)>, (last, cost)| match best {
                Some((_, lowest)) if lowest <= cost => best,
                _ => Some((last, cost)),
            },
        )?;
        let mut mask = full;
        loop {
            order.push(last + 1);
            let before = self.before[mask * stride + last];
            mask &= !(1 << last);
            if before == u8::MAX {
                break;
            }
            last = usize::from(before);
        }
        order.reverse();
        Some(cost)
    }
}

/// Every permutation of the children, cheapest first found: the reference for tests and the
/// evaluation (n! orders: for small n only).
pub fn brute_force(matrix: &CostMatrix) -> Option<(f64, Vec<usize>)> {
    let mut order: Vec<usize> = (1..=matrix.children()).collect();
    let mut best: Option<(f64, Vec<usize>)> = None;
    permute(&mut order, 0, matrix, &mut best);
    best
}

fn permute(order: &mut [usize], from: usize, matrix: &CostMatrix, best: &mut Option<(f64, Vec<usize>)>) {
    if from == order.len() {
        if let Some(cost) = matrix.path_cost(order)
            && best.as_ref().is_none_or(|(lowest, _)| cost < *lowest)
        {
            *best = Some((cost, order.to_vec()));
        }
        return;
    }
    for index in from..order.len() {
        order.swap(from, index);
        permute(order, from + 1, matrix, best);
        order.swap(from, index);
    }
}

/// A good feasible order for any number of children (not necessarily the cheapest): from each
/// child as the first, the nearest feasible neighbour at each step (backtracking when it gets
/// stuck), then 2-opt (reverse a run) and or-opt (move a run of up to 3) moves while one lowers
/// the cost; the cheapest of these.
pub fn heuristic(matrix: &CostMatrix) -> Option<(f64, Vec<usize>)> {
    let mut best: Option<(f64, Vec<usize>)> = None;
    for first in 1..=matrix.children() {
        let Some(start) = nearest_neighbour(matrix, first) else { continue };
        let Some(found) = improve(matrix, start) else { continue };
        if best.as_ref().is_none_or(|(lowest, _)| found.0 < *lowest) {
            best = Some(found);
        }
    }
    if matrix.children() == 0 {
        return Some((0.0, Vec::new()));
    }
    best
}

/// 2-opt and or-opt moves on `order` while one lowers its cost.
fn improve(matrix: &CostMatrix, mut order: Vec<usize>) -> Option<(f64, Vec<usize>)> {
    let mut cost = matrix.path_cost(&order)?;
    let n = order.len();
    let mut improved = true;
    while improved {
        improved = false;
        for start in 0..n {
            for end in start + 1..n {
                let mut candidate = order.clone();
                candidate[start..=end].reverse();
                improved |= accept(matrix, &mut order, &mut cost, candidate);
                for length in 1..=3.min(n - start) {
                    let mut candidate = order.clone();
                    let run: Vec<usize> = candidate.drain(start..start + length).collect();
                    let at = end.min(candidate.len());
                    candidate.splice(at..at, run);
                    improved |= accept(matrix, &mut order, &mut cost, candidate);
                }
            }
        }
    }
    Some((cost, order))
}

fn accept(matrix: &CostMatrix, order: &mut Vec<usize>, cost: &mut f64, candidate: Vec<usize>) -> bool {
    match matrix.path_cost(&candidate) {
        Some(candidate_cost) if candidate_cost < *cost - 1e-12 => {
            *order = candidate;
            *cost = candidate_cost;
            true
        }
        _ => false,
    }
}

/// `first` (if the end-effector can start there), then the nearest feasible neighbour at each
/// step, trying the next nearest where a choice leads to a dead end (depth-first, cheapest
/// first; bounded to `n²` dead ends, then `None`).
fn nearest_neighbour(matrix: &CostMatrix, first: usize) -> Option<Vec<usize>> {
    matrix.cost(0, first)?;
    let n = matrix.children();
    let mut order = Vec::with_capacity(n);
    let mut used = vec![false; n + 1];
    used[first] = true;
    order.push(first);
    let mut budget = n * n + 1;
    extend(matrix, first, &mut order, &mut used, &mut budget).then_some(order)
}

fn extend(matrix: &CostMatrix, at: usize, order: &mut Vec<usize>, used: &mut [bool], budget: &mut usize) -> bool {
    if order.len() == matrix.children() {
        return true;
    }
    let mut next: Vec<(f64, usize)> =
        (1..=matrix.children()).filter(|&child| !used[child]).filter_map(|child| Some((matrix.cost(at, child)?, child))).collect();
    next.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    for (_, child) in next {
        used[child] = true;
        order.push(child);
        if extend(matrix, child, order, used, budget) {
            return true;
        }
        order.pop();
        used[child] = false;
        if *budget == 0 {
            return false;
        }
        *budget -= 1;
    }
    false
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::float_cmp)]

    use proptest::prelude::*;

    use super::*;

    fn matrix(children: usize, costs: &[(usize, usize, f64)]) -> CostMatrix {
        let mut matrix = CostMatrix::new(children);
        for &(from, to, cost) in costs {
            matrix.set(from, to, Some(cost));
        }
        matrix
    }

    #[test]
    fn the_cheapest_path_from_the_end_effector_visits_every_child_once() {
        // Three parts on a line: the end-effector next to 3, then 2, then 1.
        let distance = |a: usize, b: usize| (a.abs_diff(b) as f64) * 10.0;
        let position = |node: usize| if node == 0 { 4 } else { node };
        let line = CostMatrix::from_fn(3, |a, b| Some(distance(position(a), position(b))));
        let mut order = Vec::new();
        let cost = HeldKarp::with_capacity(3).solve(&line, &mut order).unwrap();
        assert_eq!((order.as_slice(), cost), ([3, 2, 1].as_slice(), 30.0));
        assert_eq!(brute_force(&line), Some((30.0, vec![3, 2, 1])));
        assert_eq!(heuristic(&line), Some((30.0, vec![3, 2, 1])));
    }

    #[test]
    fn infeasible_edges_are_avoided_and_no_order_is_none() {
        // 1 → 2 only: from the end-effector, 1 first is the one feasible order.
        let only = matrix(2, &[(0, 1, 5.0), (0, 2, 1.0), (1, 2, 5.0)]);
        let mut order = Vec::new();
        assert_eq!(HeldKarp::with_capacity(2).solve(&only, &mut order), Some(10.0));
        assert_eq!(order, [1, 2]);
        let none = matrix(2, &[(0, 1, 1.0), (0, 2, 1.0)]);
        assert_eq!(HeldKarp::with_capacity(2).solve(&none, &mut order), None);
        assert_eq!(brute_force(&none), None);
        assert_eq!(heuristic(&none), None);
        assert_eq!(HeldKarp::with_capacity(2).solve(&CostMatrix::new(3), &mut order), None, "more children than its capacity");
    }

    #[test]
    fn negative_costs_are_fine_for_a_path_that_visits_each_child_once() {
        let rewarding = matrix(2, &[(0, 1, -5.0), (0, 2, 1.0), (1, 2, 2.0), (2, 1, -7.0)]);
        let mut order = Vec::new();
        assert_eq!(HeldKarp::with_capacity(2).solve(&rewarding, &mut order), Some(-6.0));
        assert_eq!(order, [2, 1]);
    }

    fn random_matrix(children: usize, seed: &[(u8, i16)]) -> CostMatrix {
        let mut values = seed.iter().cycle();
        CostMatrix::from_fn(children, |_, _| {
            let &(feasible, cost) = values.next().unwrap();
            (feasible % 5 != 0).then_some(f64::from(cost) / 8.0)
        })
    }

    proptest! {
        #[test]
        fn held_karp_finds_what_brute_force_finds(children in 1_usize..=8, seed in prop::collection::vec((any::<u8>(), -400_i16..400), 1..90)) {
            let matrix = random_matrix(children, &seed);
            let mut order = Vec::new();
            let exact = HeldKarp::with_capacity(8).solve(&matrix, &mut order);
            let reference = brute_force(&matrix);
            prop_assert_eq!(exact.is_some(), reference.is_some());
            if let (Some(cost), Some((lowest, _))) = (exact, reference) {
                prop_assert!((cost - lowest).abs() < 1e-9, "{cost} vs {lowest}");
                prop_assert_eq!(matrix.path_cost(&order), Some(cost));
                let mut seen = order.clone();
                seen.sort_unstable();
                prop_assert_eq!(seen, (1..=children).collect::<Vec<_>>());
                if let Some((found, path)) = heuristic(&matrix) {
                    prop_assert!(found >= cost - 1e-9);
                    prop_assert_eq!(matrix.path_cost(&path), Some(found));
                }
            }
        }
    }
}
