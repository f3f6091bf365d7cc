//! Validated editing operations on a [`Tree`]. Each either applies completely or leaves the tree
//! untouched and returns an [`EditError`]; none can make a decorator take two children or a leaf
//! take one, or create a cycle.

use thiserror::Error;

use super::arena::Tree;
use super::node::{Node, NodeClass, NodeId, NodeKind};

/// Why an edit was refused.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum EditError {
    /// The id does not name a live node.
    #[error("node {0} does not exist")]
    UnknownNode(NodeId),
    /// The target cannot take another child.
    #[error("{node} ({kind}) cannot take another child: {reason}")]
    NoRoomForChild {
        /// The would-be parent.
        node: NodeId,
        /// Its kind's type name.
        kind: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// The child index is past the end of the children list.
    #[error("index {index} is out of range: {node} has {len} children")]
    IndexOutOfRange {
        /// The parent.
        node: NodeId,
        /// Requested index.
        index: usize,
        /// Number of children.
        len: usize,
    },
    /// A node cannot become a descendant of itself.
    #[error("cannot move {node} under its own descendant {target}")]
    WouldCreateCycle {
        /// The node being moved.
        node: NodeId,
        /// The target parent.
        target: NodeId,
    },
    /// The tree already has a root.
    #[error("the tree already has a root; insert under a node instead")]
    RootExists,
    /// The new kind cannot hold the node's current children.
    #[error("{node} has {children} children, which a {kind} node cannot hold")]
    KindDoesNotFit {
        /// The node.
        node: NodeId,
        /// Its number of children.
        children: usize,
        /// The new kind's type name.
        kind: &'static str,
    },
    /// Wrapping needs siblings that are adjacent children of one parent (or the root alone).
    #[error("nodes to wrap must be adjacent siblings under one parent: {0}")]
    NotAdjacentSiblings(&'static str),
    /// The wrapper kind must be a control node (or a decorator for a single node).
    #[error("cannot wrap {count} node(s) in a {kind} node")]
    BadWrapper {
        /// Number of nodes to wrap.
        count: usize,
        /// The wrapper's type name.
        kind: &'static str,
    },
}

/// Where a node goes: under `parent` at `index` (clamped to "append" with `usize::MAX`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Position {
    /// The parent node.
    pub parent: NodeId,
    /// Child index; `usize::MAX` appends.
    pub index: usize,
}

impl Position {
    /// Append as the last child of `parent`.
    pub fn append(parent: NodeId) -> Self {
        Self { parent, index: usize::MAX }
    }

    /// Insert before the child currently at `index`.
    pub fn at(parent: NodeId, index: usize) -> Self {
        Self { parent, index }
    }
}

impl Tree {
    /// Makes a new node the root of an empty tree.
    pub fn set_root(&mut self, node: Node) -> Result<NodeId, EditError> {
        if self.root.is_some() {
            return Err(EditError::RootExists);
        }
        let mut node = node;
        node.children.clear();
        node.parent = None;
        let id = self.alloc(node);
        self.root = Some(id);
        Ok(id)
    }

    /// Inserts a new childless node at `position`; returns its id.
    pub fn insert(&mut self, position: Position, node: Node) -> Result<NodeId, EditError> {
        let index = self.check_room(position)?;
        let mut node = node;
        node.children.clear();
        node.parent = Some(position.parent);
        let id = self.alloc(node);
        self.node_mut(position.parent)?.children.insert(index, id);
        Ok(id)
    }

    /// Inserts a new node of `kind` at `position` (shorthand for [`Tree::insert`]).
    pub fn insert_kind(&mut self, position: Position, kind: NodeKind) -> Result<NodeId, EditError> {
        self.insert(position, Node::new(kind))
    }

