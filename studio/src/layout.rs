//! Tidy top-down tree layout (Reingold–Tilford with explicit contours) and its incremental cache.
//!
//! [`tidy_layout`] is a pure function of the tree, the node sizes and the collapsed nodes:
//! children stay in tick order from left to right, a parent is centred over its first and last
//! child, subtrees are pushed apart just enough that no two nodes at the same depth come closer
//! than the gaps of [`LayoutParams`], and a subtree's shape does not depend on where it is in the
//! tree (identical subtrees are drawn identically).
//!
//! Each subtree's *shape* (its left/right contour per depth and the offsets of its children) is
//! memoized under a fingerprint of its structure and node sizes, so after an edit
//! [`LayoutCache::layout`] only recomputes the shapes of the edited node's ancestors; the final
//! pass that turns offsets into positions is a cheap O(n) walk.

use std::hash::{Hash, Hasher};
use std::rc::Rc;

use egui::{Pos2, Rect, Vec2, pos2};
use rustc_hash::{FxHashMap, FxHasher};
use umbra_engine::{NodeId, Tree};

/// Spacing of the layout, in canvas units (points at zoom 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayoutParams {
    /// Horizontal gap between neighbouring nodes at the same depth.
    pub sibling_gap: f32,
    /// Vertical gap between levels.
    pub level_gap: f32,
}

impl Default for LayoutParams {
    fn default() -> Self {
        Self { sibling_gap: 16.0, level_gap: 42.0 }
    }
}

/// A node's place in the layout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacedNode {
    /// The node.
    pub id: NodeId,
    /// Its rectangle in canvas coordinates.
    pub rect: Rect,
    /// Depth below the root.
    pub depth: u32,
    /// Its parent, `None` for the root.
    pub parent: Option<NodeId>,
    /// Descendants hidden because the node is collapsed (0 if expanded).
    pub hidden_descendants: u32,
}

/// The placed visible nodes of one tree.
#[derive(Clone, Debug, PartialEq)]
pub struct TreeLayout {
    /// Visible nodes in depth-first (tick) order.
    pub nodes: Vec<PlacedNode>,
    index: Vec<u32>,
    /// The rectangle covering every node.
    pub bounds: Rect,
}

impl Default for TreeLayout {
    fn default() -> Self {
        Self { nodes: Vec::new(), index: Vec::new(), bounds: Rect::NOTHING }
    }
}

impl TreeLayout {
    /// The placement of `id`, if it is visible.
    pub fn get(&self, id: NodeId) -> Option<&PlacedNode> {
        let slot = *self.index.get(id.index())?;
        self.nodes.get(slot as usize)
    }

    /// The topmost visible node whose rectangle contains `point`.
    pub fn node_at(&self, point: Pos2) -> Option<NodeId> {
        self.nodes.iter().rev().find(|node| node.rect.contains(point)).map(|node| node.id)
    }

    /// Visible nodes whose rectangles intersect `area` (culling).
    pub fn visible_in(&self, area: Rect) -> impl Iterator<Item = &PlacedNode> {
        self.nodes.iter().filter(move |node| node.rect.intersects(area))
    }
}

/// The horizontal extent of a subtree at each depth and where its children sit, relative to the
/// subtree root's centre.
#[derive(Clone, Debug, PartialEq)]
struct Shape {
    /// (left, right) per depth below the subtree root (index 0 = the root itself).
    contour: Vec<(f32, f32)>,
    /// x offset of each visible child's centre from this node's centre.
    child_offsets: Vec<f32>,
}

fn leaf_shape(width: f32) -> Shape {
    Shape { contour: vec![(-width / 2.0, width / 2.0)], child_offsets: Vec::new() }
}

