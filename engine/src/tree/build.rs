//! Building trees in code: nested [`NodeSpec`]s turned into a [`Tree`].
//!
//! ```
//! use umbra_engine::tree::build::{action, condition, fallback, inverter, sequence};
//! let tree = sequence([
//!     fallback([inverter(condition("(on-belt red)")), sequence([action("pick", &["red"]), action("place", &[])])]),
//! ])
//! .build();
//! assert_eq!(tree.len(), 7);
//! ```

use super::arena::Tree;
use super::edit::Position;
use super::node::{FallbackMode, LeafCall, Node, NodeKind, SequenceMode};
use crate::model::ActionModel;

/// A node with its children, not yet placed in an arena.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeSpec {
    /// The node (its `children`/`parent` are ignored).
    pub node: Node,
    /// Children in tick order.
    pub children: Vec<NodeSpec>,
}

impl NodeSpec {
    /// A spec of `kind` with no children.
    pub fn new(kind: NodeKind) -> Self {
        Self { node: Node::new(kind), children: Vec::new() }
    }

    /// Adds children (builder style).
    #[must_use]
    pub fn with_children(mut self, children: impl IntoIterator<Item = NodeSpec>) -> Self {
        self.children.extend(children);
        self
    }

    /// Sets the label (builder style).
    #[must_use]
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.node.label = Some(label.into());
        self
    }

    /// Sets the designer-given model (builder style).
    #[must_use]
    pub fn model(mut self, model: ActionModel) -> Self {
        self.node.model = Some(model);
        self
    }

    /// Builds a tree with this spec as its root. Structure is validated by the editing
    /// operations: a decorator with two children keeps only the first, a leaf none.
    pub fn build(self) -> Tree {
        let mut tree = Tree::new();
        let Ok(root) = tree.set_root(self.node) else { return tree };
        let mut stack: Vec<(super::NodeId, Vec<NodeSpec>)> = vec![(root, self.children)];
        while let Some((parent, children)) = stack.pop() {
            for child in children {
                if let Ok(id) = tree.insert(Position::append(parent), child.node) {
                    stack.push((id, child.children));
                }
            }
        }
        tree
    }
}

/// A memory sequence (Alg 8).
pub fn sequence(children: impl IntoIterator<Item = NodeSpec>) -> NodeSpec {
    NodeSpec::new(NodeKind::Sequence { mode: SequenceMode::Memory }).with_children(children)
}

/// A reactive sequence.
pub fn reactive_sequence(children: impl IntoIterator<Item = NodeSpec>) -> NodeSpec {
    NodeSpec::new(NodeKind::Sequence { mode: SequenceMode::Reactive }).with_children(children)
}

/// A memory fallback (Alg 9).
pub fn fallback(children: impl IntoIterator<Item = NodeSpec>) -> NodeSpec {
    NodeSpec::new(NodeKind::Fallback { mode: FallbackMode::Memory }).with_children(children)
}

/// A reactive fallback.
pub fn reactive_fallback(children: impl IntoIterator<Item = NodeSpec>) -> NodeSpec {
    NodeSpec::new(NodeKind::Fallback { mode: FallbackMode::Reactive }).with_children(children)
}

/// A parallel node with success threshold `m` (Alg 10).
pub fn parallel(success_threshold: u32, children: impl IntoIterator<Item = NodeSpec>) -> NodeSpec {
    NodeSpec::new(NodeKind::Parallel { success_threshold }).with_children(children)
}

/// A decorator of `kind` around `child`.
pub fn decorate(kind: NodeKind, child: NodeSpec) -> NodeSpec {
    NodeSpec::new(kind).with_children([child])
}

/// An inverter around `child`.
pub fn inverter(child: NodeSpec) -> NodeSpec {
    decorate(NodeKind::Inverter, child)
}

/// An action leaf `name(args…)`.
pub fn action(name: &str, args: &[&str]) -> NodeSpec {
    NodeSpec::new(NodeKind::Action(LeafCall::new(name, args)))
}

/// A Human Action Node `name(args…)`.
pub fn human_action(name: &str, args: &[&str]) -> NodeSpec {
    NodeSpec::new(NodeKind::HumanAction(LeafCall::new(name, args)))
}

/// A named condition leaf `name(args…)`.
pub fn named_condition(name: &str, args: &[&str]) -> NodeSpec {
    NodeSpec::new(NodeKind::NamedCondition(LeafCall::new(name, args)))
}

/// An FOL condition leaf.
pub fn condition(formula: &str) -> NodeSpec {
    NodeSpec::new(NodeKind::Condition { formula: formula.to_owned() })
}

/// A SubTree reference.
pub fn subtree(tree: &str) -> NodeSpec {
    NodeSpec::new(NodeKind::SubTree { tree: tree.to_owned(), ports: std::collections::BTreeMap::new() })
}

/// A full `arity`-ary tree with leaves at `depth` (root at depth 0): memory sequences at even
/// depths and memory fallbacks at odd depths; leaf `i` (depth-first order) is `leaf(i)`.
/// The benchmark reference tree is `alternating_full_tree(4, 5, …)`: 341 controls, 1024 leaves.
pub fn alternating_full_tree(arity: usize, depth: usize, leaf: &mut dyn FnMut(usize) -> NodeSpec) -> NodeSpec {
    fn grow(arity: usize, level: usize, depth: usize, next_leaf: &mut usize, leaf: &mut dyn FnMut(usize) -> NodeSpec) -> NodeSpec {
        if level == depth {
            let index = *next_leaf;
            *next_leaf += 1;
            return leaf(index);
        }
        let children: Vec<NodeSpec> = (0..arity).map(|_| grow(arity, level + 1, depth, next_leaf, leaf)).collect();
        if level.is_multiple_of(2) { sequence(children) } else { fallback(children) }
    }
    let mut next_leaf = 0;
    grow(arity, 0, depth, &mut next_leaf, leaf)
}
