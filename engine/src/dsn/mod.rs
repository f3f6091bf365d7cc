//! Dynamic Sequence Nodes at run time (thesis §6.2.4, Alg 7 as corrected): what a DSN knows of
//! its children, the feasibility graph over them, their costs (eq 6.2–6.7) and the cheapest
//! order whose STRIPS simulation succeeds.
//!
//! A DSN is compiled once, with its executor, into a [`DsnModel`]:
//! - **Units.** A DSN reorders *units*, not bare children: a unit is a child together with the
//!   condition children right before it. Eq 6.4 gives a condition the cost of its right sibling
//!   minus ε so that reordering keeps it in front of that sibling; ordering the two as one unit
//!   does exactly that, for any costs. (Inside a composite child a condition costs nothing: it
//!   moves nothing and takes no time, and adding `C_rs − ε` to a sum would count the sibling
//!   twice.)
//! - **Models.** Each unit's STRIPS model is the sequence model (Alg 3, corrected) of its
//!   children's models, inferred by [`crate::analysis::infer_node_model`] — the same inference
//!   the static analysis reports.
//! - **Feasibility graph.** A [`petgraph`] graph over the units and the end-effector with an
//!   edge `v1 → v2` iff `del(v1) ∩ pre⁺(v2) = ∅` and `add(v1) ∩ pre⁻(v2) = ∅` (the erratum of
//!   Alg 7 lines 3/7: the printed `del_{v1} ∩ pre_{v1}` compares a node with itself and removes
//!   every edge of a pick; a negative precondition is the mirror case). The end-effector has no
//!   effects, so every unit may come first.
//!
//! Every time the DSN (re)starts and after each unit succeeds, the remaining units are weighed
//! from the current knowledge base ([`weigh`]) and ordered ([`search`]).

mod bits;
pub mod search;
pub mod weigh;

use petgraph::graph::{DiGraph, NodeIndex};

use crate::analysis::NodeModel;
use crate::kb::{KnowledgeBase, Symbol};
use crate::model::{ActionModel, Literal, ModelAtom};
pub use bits::AtomSet;
use bits::AtomUniverse;

/// The KB function that gives an object's pose (`(pose p1)`), which a leaf's target and the
/// end-effector are read from.
pub const POSE_FUNCTION: &str = "pose";
/// The object whose pose is the end-effector's when the cell gives no [`weigh::MotionModel`].
pub const END_EFFECTOR_OBJECT: &str = "ee";
/// DSN metadata: the robot's reach `R` of eq 6.2, in metres (default 1).
pub const REACH_KEY: &str = "umbra:reach_m";
/// DSN metadata: `true` makes the DSN wait (RUNNING, re-weighing every tick) instead of failing
/// while no order is feasible only because the world has not yet made true what no child of the
/// DSN makes true — a human's or another machine's work (thesis Fig 6.14). Such *exogenous*
/// atoms are then assumed to come true in time for every child but the first.
pub const WAIT_KEY: &str = "umbra:wait_for_world";
/// Leaf metadata: the object whose pose the leaf moves the end-effector to (default: the last
/// argument of the call that has a pose in the KB).
pub const POSE_OF_KEY: &str = "umbra:pose_of";

/// How a unit's cost is computed: a small tree mirroring the unit's nodes (eq 6.5–6.7 and the
/// decorator rules of §6.2.4).
#[derive(Clone, Debug, PartialEq)]
pub enum CostNode {
    /// An action leaf: eq 6.2 from the previous target to this one's. `targets` are the KB
    /// pose keys it may move to, in preference order (the first with a pose is used).
    Action {
        /// The leaf's call (for [`weigh::MotionModel::target_m`]).
        call: crate::tree::LeafCall,
        /// Candidate pose keys (`[pose, object]`).
        targets: Vec<Box<[Symbol]>>,
        /// The leaf's STRIPS model, if known (for `I(a)` and `Q(a)`).
        model: Option<usize>,
    },
    /// A condition or any node that moves nothing (cost 0).
    Free,
    /// Eq 6.5: the sum of the children's costs, in order.
    Sequence(Vec<CostNode>),
    /// Eq 6.6: the cheapest child's cost.
    Fallback(Vec<CostNode>),
    /// Eq 6.7: `T · mean(children)`.
    Parallel {
        /// The success threshold `T`.
        threshold: u32,
        /// The children.
        children: Vec<CostNode>,
    },
    /// A repeat-n decorator: `n · cost(child)`.
    Repeat {
        /// How often the child runs.
        times: u32,
        /// The child.
        child: Box<CostNode>,
    },
}

