//! [`Tree`]: an arena of nodes with stable ids, and read-only queries over it.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};

use super::node::{Node, NodeClass, NodeId, NodeKind};

/// One behavior tree: an arena of [`Node`]s addressed by stable [`NodeId`]s and a root.
///
/// Ids are never reused, so the studio, diagnostics and traces can keep referring to a node
/// across edits. Structure is changed only through the validated editing methods of
/// [`Tree::insert`], [`Tree::remove`], [`Tree::move_node`], [`Tree::wrap`],
/// [`Tree::replace_kind`] and their kin, which keep every decorator at ≤ 1 child and every
/// leaf at none.
///
/// Each node carries a *stamp* ([`Tree::stamp`]) that changes whenever the node or anything
/// below it may have changed, so views derived from a node or its subtree (the studio's node
/// cards, the inspector's inferred model) redo only what changed. Stamps are not part of a
/// tree's value: two trees with the same nodes are equal whatever their stamps.
#[derive(Clone, Debug, Default)]
pub struct Tree {
    pub(crate) slots: Vec<Option<Node>>,
    /// The stamp of each slot (same length as `slots`).
    stamps: Vec<u64>,
    /// The stamp the mutations since the last read of a stamp share.
    batch: StampBatch,
    pub(crate) root: Option<NodeId>,
    /// Free-text description of the tree.
    pub description: Option<String>,
    /// Free key/value metadata of the tree.
    pub metadata: BTreeMap<String, String>,
    /// Where the tree came from when it was pulled in by a BT.CPP `<include path>`; exporters
    /// write the include instead of the tree.
    pub origin: Option<String>,
}

impl PartialEq for Tree {
    fn eq(&self, other: &Self) -> bool {
        self.slots == other.slots
            && self.root == other.root
            && self.description == other.description
            && self.metadata == other.metadata
            && self.origin == other.origin
    }
}

/// The source of node stamps: one counter for the whole process, so a stamp names one version
/// of one node's data even across trees that were cloned from each other and then diverged.
static NEXT_STAMP: AtomicU64 = AtomicU64::new(1);

/// The stamp of a freed slot (never handed out).
const REMOVED: u64 = 0;

/// A stamp never handed out before.
fn fresh_stamp() -> u64 {
    NEXT_STAMP.fetch_add(1, Ordering::Relaxed)
}

/// The stamp shared by a tree's mutations until a stamp is read (0: take a fresh one at the
/// next mutation). Sharing it makes a mutation stop walking up at the first ancestor that
/// already has it, so building a chain of n nodes costs O(n), not O(n²); no stamp anyone has
/// seen is ever given to other content. Cloning a tree ends the batch of both copies.
#[derive(Debug, Default)]
struct StampBatch(AtomicU64);

impl StampBatch {
    fn end(&self) {
        if self.0.load(Ordering::Relaxed) != 0 {
            self.0.store(0, Ordering::Relaxed);
        }
    }

    fn current(&self) -> u64 {
        match self.0.load(Ordering::Relaxed) {
            0 => {
                let stamp = fresh_stamp();
                self.0.store(stamp, Ordering::Relaxed);
                stamp
            }
            stamp => stamp,
        }
    }
}

impl Clone for StampBatch {
    fn clone(&self) -> Self {
        self.end();
        Self::default()
    }
}

impl Tree {
    /// An empty tree (no root).
    pub fn new() -> Self {
        Self::default()
    }

    /// A tree whose root is a new node of `kind`; returns the tree and the root id.
    pub fn with_root(kind: NodeKind) -> (Self, NodeId) {
        let mut tree = Self::new();
        let root = tree.alloc(Node::new(kind));
        tree.root = Some(root);
        (tree, root)
    }

    /// The root node id, `None` for an empty tree.
    pub fn root(&self) -> Option<NodeId> {
        self.root
    }

    /// The node with this id, if it exists.
    pub fn get(&self, id: NodeId) -> Option<&Node> {
        self.slots.get(id.index()).and_then(Option::as_ref)
    }