/// Places children shapes left to right as close as the gap allows and centres the parent.
fn combine<'s>(width: f32, mut children: impl Iterator<Item = &'s Shape>, gap: f32) -> Shape {
    let Some(first) = children.next() else { return leaf_shape(width) };
    let mut merged: Vec<(f32, f32)> = first.contour.clone();
    let mut offsets = vec![0.0_f32];
    for child in children {
        let shift = merged.iter().zip(&child.contour).map(|(&(_, right), &(left, _))| right - left + gap).fold(f32::NEG_INFINITY, f32::max);
        for (depth, &(left, right)) in child.contour.iter().enumerate() {
            if let Some(level) = merged.get_mut(depth) {
                level.1 = level.1.max(right + shift);
            } else {
                merged.push((left + shift, right + shift));
            }
        }
        offsets.push(shift);
    }
    let middle = f32::midpoint(offsets[0], offsets[offsets.len() - 1]);
    let mut contour = Vec::with_capacity(merged.len() + 1);
    contour.push((-width / 2.0, width / 2.0));
    contour.extend(merged.iter().map(|&(left, right)| (left - middle, right - middle)));
    Shape { contour, child_offsets: offsets.iter().map(|offset| offset - middle).collect() }
}

/// Lays out `tree` from scratch. `size_of` gives each node's size; the children of nodes for
/// which `collapsed` is true are hidden.
pub fn tidy_layout(tree: &Tree, size_of: &dyn Fn(NodeId) -> Vec2, collapsed: &dyn Fn(NodeId) -> bool, params: LayoutParams) -> TreeLayout {
    LayoutCache::default().layout(tree, 0, size_of, collapsed, params)
}

/// What one layout keeps for the next: the shape of every subtree and the walk over the
/// visible nodes.
#[derive(Debug, Default)]
pub struct LayoutCache {
    /// The shape of each node's subtree by its id's index, with the fingerprint of what it
    /// was computed from (the node's width, whether it is collapsed, the gap and its children's
    /// fingerprints).
    shapes: Vec<Option<(u64, Rc<Shape>)>>,
    /// Every shape computed, by fingerprint: identical subtrees (same widths, same structure)
    /// share one shape, so a tree of repeated parts is laid out from scratch quickly too.
    /// Cleared when it outgrows the tree.
    shared: FxHashMap<u64, Rc<Shape>>,
    /// The visible nodes of the last layout.
    walk: Walk,
    /// Shapes computed (not found in the cache) by the last layout; for tests and the bench.
    pub last_computed: usize,
    /// Visible nodes the last layout visited itself rather than copying them with an unchanged
    /// subtree; for tests and the bench.
    pub last_visited: usize,
}

/// The visible nodes of one layout in pre-order. Everything in an entry is relative to its
/// subtree (its parent is a slot distance back, its centre an offset from the parent's), so the
/// entries of a subtree whose stamp did not change are copied into the next walk as one block,
/// without reading its nodes again (a large tree does not fit in the CPU's caches).
#[derive(Debug, Default)]
struct Walk {
    ids: Vec<NodeId>,
    /// Each node's subtree stamp ([`Tree::stamp`]) when it was laid out.
    stamps: Vec<u64>,
    /// Visible nodes in each node's subtree, itself included.
    lens: Vec<u32>,
    /// Slots back from each node to its parent (0 for the root).
    parent_gaps: Vec<u32>,
    sizes: Vec<Vec2>,
    collapsed: Vec<bool>,
    /// Hidden descendants of each collapsed node (0 if expanded).
    hidden: Vec<u32>,
    fingerprints: Vec<u64>,
    /// x offset of each node's centre from its parent's (0 for the root).
    offsets: Vec<f32>,
    /// `true` for entries visited by this layout, `false` for those copied from the last one.
    fresh: Vec<bool>,
    /// Slot of each visible node by its id's index (`u32::MAX` if not visible).
    slot_of: Vec<u32>,
    /// The view and spacing the walk was made for.
    view: Option<(u64, LayoutParams)>,
}

impl Walk {
    fn len(&self) -> usize {
        self.ids.len()
    }

    /// The slot of a visible node whose subtree is unchanged since this walk.
    fn unchanged_slot(&self, tree: &Tree, id: NodeId) -> Option<usize> {
        let slot = *self.slot_of.get(id.index())?;
        let slot = usize::try_from(slot).ok().filter(|&slot| slot < self.len())?;
        (self.ids[slot] == id && Some(self.stamps[slot]) == tree.stamp(id)).then_some(slot)
    }

