//! What the walk knows of a node independent of its context: its model (given, bound or
//! inferred), what it may change, its success formula when it only tests the state, and how its
//! success or failure changes a context. Also the model-based conflict checks (a)–(d).

use std::collections::{BTreeMap, BTreeSet};

use super::models::{
    FallbackChoice, FallbackStrategy, ModelOrigin, NodeModel, condition_model, fallback_choice, fallback_model, inverter_model,
    sequence_model,
};
use super::prop::Prop;
use super::report::{Code, NodeRef, Severity};
use super::settle::Fact;
use super::symbolic::{ANY_STATE, ConstraintKind, Context, Touched};
use super::walk::{Reach, Walker};
use crate::logic::{POSE_FUNCTION, parse_formula};
use crate::model::{ActionModel, ModelAtom};
use crate::tree::NodeKind;

impl Walker<'_, '_> {
    /// The node's model, memoised. Emits conflict (a), missing-model and Alg 6 diagnostics the
    /// first time a composite's model is inferred.
    pub(super) fn model_of(&mut self, reference: &NodeRef) -> NodeModel {
        if let Some(model) = self.models.get(reference) {
            return model.clone();
        }
        // Placeholder against SubTree cycles.
        self.models.insert(reference.clone(), NodeModel::unknown(ModelOrigin::Unknown));
        let model = self.compute_model(reference);
        self.models.insert(reference.clone(), model.clone());
        model
    }

    pub(super) fn compute_model(&mut self, reference: &NodeRef) -> NodeModel {
        let Some(node) = self.node(reference) else { return NodeModel::unknown(ModelOrigin::Unknown) };
        let inferred = self.infer_model(reference);
        // A designer-given model overrides inference (the checks of inference still ran).
        match &node.model {
            Some(given) => NodeModel::from_action_model(given.clone(), ModelOrigin::Given),
            None => inferred,
        }
    }

    fn infer_model(&mut self, reference: &NodeRef) -> NodeModel {
        let Some(node) = self.node(reference) else { return NodeModel::unknown(ModelOrigin::Unknown) };
        let children = self.children(reference);
        match &node.kind {
            NodeKind::Action(call) | NodeKind::HumanAction(call) => match self.input.catalog.model(call) {
                Ok(Some(model)) => model,
                _ => NodeModel::unknown(ModelOrigin::Unknown),
            },
            NodeKind::Condition { formula } => condition_model(formula).unwrap_or_else(|| NodeModel::unknown(ModelOrigin::Unknown)),
            NodeKind::NamedCondition(_) | NodeKind::Cbf(_) => NodeModel::from_action_model(ActionModel::default(), ModelOrigin::Condition),
            NodeKind::SharedControl(_) => {
                let mut model = NodeModel::from_action_model(ActionModel::default(), ModelOrigin::Unknown);
                model.uncertain.insert(ModelAtom { predicate: POSE_FUNCTION.to_owned(), args: vec!["*".to_owned()] });
                model
            }
            NodeKind::Sequence { .. } => {
                let models = self.child_models(reference, &children);
                let refs: Vec<&NodeModel> = models.iter().collect();
                let (model, conflicts) = sequence_model(&refs);
                for conflict in conflicts {
                    let needing = &children[conflict.child];
                    let undoing = &children[conflict.undone_by];
                    let what = if conflict.literal.positive { "deletes" } else { "adds" };
                    let message = format!(
                        "{} needs {}, which {} {what} before it and nothing restores",
                        self.leaf_needing(needing, &conflict.literal),
                        conflict.literal,
                        self.describe(undoing)
                    );
                    let id = self.diagnose(Severity::Error, Code::PreconditionUndone, needing, message);
                    self.diagnostics[id].related.push(undoing.clone());
                    self.diagnostics[id].literal = Some(conflict.literal.to_string());
                    self.undone_reported.entry(needing.clone()).or_insert(id);
                }
                self.check_promises(reference, &children, &models);
                model
            }
            NodeKind::Fallback { .. } => {
                let models = self.child_models(reference, &children);
                let refs: Vec<&NodeModel> = models.iter().collect();
                if refs.is_empty() {
                    return NodeModel::unknown(ModelOrigin::Unknown);
                }
                let strategy = node
                    .metadata
                    .get(FallbackStrategy::METADATA_KEY)
                    .and_then(|name| FallbackStrategy::from_name(name))
                    .unwrap_or_default();
                match fallback_choice(&refs, strategy, self.input.initial_state) {
                    FallbackChoice::Child(index) => fallback_model(&refs, index),
                    FallbackChoice::NoApplicableChild => {
                        let message = format!(
                            "no child of the real-time fallback {} is applicable in the initial state (Alg 6)",
                            self.describe(reference)
                        );
                        self.diagnose(Severity::Warning, Code::NoApplicableChild, reference, message);
                        fallback_model(&refs, 0)
                    }
                }
            }
            NodeKind::Parallel { .. } | NodeKind::DynamicSequence => {
                let models = self.child_models(reference, &children);
                self.check_interference(reference, &children, &models);
                NodeModel::unknown(ModelOrigin::Unknown)
            }
            NodeKind::Inverter => {
                children.first().map_or_else(|| NodeModel::unknown(ModelOrigin::Unknown), |child| inverter_model(&self.model_of(child)))
            }
            NodeKind::ForceSuccess | NodeKind::ForceFailure => match children.first() {
                Some(child) => {
                    let inner = self.model_of(child);
                    let mut model = NodeModel::from_action_model(ActionModel::default(), ModelOrigin::Inferred);
                    model.uncertain = inner.touched().cloned().collect();
                    model.opaque = inner.opaque;
                    model
                }
                None => NodeModel::unknown(ModelOrigin::Unknown),
            },
            NodeKind::CustomControl(_) | NodeKind::CustomDecorator(_) => NodeModel::unknown(ModelOrigin::Unknown),
            // Repeat, Retry, Timeout, δ and SubTree succeed exactly when their child does.
            _ => children.first().map_or_else(|| NodeModel::unknown(ModelOrigin::Unknown), |child| self.model_of(child)),
        }
    }