    /// Mutable access to a node's non-structural data (kind, label, metadata, model). The
    /// node and its ancestors get a new [`Tree::stamp`].
    ///
    /// Changing the kind here is not validated; use [`Tree::replace_kind`] for that.
    pub fn get_mut(&mut self, id: NodeId) -> Option<&mut Node> {
        self.get(id)?;
        self.touch(id);
        self.slots.get_mut(id.index()).and_then(Option::as_mut)
    }

    /// The stamp of the subtree at `id`: equal stamps (of this tree, or of any tree in the
    /// process) mean the node and its descendants are the same — every mutable access to a
    /// node gives it and its ancestors a stamp never used before. `None` for unknown ids. Reads
    /// no node, so scanning every id's stamp is cheap.
    pub fn stamp(&self, id: NodeId) -> Option<u64> {
        self.batch.end();
        self.stamps.get(id.index()).copied().filter(|&stamp| stamp != REMOVED)
    }

    /// Gives `id` and its ancestors the stamp of the current batch.
    fn touch(&mut self, id: NodeId) {
        let stamp = self.batch.current();
        let mut next = Some(id);
        // At most one step per slot, even if a malformed tree had a parent cycle.
        for _ in 0..self.slots.len() {
            let Some(current) = next else { break };
            let Some(slot) = self.stamps.get_mut(current.index()) else { break };
            if *slot == stamp {
                // Its ancestors got this stamp with it.
                break;
            }
            *slot = stamp;
            next = self.parent(current);
        }
    }

    /// Frees the slot of a removed node.
    pub(crate) fn free(&mut self, id: NodeId) {
        if let Some(slot) = self.slots.get_mut(id.index()) {
            *slot = None;
        }
        if let Some(stamp) = self.stamps.get_mut(id.index()) {
            *stamp = REMOVED;
        }
    }

    /// `true` if a node with this id exists.
    pub fn contains(&self, id: NodeId) -> bool {
        self.get(id).is_some()
    }

    /// The number of live nodes.
    pub fn len(&self) -> usize {
        self.slots.iter().filter(|slot| slot.is_some()).count()
    }

    /// `true` when the tree has no nodes.
    pub fn is_empty(&self) -> bool {
        self.root.is_none()
    }

    /// One past the largest id ever allocated (the arena capacity in ids).
    pub fn id_bound(&self) -> u32 {
        self.slots.len() as u32
    }

    /// The children of `id` in tick order (empty for unknown ids).
    pub fn children(&self, id: NodeId) -> &[NodeId] {
        self.get(id).map_or(&[], |node| node.children.as_slice())
    }

    /// The parent of `id`.
    pub fn parent(&self, id: NodeId) -> Option<NodeId> {
        self.get(id).and_then(|node| node.parent)
    }

    /// The position of `id` among its parent's children.
    pub fn index_in_parent(&self, id: NodeId) -> Option<usize> {
        let parent = self.parent(id)?;
        self.children(parent).iter().position(|&child| child == id)
    }

    /// Live nodes in id order.
    pub fn iter(&self) -> impl Iterator<Item = (NodeId, &Node)> {
        self.slots.iter().enumerate().filter_map(|(index, slot)| slot.as_ref().map(|node| (NodeId(index as u32), node)))
    }

    /// Node ids of the subtree at `start` in depth-first pre-order (tick order).
    pub fn depth_first(&self, start: NodeId) -> Vec<NodeId> {
        self.iter_depth_first(start).collect()
    }

