//! Dynamic Sequence Nodes in the executor (thesis §6.2.4): compiled into a [`DsnModel`] with
//! the plan, reordered when the DSN (re)starts and after each of its units succeeds.
//!
//! A DSN runs its units one at a time, like a memory sequence over the chosen order: the first
//! unit of the cheapest STRIPS-feasible order of the units still to do, weighed from the
//! current KB — so a part moved while the robot works changes the next choice. A unit that
//! fails fails the DSN; when no order is feasible the DSN fails without ticking a child and
//! [`DsnState::failure`] says why — or, if it waits for the world ([`crate::dsn::WAIT_KEY`]),
//! returns RUNNING and weighs again at the next tick.

use super::plan::{LeafRuntime, Plan, PlanIndex, PlanOp};
use super::tick::children;
use crate::analysis::models::{ModelOrigin, infer_node_model, sequence_model};
use crate::analysis::{NoCatalog, NodeModel};
use crate::dsn::search::OrderMethod;
use crate::dsn::weigh::WeighScratch;
use crate::dsn::{CostNode, DsnModel, POSE_FUNCTION, POSE_OF_KEY, REACH_KEY, UnitSpec, WAIT_KEY, distinct_models};
use crate::kb::KnowledgeBase;
use crate::model::ActionModel;
use crate::order::CostMatrix;
use crate::tree::{NodeKind, TreeDocument};

/// A DSN's run-time state.
#[derive(Clone, Debug)]
pub(crate) struct DsnRuntime {
    pub index: PlanIndex,
    pub model: DsnModel,
    pub scratch: WeighScratch,
    pub matrix: CostMatrix,
    /// Units not finished in this run of the DSN, in child order.
    pub remaining: Vec<usize>,
    /// Finished units, in the order they ran.
    pub done: Vec<usize>,
    /// The chosen order of `remaining` (the running unit first).
    pub order: Vec<usize>,
    pub current: Option<usize>,
    pub cost: f64,
    pub method: Option<OrderMethod>,
    pub failure: Option<String>,
    /// How often an order was chosen.
    pub choices: u64,
    /// How often the cheapest pairwise-feasible order failed the STRIPS simulation.
    pub strips_rejections: u64,
}

impl DsnRuntime {
    fn new(index: PlanIndex, model: DsnModel) -> Self {
        let n = model.units().len();
        Self {
            index,
            scratch: model.weigh_scratch(),
            matrix: CostMatrix::new(n),
            remaining: Vec::with_capacity(n),
            done: Vec::with_capacity(n),
            order: Vec::with_capacity(n),
            current: None,
            cost: 0.0,
            method: None,
            failure: None,
            choices: 0,
            strips_rejections: 0,
            model,
        }
    }

    /// A new run of the DSN: every unit is to do.
    pub fn start(&mut self) {
        self.remaining.clear();
        self.remaining.extend(0..self.model.units().len());
        self.done.clear();
        self.order.clear();
        self.current = None;
        self.failure = None;
    }
}

/// A DSN's state as the studio and the trace show it.
#[derive(Clone, Copy, Debug)]
pub struct DsnState<'a> {
    /// The DSN's instance.
    pub index: PlanIndex,
    /// Its compiled model (units, feasibility graph).
    pub model: &'a DsnModel,
    /// Units finished in this run, in the order they ran.
    pub done: &'a [usize],
    /// The chosen order of the units still to do; the first is running.
    pub planned: &'a [usize],
    /// The chosen order's cost (eq 6.2–6.7).
    pub cost: f64,
    /// How the order was found, once one was.
    pub method: Option<OrderMethod>,
    /// Why the DSN failed without ticking a child — no order of its remaining children is
    /// feasible — or, for a DSN that waits for the world ([`crate::dsn::WAIT_KEY`]), why it
    /// waits.
    pub failure: Option<&'a str>,
    /// The DSN waits for the world instead of failing.
    pub waits_for_world: bool,
    /// How often an order was chosen so far.
    pub choices: u64,
    /// How often the cheapest pairwise-feasible order failed the STRIPS simulation, so that
    /// the branch and bound chose.
    pub strips_rejections: u64,
}

impl DsnRuntime {
    pub(crate) fn view(&self) -> DsnState<'_> {
        DsnState {
            index: self.index,
            model: &self.model,
            done: &self.done,
            planned: &self.order,
            cost: self.cost,
            method: self.method,
            failure: self.failure.as_deref(),
            waits_for_world: self.model.waits_for_world(),
            choices: self.choices,
            strips_rejections: self.strips_rejections,
        }
    }
}

