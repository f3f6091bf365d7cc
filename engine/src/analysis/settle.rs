//! [`Walker::settle`]: a node's memoised facts (its model, what it may change) inferred for a
//! whole subtree on an explicit stack, with a pause point per node, so that a sliced analysis
//! can stop between any two nodes of even the largest subtree.

use super::models::{ModelOrigin, NodeModel};
use super::report::NodeRef;
use super::symbolic::Touched;
use super::walk::Walker;
use crate::tree::NodeKind;

/// A memoised fact of a node that its children's facts determine, inferred by
/// [`Walker::settle`].
#[derive(Clone, Copy)]
pub(super) enum Fact {
    /// [`Walker::model_of`].
    Model,
    /// [`Walker::touched_by`].
    Touched,
}

/// A step of [`Walker::settle`]'s post-order.
enum Visit {
    Enter(NodeRef),
    Exit(NodeRef),
}

impl Walker<'_, '_> {
    /// Infers `fact` of `root` and of every node below it not inferred yet, children first,
    /// with a pause point per node: the same nodes, in the same order and with the same
    /// placeholders against SubTree cycles, as the recursive memoised definitions
    /// ([`Walker::model_of`], [`Walker::touched_by`]) visit them, but on an explicit stack, so a
    /// sliced analysis can stop between any two nodes.
    pub(super) async fn settle(&mut self, fact: Fact, root: &NodeRef) {
        if self.knows(fact, root) {
            return;
        }
        let mut stack = vec![Visit::Enter(root.clone())];
        while let Some(visit) = stack.pop() {
            match visit {
                Visit::Enter(node) => {
                    if self.knows(fact, &node) {
                        continue;
                    }
                    let inputs = match fact {
                        Fact::Model => {
                            self.models.insert(node.clone(), NodeModel::unknown(ModelOrigin::Unknown));
                            self.model_inputs(&node)
                        }
                        Fact::Touched => {
                            self.touched.insert(node.clone(), Touched::EVERYTHING);
                            self.touched_inputs(&node)
                        }
                    };
                    stack.push(Visit::Exit(node));
                    stack.extend(inputs.into_iter().rev().map(Visit::Enter));
                }
                Visit::Exit(node) => {
                    match fact {
                        Fact::Model => {
                            let model = self.compute_model(&node);
                            self.models.insert(node, model);
                        }
                        Fact::Touched => {
                            if let Some(touched) = self.compute_touched(&node) {
                                self.touched.insert(node, touched);
                            }
                        }
                    }
                    self.pause_point().await;
                }
            }
        }
    }

    fn knows(&self, fact: Fact, reference: &NodeRef) -> bool {
        match fact {
            Fact::Model => self.models.contains_key(reference),
            Fact::Touched => self.touched.contains_key(reference),
        }
    }

    /// The children whose models [`Walker::infer_model`] composes.
    fn model_inputs(&self, reference: &NodeRef) -> Vec<NodeRef> {
        let Some(node) = self.node(reference) else { return Vec::new() };
        let mut children = self.children(reference);
        match &node.kind {
            NodeKind::Sequence { .. } | NodeKind::Fallback { .. } | NodeKind::Parallel { .. } | NodeKind::DynamicSequence => children,
            NodeKind::Action(_)
            | NodeKind::HumanAction(_)
            | NodeKind::Condition { .. }
            | NodeKind::NamedCondition(_)
            | NodeKind::Cbf(_)
            | NodeKind::SharedControl(_)
            | NodeKind::CustomControl(_)
            | NodeKind::CustomDecorator(_) => Vec::new(),
            _ => {
                children.truncate(1);
                children
            }
        }
    }

    /// The children whose effects [`Walker::touched_by`] unites.
    fn touched_inputs(&self, reference: &NodeRef) -> Vec<NodeRef> {
        match self.node(reference).map(|node| &node.kind) {
            None
            | Some(
                NodeKind::Action(_)
                | NodeKind::HumanAction(_)
                | NodeKind::SharedControl(_)
                | NodeKind::CustomControl(_)
                | NodeKind::CustomDecorator(_),
            ) => Vec::new(),
            Some(_) => self.children(reference),
        }
    }
}
