//! [`NodePath`]: where a node sits in a tree, as child indices from the root.
//!
//! Undo and redo address nodes by path rather than by [`NodeId`]: undoing a removal re-creates
//! the subtree with fresh ids, but at the same path, so every command further down the history
//! still finds its node.

use std::fmt;

use serde::{Deserialize, Serialize};
use umbra_engine::{NodeId, Tree};

/// Child indices from a tree's root down to a node; the empty path is the root.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct NodePath(pub Vec<usize>);

impl NodePath {
    /// The path of the root.
    pub fn root() -> Self {
        Self(Vec::new())
    }

    /// The path of `id` in `tree` (`None` if the node is not in the tree).
    pub fn of(tree: &Tree, id: NodeId) -> Option<Self> {
        if !tree.contains(id) {
            return None;
        }
        let chain = tree.path_to(id);
        if chain.first().copied() != tree.root() {
            return None;
        }
        let mut indices = Vec::with_capacity(chain.len().saturating_sub(1));
        for &node in chain.iter().skip(1) {
            indices.push(tree.index_in_parent(node)?);
        }
        Some(Self(indices))
    }

    /// The node at this path in `tree`.
    pub fn resolve(&self, tree: &Tree) -> Option<NodeId> {
        let mut current = tree.root()?;
        for &index in &self.0 {
            current = *tree.children(current).get(index)?;
        }
        Some(current)
    }

    /// The parent's path and this node's index under it; `None` for the root.
    pub fn split_last(&self) -> Option<(NodePath, usize)> {
        let (&last, rest) = self.0.split_last()?;
        Some((NodePath(rest.to_vec()), last))
    }

    /// The path of child `index` of this node.
    #[must_use]
    pub fn child(&self, index: usize) -> NodePath {
        let mut indices = self.0.clone();
        indices.push(index);
        NodePath(indices)
    }

    /// `true` if `self` is a proper ancestor of `other`.
    pub fn is_ancestor_of(&self, other: &NodePath) -> bool {
        other.0.len() > self.0.len() && other.0.starts_with(&self.0)
    }

    /// Depth below the root (root = 0).
    pub fn depth(&self) -> usize {
        self.0.len()
    }
}

impl fmt::Display for NodePath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("root");
        }
        let parts: Vec<String> = self.0.iter().map(ToString::to_string).collect();
        write!(f, "root/{}", parts.join("/"))
    }
}