/// One unit of a DSN as the executor describes it when compiling.
#[derive(Clone, Debug)]
pub struct UnitSpec {
    /// The positions of the unit's children among the DSN's children (conditions, then one
    /// other child, or conditions only at the end).
    pub children: std::ops::Range<usize>,
    /// The unit's model: the sequence model of its children's models.
    pub model: NodeModel,
    /// How its cost is computed.
    pub cost: CostNode,
    /// A name for diagnostics (the last child's label).
    pub name: String,
}

/// A vertex of the feasibility graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Vertex {
    /// Where the end-effector is when ordering starts.
    EndEffector,
    /// Unit `i` of the DSN.
    Unit(usize),
}

/// A unit's STRIPS model over the DSN's atom universe.
#[derive(Clone, Debug, Default)]
pub(crate) struct UnitMasks {
    pub pre_true: AtomSet,
    pub pre_false: AtomSet,
    pub add: AtomSet,
    pub del: AtomSet,
    /// Atoms the unit may change without the model saying how.
    pub uncertain: AtomSet,
    /// The unit's precondition is not a conjunction of literals (only its literals are checked),
    /// or the unit may change anything.
    pub opaque: bool,
}

impl UnitMasks {
    /// `true` iff the known preconditions hold in `state` (atoms in `unknown` pass).
    pub fn applicable(&self, state: &AtomSet, unknown: &AtomSet) -> bool {
        self.pre_true.subset_of_or(state, unknown) && self.pre_false.disjoint_or(state, unknown)
    }

    /// `state ← (state \ del) ∪ add`, ignoring what is uncertain (for weighing).
    pub fn apply_effects(&self, state: &mut AtomSet) {
        state.remove_all(&self.del);
        state.insert_all(&self.add);
    }

    /// `state ← (state \ del) ∪ add`, uncertain atoms become unknown.
    pub fn apply(&self, state: &mut AtomSet, unknown: &mut AtomSet) {
        state.remove_all(&self.del);
        state.insert_all(&self.add);
        unknown.insert_all(&self.uncertain);
        if self.opaque {
            unknown.fill();
        }
    }
}

/// A compiled DSN: units, atoms, ground actions and the feasibility graph.
#[derive(Clone, Debug)]
pub struct DsnModel {
    pub(crate) units: Vec<UnitSpec>,
    pub(crate) masks: Vec<UnitMasks>,
    /// Leaf models referenced by [`CostNode::Action`] (`pre_true`, `pre_false`, `add`, `del`).
    pub(crate) leaf_masks: Vec<UnitMasks>,
    /// The ground actions `A` of eq 6.3.
    pub(crate) actions: Vec<UnitMasks>,
    pub(crate) universe: AtomUniverse,
    pub(crate) graph: DiGraph<Vertex, ()>,
    /// The graph's unit edges as a dense table, `feasible[from * n + to]`, for weighing, which
    /// asks for every pair (the end-effector reaches all).
    pub(crate) feasible: Vec<bool>,
    pub(crate) reach_m: f64,
    /// [`WAIT_KEY`]: the exogenous atoms (preconditions no unit establishes), or `None` when the
    /// DSN fails instead of waiting.
    pub(crate) exogenous: Option<AtomSet>,
}

impl DsnModel {
    /// Compiles a DSN from its units, the leaf models its cost trees refer to and the ground
    /// actions `A` of eq 6.3 (the domain's; the caller passes the tree's action models when it
    /// has no domain). `kb` interns the atoms' symbols.
    pub fn new(units: Vec<UnitSpec>, leaf_models: &[ActionModel], actions: &[ActionModel], reach_m: f64, kb: &mut KnowledgeBase) -> Self {
        let mut universe = AtomUniverse::default();
        let mut masks: Vec<UnitMasks> = units.iter().map(|unit| unit_masks(&unit.model, &mut universe, kb)).collect();
        let mut leaf_masks: Vec<UnitMasks> = leaf_models.iter().map(|model| model_masks(model, &mut universe, kb)).collect();
        let mut actions: Vec<UnitMasks> = actions.iter().map(|model| model_masks(model, &mut universe, kb)).collect();
        let words = universe.words();
        let resize = |set: &mut UnitMasks| {
            for part in [&mut set.pre_true, &mut set.pre_false, &mut set.add, &mut set.del, &mut set.uncertain] {
                part.resize(words);
            }
        };
        masks.iter_mut().chain(&mut leaf_masks).chain(&mut actions).for_each(resize);
        let n = units.len();
        let mut graph = DiGraph::with_capacity(n + 1, n * n + n);
        let end_effector = graph.add_node(Vertex::EndEffector);
        let vertices: Vec<NodeIndex> = (0..n).map(|unit| graph.add_node(Vertex::Unit(unit))).collect();
        let mut feasible = vec![false; n * n];
        for &to in &vertices {
            graph.add_edge(end_effector, to, ());
        }
        for from in 0..n {
            for to in 0..n {
                if from != to && edge_feasible(&masks[from], &masks[to]) {
                    graph.add_edge(vertices[from], vertices[to], ());
                    feasible[from * n + to] = true;
                }
            }
        }
        let reach_m = if reach_m.is_finite() && reach_m > 0.0 { reach_m } else { 1.0 };
        Self { units, masks, leaf_masks, actions, universe, graph, feasible, reach_m, exogenous: None }
    }