    /// Appends the entries of `slots` of `from`.
    fn copy(&mut self, from: &Walk, slots: std::ops::Range<usize>) {
        self.ids.extend_from_slice(&from.ids[slots.clone()]);
        self.stamps.extend_from_slice(&from.stamps[slots.clone()]);
        self.lens.extend_from_slice(&from.lens[slots.clone()]);
        self.parent_gaps.extend_from_slice(&from.parent_gaps[slots.clone()]);
        self.sizes.extend_from_slice(&from.sizes[slots.clone()]);
        self.collapsed.extend_from_slice(&from.collapsed[slots.clone()]);
        self.hidden.extend_from_slice(&from.hidden[slots.clone()]);
        self.fingerprints.extend_from_slice(&from.fingerprints[slots.clone()]);
        self.offsets.extend_from_slice(&from.offsets[slots.clone()]);
        self.fresh.resize(self.fresh.len() + slots.len(), false);
    }

    /// The slots of the visible children of the node at `slot`, in tick order.
    fn child_slots(&self, slot: usize) -> impl Iterator<Item = usize> + '_ {
        let end = slot + self.lens[slot] as usize;
        let mut next = slot + 1;
        std::iter::from_fn(move || {
            let child = next;
            (child < end).then(|| {
                next = child + self.lens[child] as usize;
                child
            })
        })
    }
}

impl LayoutCache {
    /// Lays out `tree`, reusing the shapes and walk of unchanged subtrees; gives the same
    /// result as [`tidy_layout`]. `view_revision` must change whenever `size_of` or `collapsed`
    /// may answer differently for a node whose [`Tree::stamp`] did not change (a node expanded,
    /// a font changed); while it stays the same, subtrees with unchanged stamps are not visited.
    pub fn layout(
        &mut self,
        tree: &Tree,
        view_revision: u64,
        size_of: &dyn Fn(NodeId) -> Vec2,
        collapsed: &dyn Fn(NodeId) -> bool,
        params: LayoutParams,
    ) -> TreeLayout {
        let previous = std::mem::take(&mut self.walk);
        let Some(root) = tree.root() else { return TreeLayout::default() };
        let view = Some((view_revision, params));
        let previous = if previous.view == view { Some(previous) } else { None };
        let mut walk = self.visit(tree, root, previous.as_ref(), size_of, collapsed);
        walk.view = view;
        self.shape(&mut walk, params);
        let layout = place(&walk, params);
        self.walk = walk;
        layout
    }

    /// The new walk: unchanged subtrees copied from `previous`, the rest visited.
    fn visit(
        &mut self,
        tree: &Tree,
        root: NodeId,
        previous: Option<&Walk>,
        size_of: &dyn Fn(NodeId) -> Vec2,
        collapsed: &dyn Fn(NodeId) -> bool,
    ) -> Walk {
        let mut walk = Walk::default();
        self.last_visited = 0;
        // (node, slot of its parent) in pre-order.
        let mut stack: Vec<(NodeId, Option<usize>)> = vec![(root, None)];
        while let Some((id, parent)) = stack.pop() {
            let slot = walk.len();
            let gap = parent.map_or(0, |parent| (slot - parent) as u32);
            if let Some(previous) = previous
                && let Some(from) = previous.unchanged_slot(tree, id)
            {
                walk.copy(previous, from..from + previous.lens[from] as usize);
                walk.parent_gaps[slot] = gap;
                continue;
            }
            self.last_visited += 1;
            let is_collapsed = collapsed(id);
            let hidden = if is_collapsed { tree.depth_first(id).len().saturating_sub(1) as u32 } else { 0 };
            walk.ids.push(id);
            walk.stamps.push(tree.stamp(id).unwrap_or_default());
            walk.lens.push(1);
            walk.parent_gaps.push(gap);
            walk.sizes.push(size_of(id));
            walk.collapsed.push(is_collapsed);
            walk.hidden.push(hidden);
            walk.fingerprints.push(0);
            walk.offsets.push(0.0);
            walk.fresh.push(true);
            if !is_collapsed {
                stack.extend(tree.children(id).iter().rev().map(|&child| (child, Some(slot))));
            }
        }
        walk.slot_of = vec![u32::MAX; tree.id_bound() as usize];
        for (slot, id) in walk.ids.iter().enumerate() {
            if let Some(entry) = walk.slot_of.get_mut(id.index()) {
                *entry = slot as u32;
            }
        }
        walk
    }