    /// The children's models; a parallel node or DSN child without a given model is reported:
    /// its parent's model cannot be inferred through it (§6.2.3).
    fn child_models(&mut self, reference: &NodeRef, children: &[NodeRef]) -> Vec<NodeModel> {
        children
            .iter()
            .map(|child| {
                let needs_model = self
                    .node(child)
                    .is_some_and(|node| node.model.is_none() && matches!(node.kind, NodeKind::Parallel { .. } | NodeKind::DynamicSequence));
                if needs_model {
                    let message = format!(
                        "{} has no designer-given model; the model of {} cannot be inferred through it (§6.2.3)",
                        self.describe(child),
                        self.describe(reference)
                    );
                    self.diagnose(Severity::Warning, Code::MissingModel, child, message);
                }
                self.model_of(child)
            })
            .collect()
    }

    /// (c) Parallel children interfere: one deletes what another needs or adds.
    fn check_interference(&mut self, reference: &NodeRef, children: &[NodeRef], models: &[NodeModel]) {
        for (i, first) in models.iter().enumerate() {
            for (j, second) in models.iter().enumerate() {
                if i == j {
                    continue;
                }
                let needed: BTreeSet<&ModelAtom> =
                    second.model.pre.iter().filter(|l| l.positive).map(|l| &l.atom).chain(&second.model.add).collect();
                let clashing: Vec<String> = first.model.del.iter().filter(|atom| needed.contains(atom)).map(ToString::to_string).collect();
                if clashing.is_empty() {
                    continue;
                }
                let uses = if clashing.iter().all(|atom| second.model.add.iter().any(|a| a.to_string() == *atom)) {
                    "adds"
                } else {
                    "needs or adds"
                };
                let message = format!(
                    "parallel children interfere: {} deletes {}, which {} {uses}",
                    self.describe(&children[i]),
                    clashing.join(" "),
                    self.describe(&children[j])
                );
                let id = self.diagnose(Severity::Warning, Code::ParallelInterference, &children[i], message);
                self.diagnostics[id].related.extend([children[j].clone(), reference.clone()]);
                self.diagnostics[id].literal = clashing.first().cloned();
            }
        }
    }

    /// (d) In a sequence whose model the designer gave, a child deletes an atom an earlier child
    /// added and the given model promises.
    fn check_promises(&mut self, reference: &NodeRef, children: &[NodeRef], models: &[NodeModel]) {
        let Some(promised) = self.node(reference).and_then(|node| node.model.as_ref()).map(|model| model.add.clone()) else { return };
        self.undone_promises(reference, children, models, &promised, "the sequence's model promises");
    }