    /// Makes the DSN wait for the world ([`WAIT_KEY`]) instead of failing when only exogenous
    /// preconditions block it.
    #[must_use]
    pub fn waiting_for_world(mut self) -> Self {
        let mut established = AtomSet::with_words(self.universe.words());
        for masks in &self.masks {
            established.insert_all(&masks.add);
            established.insert_all(&masks.del);
            established.insert_all(&masks.uncertain);
        }
        let mut exogenous = AtomSet::with_words(self.universe.words());
        for masks in &self.masks {
            exogenous.insert_all(&masks.pre_true);
            exogenous.insert_all(&masks.pre_false);
        }
        exogenous.remove_all(&established);
        self.exogenous = Some(exogenous);
        self
    }

    /// Whether the DSN waits for the world instead of failing ([`WAIT_KEY`]).
    pub fn waits_for_world(&self) -> bool {
        self.exogenous.is_some()
    }

    /// The units, in the DSN's child order.
    pub fn units(&self) -> &[UnitSpec] {
        &self.units
    }

    /// The feasibility graph (vertex 0 is the end-effector, vertex `i + 1` unit `i`).
    pub fn graph(&self) -> &DiGraph<Vertex, ()> {
        &self.graph
    }

    /// Whether unit `to` may follow unit `from` (Alg 7, corrected).
    pub fn may_follow(&self, from: usize, to: usize) -> bool {
        from != to && self.feasible.get(from * self.units.len() + to).copied().unwrap_or(false)
    }

    /// The robot's reach `R` (eq 6.2), metres.
    pub fn reach_m(&self) -> f64 {
        self.reach_m
    }

    /// The truth of every atom of the universe in `kb`.
    pub(crate) fn read_state(&self, kb: &KnowledgeBase, state: &mut AtomSet) {
        state.clear();
        for (index, key) in self.universe.keys().iter().enumerate() {
            if kb.holds_ids(key) {
                state.insert(index);
            }
        }
    }

    /// Words of this DSN's atom sets.
    pub(crate) fn words(&self) -> usize {
        self.universe.words()
    }

    /// An empty atom set of this DSN's size.
    pub(crate) fn empty_set(&self) -> AtomSet {
        AtomSet::with_words(self.universe.words())
    }
}

/// Alg 7 (corrected) lines 3/7: `v2` may follow `v1` unless `v1` undoes a precondition of `v2`.
fn edge_feasible(from: &UnitMasks, to: &UnitMasks) -> bool {
    from.del.disjoint(&to.pre_true) && from.add.disjoint(&to.pre_false)
}

fn unit_masks(model: &NodeModel, universe: &mut AtomUniverse, kb: &mut KnowledgeBase) -> UnitMasks {
    let mut masks = model_masks(&model.model, universe, kb);
    for atom in &model.uncertain {
        masks.uncertain.insert(universe.index(atom, kb));
    }
    masks.opaque = model.opaque;
    masks
}

fn model_masks(model: &ActionModel, universe: &mut AtomUniverse, kb: &mut KnowledgeBase) -> UnitMasks {
    let mut masks = UnitMasks::default();
    for Literal { positive, atom } in &model.pre {
        let index = universe.index(atom, kb);
        if *positive { masks.pre_true.insert(index) } else { masks.pre_false.insert(index) }
    }
    for atom in &model.add {
        masks.add.insert(universe.index(atom, kb));
    }
    for atom in &model.del {
        masks.del.insert(universe.index(atom, kb));
    }
    masks
}

/// The distinct action models of `models`, in first-seen order (the default `A` of eq 6.3).
pub fn distinct_models<'a>(models: impl IntoIterator<Item = &'a ActionModel>) -> Vec<ActionModel> {
    let mut distinct: Vec<ActionModel> = Vec::new();
    for model in models {
        if !distinct.contains(model) {
            distinct.push(model.clone());
        }
    }
    distinct
}

/// The KB key `[predicate, args…]` of a ground atom.
pub(crate) fn atom_key(atom: &ModelAtom, kb: &mut KnowledgeBase) -> Box<[Symbol]> {
    std::iter::once(kb.intern(&atom.predicate)).chain(atom.args.iter().map(|arg| kb.intern(arg))).collect()
}