    /// Completes the visited entries of `walk`, children before parents: subtree sizes,
    /// fingerprints, shapes (only those whose fingerprint changed are computed) and the offsets
    /// of their children.
    fn shape(&mut self, walk: &mut Walk, params: LayoutParams) {
        if self.shapes.len() < walk.slot_of.len() {
            self.shapes.resize_with(walk.slot_of.len(), || None);
        }
        self.last_computed = 0;
        for slot in (0..walk.len()).rev() {
            if walk.fresh[slot] {
                let mut hasher = FxHasher::default();
                walk.sizes[slot].x.to_bits().hash(&mut hasher);
                walk.collapsed[slot].hash(&mut hasher);
                params.sibling_gap.to_bits().hash(&mut hasher);
                for child in walk.child_slots(slot) {
                    walk.fingerprints[child].hash(&mut hasher);
                }
                let fingerprint = hasher.finish();
                walk.fingerprints[slot] = fingerprint;
                let id = walk.ids[slot].index();
                if self.shapes[id].as_ref().is_none_or(|(known, _)| *known != fingerprint) {
                    let shape = if let Some(shape) = self.shared.get(&fingerprint) {
                        Rc::clone(shape)
                    } else {
                        self.last_computed += 1;
                        let shapes = &self.shapes;
                        let children =
                            walk.child_slots(slot).filter_map(|child| shapes[walk.ids[child].index()].as_ref().map(|(_, shape)| &**shape));
                        let shape = Rc::new(combine(walk.sizes[slot].x, children, params.sibling_gap));
                        self.shared.insert(fingerprint, Rc::clone(&shape));
                        shape
                    };
                    self.shapes[id] = Some((fingerprint, shape));
                }
                if let Some((_, shape)) = &self.shapes[id] {
                    let children: Vec<usize> = walk.child_slots(slot).collect();
                    for (child, &offset) in children.into_iter().zip(&shape.child_offsets) {
                        walk.offsets[child] = offset;
                    }
                }
            }
            // A visited parent's size is the sum of its children's, which come after it.
            let gap = walk.parent_gaps[slot] as usize;
            if gap > 0 && walk.fresh[slot - gap] {
                walk.lens[slot - gap] += walk.lens[slot];
            }
        }
        if self.shared.len() > 2 * self.shapes.len() + 1_024 {
            self.shared.clear();
        }
    }
}

/// Turns the walk into positions: each node's centre is its parent's plus its offset, each
/// level starts below the tallest node of the level above.
fn place(walk: &Walk, params: LayoutParams) -> TreeLayout {
    let count = walk.len();
    let mut depth = vec![0_u32; count];
    let mut center_x = vec![0.0_f32; count];
    for slot in 1..count {
        let parent = slot - walk.parent_gaps[slot] as usize;
        depth[slot] = depth[parent] + 1;
        center_x[slot] = center_x[parent] + walk.offsets[slot];
    }
    let levels = depth.iter().max().map_or(0, |&max| max as usize + 1);
    let mut level_height = vec![0.0_f32; levels];
    for (slot, size) in walk.sizes.iter().enumerate() {
        let level = &mut level_height[depth[slot] as usize];
        *level = level.max(size.y);
    }
    let mut level_top = vec![0.0_f32; levels];
    for level in 1..levels {
        level_top[level] = level_top[level - 1] + level_height[level - 1] + params.level_gap;
    }
    let mut nodes = Vec::with_capacity(count);
    let mut bounds = Rect::NOTHING;
    for slot in 0..count {
        let size = walk.sizes[slot];
        let rect = Rect::from_min_size(pos2(center_x[slot] - size.x / 2.0, level_top[depth[slot] as usize]), size);
        bounds = bounds.union(rect);
        let gap = walk.parent_gaps[slot] as usize;
        let parent = (gap > 0).then(|| walk.ids[slot - gap]);
        nodes.push(PlacedNode { id: walk.ids[slot], rect, depth: depth[slot], parent, hidden_descendants: walk.hidden[slot] });
    }
    TreeLayout { nodes, index: walk.slot_of.clone(), bounds }
}