/// Compiles every DSN of `plan`. `actions` is eq 6.3's `A` (the domain's ground actions), or
/// `None` for the distinct models of the tree's action leaves.
pub(crate) fn compile_dsns<W>(
    plan: &Plan,
    leaves: &[LeafRuntime<W>],
    documents: &[&TreeDocument],
    kb: &mut KnowledgeBase,
    actions: Option<&[ActionModel]>,
) -> Vec<DsnRuntime> {
    let dsns: Vec<PlanIndex> =
        (0..plan.nodes.len() as PlanIndex).filter(|&index| matches!(plan.nodes[index as usize].op, PlanOp::DynamicSequence(_))).collect();
    if dsns.is_empty() {
        return Vec::new();
    }
    let tree_actions;
    let actions = if let Some(actions) = actions {
        actions
    } else {
        let models = plan.leaf_info.iter().zip(leaves).filter(|(_, leaf)| matches!(leaf, LeafRuntime::Action(_)));
        tree_actions = distinct_models(models.filter_map(|(info, _)| info.model.as_ref()));
        &tree_actions
    };
    let builder = Builder { plan, documents };
    dsns.into_iter()
        .map(|index| {
            let mut leaf_models = Vec::new();
            let units = builder.units(index, kb, &mut leaf_models);
            let reach_m =
                builder.node(index).and_then(|node| node.metadata.get(REACH_KEY)).and_then(|text| text.parse().ok()).unwrap_or(1.0);
            let model = DsnModel::new(units, &leaf_models, actions, reach_m, kb);
            let waits = builder.node(index).and_then(|node| node.metadata.get(WAIT_KEY)).is_some_and(|text| text == "true");
            DsnRuntime::new(index, if waits { model.waiting_for_world() } else { model })
        })
        .collect()
}

struct Builder<'a> {
    plan: &'a Plan,
    documents: &'a [&'a TreeDocument],
}

impl Builder<'_> {
    fn node(&self, index: PlanIndex) -> Option<&crate::tree::Node> {
        let node = self.plan.nodes[index as usize];
        let name = &self.plan.tree_names[node.tree as usize];
        self.documents.iter().find_map(|document| document.tree(name)).and_then(|tree| tree.get(node.node))
    }

    /// The model of a plan node by the analysis's inference (Alg 3–6, corrected).
    fn model(&self, index: PlanIndex) -> NodeModel {
        let node = self.plan.nodes[index as usize];
        let name = &self.plan.tree_names[node.tree as usize];
        self.documents
            .iter()
            .find(|document| document.tree(name).is_some())
            .and_then(|document| infer_node_model(document, name, node.node, &NoCatalog, None))
            .unwrap_or_else(|| NodeModel::unknown(ModelOrigin::Unknown))
    }

    fn is_condition(&self, index: PlanIndex) -> bool {
        matches!(self.plan.nodes[index as usize].op, PlanOp::Formula(_) | PlanOp::ScriptCondition(_))
            || self.node(index).is_some_and(|node| matches!(node.kind, NodeKind::Condition { .. } | NodeKind::NamedCondition(_)))
    }

    /// The DSN's units: each child with the conditions right before it.
    fn units(&self, dsn: PlanIndex, kb: &mut KnowledgeBase, leaf_models: &mut Vec<ActionModel>) -> Vec<UnitSpec> {
        let kids = children(self.plan, self.plan.nodes[dsn as usize].children);
        let mut units = Vec::new();
        let mut first = 0;
        for (position, &child) in kids.iter().enumerate() {
            let last = position + 1 == kids.len();
            if self.is_condition(child) && !last {
                continue;
            }
            let members = &kids[first..=position];
            let models: Vec<NodeModel> = members.iter().map(|&member| self.model(member)).collect();
            let refs: Vec<&NodeModel> = models.iter().collect();
            let (model, _) = sequence_model(&refs);
            let costs: Vec<CostNode> = members.iter().map(|&member| self.cost(member, kb, leaf_models)).collect();
            let name = self.node(child).map_or_else(|| format!("child {}", position + 1), crate::tree::Node::display_name);
            units.push(UnitSpec { children: first..position + 1, model, cost: CostNode::Sequence(costs), name });
            first = position + 1;
        }
        units
    }

    /// How a plan node's cost is computed (eq 6.5–6.7 and the decorator rules).
    fn cost(&self, index: PlanIndex, kb: &mut KnowledgeBase, leaf_models: &mut Vec<ActionModel>) -> CostNode {
        let node = self.plan.nodes[index as usize];
        let kids = children(self.plan, node.children);
        let mut each = |builder: &Self| kids.iter().map(|&child| builder.cost(child, kb, leaf_models)).collect::<Vec<_>>();
        match node.op {
            PlanOp::Leaf(leaf) => {
                let info = &self.plan.leaf_info[leaf as usize];
                let named = self.node(index).and_then(|node| node.metadata.get(POSE_OF_KEY)).cloned();
                let objects: Vec<String> = named.map_or_else(|| info.call.args.iter().rev().cloned().collect(), |object| vec![object]);
                let pose = kb.intern(POSE_FUNCTION);
                let targets = objects.iter().map(|object| vec![pose, kb.intern(object)].into_boxed_slice()).collect();
                let model = info.model.clone().map(|model| {
                    leaf_models.push(model);
                    leaf_models.len() - 1
                });
                CostNode::Action { call: info.call.clone(), targets, model }
            }
            PlanOp::Fallback(_) | PlanOp::AsyncFallback => CostNode::Fallback(each(self)),
            PlanOp::Parallel(threshold) => CostNode::Parallel { threshold, children: each(self) },
            PlanOp::ParallelAll(_) => CostNode::Parallel { threshold: kids.len() as u32, children: each(self) },
            PlanOp::Repeat(times) => {
                let child = each(self).pop().unwrap_or(CostNode::Free);
                CostNode::Repeat { times: times.unwrap_or(1), child: Box::new(child) }
            }
            _ if kids.is_empty() => CostNode::Free,
            // Sequences, DSNs, other controls and decorators: their children in order.
            _ => CostNode::Sequence(each(self)),
        }
    }
}

