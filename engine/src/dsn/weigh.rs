//! The costs of a DSN's units from the current knowledge base (thesis eq 6.2–6.7).
//!
//! At a leaf, doing action `a'` after `a` costs `cost(a, a') = D(a, a')/R − I(a')·Q(a')`
//! (eq 6.2): `D` is the length of the end-effector's path from `a`'s target to `a'`'s (a
//! [`MotionModel`] may add detours; straight by default), `R` the robot's reach, `I(a') = 1`
//! iff `a'` is executable in the state the simulated predecessors leave, and
//! `Q(a') = |{b ∈ A | pre_b ⊆ S ∪ add_{a'} \ del_{a'}}| / |A|` (eq 6.3) the share of the ground
//! actions `A` that are executable afterwards. The quality term is charged to the action it
//! describes: evaluated in the state its predecessor leaves, it rewards putting a unit where it
//! can run and enables most. Costs can be negative — a Hamiltonian path visits each unit once,
//! so the ordering stays well defined ([`crate::order`]).
//!
//! Composite children add up their leaves (sequence, eq 6.5), take their cheapest child
//! (fallback, eq 6.6) or `T · mean` (parallel, eq 6.7); a repeat-n costs `n ·` its child, other
//! decorators their child, conditions nothing (see [`super`] for why). A leaf's target is where
//! the cell's [`MotionModel::target_m`] says, else the KB pose `(pose o)` of the object its
//! metadata [`super::POSE_OF_KEY`] names, else of the last argument that has one; a leaf
//! without a target does not move the end-effector.

use nalgebra::Point3;

use super::{AtomSet, CostNode, DsnModel, POSE_FUNCTION};
use crate::kb::KnowledgeBase;
use crate::order::CostMatrix;
use crate::tree::LeafCall;

/// What a cell tells a DSN about its robot's motion.
pub trait MotionModel<W> {
    /// Where the end-effector is now (metres, world frame); `None` if unknown.
    fn end_effector_m(&self, world: &W, kb: &KnowledgeBase) -> Option<Point3<f64>>;

    /// The length of the path the end-effector takes from `from` to `to`, detours included
    /// (metres). Straight by default.
    fn path_length_m(&self, world: &W, from: Point3<f64>, to: Point3<f64>) -> f64 {
        let _ = world;
        (to - from).norm()
    }

    /// Where the action `call` takes the end-effector, if the cell knows better than the KB
    /// pose of its object (a grasp point above a part, a slot of a fixture). `None` by default.
    fn target_m(&self, world: &W, kb: &KnowledgeBase, call: &LeafCall) -> Option<Point3<f64>> {
        let _ = (world, kb, call);
        None
    }
}

/// What weighing asks of the robot's geometry ([`MotionModel`] bound to a world).
pub struct Geometry<'a> {
    /// Path length from one point to another, metres.
    pub path_length_m: &'a dyn Fn(Point3<f64>, Point3<f64>) -> f64,
    /// An action's target, when the cell gives one.
    pub target_m: &'a dyn Fn(&LeafCall) -> Option<Point3<f64>>,
}

/// The motion model used when the cell gives none: the end-effector is the KB pose
/// `(pose ee)`, and paths are straight.
pub struct KbMotion;

impl<W> MotionModel<W> for KbMotion {
    fn end_effector_m(&self, _world: &W, kb: &KnowledgeBase) -> Option<Point3<f64>> {
        // Looked up by symbol: no key is built (weighing does not allocate).
        let key = [kb.symbols().lookup(POSE_FUNCTION)?, kb.symbols().lookup(super::END_EFFECTOR_OBJECT)?];
        kb.pose_ids(&key).map(|pose| Point3::from(pose.translation.vector))
    }
}

/// Preallocated working memory for weighing one DSN.
#[derive(Clone, Debug)]
pub struct WeighScratch {
    /// The current state `S`.
    pub(crate) now: AtomSet,
    /// `S` after each remaining unit (by position in the remaining list).
    after: Vec<AtomSet>,
    /// Where each remaining unit leaves the end-effector.
    exits: Vec<Option<Point3<f64>>>,
    state: AtomSet,
    pool: Vec<AtomSet>,
    empty: AtomSet,
}

impl DsnModel {
    /// Working memory for weighing this DSN (allocated once, with the executor).
    pub fn weigh_scratch(&self) -> WeighScratch {
        let depth = self.units.iter().map(|unit| cost_depth(&unit.cost)).max().unwrap_or(1) + 1;
        WeighScratch {
            now: self.empty_set(),
            after: vec![self.empty_set(); self.units.len()],
            exits: vec![None; self.units.len()],
            state: self.empty_set(),
            pool: vec![self.empty_set(); depth],
            empty: self.empty_set(),
        }
    }