    /// Copies the whole of `source` (its root and descendants) to `position`, or makes it the
    /// root when `position` is `None` and this tree is empty. Returns the new id of the copied
    /// root. Used for paste, duplicate and undo of a removal.
    pub fn insert_tree(&mut self, position: Option<Position>, source: &Tree) -> Result<Option<NodeId>, EditError> {
        let Some(source_root) = source.root else { return Ok(None) };
        let index = match position {
            Some(position) => Some(self.check_room(position)?),
            None if self.root.is_some() => return Err(EditError::RootExists),
            None => None,
        };
        let new_root = self.copy_from(source, source_root, position.map(|p| p.parent));
        match (position, index) {
            (Some(position), Some(index)) => self.node_mut(position.parent)?.children.insert(index, new_root),
            _ => self.root = Some(new_root),
        }
        Ok(Some(new_root))
    }

    /// Removes `id` and its descendants; returns them as a detached tree (ids renumbered from 0
    /// in depth-first order) so the removal can be undone with [`Tree::insert_tree`].
    pub fn remove(&mut self, id: NodeId) -> Result<Tree, EditError> {
        if !self.contains(id) {
            return Err(EditError::UnknownNode(id));
        }
        let detached = self.extract(id);
        match self.parent(id) {
            Some(parent) => self.node_mut(parent)?.children.retain(|&child| child != id),
            None => self.root = None,
        }
        for descendant in self.depth_first(id) {
            self.free(descendant);
        }
        Ok(detached)
    }

    /// Moves `id` (with its subtree) to `position`. Moving within the same parent reorders.
    pub fn move_node(&mut self, id: NodeId, position: Position) -> Result<(), EditError> {
        if !self.contains(id) {
            return Err(EditError::UnknownNode(id));
        }
        if self.is_ancestor_or_self(id, position.parent) {
            return Err(EditError::WouldCreateCycle { node: id, target: position.parent });
        }
        let old_parent = self.parent(id).ok_or(EditError::NotAdjacentSiblings("the root cannot be moved"))?;
        let old_index = self.index_in_parent(id).unwrap_or(0);
        let same_parent = old_parent == position.parent;
        let mut index = position.index;
        if same_parent {
            let len = self.children(old_parent).len();
            index = index.min(len);
            if index > old_index {
                index -= 1;
            }
        } else {
            index = self.check_room(position)?;
        }
        self.node_mut(old_parent)?.children.remove(old_index);
        let parent = self.node_mut(position.parent)?;
        let index = index.min(parent.children.len());
        parent.children.insert(index, id);
        self.node_mut(id)?.parent = Some(position.parent);
        Ok(())
    }

    /// Wraps the adjacent siblings `ids` (in their order) in a new node of `kind`, which takes
    /// their place. A decorator wraps exactly one node; a leaf wraps nothing.
    pub fn wrap(&mut self, ids: &[NodeId], kind: NodeKind) -> Result<NodeId, EditError> {
        let bad_wrapper = EditError::BadWrapper { count: ids.len(), kind: kind.type_name() };
        if ids.is_empty() || ids.len() > kind.max_children() {
            return Err(bad_wrapper);
        }
        for &id in ids {
            if !self.contains(id) {
                return Err(EditError::UnknownNode(id));
            }
        }
        let parent = self.parent(ids[0]);
        let mut positions = Vec::with_capacity(ids.len());
        for &id in ids {
            if self.parent(id) != parent {
                return Err(EditError::NotAdjacentSiblings("they have different parents"));
            }
            positions.push(self.index_in_parent(id).unwrap_or(0));
        }
        positions.sort_unstable();
        if positions.windows(2).any(|pair| pair[1] != pair[0] + 1) {
            return Err(EditError::NotAdjacentSiblings("they are not next to each other"));
        }
        let mut ordered: Vec<NodeId> = ids.to_vec();
        ordered.sort_by_key(|&id| self.index_in_parent(id).unwrap_or(0));
        let mut wrapper = Node::new(kind);
        wrapper.parent = parent;
        wrapper.children.clone_from(&ordered);
        let wrapper_id = self.alloc(wrapper);
        for &id in &ordered {
            self.node_mut(id)?.parent = Some(wrapper_id);
        }
        match parent {
            Some(parent) => {
                let first = positions[0];
                let children = &mut self.node_mut(parent)?.children;
                children.drain(first..first + ordered.len());
                children.insert(first, wrapper_id);
            }
            None => self.root = Some(wrapper_id),
        }
        Ok(wrapper_id)
    }