impl<W> super::tick::Ticker<'_, W> {
    /// A DSN's tick: resume the running unit, or choose the next one from the current KB.
    pub(super) fn dynamic_sequence(
        &mut self,
        index: PlanIndex,
        node: super::plan::PlanNode,
        dsn: u32,
        previous: super::tick::NodeState,
    ) -> crate::Status {
        use crate::Status;
        let plan = self.plan;
        let kids = children(plan, node.children);
        let dsn = dsn as usize;
        if !previous.is_active() {
            self.dsns[dsn].start();
        }
        loop {
            let unit = if let Some(unit) = self.dsns[dsn].current {
                unit
            } else {
                if self.dsns[dsn].remaining.is_empty() {
                    self.halt_all(kids);
                    self.state[index as usize].child_index = 0;
                    return Status::Success;
                }
                let Some(unit) = self.choose_unit(dsn) else {
                    if self.dsns[dsn].model.waits_for_world() {
                        // Nothing can start until the world changes: look again next tick.
                        return Status::Running;
                    }
                    self.halt_all(kids);
                    return Status::Failure;
                };
                self.dsns[dsn].current = Some(unit);
                self.state[index as usize].child_index = self.dsns[dsn].model.units()[unit].children.start as u32;
                unit
            };
            let members = self.dsns[dsn].model.units()[unit].children.clone();
            let start = (self.state[index as usize].child_index as usize).clamp(members.start, members.end);
            for position in start..members.end {
                match self.tick_node(kids[position]) {
                    Status::Success | Status::Skipped => {}
                    Status::Failure => {
                        self.halt_all(kids);
                        self.dsns[dsn].current = None;
                        return Status::Failure;
                    }
                    status => {
                        self.state[index as usize].child_index = position as u32;
                        return status;
                    }
                }
            }
            let runtime = &mut self.dsns[dsn];
            runtime.remaining.retain(|&remaining| remaining != unit);
            runtime.order.retain(|&planned| planned != unit);
            runtime.done.push(unit);
            runtime.current = None;
        }
    }

    /// Weighs the remaining units from the current KB and orders them; the first of the order,
    /// or `None` (with the reason kept) when no order is feasible.
    fn choose_unit(&mut self, dsn: usize) -> Option<usize> {
        let motion = self.motion;
        let world: &W = self.world;
        let kb: &KnowledgeBase = self.kb;
        let runtime = &mut self.dsns[dsn];
        let end_effector = motion.end_effector_m(world, kb);
        let path = |from, to| motion.path_length_m(world, from, to);
        let target = |call: &crate::tree::LeafCall| motion.target_m(world, kb, call);
        let geometry = crate::dsn::weigh::Geometry { path_length_m: &path, target_m: &target };
        let DsnRuntime { model, scratch, matrix, remaining, .. } = runtime;
        model.weigh(remaining, kb, end_effector, &geometry, scratch, matrix);
        runtime.choices += 1;
        match self.order_search.order(&runtime.model, &runtime.remaining, &runtime.matrix, &runtime.scratch.now, kb, &mut runtime.order) {
            Ok((cost, method)) => {
                runtime.cost = cost;
                runtime.method = Some(method);
                runtime.strips_rejections += u64::from(method == OrderMethod::BranchAndBound);
                runtime.failure = None;
                runtime.order.first().copied()
            }
            Err(reason) => {
                runtime.failure = Some(reason);
                None
            }
        }
    }
}