    /// Reports promised atoms that a child achieved and a later child deleted for good (a
    /// temporary delete that a still later child repairs is fine: the promise is about the end).
    pub(super) fn undone_promises(
        &mut self,
        reference: &NodeRef,
        children: &[NodeRef],
        models: &[NodeModel],
        promised: &BTreeSet<ModelAtom>,
        whose: &str,
    ) {
        for atom in promised {
            let mut achieved_by = None;
            let mut undone = None;
            for (index, model) in models.iter().enumerate() {
                if model.model.add.contains(atom) {
                    achieved_by = Some(index);
                    undone = None;
                } else if model.model.del.contains(atom)
                    && let Some(achiever) = achieved_by.take()
                {
                    undone = Some((index, achiever));
                }
            }
            let Some((deleter, achiever)) = undone else { continue };
            let message = format!(
                "{} deletes {atom}, which {} achieved and {whose}",
                self.describe(&children[deleter]),
                self.describe(&children[achiever])
            );
            let id = self.diagnose(Severity::Error, Code::UndoesPromisedEffect, &children[deleter], message);
            self.diagnostics[id].related.extend([children[achiever].clone(), reference.clone()]);
            self.diagnostics[id].literal = Some(atom.to_string());
        }
    }

    /// (d) for the root: the problem's goal is what the tree promises.
    pub(super) fn goal_promises(&mut self, root: &NodeRef) {
        let Some(goal) = self.input.goal else { return };
        let Some(literals) = super::models::conjunctive_literals(goal) else { return };
        let promised: BTreeSet<ModelAtom> = literals.into_iter().filter(|l| l.positive).map(|l| l.atom).collect();
        if !matches!(self.node(root).map(|n| &n.kind), Some(NodeKind::Sequence { .. })) {
            return;
        }
        let children = self.children(root);
        let models: Vec<NodeModel> = children.iter().map(|child| self.model_of(child)).collect();
        self.undone_promises(root, &children, &models, &promised, "the problem's goal needs");
    }

    /// What a node may change, memoised.
    pub(super) fn touched_by(&mut self, reference: &NodeRef) -> Touched {
        if let Some(touched) = self.touched.get(reference) {
            return touched.clone();
        }
        // Placeholder against SubTree cycles.
        self.touched.insert(reference.clone(), Touched::EVERYTHING);
        let Some(touched) = self.compute_touched(reference) else { return Touched::default() };
        self.touched.insert(reference.clone(), touched.clone());
        touched
    }

    /// [`Walker::touched_by`] of a subtree of any size, with pause points.
    pub(super) async fn touched(&mut self, reference: &NodeRef) -> Touched {
        self.settle(Fact::Touched, reference).await;
        self.touched_by(reference)
    }

    /// What the node may change, from its model or its children's; `None` for a node that does
    /// not exist.
    pub(super) fn compute_touched(&mut self, reference: &NodeRef) -> Option<Touched> {
        let node = self.node(reference)?;
        let mut touched = Touched::default();
        match &node.kind {
            NodeKind::Action(_) | NodeKind::HumanAction(_) => {
                let model = self.model_of(reference);
                touched.everything = model.opaque && node.model.is_none();
                touched.atoms.extend(model.touched().cloned());
            }
            NodeKind::SharedControl(_) => {
                touched.predicates.insert(POSE_FUNCTION.to_owned());
            }
            NodeKind::CustomControl(_) | NodeKind::CustomDecorator(_) => touched.everything = true,
            _ => {
                for child in self.children(reference) {
                    let inner = self.touched_by(&child);
                    touched.extend(&inner);
                }
            }
        }
        Some(touched)
    }

    /// The success formula of a subtree that only tests the state (conditions under
    /// sequences, fallbacks and decorators); `None` if it contains actions.
    pub(super) fn pure_success(&mut self, reference: &NodeRef) -> Option<Prop> {
        if let Some(pure) = self.pure.get(reference) {
            return pure.clone();
        }
        self.pure.insert(reference.clone(), None);
        let result = self.compute_pure(reference);
        self.pure.insert(reference.clone(), result.clone());
        result
    }