    /// Replaces the kind of `id`, keeping label, metadata, model and children; refused when the
    /// new kind cannot hold the current children. Returns the previous kind.
    pub fn replace_kind(&mut self, id: NodeId, kind: NodeKind) -> Result<NodeKind, EditError> {
        let node = self.get(id).ok_or(EditError::UnknownNode(id))?;
        if node.children.len() > kind.max_children() {
            return Err(EditError::KindDoesNotFit { node: id, children: node.children.len(), kind: kind.type_name() });
        }
        Ok(std::mem::replace(&mut self.node_mut(id)?.kind, kind))
    }

    /// Removes the node `id` but keeps its children, which take its place (the inverse of
    /// [`Tree::wrap`]). Refused for a root with more than one child.
    pub fn unwrap_node(&mut self, id: NodeId) -> Result<Vec<NodeId>, EditError> {
        let node = self.get(id).ok_or(EditError::UnknownNode(id))?;
        let children = node.children.clone();
        if let Some(parent) = node.parent {
            let parent_node = self.get(parent).ok_or(EditError::UnknownNode(parent))?;
            let new_count = parent_node.children.len() - 1 + children.len();
            if new_count > parent_node.kind.max_children() {
                return Err(EditError::NoRoomForChild {
                    node: parent,
                    kind: parent_node.kind.type_name(),
                    reason: "a decorator holds one child",
                });
            }
            let index = self.index_in_parent(id).unwrap_or(0);
            let parent_children = &mut self.node_mut(parent)?.children;
            parent_children.splice(index..=index, children.iter().copied());
            for &child in &children {
                self.node_mut(child)?.parent = Some(parent);
            }
        } else {
            if children.len() > 1 {
                return Err(EditError::NotAdjacentSiblings("a tree has one root; unwrapping would leave several"));
            }
            self.root = children.first().copied();
            if let Some(&child) = children.first() {
                self.node_mut(child)?.parent = None;
            }
        }
        self.free(id);
        Ok(children)
    }

    /// A detached copy of the subtree at `id` (ids renumbered from 0 in depth-first order).
    #[must_use]
    pub fn extract(&self, id: NodeId) -> Tree {
        let mut copy = Tree::new();
        if self.contains(id) {
            let root = copy.copy_from(self, id, None);
            copy.root = Some(root);
        }
        copy
    }

    fn check_room(&self, position: Position) -> Result<usize, EditError> {
        let parent = self.get(position.parent).ok_or(EditError::UnknownNode(position.parent))?;
        let len = parent.children.len();
        let reason = match parent.kind.class() {
            NodeClass::Leaf => Some("leaves have no children"),
            NodeClass::Decorator if len >= 1 => Some("a decorator holds one child"),
            _ => None,
        };
        if let Some(reason) = reason {
            return Err(EditError::NoRoomForChild { node: position.parent, kind: parent.kind.type_name(), reason });
        }
        if position.index == usize::MAX {
            return Ok(len);
        }
        if position.index > len {
            return Err(EditError::IndexOutOfRange { node: position.parent, index: position.index, len });
        }
        Ok(position.index)
    }

    fn copy_from(&mut self, source: &Tree, source_id: NodeId, parent: Option<NodeId>) -> NodeId {
        // Iterative copy: (source node, new parent) pairs in pre-order.
        let mut new_root = None;
        let mut stack = vec![(source_id, parent)];
        while let Some((from, new_parent)) = stack.pop() {
            let Some(node) = source.get(from) else { continue };
            let mut copy = node.clone();
            copy.children.clear();
            copy.parent = new_parent;
            let id = self.alloc(copy);
            if let Some(new_parent) = new_parent.filter(|_| new_root.is_some())
                && let Some(Some(parent_node)) = self.slots.get_mut(new_parent.index())
            {
                parent_node.children.push(id);
            }
            new_root.get_or_insert(id);
            for &child in node.children.iter().rev() {
                stack.push((child, Some(id)));
            }
        }
        new_root.unwrap_or(NodeId(0))
    }

    fn node_mut(&mut self, id: NodeId) -> Result<&mut Node, EditError> {
        self.get_mut(id).ok_or(EditError::UnknownNode(id))
    }
}
