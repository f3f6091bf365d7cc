//! The symbolic walk: visits every node with the context that must hold when it is ticked,
//! asks the SAT solver what the node can return there, and reports unsatisfiable and
//! tautological guards, dead branches, subtrees that never succeed and precondition problems.

use std::collections::BTreeSet;

use rustc_hash::FxHashMap;

use super::AnalysisInput;
use super::models::NodeModel;
use super::prop::Prop;
use super::report::{Code, Diagnostic, Explanation, NodeRef, Severity};
use super::settle::Fact;
use super::sliced::Pacer;
use super::symbolic::{ConstraintKind, Context, SymbolicState, Touched};
use crate::limits::Expansion;
use crate::tree::{Node, NodeKind, Tree};

/// What a node can return in its context.
#[derive(Clone, Copy, Debug)]
pub(super) struct Reach {
    pub may_succeed: bool,
    pub may_fail: bool,
    /// A diagnostic explaining why it cannot succeed or cannot fail (dead nodes are added to it).
    pub cause: Option<usize>,
}

impl Reach {
    pub(super) const ANY: Reach = Reach { may_succeed: true, may_fail: true, cause: None };
}

/// The walker: symbolic state, memoised node facts and the diagnostics found.
pub(super) struct Walker<'i, 'a> {
    pub input: &'i AnalysisInput<'a>,
    pub state: &'i mut SymbolicState,
    pub diagnostics: Vec<Diagnostic>,
    pub models: FxHashMap<NodeRef, NodeModel>,
    pub touched: FxHashMap<NodeRef, Touched>,
    pub pure: FxHashMap<NodeRef, Option<Prop>>,
    /// Trees being expanded (SubTree recursion guard).
    pub stack: Vec<String>,
    /// Nodes whose precondition conflict (a) was already reported, with that diagnostic.
    pub undone_reported: FxHashMap<NodeRef, usize>,
    pub path: Vec<NodeRef>,
    /// Counts units of work (a node visited by the walk, a node's model or effects inferred)
    /// and pauses a sliced analysis.
    pub pacer: &'i mut Pacer,
}

/// The walk's memo tables, kept empty between analyses (in the [`super::AnalysisCache`]) so
/// their allocations are reused: a sliced analysis then never frees, nor grows, a table of a
/// whole tree in one step.
#[derive(Default)]
pub(super) struct Memo {
    models: FxHashMap<NodeRef, NodeModel>,
    touched: FxHashMap<NodeRef, Touched>,
    pure: FxHashMap<NodeRef, Option<Prop>>,
}

impl Memo {
    /// Tables larger than this are not kept (their memory is worth more than their reuse).
    const MAX_KEPT_CAPACITY: usize = 1 << 18;
}

