//! Compiling a tree document into an execution plan: SubTrees inlined, children stored
//! contiguously, leaves bound to their behaviours and conditions compiled against the KB.

use std::fmt;

use thiserror::Error;

use super::INITIAL_PHASE;
pub(crate) use super::op::PlanOp;
use super::registry::{ActionBehavior, BarrierFunction, BehaviorRegistry, ConditionBehavior, SharedControlFunction};
use super::scripting::{self, NodeScripts, ScriptCompiler, SetBlackboard};
use crate::blackboard::{Blackboard, Program, ScopeId};
use crate::kb::KnowledgeBase;
use crate::limits::{Expansion, Limit, Limits};
use crate::logic::{CompiledFormula, parse_formula};
use crate::model::ActionModel;
use crate::tree::{LeafCall, NodeClass, NodeId, NodeKind, Tree, TreeDocument};

/// Index of a node in the compiled plan (an "instance": a tree referenced twice by SubTree
/// nodes has two instances of each of its nodes).
pub type PlanIndex = u32;

/// One problem that keeps a tree from being executed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CompileProblem {
    /// The tree the node belongs to.
    pub tree: String,
    /// The node, if the problem is about one.
    pub node: Option<NodeId>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for CompileProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.node {
            Some(node) => write!(f, "tree `{}`, node {node}: {}", self.tree, self.message),
            None => write!(f, "tree `{}`: {}", self.tree, self.message),
        }
    }
}

