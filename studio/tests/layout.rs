//! The tidy layout: order, centring, no overlaps, identical subtrees drawn identically, collapse,
//! and the incremental cache giving exactly the from-scratch result.

#![allow(clippy::unwrap_used)]

use egui::Vec2;
use umbra_engine::tree::build::{action, condition, fallback, sequence};
use umbra_engine::{NodeId, Tree};
use umbra_studio::examples::generated_document;
use umbra_studio::layout::{LayoutCache, LayoutParams, TreeLayout, tidy_layout};

fn size(_: NodeId) -> Vec2 {
    Vec2::new(120.0, 50.0)
}

fn layout(tree: &Tree) -> TreeLayout {
    tidy_layout(tree, &size, &|_| false, LayoutParams::default())
}

fn assert_no_overlaps(layout: &TreeLayout, gap: f32) {
    for (i, a) in layout.nodes.iter().enumerate() {
        for b in &layout.nodes[i + 1..] {
            if a.depth == b.depth {
                let apart = a.rect.right() + gap <= b.rect.left() + 0.01 || b.rect.right() + gap <= a.rect.left() + 0.01;
                assert!(apart, "{:?} and {:?} overlap at depth {}", a.id, b.id, a.depth);
            }
        }
    }
}

#[test]
fn children_are_ordered_left_to_right_and_parents_centred() {
    let tree = sequence([action("a", &[]), fallback([condition("(x)"), action("b", &[])]), action("c", &[])]).build();
    let layout = layout(&tree);
    let root = tree.root().unwrap();
    let children = tree.children(root);
    let xs: Vec<f32> = children.iter().map(|&child| layout.get(child).unwrap().rect.center().x).collect();
    assert!(xs.windows(2).all(|pair| pair[0] < pair[1]), "{xs:?}");
    let root_x = layout.get(root).unwrap().rect.center().x;
    assert!((root_x - f32::midpoint(xs[0], xs[2])).abs() < 0.01);
    for placed in &layout.nodes {
        if let Some(parent) = placed.parent {
            assert!(layout.get(parent).unwrap().rect.bottom() < placed.rect.top());
        }
    }
}

#[test]
fn no_two_nodes_of_a_level_overlap_even_with_uneven_subtrees() {
    let deep = || sequence([fallback([sequence([action("x", &[]), action("y", &[]), action("z", &[])])]), action("w", &[])]);
    let tree = sequence([deep(), action("lonely", &[]), deep(), sequence([deep(), deep()])]).build();
    assert_no_overlaps(&layout(&tree), LayoutParams::default().sibling_gap);
    let big = generated_document(1_000);
    let layout = tidy_layout(big.main().unwrap(), &size, &|_| false, LayoutParams::default());
    assert_eq!(layout.nodes.len(), big.node_count());
    assert_no_overlaps(&layout, LayoutParams::default().sibling_gap);
}

#[test]
fn identical_subtrees_have_identical_shapes() {
    let branch = || fallback([condition("(a)"), sequence([action("b", &[]), action("c", &[])])]);
    let tree = sequence([branch(), action("mid", &[]), branch()]).build();
    let layout = layout(&tree);
    let root = tree.root().unwrap();
    let [left, _, right] = tree.children(root) else { panic!("three children") };
    let offsets = |top: NodeId| -> Vec<(f32, f32)> {
        let origin = layout.get(top).unwrap().rect.min;
        tree.depth_first(top).iter().map(|&id| (layout.get(id).unwrap().rect.min - origin).into()).collect()
    };
    assert_eq!(offsets(*left), offsets(*right));
}

#[test]
fn collapsed_nodes_hide_their_descendants() {
    let tree = sequence([fallback([action("a", &[]), action("b", &[])]), action("c", &[])]).build();
    let root = tree.root().unwrap();
    let collapsed = tree.children(root)[0];
    let layout = tidy_layout(&tree, &size, &|id| id == collapsed, LayoutParams::default());
    assert_eq!(layout.nodes.len(), 3);
    assert_eq!(layout.get(collapsed).unwrap().hidden_descendants, 2);
    assert!(layout.get(tree.children(collapsed)[0]).is_none());
}

#[test]
fn incremental_layout_equals_the_layout_from_scratch() {
    let document = generated_document(2_000);
    let mut tree = document.main().unwrap().clone();
    let mut cache = LayoutCache::default();
    let first = cache.layout(&tree, 0, &size, &|_| false, LayoutParams::default());
    assert_eq!(first, layout(&tree));
    let total = cache.last_computed;
    // Widen one deep leaf: only its ancestors' shapes are recomputed.
    let leaf = tree.depth_first_from_root()[700];
    let depth = tree.depth(leaf);
    let wide = |id: NodeId| if id == leaf { Vec2::new(300.0, 50.0) } else { size(id) };
    // The size of an unchanged node changed: a new view revision.
    let second = cache.layout(&tree, 1, &wide, &|_| false, LayoutParams::default());
    assert_eq!(second, tidy_layout(&tree, &wide, &|_| false, LayoutParams::default()));
    assert!(
        cache.last_computed <= depth + 1,
        "recomputed {} shapes for a change at depth {depth} (first layout: {total})",
        cache.last_computed
    );
    // A structural edit: remove a subtree.
    let victim = tree.depth_first_from_root()[40];
    tree.remove(victim).unwrap();
    let third = cache.layout(&tree, 2, &size, &|_| false, LayoutParams::default());
    assert_eq!(third, layout(&tree));
    // Reorder a deep node among its siblings in the same view: only the nodes whose subtree
    // changed (the moved node and its ancestors) are visited, the rest is copied.
    let moved = tree.depth_first_from_root()[900];
    let parent = tree.parent(moved).unwrap();
    tree.move_node(moved, umbra_engine::tree::Position::at(parent, 0)).unwrap();
    let fourth = cache.layout(&tree, 2, &size, &|_| false, LayoutParams::default());
    assert_eq!(fourth, layout(&tree));
    assert!(
        cache.last_visited <= tree.depth(moved) + 1,
        "visited {} nodes for a move at depth {} of a {}-node tree",
        cache.last_visited,
        tree.depth(moved),
        tree.len()
    );
    // Collapsing a node under a new view revision hides its subtree.
    let collapsed = tree.depth_first_from_root()[10];
    let fifth = cache.layout(&tree, 3, &size, &|id| id == collapsed, LayoutParams::default());
    assert_eq!(fifth, tidy_layout(&tree, &size, &|id| id == collapsed, LayoutParams::default()));
}

#[test]
fn an_empty_tree_has_an_empty_layout() {
    let layout = layout(&Tree::new());
    assert!(layout.nodes.is_empty());
    assert!(layout.node_at(egui::pos2(0.0, 0.0)).is_none());
}