/// Walks every tree that is executed on its own (the main tree, or every tree no other tree
/// references) and is within the depth and SubTree-instance budgets (the walk recurses on the
/// inlined tree); a tree over them gets a [`Code::LimitExceeded`] error instead. The walk is
/// pending whenever `pacer` pauses and goes on where it stopped when polled again.
pub(super) async fn run(input: &AnalysisInput<'_>, state: &mut SymbolicState, pacer: &mut Pacer, memo: &mut Memo) -> Vec<Diagnostic> {
    let expansion = Expansion::of(input.document, &input.libraries);
    let mut walker = Walker {
        input,
        state,
        diagnostics: Vec::new(),
        models: std::mem::take(&mut memo.models),
        touched: std::mem::take(&mut memo.touched),
        pure: std::mem::take(&mut memo.pure),
        stack: Vec::new(),
        undone_reported: FxHashMap::default(),
        path: Vec::new(),
        pacer,
    };
    // A table of a whole tree grown by doubling moves every entry in one step; reserved, it
    // never grows during the walk (a kept table already has the room).
    let nodes = input.document.node_count();
    walker.models.reserve(nodes);
    walker.touched.reserve(nodes);
    walker.pure.reserve(nodes);
    // Measuring the expansion (a pass over the whole document) and reserving end a step.
    walker.pacer.pause().await;
    for name in entry_trees(input) {
        let Some(root) = walker.tree(&name).and_then(Tree::root) else { continue };
        let root = NodeRef { tree: name, node: root };
        if let Err(exceeded) = expansion.check(&root.tree, &input.limits) {
            let message = format!("{exceeded}; the tree was not analysed further");
            walker.diagnose(Severity::Error, Code::LimitExceeded, &root, message);
            continue;
        }
        walker.stack.push(root.tree.clone());
        walker.walk(&root, &Context::new()).await;
        walker.goal_promises(&root);
        walker.stack.clear();
    }
    let fallback =
        input.document.main_tree_name().and_then(|name| Some(NodeRef { tree: name.to_owned(), node: walker.tree(name)?.root()? }));
    for (node, exceeded) in walker.state.take_limit_notes() {
        let Some(node) = node.or_else(|| fallback.clone()) else { continue };
        let message = match exceeded.limit {
            crate::limits::Limit::SatClauses => format!("{exceeded}; that check was skipped"),
            _ => format!("{exceeded}; the guard checks leave it out"),
        };
        let path = vec![node.clone()];
        walker.diagnostics.push(Diagnostic::new(Severity::Warning, Code::LimitExceeded, message, node, path));
    }
    // Name the dead nodes in the message of the finding that kills them.
    for index in 0..walker.diagnostics.len() {
        let diagnostic = &walker.diagnostics[index];
        if diagnostic.dead.is_empty() || diagnostic.code == Code::DeadBranch {
            continue;
        }
        let names: Vec<String> = diagnostic.dead.iter().map(|node| walker.name(node)).collect();
        let suffix = format!("; so {} can never be ticked", names.join(", "));
        walker.diagnostics[index].message.push_str(&suffix);
    }
    let diagnostics = std::mem::take(&mut walker.diagnostics);
    walker.release().await;
    let keep = |capacity: usize| capacity <= Memo::MAX_KEPT_CAPACITY;
    if keep(walker.models.capacity()) && keep(walker.touched.capacity()) && keep(walker.pure.capacity()) {
        *memo = Memo { models: walker.models, touched: walker.touched, pure: walker.pure };
    }
    diagnostics
}

/// Drops `entries`, a unit of work per [`DROPPED_PER_UNIT`] of them.
async fn drop_in_units<T>(mut entries: impl Iterator<Item = T>, pacer: &mut Pacer) {
    while entries.by_ref().take(DROPPED_PER_UNIT).count() > 0 {
        pacer.unit().await;
    }
}

/// Memo entries dropped per unit of work (freeing a model takes about as long as a few dozen
/// entries of the other tables).
const DROPPED_PER_UNIT: usize = 32;

fn entry_trees(input: &AnalysisInput<'_>) -> Vec<String> {
    if let Some(main) = input.document.main_tree_name() {
        return vec![main.to_owned()];
    }
    let referenced: BTreeSet<&str> =
        input.document.trees.values().flat_map(|tree| tree.subtree_references().into_iter().map(|(_, name)| name)).collect();
    input.document.trees.keys().filter(|name| !referenced.contains(name.as_str())).cloned().collect()
}