    /// Fills `matrix` (node 0 the end-effector at `end_effector`, node `k + 1` the unit
    /// `remaining[k]`) with the cost of doing each unit after each other one, or `None` where
    /// the feasibility graph has no edge. `geometry` gives path lengths and targets;
    /// `scratch.now` is read from `kb` first. Does not allocate once `matrix` has held this
    /// many units.
    pub fn weigh(
        &self,
        remaining: &[usize],
        kb: &KnowledgeBase,
        end_effector: Option<Point3<f64>>,
        geometry: &Geometry<'_>,
        scratch: &mut WeighScratch,
        matrix: &mut CostMatrix,
    ) {
        matrix.reset(remaining.len());
        self.read_state(kb, &mut scratch.now);
        let WeighScratch { now, after, exits, state, pool, empty } = scratch;
        let eval = Evaluator { model: self, kb, geometry, empty };
        for (k, &unit) in remaining.iter().enumerate() {
            state.copy_from(now);
            let mut at = end_effector;
            let cost = eval.cost(&self.units[unit].cost, &mut at, state, pool);
            matrix.set(0, k + 1, Some(cost));
            exits[k] = at;
            after[k].copy_from(now);
            self.masks[unit].apply_effects(&mut after[k]);
        }
        for (i, &from) in remaining.iter().enumerate() {
            for (j, &to) in remaining.iter().enumerate() {
                if i == j || !self.may_follow(from, to) {
                    continue;
                }
                state.copy_from(&after[i]);
                let mut at = exits[i];
                let cost = eval.cost(&self.units[to].cost, &mut at, state, pool);
                matrix.set(i + 1, j + 1, Some(cost));
            }
        }
    }
}

struct Evaluator<'a> {
    model: &'a DsnModel,
    kb: &'a KnowledgeBase,
    geometry: &'a Geometry<'a>,
    empty: &'a AtomSet,
}

impl Evaluator<'_> {
    /// The cost of `node` starting with the end-effector `at` in `state`; moves `at` and
    /// applies the leaves' models to `state` as the node would.
    fn cost(&self, node: &CostNode, at: &mut Option<Point3<f64>>, state: &mut AtomSet, pool: &mut [AtomSet]) -> f64 {
        match node {
            CostNode::Free => 0.0,
            CostNode::Action { call, targets, model } => {
                let target = (self.geometry.target_m)(call)
                    .or_else(|| targets.iter().find_map(|key| self.kb.pose_ids(key)).map(|pose| Point3::from(pose.translation.vector)));
                let distance = match (*at, target) {
                    (Some(from), Some(to)) => (self.geometry.path_length_m)(from, to),
                    _ => 0.0,
                };
                *at = target.or(*at);
                let mut cost = distance / self.model.reach_m;
                if let Some(leaf) = model.map(|index| &self.model.leaf_masks[index]) {
                    let executable = leaf.applicable(state, self.empty);
                    leaf.apply_effects(state);
                    if executable {
                        cost -= self.quality(state);
                    }
                }
                cost
            }
            CostNode::Sequence(children) => children.iter().map(|child| self.cost(child, at, state, pool)).sum(),
            CostNode::Fallback(children) => {
                let Some((scratch, deeper)) = pool.split_first_mut() else { return 0.0 };
                let mut best: Option<(f64, usize)> = None;
                for (index, child) in children.iter().enumerate() {
                    scratch.copy_from(state);
                    let mut child_at = *at;
                    let cost = self.cost(child, &mut child_at, scratch, deeper);
                    if best.is_none_or(|(lowest, _)| cost < lowest) {
                        best = Some((cost, index));
                    }
                }
                let Some((cost, index)) = best else { return 0.0 };
                // Replay the cheapest branch on the caller's state and end-effector.
                self.cost(&children[index], at, state, deeper);
                cost
            }
            CostNode::Parallel { threshold, children } => {
                if children.is_empty() {
                    return 0.0;
                }
                let sum: f64 = children.iter().map(|child| self.cost(child, at, state, pool)).sum();
                f64::from(*threshold) * sum / children.len() as f64
            }
            CostNode::Repeat { times, child } => f64::from(*times) * self.cost(child, at, state, pool),
        }
    }

    /// Eq 6.3 in `state` (the state right after the action).
    fn quality(&self, state: &AtomSet) -> f64 {
        let actions = &self.model.actions;
        if actions.is_empty() {
            return 0.0;
        }
        let enabled = actions.iter().filter(|action| action.applicable(state, self.empty)).count();
        enabled as f64 / actions.len() as f64
    }
}

fn cost_depth(node: &CostNode) -> usize {
    match node {
        CostNode::Free | CostNode::Action { .. } => 0,
        CostNode::Sequence(children) | CostNode::Parallel { children, .. } => children.iter().map(cost_depth).max().unwrap_or(0),
        CostNode::Fallback(children) => 1 + children.iter().map(cost_depth).max().unwrap_or(0),
        CostNode::Repeat { child, .. } => cost_depth(child),
    }
}