    fn compute_pure(&mut self, reference: &NodeRef) -> Option<Prop> {
        let node = self.node(reference)?;
        let children = self.children(reference);
        let mut parts = || -> Option<Vec<Prop>> { children.iter().map(|child| self.pure_success(child)).collect() };
        match &node.kind {
            NodeKind::Condition { formula } => {
                let parsed = parse_formula(formula).ok()?;
                Some(self.state.ground(&parsed, &BTreeMap::new(), reference))
            }
            NodeKind::NamedCondition(call) | NodeKind::Cbf(call) => {
                let text = if matches!(node.kind, NodeKind::Cbf(_)) { format!("CBF {call} ≥ 0") } else { call.to_string() };
                let marker = ModelAtom { predicate: ANY_STATE.to_owned(), args: Vec::new() };
                Some(Prop::Var(self.state.opaque(text, vec![marker])))
            }
            NodeKind::Sequence { .. } => parts().map(Prop::and),
            NodeKind::Fallback { .. } => parts().map(Prop::or),
            NodeKind::Parallel { success_threshold } => {
                let parts = parts()?;
                let m = *success_threshold as usize;
                if m == parts.len() {
                    Some(Prop::and(parts))
                } else if m == 1 {
                    Some(Prop::or(parts))
                } else {
                    None
                }
            }
            NodeKind::Inverter => Some(parts()?.pop()?.negate()),
            NodeKind::ForceSuccess => parts().map(|_| Prop::True),
            NodeKind::ForceFailure => parts().map(|_| Prop::False),
            NodeKind::Repeat { .. } | NodeKind::RetryUntilSuccess { .. } | NodeKind::Timeout { .. } | NodeKind::SubTree { .. } => {
                parts()?.pop()
            }
            NodeKind::Delta { phase } => {
                let inner = parts()?.pop()?;
                let marker = ModelAtom { predicate: ANY_STATE.to_owned(), args: Vec::new() };
                let in_phase = Prop::Var(self.state.opaque(format!("phase = {phase}"), vec![marker]));
                Some(Prop::and(vec![in_phase, inner]))
            }
            _ => None,
        }
    }

    /// The context after `reference` succeeded in `context`.
    pub(super) async fn after_success(&mut self, reference: &NodeRef, context: &Context) -> Context {
        self.pause_point().await;
        if let Some(success) = self.pure_success(reference) {
            let text = self.guard_text(reference, true);
            let id = self.state.constrain(&success, reference.clone(), ConstraintKind::GuardSucceeded, text);
            let mut next = context.clone();
            next.push(id);
            return next;
        }
        let Some(node) = self.node(reference) else { return Context::new() };
        match &node.kind {
            NodeKind::Action(_) | NodeKind::HumanAction(_) => {
                let model = self.model_of(reference);
                let touched = self.touched(reference).await;
                let mut next = self.state.havoc(context, &touched);
                for literal in &model.model.pre {
                    if !touched.changes(&literal.atom) {
                        let prop = self.state.literal(literal);
                        next.push(self.state.constrain(&prop, reference.clone(), ConstraintKind::Precondition, literal.to_string()));
                    }
                }
                for atom in &model.model.add {
                    let prop = Prop::Var(self.state.atom(atom));
                    next.push(self.state.constrain(&prop, reference.clone(), ConstraintKind::Effect, format!("{atom} (added)")));
                }
                for atom in &model.model.del {
                    let prop = Prop::Var(self.state.atom(atom)).negate();
                    next.push(self.state.constrain(&prop, reference.clone(), ConstraintKind::Effect, format!("(not {atom}) (deleted)")));
                }
                next
            }
            NodeKind::Sequence { .. } => {
                let mut next = context.clone();
                for child in self.children(reference) {
                    next = Box::pin(self.after_success(&child, &next)).await;
                }
                next
            }
            NodeKind::Inverter => match self.children(reference).first() {
                Some(child) => Box::pin(self.after_failure(child, context)).await,
                None => context.clone(),
            },
            NodeKind::Repeat { .. } | NodeKind::RetryUntilSuccess { .. } | NodeKind::Timeout { .. } | NodeKind::Delta { .. } => {
                // They succeed exactly when their child's last run succeeded.
                match self.children(reference).first() {
                    Some(child) => Box::pin(self.after_success(child, context)).await,
                    None => context.clone(),
                }
            }
            NodeKind::SubTree { tree, .. } => {
                // As its tree's root; a tree already being expanded on this path (a SubTree
                // cycle, reported by the structure checks) is not entered again: only what it
                // may change is forgotten.
                let Some(root) = self.children(reference).into_iter().next() else {
                    let touched = self.touched(reference).await;
                    return self.state.havoc(context, &touched);
                };
                self.stack.push(tree.clone());
                let next = Box::pin(self.after_success(&root, context)).await;
                self.stack.pop();
                next
            }
            _ => {
                let touched = self.touched(reference).await;
                self.state.havoc(context, &touched)
            }
        }
    }