impl<'a> Walker<'_, 'a> {
    pub fn tree(&self, name: &str) -> Option<&'a Tree> {
        self.input.document.tree(name).or_else(|| self.input.libraries.iter().find_map(|library| library.tree(name)))
    }

    pub fn node(&self, reference: &NodeRef) -> Option<&'a Node> {
        self.tree(&reference.tree)?.get(reference.node)
    }

    /// The children of a node; a SubTree's child is the referenced tree's root (none while that
    /// tree is being expanded: recursion is reported by the structure checks).
    pub fn children(&self, reference: &NodeRef) -> Vec<NodeRef> {
        let Some(node) = self.node(reference) else { return Vec::new() };
        if let NodeKind::SubTree { tree, .. } = &node.kind {
            if self.stack.iter().any(|name| name == tree) {
                return Vec::new();
            }
            return self.tree(tree).and_then(Tree::root).map(|root| vec![NodeRef { tree: tree.clone(), node: root }]).unwrap_or_default();
        }
        node.children().iter().map(|&child| NodeRef { tree: reference.tree.clone(), node: child }).collect()
    }

    pub fn diagnose(&mut self, severity: Severity, code: Code, node: &NodeRef, message: String) -> usize {
        let mut path = self.path.clone();
        if path.last() != Some(node) {
            path.push(node.clone());
        }
        self.diagnostics.push(Diagnostic::new(severity, code, message, node.clone(), path));
        self.diagnostics.len() - 1
    }

    fn name(&self, reference: &NodeRef) -> String {
        let name = self.node(reference).map(Node::display_name).unwrap_or_default();
        format!("`{name}` {}", reference.node)
    }

    /// Empties the memo tables, keeping their allocations; when the analysis pauses, a few
    /// hundred entries per pause point: else the last step of a sliced analysis of a large tree
    /// spends as long freeing them as a hundred steps of walking. Each table is drained in one
    /// pass (taking entries from the front again and again would rescan the emptied buckets).
    async fn release(&mut self) {
        if !self.pacer.pauses() {
            self.models.clear();
            self.touched.clear();
            self.pure.clear();
            return;
        }
        drop_in_units(self.models.drain(), self.pacer).await;
        drop_in_units(self.touched.drain(), self.pacer).await;
        drop_in_units(self.pure.drain(), self.pacer).await;
    }

    /// Counts one unit of work (a sliced analysis may pause here).
    pub async fn pause_point(&mut self) {
        self.pacer.unit().await;
    }

    /// Visits `reference` ticked in `context`.
    pub async fn walk(&mut self, reference: &NodeRef, context: &Context) -> Reach {
        self.pause_point().await;
        let Some(node) = self.node(reference) else { return Reach::ANY };
        self.path.push(reference.clone());
        if node.kind.max_children() > 1 {
            // Infer composite models first: it reports conflicts (a), (c), (d).
            self.settle(Fact::Model, reference).await;
        }
        let entered_subtree = if let NodeKind::SubTree { tree, .. } = &node.kind { Some(tree.clone()) } else { None };
        let children = self.children(reference);
        if let Some(tree) = &entered_subtree {
            self.stack.push(tree.clone());
        }
        let reach = match &node.kind {
            NodeKind::Sequence { .. } => self.walk_sequence(reference, &children, context).await,
            NodeKind::Fallback { .. } => self.walk_fallback(reference, &children, context).await,
            NodeKind::Parallel { success_threshold } => self.walk_concurrent(&children, context, Some(*success_threshold)).await,
            NodeKind::DynamicSequence => self.walk_concurrent(&children, context, None).await,
            NodeKind::Condition { formula } => self.walk_condition(reference, formula, context),
            NodeKind::Action(_) | NodeKind::HumanAction(_) => self.walk_action(reference, context),
            NodeKind::SharedControl(_) => Reach { may_succeed: true, may_fail: false, cause: None },
            NodeKind::NamedCondition(_) | NodeKind::Cbf(_) => Reach::ANY,
            NodeKind::CustomControl(_) | NodeKind::CustomDecorator(_) => {
                let havocked = Context::new();
                for child in &children {
                    Box::pin(self.walk(child, &havocked)).await;
                }
                Reach::ANY
            }
            _ => self.walk_decorator(node, &children, context).await,
        };
        if entered_subtree.is_some() {
            self.stack.pop();
        }
        self.path.pop();
        reach
    }

    async fn walk_decorator(&mut self, node: &Node, children: &[NodeRef], context: &Context) -> Reach {
        let Some(child) = children.first() else { return Reach::ANY };
        let inner = Box::pin(self.walk(child, context)).await;
        match &node.kind {
            NodeKind::Inverter => Reach { may_succeed: inner.may_fail, may_fail: inner.may_succeed, cause: inner.cause },
            NodeKind::ForceSuccess | NodeKind::Repeat { times: Some(0) } => Reach { may_succeed: true, may_fail: false, cause: None },
            NodeKind::ForceFailure | NodeKind::RetryUntilSuccess { attempts: Some(0) } => {
                Reach { may_succeed: false, may_fail: true, cause: None }
            }
            NodeKind::Timeout { .. } | NodeKind::Delta { .. } => {
                Reach { may_succeed: inner.may_succeed, may_fail: true, cause: inner.cause }
            }
            _ => inner,
        }
    }

    /// Sequence: child i is ticked only after children 0..i succeeded.
    async fn walk_sequence(&mut self, reference: &NodeRef, children: &[NodeRef], context: &Context) -> Reach {
        let mut current = context.clone();
        let mut may_fail = false;
        for (index, child) in children.iter().enumerate() {
            if index > 0 {
                let previous = current.clone();
                current = self.after_success(&children[index - 1], &current).await;
                if current.iter().any(|id| !previous.contains(id))
                    && let Some(cause) = self.unreachable(&current)
                {
                    self.report_dead(reference, &children[index..], cause);
                    return Reach { may_succeed: false, may_fail, cause: Some(cause) };
                }
            }
            let reach = Box::pin(self.walk(child, &current)).await;
            may_fail |= reach.may_fail;
            if !reach.may_succeed {
                if index + 1 < children.len() {
                    self.mark_dead(reference, &children[index + 1..], child, reach.cause, "never succeeds");
                }
                return Reach { may_succeed: false, may_fail, cause: reach.cause };
            }
        }
        Reach { may_succeed: true, may_fail, cause: None }
    }

    /// Fallback: child i is ticked only after children 0..i failed.
    async fn walk_fallback(&mut self, reference: &NodeRef, children: &[NodeRef], context: &Context) -> Reach {
        let mut current = context.clone();
        let mut may_succeed = false;
        for (index, child) in children.iter().enumerate() {
            if index > 0 {
                let previous = current.clone();
                current = self.after_failure(&children[index - 1], &current).await;
                if current.iter().any(|id| !previous.contains(id))
                    && let Some(cause) = self.unreachable(&current)
                {
                    self.report_dead(reference, &children[index..], cause);
                    return Reach { may_succeed, may_fail: false, cause: Some(cause) };
                }
            }
            let reach = Box::pin(self.walk(child, &current)).await;
            let deliberate = matches!(self.node(child).map(|n| &n.kind), Some(NodeKind::ForceFailure));
            if !reach.may_succeed && reach.may_fail && self.is_composite(child) && !deliberate {
                let id = self.diagnose(
                    Severity::Warning,
                    Code::NeverSucceeds,
                    child,
                    format!("{} can never succeed: the fallback always moves on past it", self.name(child)),
                );
                self.link_cause(id, reach.cause);
            }
            may_succeed |= reach.may_succeed;
            if !reach.may_fail {
                if index + 1 < children.len() {
                    self.mark_dead(reference, &children[index + 1..], child, reach.cause, "always succeeds");
                }
                return Reach { may_succeed, may_fail: false, cause: reach.cause };
            }
        }
        Reach { may_succeed, may_fail: true, cause: None }
    }

    /// Parallel and DSN children run in any order: each sees the context without what its
    /// siblings may change. `threshold` None = DSN (all must succeed).
    async fn walk_concurrent(&mut self, children: &[NodeRef], context: &Context, threshold: Option<u32>) -> Reach {
        let mut successes = 0_u32;
        let mut failures = 0_u32;
        for (index, child) in children.iter().enumerate() {
            let mut others = Touched::default();
            for (other_index, other) in children.iter().enumerate() {
                if other_index != index {
                    let touched = self.touched(other).await;
                    others.extend(&touched);
                }
            }
            let child_context = self.state.havoc(context, &others);
            let reach = Box::pin(self.walk(child, &child_context)).await;
            successes += u32::from(reach.may_succeed);
            failures += u32::from(reach.may_fail);
        }
        let n = children.len() as u32;
        let m = threshold.unwrap_or(n);
        Reach { may_succeed: successes >= m, may_fail: failures > n.saturating_sub(m), cause: None }
    }

    fn walk_condition(&mut self, reference: &NodeRef, formula_text: &str, context: &Context) -> Reach {
        let Some(success) = self.pure_success(reference) else { return Reach::ANY };
        let query =
            self.state.constrain(&success, reference.clone(), ConstraintKind::Query, format!("the condition {formula_text} itself"));
        let negated = self.state.constrain(
            &success.clone().negate(),
            reference.clone(),
            ConstraintKind::Query,
            format!("the condition {formula_text} failing"),
        );
        let may_succeed = self.state.check(context, &[query], reference).is_sat();
        let may_fail = self.state.check(context, &[negated], reference).is_sat();
        let mut cause = None;
        if !may_succeed {
            let id = self.diagnose(
                Severity::Error,
                Code::UnsatisfiableGuard,
                reference,
                format!("condition {formula_text} can never succeed here"),
            );
            self.diagnostics[id].explanation = self.state.explain(context, &[query]);
            cause = Some(id);
        } else if !may_fail {
            let id = self.diagnose(
                Severity::Warning,
                Code::TautologicalGuard,
                reference,
                format!("condition {formula_text} always succeeds here"),
            );
            self.diagnostics[id].explanation = self.state.explain(context, &[negated]);
            cause = Some(id);
        }
        Reach { may_succeed, may_fail, cause }
    }

    fn walk_action(&mut self, reference: &NodeRef, context: &Context) -> Reach {
        let model = self.model_of(reference);
        if model.opaque && model.model.pre.is_empty() && model.precondition.is_none() {
            return Reach::ANY;
        }
        self.check_preconditions(reference, &model, context)
    }

    /// A dead context: an explanation diagnostic index when `context` is unsatisfiable.
    fn unreachable(&mut self, context: &Context) -> Option<usize> {
        let at = self.path.last().cloned()?;
        if self.state.check(context, &[], &at).is_sat() {
            return None;
        }
        let explanation = self.state.explain(context, &[]);
        let node = self.path.last().cloned()?;
        let id = self.diagnose(Severity::Warning, Code::DeadBranch, &node, "the constraints on this path contradict each other".to_owned());
        self.diagnostics[id].explanation = explanation;
        Some(id)
    }

    /// Reports `dead` (siblings that can never be ticked) on the diagnostic `cause`.
    fn report_dead(&mut self, parent: &NodeRef, dead: &[NodeRef], cause: usize) {
        let names: Vec<String> = dead.iter().map(|node| self.name(node)).collect();
        let diagnostic = &mut self.diagnostics[cause];
        diagnostic.node = Some(dead[0].clone());
        diagnostic.path = self.path.iter().cloned().chain(std::iter::once(dead[0].clone())).collect();
        diagnostic.message = format!("{} can never be ticked: the constraints on the path to it contradict each other", names.join(", "));
        diagnostic.related.push(parent.clone());
        diagnostic.dead.extend(dead.iter().cloned());
    }

    /// Marks `dead` siblings after `blocker` (which never succeeds / always succeeds).
    fn mark_dead(&mut self, parent: &NodeRef, dead: &[NodeRef], blocker: &NodeRef, cause: Option<usize>, why: &str) {
        if let Some(cause) = cause {
            self.diagnostics[cause].dead.extend(dead.iter().cloned());
        } else {
            let names: Vec<String> = dead.iter().map(|node| self.name(node)).collect();
            let message = format!("{} can never be ticked: {} {why}", names.join(", "), self.name(blocker));
            let id = self.diagnose(Severity::Warning, Code::DeadBranch, &dead[0], message);
            self.diagnostics[id].related.extend([parent.clone(), blocker.clone()]);
            self.diagnostics[id].dead.extend(dead.iter().cloned());
        }
    }

    fn link_cause(&mut self, id: usize, cause: Option<usize>) {
        if let Some(cause) = cause {
            let explanation: Vec<Explanation> = self.diagnostics[cause].explanation.clone();
            let node = self.diagnostics[cause].node.clone();
            self.diagnostics[id].explanation = explanation;
            self.diagnostics[id].related.extend(node);
        }
    }

    fn is_composite(&self, reference: &NodeRef) -> bool {
        self.node(reference).is_some_and(|node| node.kind.max_children() > 0 || matches!(node.kind, NodeKind::SubTree { .. }))
    }
}
