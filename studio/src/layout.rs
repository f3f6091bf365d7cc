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

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::rc::Rc;

use egui::{Pos2, Rect, Vec2, pos2};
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
fn combine(width: f32, children: &[Rc<Shape>], gap: f32) -> Shape {
    let Some(first) = children.first() else { return leaf_shape(width) };
    let mut merged: Vec<(f32, f32)> = first.contour.clone();
    let mut offsets = vec![0.0_f32];
    for child in &children[1..] {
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
    LayoutCache::default().layout(tree, size_of, collapsed, params)
}

/// Memoized subtree shapes, reused across layouts of successive versions of a tree.
#[derive(Debug, Default)]
pub struct LayoutCache {
    shapes: HashMap<u64, Rc<Shape>>,
    /// Shapes computed (not found in the cache) by the last layout; for tests and the bench.
    pub last_computed: usize,
}

struct Visit {
    id: NodeId,
    children: Vec<NodeId>,
    size: Vec2,
    collapsed: bool,
}

impl LayoutCache {
    /// Lays out `tree`, reusing the shapes of unchanged subtrees. Gives the same result as
    /// [`tidy_layout`].
    pub fn layout(
        &mut self,
        tree: &Tree,
        size_of: &dyn Fn(NodeId) -> Vec2,
        collapsed: &dyn Fn(NodeId) -> bool,
        params: LayoutParams,
    ) -> TreeLayout {
        let Some(root) = tree.root() else { return TreeLayout::default() };
        // Visible nodes in pre-order, with their visible children.
        let mut visits: Vec<Visit> = Vec::new();
        let mut stack = vec![root];
        while let Some(id) = stack.pop() {
            let is_collapsed = collapsed(id);
            let children = if is_collapsed { Vec::new() } else { tree.children(id).to_vec() };
            stack.extend(children.iter().rev());
            visits.push(Visit { id, children, size: size_of(id), collapsed: is_collapsed });
        }
        let mut slot_of: HashMap<NodeId, usize> = HashMap::with_capacity(visits.len());
        for (slot, visit) in visits.iter().enumerate() {
            slot_of.insert(visit.id, slot);
        }
        // Post-order (reverse pre-order visits children before parents): fingerprints, shapes.
        let mut fingerprints = vec![0_u64; visits.len()];
        let mut shapes: Vec<Option<Rc<Shape>>> = vec![None; visits.len()];
        let mut used: HashMap<u64, Rc<Shape>> = HashMap::with_capacity(self.shapes.len().max(visits.len()));
        self.last_computed = 0;
        for slot in (0..visits.len()).rev() {
            let visit = &visits[slot];
            let child_slots: Vec<usize> = visit.children.iter().map(|child| slot_of[child]).collect();
            let mut hasher = std::collections::hash_map::DefaultHasher::new();
            visit.size.x.to_bits().hash(&mut hasher);
            visit.collapsed.hash(&mut hasher);
            params.sibling_gap.to_bits().hash(&mut hasher);
            for &child in &child_slots {
                fingerprints[child].hash(&mut hasher);
            }
            let fingerprint = hasher.finish();
            fingerprints[slot] = fingerprint;
            let shape = if let Some(shape) = used.get(&fingerprint).or_else(|| self.shapes.get(&fingerprint)) {
                Rc::clone(shape)
            } else {
                self.last_computed += 1;
                let children: Vec<Rc<Shape>> = child_slots.iter().filter_map(|&child| shapes[child].clone()).collect();
                Rc::new(combine(visit.size.x, &children, params.sibling_gap))
            };
            used.insert(fingerprint, Rc::clone(&shape));
            shapes[slot] = Some(shape);
        }
        self.shapes = used;
        place(tree, &visits, &slot_of, &shapes, params)
    }
}

fn place(
    tree: &Tree,
    visits: &[Visit],
    slot_of: &HashMap<NodeId, usize>,
    shapes: &[Option<Rc<Shape>>],
    params: LayoutParams,
) -> TreeLayout {
    let count = visits.len();
    let mut depth = vec![0_u32; count];
    let mut parent: Vec<Option<NodeId>> = vec![None; count];
    let mut center_x = vec![0.0_f32; count];
    for slot in 0..count {
        let Some(shape) = &shapes[slot] else { continue };
        for (&child, &offset) in visits[slot].children.iter().zip(&shape.child_offsets) {
            let child_slot = slot_of[&child];
            depth[child_slot] = depth[slot] + 1;
            parent[child_slot] = Some(visits[slot].id);
            center_x[child_slot] = center_x[slot] + offset;
        }
    }
    let levels = depth.iter().max().map_or(0, |&max| max as usize + 1);
    let mut level_height = vec![0.0_f32; levels];
    for (slot, visit) in visits.iter().enumerate() {
        let level = &mut level_height[depth[slot] as usize];
        *level = level.max(visit.size.y);
    }
    let mut level_top = vec![0.0_f32; levels];
    for level in 1..levels {
        level_top[level] = level_top[level - 1] + level_height[level - 1] + params.level_gap;
    }
    let mut nodes = Vec::with_capacity(count);
    let mut index = vec![u32::MAX; tree.id_bound() as usize];
    let mut bounds = Rect::NOTHING;
    for (slot, visit) in visits.iter().enumerate() {
        let top = level_top[depth[slot] as usize];
        let rect = Rect::from_min_size(pos2(center_x[slot] - visit.size.x / 2.0, top), visit.size);
        bounds = bounds.union(rect);
        let hidden_descendants = if visit.collapsed { tree.depth_first(visit.id).len().saturating_sub(1) as u32 } else { 0 };
        if let Some(entry) = index.get_mut(visit.id.index()) {
            *entry = slot as u32;
        }
        nodes.push(PlacedNode { id: visit.id, rect, depth: depth[slot], parent: parent[slot], hidden_descendants });
    }
    TreeLayout { nodes, index, bounds }
}