/// Why a document could not be compiled; lists every problem found, not just the first.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("{} problem(s) keep the tree from running:\n  {}", problems.len(), problems.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n  "))]
pub struct CompileError {
    /// The problems, in tree order.
    pub problems: Vec<CompileProblem>,
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct ChildRange {
    pub start: u32,
    pub len: u32,
}

/// A phase of a PHAST tree (thesis §6.4.2): what a δ decorator waits for, and what
/// [`super::Executor::phase`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseRef {
    /// p₀ ([`INITIAL_PHASE`]): no second-level node ran yet.
    Initial,
    /// The root's child at this position ran last.
    RootChild(u32),
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct PlanNode {
    pub op: PlanOp,
    pub children: ChildRange,
    pub tree: u32,
    pub node: NodeId,
    pub parent: Option<PlanIndex>,
    /// The blackboard scope of the tree instance the node belongs to.
    pub scope: ScopeId,
    /// The node's pre- and post-condition scripts (index into [`Plan::node_scripts`]).
    pub scripts: Option<u32>,
}

/// Static data of a leaf instance.
pub(crate) struct LeafInfo {
    pub call: LeafCall,
    pub model: Option<ActionModel>,
}

/// Run-time behaviour of a leaf instance.
pub(crate) enum LeafRuntime<W> {
    Action(Box<dyn ActionBehavior<W>>),
    /// A HAN with a registered behaviour.
    Human(Box<dyn ActionBehavior<W>>),
    /// A HAN without one: PAUSED until this formula (its expected effects) holds (eq 6.8).
    HumanExpectation(u32),
    Condition(Box<dyn ConditionBehavior<W>>),
    Barrier(Box<dyn BarrierFunction<W>>),
    SharedControl(Box<dyn SharedControlFunction<W>>),
}

/// The compiled, immutable structure.
pub(crate) struct Plan {
    pub nodes: Vec<PlanNode>,
    pub children: Vec<PlanIndex>,
    pub tree_names: Vec<String>,
    pub leaf_info: Vec<LeafInfo>,
    /// Every script of the tree, parsed.
    pub programs: Vec<Program>,
    pub node_scripts: Vec<NodeScripts>,
    pub set_blackboards: Vec<SetBlackboard>,
    pub switches: Vec<super::builtins::SwitchSpec>,
    pub loops: Vec<super::entries::LoopSpec>,
    /// The entries `WasEntryUpdated`, `SkipUnlessUpdated` and `WaitValueUpdate` nodes watch.
    pub entry_keys: Vec<String>,
    /// The `key` ports of `UnsetBlackboard` nodes.
    pub unset_keys: Vec<crate::blackboard::PortText>,
    /// The durations of `Sleep` and `Delay` nodes.
    pub durations: Vec<super::timers::Duration>,
    /// Per child of the root, the PHAST phase it stands for and that phase's name: its label,
    /// or p₀ for an unlabelled child or one labelled `p0` (the fall-back phase, Alg 12).
    pub root_phases: Vec<(PhaseRef, String)>,
    /// The tree has δ nodes (a PHAST tree): its phase is kept on the blackboard.
    pub has_deltas: bool,
}

/// Everything compilation produces.
pub(crate) struct Compiled<W> {
    pub plan: Plan,
    pub leaves: Vec<LeafRuntime<W>>,
    pub formulas: Vec<CompiledFormula>,
    /// The blackboard before the first tick: a scope per tree instance, literal SubTree ports set.
    pub blackboard: Blackboard,
}

pub(crate) fn compile<W: 'static>(
    document: &TreeDocument,
    tree_name: &str,
    libraries: &[&TreeDocument],
    registry: &BehaviorRegistry<W>,
    kb: &mut KnowledgeBase,
    limits: &Limits,
) -> Result<Compiled<W>, CompileError> {
    // The budgets first, from sizes computed without inlining (a SubTree "billion laughs" is
    // refused here instead of being expanded). Plan indices are u32.
    let mut budget = *limits;
    budget.max_subtree_instances = budget.max_subtree_instances.min(u64::from(u32::MAX));
    if let Err(error) = Expansion::of(document, libraries).check(tree_name, &budget) {
        return Err(CompileError { problems: vec![CompileProblem { tree: tree_name.to_owned(), node: None, message: error.to_string() }] });
    }
    let mut compiler = Compiler {
        document,
        libraries,
        registry,
        kb,
        plan: Plan {
            nodes: Vec::new(),
            children: Vec::new(),
            tree_names: Vec::new(),
            leaf_info: Vec::new(),
            programs: Vec::new(),
            node_scripts: Vec::new(),
            set_blackboards: Vec::new(),
            switches: Vec::new(),
            loops: Vec::new(),
            entry_keys: Vec::new(),
            unset_keys: Vec::new(),
            durations: Vec::new(),
            root_phases: Vec::new(),
            has_deltas: false,
        },
        blackboard: Blackboard::new(),
        scope: Blackboard::ROOT,
        leaves: Vec::new(),
        formulas: Vec::new(),
        problems: Vec::new(),
        stack: Vec::new(),
        deltas: Vec::new(),
        max_depth: limits.max_tree_depth,
        dsn_count: 0,
    };
    match compiler.find_tree(tree_name) {
        Some(tree) => match tree.root() {
            Some(root) => {
                compiler.stack.push(tree_name.to_owned());
                let tree_index = compiler.tree_index(tree_name);
                compiler.node(tree, tree_index, root, None, 0);
            }
            None => compiler.problem(tree_name, None, "the tree is empty".to_owned()),
        },
        None => compiler.problem(tree_name, None, "no such tree in the document or its libraries".to_owned()),
    }
    compiler.resolve_deltas();
    if compiler.problems.is_empty() {
        Ok(Compiled { plan: compiler.plan, leaves: compiler.leaves, formulas: compiler.formulas, blackboard: compiler.blackboard })
    } else {
        Err(CompileError { problems: compiler.problems })
    }
}

struct Compiler<'a, W> {
    document: &'a TreeDocument,
    libraries: &'a [&'a TreeDocument],
    registry: &'a BehaviorRegistry<W>,
    kb: &'a mut KnowledgeBase,
    plan: Plan,
    /// The blackboard's scopes, one per tree instance inlined so far.
    blackboard: Blackboard,
    /// The scope of the tree instance being compiled.
    scope: ScopeId,
    leaves: Vec<LeafRuntime<W>>,
    formulas: Vec<CompiledFormula>,
    problems: Vec<CompileProblem>,
    /// Trees being inlined (to detect SubTree recursion).
    stack: Vec<String>,
    /// δ nodes and the phase names they wait for.
    deltas: Vec<(PlanIndex, String)>,
    /// [`Limits::max_tree_depth`]: the recursion below never goes deeper (a backstop for
    /// recursive SubTrees, which the expansion counts only once).
    max_depth: usize,
    /// DSNs compiled so far.
    dsn_count: u32,
}