    /// [`Tree::depth_first`] one id at a time: what it costs is paid as the ids are taken, so
    /// a walk that stops between nodes (a check in slices) never pays for the whole tree at once.
    pub fn iter_depth_first(&self, start: NodeId) -> impl Iterator<Item = NodeId> + '_ {
        let mut stack = vec![start];
        std::iter::from_fn(move || {
            while let Some(id) = stack.pop() {
                if let Some(node) = self.get(id) {
                    stack.extend(node.children.iter().rev());
                    return Some(id);
                }
            }
            None
        })
    }

    /// Node ids of the whole tree in depth-first pre-order.
    pub fn depth_first_from_root(&self) -> Vec<NodeId> {
        self.iter_depth_first_from_root().collect()
    }

    /// [`Tree::depth_first_from_root`] one id at a time (see [`Tree::iter_depth_first`]).
    pub fn iter_depth_first_from_root(&self) -> impl Iterator<Item = NodeId> + '_ {
        self.root.into_iter().flat_map(|root| self.iter_depth_first(root))
    }

    /// The ids from the root down to `id`, both included.
    pub fn path_to(&self, id: NodeId) -> Vec<NodeId> {
        let mut path = Vec::new();
        let mut current = Some(id);
        while let Some(node) = current {
            path.push(node);
            current = self.parent(node);
        }
        path.reverse();
        path
    }

    /// The depth of `id` (root = 0).
    pub fn depth(&self, id: NodeId) -> usize {
        self.path_to(id).len().saturating_sub(1)
    }

    /// `true` if `ancestor` is `node` or lies on the path from the root to `node`.
    pub fn is_ancestor_or_self(&self, ancestor: NodeId, node: NodeId) -> bool {
        let mut current = Some(node);
        while let Some(id) = current {
            if id == ancestor {
                return true;
            }
            current = self.parent(id);
        }
        false
    }

    /// The names of trees referenced by `SubTree` nodes of this tree, in depth-first order.
    pub fn subtree_references(&self) -> Vec<(NodeId, &str)> {
        // Most trees have none, which a scan of the slots tells without walking the tree.
        if !self.iter().any(|(_, node)| matches!(node.kind, NodeKind::SubTree { .. })) {
            return Vec::new();
        }
        self.iter_depth_first_from_root()
            .filter_map(|id| match &self.get(id)?.kind {
                NodeKind::SubTree { tree, .. } => Some((id, tree.as_str())),
                _ => None,
            })
            .collect()
    }

    /// Structural problems that editing tolerates but execution does not: a control node
    /// without children and a decorator without its child (Definition 2.3.1).
    pub fn structure_problems(&self) -> Vec<StructureProblem> {
        self.iter_depth_first_from_root().flat_map(|id| self.node_structure_problems(id)).collect()
    }

    /// The problems of [`Tree::structure_problems`] at node `id` alone (none for a free slot).
    pub fn node_structure_problems(&self, id: NodeId) -> Vec<StructureProblem> {
        let mut problems = Vec::new();
        let Some(node) = self.get(id) else { return problems };
        let count = node.children.len();
        match node.kind.class() {
            NodeClass::Control if count == 0 => {
                problems.push(StructureProblem { node: id, message: "a control node needs at least one child".to_owned() });
            }
            NodeClass::Decorator if count != 1 => {
                problems.push(StructureProblem { node: id, message: "a decorator needs exactly one child".to_owned() });
            }
            _ => {}
        }
        if let NodeKind::Parallel { success_threshold } = node.kind
            && (success_threshold == 0 || success_threshold as usize > count.max(1))
        {
            problems.push(StructureProblem {
                node: id,
                message: format!("parallel threshold m = {success_threshold} must satisfy 1 ≤ m ≤ N = {count}"),
            });
        }
        problems
    }

    /// A tree of these slots (a reader's, checked by the caller), each with a fresh stamp.
    pub(crate) fn from_slots(slots: Vec<Option<Node>>, root: Option<NodeId>) -> Self {
        let stamps = slots.iter().map(|_| fresh_stamp()).collect();
        Self { slots, stamps, root, ..Self::default() }
    }

    pub(crate) fn alloc(&mut self, node: Node) -> NodeId {
        let id = NodeId(self.slots.len() as u32);
        self.slots.push(Some(node));
        self.stamps.push(fresh_stamp());
        id
    }
}

/// A structural problem found by [`Tree::structure_problems`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StructureProblem {
    /// The offending node.
    pub node: NodeId,
    /// What is wrong.
    pub message: String,
}