    /// The context after `reference` failed in `context`.
    pub(super) async fn after_failure(&mut self, reference: &NodeRef, context: &Context) -> Context {
        if let Some(success) = self.pure_success(reference) {
            let text = self.guard_text(reference, false);
            let id = self.state.constrain(&success.negate(), reference.clone(), ConstraintKind::GuardFailed, text);
            let mut next = context.clone();
            next.push(id);
            return next;
        }
        if let Some(NodeKind::Inverter) = self.node(reference).map(|n| &n.kind)
            && let Some(child) = self.children(reference).first()
        {
            return Box::pin(self.after_success(child, context)).await;
        }
        let touched = self.touched(reference).await;
        self.state.havoc(context, &touched)
    }

    /// Preconditions of an action in its context: impossible (error with core) or, given an
    /// initial state, established by nothing (conflict (b)).
    pub(super) fn check_preconditions(&mut self, reference: &NodeRef, model: &NodeModel, context: &Context) -> Reach {
        let mut parts: Vec<Prop> = model.model.pre.iter().map(|literal| self.state.literal(literal)).collect();
        if let Some(formula) = &model.precondition {
            parts.push(self.state.ground(formula, &BTreeMap::new(), reference));
        }
        let pre = Prop::and(parts);
        let query =
            self.state.constrain(&pre, reference.clone(), ConstraintKind::Query, format!("its precondition {}", precondition_text(model)));
        if !self.state.check(context, &[query], reference).is_sat() {
            if let Some(&cause) = self.undone_reported.get(reference) {
                return Reach { may_succeed: false, may_fail: true, cause: Some(cause) };
            }
            let message = format!("the precondition of {} can never hold here", self.describe(reference));
            let id = self.diagnose(Severity::Error, Code::PreconditionImpossible, reference, message);
            self.diagnostics[id].explanation = self.state.explain(context, &[query]);
            return Reach { may_succeed: false, may_fail: true, cause: Some(id) };
        }
        if let Some(initial) = self.input.initial_state {
            for literal in model.model.pre.iter().filter(|literal| literal.positive) {
                let args: Vec<&str> = literal.atom.args.iter().map(String::as_str).collect();
                if initial.holds(&literal.atom.predicate, &args) {
                    continue;
                }
                let negation = self.state.literal(&literal.negated());
                let probe = self.state.constrain(&negation, reference.clone(), ConstraintKind::Query, format!("(not {})", literal.atom));
                if self.state.check(context, &[probe], reference).is_sat() {
                    let message = format!(
                        "{} needs {}, which neither the initial state, an earlier sibling nor a guard on the path establishes",
                        self.describe(reference),
                        literal.atom
                    );
                    let id = self.diagnose(Severity::Warning, Code::PreconditionUnestablished, reference, message);
                    self.diagnostics[id].literal = Some(literal.atom.to_string());
                }
            }
        }
        Reach::ANY
    }

    /// `(holding p1) held` for a condition, `` `name` #id succeeded `` for other guards.
    fn guard_text(&self, reference: &NodeRef, succeeded: bool) -> String {
        match self.node(reference).map(|node| &node.kind) {
            Some(NodeKind::Condition { formula }) => format!("{formula} {}", if succeeded { "held" } else { "did not hold" }),
            _ => format!("{} {}", self.describe(reference), if succeeded { "succeeded" } else { "failed" }),
        }
    }

    /// `` `label` #id ``.
    pub(super) fn describe(&self, reference: &NodeRef) -> String {
        let name = self.node(reference).map(crate::Node::display_name).unwrap_or_default();
        format!("`{name}` {}", reference.node)
    }

    /// The leaf inside `reference` that needs `literal` (for messages about composite children).
    /// A SubTree cycle ends the descent where it comes back to a node it passed.
    fn leaf_needing(&mut self, reference: &NodeRef, literal: &crate::model::Literal) -> String {
        let mut current = reference.clone();
        let mut passed = rustc_hash::FxHashSet::default();
        while passed.insert(current.clone()) {
            let children = self.children(&current);
            match children.into_iter().find(|child| self.model_of(child).model.pre.contains(literal)) {
                Some(child) => current = child,
                None => break,
            }
        }
        self.describe(&current)
    }
}

/// `(and (free) (at p1 l1))`: the precondition of a model as text.
fn precondition_text(model: &NodeModel) -> String {
    if let Some(formula) = &model.precondition {
        return formula.to_string();
    }
    let literals: Vec<String> = model.model.pre.iter().map(ToString::to_string).collect();
    match literals.as_slice() {
        [single] => single.clone(),
        _ => format!("(and {})", literals.join(" ")),
    }
}