impl<'a, W: 'static> Compiler<'a, W> {
    fn find_tree(&self, name: &str) -> Option<&'a Tree> {
        self.document.tree(name).or_else(|| self.libraries.iter().find_map(|library| library.tree(name)))
    }

    fn tree_index(&mut self, name: &str) -> u32 {
        if let Some(index) = self.plan.tree_names.iter().position(|n| n == name) {
            return index as u32;
        }
        self.plan.tree_names.push(name.to_owned());
        (self.plan.tree_names.len() - 1) as u32
    }

    fn problem(&mut self, tree: &str, node: Option<NodeId>, message: String) {
        self.problems.push(CompileProblem { tree: tree.to_owned(), node, message });
    }

    fn node(&mut self, tree: &Tree, tree_index: u32, id: NodeId, parent: Option<PlanIndex>, depth: usize) -> PlanIndex {
        let index = self.plan.nodes.len() as PlanIndex;
        self.plan.nodes.push(PlanNode {
            op: PlanOp::Invalid,
            children: ChildRange { start: 0, len: 0 },
            tree: tree_index,
            node: id,
            parent,
            scope: self.scope,
            scripts: None,
        });
        let tree_name = self.plan.tree_names[tree_index as usize].clone();
        let Some(node) = tree.get(id) else {
            self.problem(&tree_name, Some(id), "dangling node reference".to_owned());
            return index;
        };
        if depth >= self.max_depth {
            let unit = Limit::TreeDepth.unit();
            let message = format!("the tree is deeper than {} {unit} ({})", self.max_depth, Limit::TreeDepth.name());
            self.problem(&tree_name, Some(id), message);
            return index;
        }
        let child_count = node.children().len();
        match node.kind.class() {
            NodeClass::Control if child_count == 0 => {
                self.problem(&tree_name, Some(id), "a control node needs at least one child".to_owned());
            }
            NodeClass::Decorator if child_count != 1 => {
                self.problem(&tree_name, Some(id), "a decorator needs exactly one child".to_owned());
            }
            _ => {}
        }
        let scripts = self.node_scripts(&tree_name, id, node);
        let op = self.op(&tree_name, id, node, index);
        // BT.CPP creates the entries its built-ins' `{key}` ports name when it builds the tree.
        if let Some(call) = node.kind.call().filter(|_| super::builtins::executes_builtin(&node.kind)) {
            super::entries::declare_port_entries(&mut self.blackboard, self.scope, call);
        }
        let mut child_indices: Vec<PlanIndex> =
            node.children().iter().map(|&child| self.node(tree, tree_index, child, Some(index), depth + 1)).collect();
        if let (NodeKind::SubTree { tree: referenced, .. }, PlanOp::SubTree) = (&node.kind, op)
            && let Some(child) = self.inline_subtree(&tree_name, id, node, referenced, index, depth)
        {
            child_indices.push(child);
        }
        let start = self.plan.children.len() as u32;
        self.plan.children.extend(&child_indices);
        let plan_node = &mut self.plan.nodes[index as usize];
        plan_node.op = op;
        plan_node.scripts = scripts;
        plan_node.children = ChildRange { start, len: child_indices.len() as u32 };
        index
    }

    fn scripts(&mut self) -> ScriptCompiler<'_> {
        ScriptCompiler { programs: &mut self.plan.programs }
    }

    /// The node's `_failureIf` … `_onHalted` scripts, parsed into the plan.
    fn node_scripts(&mut self, tree_name: &str, id: NodeId, node: &crate::tree::Node) -> Option<u32> {
        match self.scripts().node_scripts(node) {
            Ok(Some(scripts)) => {
                self.plan.node_scripts.push(scripts);
                Some((self.plan.node_scripts.len() - 1) as u32)
            }
            Ok(None) => None,
            Err(problems) => {
                for problem in problems {
                    self.problem(tree_name, Some(id), problem);
                }
                None
            }
        }
    }

    /// A scripting node's operation ([`scripting`]).
    fn scripting_op(&mut self, kind: &NodeKind) -> Result<PlanOp, String> {
        match kind {
            NodeKind::Action(call) if call.name == "SetBlackboard" => {
                self.plan.set_blackboards.push(scripting::set_blackboard(call)?);
                Ok(PlanOp::SetBlackboard((self.plan.set_blackboards.len() - 1) as u32))
            }
            NodeKind::Action(call) => Ok(PlanOp::Script(self.scripts().code(call)?)),
            NodeKind::NamedCondition(call) => Ok(PlanOp::ScriptCondition(self.scripts().code(call)?)),
            NodeKind::CustomDecorator(call) => {
                let (program, otherwise) = self.scripts().precondition(call)?;
                Ok(PlanOp::Precondition(program, otherwise))
            }
            _ => Err("not a scripting node".to_owned()),
        }
    }

    fn inline_subtree(
        &mut self,
        tree_name: &str,
        id: NodeId,
        node: &crate::tree::Node,
        referenced: &str,
        index: PlanIndex,
        depth: usize,
    ) -> Option<PlanIndex> {
        if self.stack.iter().any(|name| name == referenced) {
            let cycle = format!("{} → {referenced}", self.stack.join(" → "));
            self.problem(tree_name, Some(id), format!("SubTree `{referenced}` is recursive ({cycle})"));
            return None;
        }
        let Some(subtree) = self.find_tree(referenced) else {
            self.problem(tree_name, Some(id), format!("SubTree `{referenced}` names no tree of the document or its libraries"));
            return None;
        };
        let Some(root) = subtree.root() else {
            self.problem(tree_name, Some(id), format!("SubTree `{referenced}` is empty"));
            return None;
        };
        // The SubTree's own blackboard scope, as BT.CPP creates one per SubTree node.
        let outer = self.scope;
        match scripting::subtree_scope(&mut self.blackboard, outer, node) {
            Ok(scope) => self.scope = scope,
            Err(message) => self.problem(tree_name, Some(id), message),
        }
        self.stack.push(referenced.to_owned());
        let sub_index = self.tree_index(referenced);
        let child = self.node(subtree, sub_index, root, Some(index), depth + 1);
        self.stack.pop();
        self.scope = outer;
        Some(child)
    }

    fn op(&mut self, tree_name: &str, id: NodeId, node: &crate::tree::Node, index: PlanIndex) -> PlanOp {
        match &node.kind {
            NodeKind::Sequence { mode } => PlanOp::Sequence(*mode),
            // Reordered at run time (thesis §6.2.4, `super::dynamic`).
            NodeKind::DynamicSequence => {
                self.dsn_count += 1;
                PlanOp::DynamicSequence(self.dsn_count - 1)
            }
            NodeKind::Fallback { mode } => PlanOp::Fallback(*mode),
            NodeKind::Parallel { success_threshold } => {
                let n = node.children().len() as u32;
                if *success_threshold == 0 || *success_threshold > n {
                    self.problem(tree_name, Some(id), format!("parallel threshold m = {success_threshold} must satisfy 1 ≤ m ≤ N = {n}"));
                }
                PlanOp::Parallel(*success_threshold)
            }
            NodeKind::Inverter => PlanOp::Inverter,
            NodeKind::Repeat { times } => PlanOp::Repeat(*times),
            NodeKind::RetryUntilSuccess { attempts } => PlanOp::Retry(*attempts),
            NodeKind::ForceSuccess => PlanOp::ForceSuccess,
            NodeKind::ForceFailure => PlanOp::ForceFailure,
            NodeKind::Timeout { ticks } => PlanOp::Timeout(*ticks),
            NodeKind::Delta { phase } => {
                self.deltas.push((index, phase.clone()));
                PlanOp::Delta(PhaseRef::Initial)
            }
            NodeKind::SubTree { .. } => PlanOp::SubTree,
            kind if scripting::is_scripting_node(kind) => {
                let op = self.scripting_op(kind);
                self.or_invalid(tree_name, id, op)
            }
            kind if super::timers::is_timer_node(kind) => {
                let op = super::timers::timer_op(kind, &mut self.plan);
                self.or_invalid(tree_name, id, op)
            }
            kind if super::entries::is_entry_node(kind) => {
                let op = super::entries::entry_op(kind, &mut self.plan);
                self.or_invalid(tree_name, id, op)
            }
            kind @ (NodeKind::CustomControl(_) | NodeKind::CustomDecorator(_)) if super::builtins::executes_builtin(kind) => {
                let op = super::builtins::builtin_op(kind, node.children().len(), &mut self.plan);
                self.or_invalid(tree_name, id, op)
            }
            NodeKind::CustomControl(call) | NodeKind::CustomDecorator(call) => {
                self.problem(
                    tree_name,
                    Some(id),
                    format!("`{}` is a node type of another tool that Umbra keeps but cannot execute", call.name),
                );
                PlanOp::Invalid
            }
            NodeKind::Condition { formula } => self.formula(tree_name, id, formula),
            NodeKind::Action(call) => self.action_leaf(tree_name, id, call, node.model.as_ref()),
            NodeKind::HumanAction(call) => self.human_leaf(tree_name, id, call, node.model.as_ref()),
            NodeKind::NamedCondition(call) => {
                let factory = self.registry.conditions.get(&call.name).or(self.registry.default_condition.as_ref()).cloned();
                let Some(factory) = factory else {
                    self.problem(tree_name, Some(id), format!("no behaviour is registered for condition `{}`", call.name));
                    return PlanOp::Invalid;
                };
                let made = factory(call);
                self.leaf(tree_name, id, call, node.model.as_ref(), made.map(LeafRuntime::Condition))
            }
            NodeKind::Cbf(call) => {
                let Some(factory) = self.registry.barriers.get(&call.name).cloned() else {
                    self.problem(tree_name, Some(id), format!("no barrier function `{}` is registered", call.name));
                    return PlanOp::Invalid;
                };
                let made = factory(call);
                self.leaf(tree_name, id, call, node.model.as_ref(), made.map(LeafRuntime::Barrier))
            }
            NodeKind::SharedControl(call) => {
                let Some(factory) = self.registry.shared_control.get(&call.name).cloned() else {
                    self.problem(tree_name, Some(id), format!("no shared-control function `{}` is registered", call.name));
                    return PlanOp::Invalid;
                };
                let made = factory(call);
                self.leaf(tree_name, id, call, node.model.as_ref(), made.map(LeafRuntime::SharedControl))
            }
        }
    }

    /// The operation, or [`PlanOp::Invalid`] with the problem kept.
    fn or_invalid(&mut self, tree_name: &str, id: NodeId, op: Result<PlanOp, String>) -> PlanOp {
        op.unwrap_or_else(|message| {
            self.problem(tree_name, Some(id), message);
            PlanOp::Invalid
        })
    }

    fn formula(&mut self, tree_name: &str, id: NodeId, text: &str) -> PlanOp {
        let compiled = parse_formula(text).and_then(|formula| CompiledFormula::compile(&formula, text, self.kb));
        match compiled {
            Ok(compiled) => {
                self.formulas.push(compiled);
                PlanOp::Formula((self.formulas.len() - 1) as u32)
            }
            Err(error) => {
                self.problem(tree_name, Some(id), format!("condition {text:?}: {error}"));
                PlanOp::Invalid
            }
        }
    }

    fn action_leaf(&mut self, tree_name: &str, id: NodeId, call: &LeafCall, model: Option<&ActionModel>) -> PlanOp {
        let factory = self.registry.actions.get(&call.name).or(self.registry.default_action.as_ref()).cloned();
        let Some(factory) = factory else {
            self.problem(tree_name, Some(id), format!("no behaviour is registered for action `{}`", call.name));
            return PlanOp::Invalid;
        };
        let made = factory(call);
        self.leaf(tree_name, id, call, model, made.map(LeafRuntime::Action))
    }

    fn human_leaf(&mut self, tree_name: &str, id: NodeId, call: &LeafCall, model: Option<&ActionModel>) -> PlanOp {
        if let Some(factory) = self.registry.human_actions.get(&call.name).cloned() {
            let made = factory(call);
            return self.leaf(tree_name, id, call, model, made.map(LeafRuntime::Human));
        }
        let Some(model) = model.filter(|m| !m.add.is_empty() || !m.del.is_empty()) else {
            self.problem(
                tree_name,
                Some(id),
                format!("human action `{}` needs a registered behaviour or a model with the effects to wait for", call.name),
            );
            return PlanOp::Invalid;
        };
        let text = model.expectation_formula().unwrap_or_default();
        match parse_formula(&text).and_then(|formula| CompiledFormula::compile(&formula, &text, self.kb)) {
            Ok(compiled) => {
                self.formulas.push(compiled);
                let formula = (self.formulas.len() - 1) as u32;
                self.leaf(tree_name, id, call, Some(model), Ok(LeafRuntime::HumanExpectation(formula)))
            }
            Err(error) => {
                self.problem(tree_name, Some(id), format!("human action `{}`: its model cannot be checked: {error}", call.name));
                PlanOp::Invalid
            }
        }
    }

    fn leaf(
        &mut self,
        tree_name: &str,
        id: NodeId,
        call: &LeafCall,
        model: Option<&ActionModel>,
        made: Result<LeafRuntime<W>, String>,
    ) -> PlanOp {
        match made {
            Ok(runtime) => {
                self.leaves.push(runtime);
                self.plan.leaf_info.push(LeafInfo { call: call.clone(), model: model.cloned() });
                PlanOp::Leaf((self.leaves.len() - 1) as u32)
            }
            Err(message) => {
                self.problem(tree_name, Some(id), format!("`{}`: {message}", call.name));
                PlanOp::Invalid
            }
        }
    }

    /// δ_p(λ) waits for the root child labelled p (the phases of a PHAST tree, §6.4.4).
    fn resolve_deltas(&mut self) {
        self.plan.has_deltas = !self.deltas.is_empty();
        let Some(root) = self.plan.nodes.first().copied() else { return };
        let root_children: Vec<PlanIndex> =
            self.plan.children[root.children.start as usize..(root.children.start + root.children.len) as usize].to_vec();
        self.plan.root_phases = root_children
            .iter()
            .enumerate()
            .map(|(position, &child)| match crate::phast::phase_of_label(self.label_of(child)) {
                Some(label) => (PhaseRef::RootChild(position as u32), label.to_owned()),
                None => (PhaseRef::Initial, INITIAL_PHASE.to_owned()),
            })
            .collect();
        for (delta, phase) in std::mem::take(&mut self.deltas) {
            let reference = if phase == INITIAL_PHASE {
                Some(PhaseRef::Initial)
            } else {
                root_children.iter().position(|&child| self.label_of(child) == Some(phase.as_str())).map(|i| PhaseRef::RootChild(i as u32))
            };
            let node = self.plan.nodes[delta as usize];
            if let Some(reference) = reference {
                self.plan.nodes[delta as usize].op = PlanOp::Delta(reference);
            } else {
                let tree = self.plan.tree_names[node.tree as usize].clone();
                self.problem(
                    &tree,
                    Some(node.node),
                    format!("δ phase `{phase}` is neither `{INITIAL_PHASE}` nor the label of a child of the root"),
                );
            }
        }
    }

    fn label_of(&self, index: PlanIndex) -> Option<&str> {
        let node = self.plan.nodes[index as usize];
        let tree_name = &self.plan.tree_names[node.tree as usize];
        self.find_tree(tree_name)?.get(node.node)?.label.as_deref()
    }
}
