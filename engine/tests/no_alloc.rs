//! Steady-state ticking does not allocate: a counting global allocator watches 100 ticks of the
//! reference tree (named and FOL leaves, with a running leaf so state is kept between ticks), and
//! seven runs of a Dynamic Sequence Node that reorders its children after each success.

// A global allocator needs `unsafe impl GlobalAlloc`; it only forwards to `System`.
#![allow(unsafe_code, clippy::unwrap_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use umbra_engine::exec::{BehaviorRegistry, Executor};
use umbra_engine::tree::build::{NodeSpec, action, alternating_full_tree, condition, inverter, named_condition, parallel, sequence};
use umbra_engine::{KnowledgeBase, Status, TreeDocument};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards every call to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn leaf(index: usize) -> NodeSpec {
    match index % 4 {
        0 if index.is_multiple_of(16) => named_condition("CondF", &[]),
        1 => condition("(exists (?c - cube) (and (on-belt ?c) (not (= ?c blue))))"),
        2 => condition("(< (distance hand tcp) 0.5)"),
        _ => named_condition("CondS", &[]),
    }
}

#[test]
fn steady_state_ticking_does_not_allocate() {
    let mut registry = BehaviorRegistry::new();
    registry.register_condition_fn("CondS", |_| true);
    registry.register_condition_fn("CondF", |_| false);
    let mut ticks = 0_u32;
    registry.register_action_fn("durative", move |_| {
        ticks += 1;
        if ticks.is_multiple_of(5) { Status::Success } else { Status::Running }
    });
    let tree = sequence([
        alternating_full_tree(4, 5, &mut leaf),
        parallel(1, [action("durative", &[]), inverter(condition("(forall (?c - cube) (on-belt ?c))"))]),
    ]);
    let document = TreeDocument::single("Main", tree.build());
    let mut kb = KnowledgeBase::new();
    kb.add_type("cube", None).unwrap();
    for cube in ["red", "green", "blue"] {
        kb.add_object(cube, Some("cube")).unwrap();
    }
    kb.assert_atom("on-belt", &["red"]);
    kb.set_pose("pose", &["hand"], nalgebra::Isometry3::translation(0.2, 0.0, 0.0));
    kb.set_pose("pose", &["tcp"], nalgebra::Isometry3::identity());
    let mut executor = Executor::new(&document, &registry, &mut kb).unwrap();
    for _ in 0..10 {
        executor.tick_kb(&mut kb);
    }
    COUNTING.store(true, Ordering::SeqCst);
    let mut statuses = [0_usize; 4];
    for _ in 0..100 {
        let status = executor.tick_kb(&mut kb);
        statuses[status as usize] += 1;
    }
    COUNTING.store(false, Ordering::SeqCst);
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst), 0, "ticking allocated");
    assert!(executor.visited_last_tick() > 100, "the tree was really ticked");
    // Statuses by `Status as usize`: the root succeeds every tick — the parallel branch (m = 1)
    // succeeds through its inverted condition and halts the running durative action each time,
    // so halting is part of the steady state measured above.
    assert_eq!(statuses, [100, 0, 0, 0], "root statuses over 100 ticks");
}

#[test]
fn reordering_a_dynamic_sequence_does_not_allocate() {
    // Eight inspection points; each visit takes three ticks and the next starts in the tick the
    // last one finished, so a run of the DSN takes 3 + 7 × 2 = 17 ticks and orders its remaining
    // children (weighing, Held–Karp, the STRIPS check) 8 times; it starts over when it succeeds.
    let mut registry = BehaviorRegistry::new();
    let mut ticks = 0_u32;
    registry.register_action_fn("visit", move |_| {
        ticks += 1;
        if ticks.is_multiple_of(3) { Status::Success } else { Status::Running }
    });
    let points: Vec<String> = (0..8).map(|i| format!("l{i}")).collect();
    let children: Vec<NodeSpec> = points.iter().map(|point| action("visit", &[point])).collect();
    let tree = NodeSpec::new(umbra_engine::NodeKind::DynamicSequence).with_children(children);
    let document = TreeDocument::single("Main", tree.build());
    let mut kb = KnowledgeBase::new();
    kb.set_pose("pose", &["ee"], nalgebra::Isometry3::identity());
    for (i, point) in points.iter().enumerate() {
        let angle = i as f64 * 0.7;
        kb.set_pose("pose", &[point], nalgebra::Isometry3::translation(angle.cos(), angle.sin(), 0.0));
    }
    let mut executor = Executor::new(&document, &registry, &mut kb).unwrap();
    for _ in 0..34 {
        executor.tick_kb(&mut kb);
    }
    let before = executor.dsn_states().next().unwrap().choices;
    COUNTING.store(true, Ordering::SeqCst);
    for _ in 0..7 * 17 {
        executor.tick_kb(&mut kb);
    }
    COUNTING.store(false, Ordering::SeqCst);
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst), 0, "reordering allocated");
    assert_eq!(executor.dsn_states().next().unwrap().choices - before, 7 * 8, "seven runs of eight choices");
}
