//! CPU time per studio frame for generated trees of 1k, 10k and 50k nodes, headless (no GPU):
//! - `layout/scratch` and `layout/incremental`: the tidy layout alone, from nothing and after
//!   one node's size changed (the cache reuses the shape of every untouched subtree);
//! - `frame/fit`, `frame/zoom1`: a whole studio frame (all panels, the canvas culled to the
//!   view) plus tessellation, with the tree fitted into the window or at 1:1 around the root;
//! - `frame/edit`: a frame right after a view change (collapse toggled), so it re-lays out the tree;
//! - `frame/document_edit`: a frame right after a document edit (a node moved among its siblings,
//!   an undoable command): re-layout, palette entries of the document, run reset (diagnostics
//!   are debounced, see `diagnostics`);
//! - `frame/overview`: the frame of a large tree as it opens (collapsed below level 3);
//! - `diagnostics`: the document check after an edit (1k, 10k and 50k nodes), from scratch,
//!   reusing the previous check's answers (`AnalysisCache`) as the studio does, and the same in
//!   slices (`SlicedAnalysis`, all steps of it), as the studio runs it in the browser.
//!
//! - `frame/monitor`: a frame of a BehaviorTree.CPP run of 1,000 nodes watched live, taking
//!   in a 60 Hz frame's share of a 100 Hz process's transitions.
//!
//! Every tree is fully expanded except in `overview`. Baseline in the same run: `frame/empty`,
//! the same studio with an empty tree.

#![allow(missing_docs, clippy::unwrap_used)]

use std::hint::black_box;
use std::rc::Rc;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use egui::{Pos2, RawInput, Rect, Vec2, vec2};
use umbra_engine::analysis::{AnalysisCache, CheckWorld, SlicedAnalysis, Step, analyze, analyze_with_cache};
use umbra_studio::StudioApp;
use umbra_studio::actions::Action;
use umbra_studio::examples::generated_document;
use umbra_studio::layout::{LayoutCache, LayoutParams, tidy_layout};

const SIZES: [usize; 3] = [1_000, 10_000, 50_000];

fn input() -> RawInput {
    RawInput { screen_rect: Some(Rect::from_min_size(Pos2::ZERO, vec2(1600.0, 1000.0))), ..RawInput::default() }
}

fn frame(ctx: &egui::Context, app: &mut StudioApp) -> usize {
    let output = ctx.run_ui(input(), |ui| app.show(ui));
    let primitives = ctx.tessellate(output.shapes, output.pixels_per_point);
    primitives.len()
}

fn setup(nodes: usize, zoom_to_fit: bool) -> (egui::Context, StudioApp) {
    setup_view(nodes, zoom_to_fit, true)
}

fn setup_view(nodes: usize, zoom_to_fit: bool, expand: bool) -> (egui::Context, StudioApp) {
    let ctx = egui::Context::default();
    let mut app = if nodes == 0 { StudioApp::empty() } else { StudioApp::with_document(generated_document(nodes)) };
    if expand {
        app.perform(Action::ExpandAll, &ctx);
        app.perform(Action::FitView, &ctx);
    }
    for _ in 0..3 {
        frame(&ctx, &mut app);
    }
    if !zoom_to_fit {
        app.canvas.zoom_by(1.0 / app.canvas.zoom(), None);
        frame(&ctx, &mut app);
    }
    (ctx, app)
}

fn bench_layout(c: &mut Criterion) {
    let mut group = c.benchmark_group("layout");
    for nodes in SIZES {
        let document = generated_document(nodes);
        let tree = document.main().unwrap().clone();
        let size = |_| Vec2::new(140.0, 50.0);
        group.bench_with_input(BenchmarkId::new("scratch", nodes), &tree, |b, tree| {
            b.iter(|| black_box(tidy_layout(tree, &size, &|_| false, LayoutParams::default())));
        });
        let mut cache = LayoutCache::default();
        let leaf = tree.depth_first_from_root().last().copied().unwrap();
        let mut wide = false;
        let mut view_revision = 0;
        group.bench_with_input(BenchmarkId::new("incremental", nodes), &tree, |b, tree| {
            b.iter(|| {
                wide = !wide;
                view_revision += 1;
                let size = |id| if id == leaf && wide { Vec2::new(200.0, 50.0) } else { Vec2::new(140.0, 50.0) };
                black_box(cache.layout(tree, view_revision, &size, &|_| false, LayoutParams::default()))
            });
        });
    }
    group.finish();
}

fn bench_frames(c: &mut Criterion) {
    let mut group = c.benchmark_group("frame");
    group.sample_size(20);
    let (ctx, mut app) = setup(0, true);
    group.bench_function("empty", |b| b.iter(|| black_box(frame(&ctx, &mut app))));
    for nodes in SIZES {
        let (ctx, mut app) = setup(nodes, true);
        group.bench_function(BenchmarkId::new("fit", nodes), |b| b.iter(|| black_box(frame(&ctx, &mut app))));
        let (ctx, mut app) = setup(nodes, false);
        group.bench_function(BenchmarkId::new("zoom1", nodes), |b| b.iter(|| black_box(frame(&ctx, &mut app))));
        let (ctx, mut app) = setup_view(nodes, true, false);
        group.bench_function(BenchmarkId::new("overview", nodes), |b| b.iter(|| black_box(frame(&ctx, &mut app))));
        let (ctx, mut app) = setup(nodes, true);
        let node = app.editor.current_tree().depth_first_from_root()[1];
        group.bench_function(BenchmarkId::new("edit", nodes), |b| {
            b.iter(|| {
                let collapsed = app.editor.is_collapsed(node);
                app.editor.set_collapsed(node, !collapsed);
                black_box(frame(&ctx, &mut app))
            });
        });
        let (ctx, mut app) = setup(nodes, true);
        let moved = app.editor.current_tree().depth_first_from_root()[2];
        app.editor.select(moved);
        let mut right = false;
        group.bench_function(BenchmarkId::new("document_edit", nodes), |b| {
            b.iter(|| {
                right = !right;
                app.perform(Action::Shift(if right { 1 } else { -1 }), &ctx);
                black_box(frame(&ctx, &mut app))
            });
        });
    }
    group.finish();
}

/// The document check after an edit (moving a node among its siblings, as in
/// `frame/document_edit`): from scratch (`umbra check`'s cost) and incrementally, reusing the
/// previous check's answers as the studio does. Both give the same report (asserted).
fn bench_diagnostics(c: &mut Criterion) {
    let mut group = c.benchmark_group("diagnostics");
    group.sample_size(10);
    for nodes in [1_000, 10_000, 50_000] {
        let ctx = egui::Context::default();
        let mut app = StudioApp::with_document(generated_document(nodes));
        let world = CheckWorld::new(app.limits).with_kb(app.run.initial_kb());
        let moved = app.editor.current_tree().depth_first_from_root()[2];
        app.editor.select(moved);
        let mut cache = AnalysisCache::new();
        let _ = analyze_with_cache(&world.input(app.editor.document(), &[]), &mut cache);
        let mut right = false;
        let mut edit = |app: &mut StudioApp| {
            right = !right;
            app.perform(Action::Shift(if right { 1 } else { -1 }), &ctx);
        };
        edit(&mut app);
        let incremental = analyze_with_cache(&world.input(app.editor.document(), &[]), &mut cache);
        assert_eq!(incremental, analyze(&world.input(app.editor.document(), &[])), "the incremental check reports what a fresh one does");
        group.bench_function(BenchmarkId::new("from_scratch_after_edit", nodes), |b| {
            b.iter(|| {
                edit(&mut app);
                black_box(analyze(&world.input(app.editor.document(), &[])).diagnostics.len())
            });
        });
        group.bench_function(BenchmarkId::new("incremental_after_edit", nodes), |b| {
            b.iter(|| {
                edit(&mut app);
                black_box(analyze_with_cache(&world.input(app.editor.document(), &[]), &mut cache).diagnostics.len())
            });
        });
        let sliced_world = Rc::new(CheckWorld::new(app.limits).with_kb(app.run.initial_kb()));
        let mut sliced_cache = Some(std::mem::take(&mut cache));
        group.bench_function(BenchmarkId::new("sliced_after_edit", nodes), |b| {
            b.iter(|| {
                edit(&mut app);
                let cache = sliced_cache.take().unwrap_or_default();
                let mut analysis = SlicedAnalysis::new(Rc::clone(&sliced_world), app.editor.shared_document(), Vec::new(), cache);
                loop {
                    match analysis.step() {
                        Step::Running(next) => analysis = next,
                        Step::Done { report, cache, .. } => {
                            sliced_cache = Some(cache);
                            break black_box(report.diagnostics.len());
                        }
                    }
                }
            });
        });
    }
    group.finish();
}

/// A BehaviorTree.CPP tree of 1,000 nodes watched live (`frame/monitor`): the tree BT.CPP
/// sends (its generated dense shape, as in `scripts/bench-groot2.sh`), the Run tab with the
/// timeline, and every frame 3,700 new transitions — what a process ticking it at 100 Hz
/// makes in a 60 Hz frame (every node twice a tick). Baseline in the same run: `frame/fit` of
/// the studio's own 1,000-node tree without a run.
fn bench_monitor(c: &mut Criterion) {
    use std::fmt::Write as _;

    use umbra_engine::format::btlog::{BtLog, Transition};
    let mut group = c.benchmark_group("frame");
    group.sample_size(20);
    let mut xml = String::from(r#"<root BTCPP_format="4"><BehaviorTree ID="Main" _fullpath=""><Sequence name="main" _uid="1">"#);
    let mut uid = 1;
    let mut next = || {
        uid += 1;
        uid
    };
    for _ in 0..111 {
        let (fallback, failure, sequence) = (next(), next(), next());
        write!(xml, r#"<Fallback _uid="{fallback}"><AlwaysFailure _uid="{failure}"/><Sequence _uid="{sequence}">"#).unwrap();
        for _ in 0..6 {
            write!(xml, r#"<AlwaysSuccess _uid="{}"/>"#, next()).unwrap();
        }
        xml.push_str("</Sequence></Fallback>");
    }
    xml.push_str("</Sequence></BehaviorTree></root>");
    let tree = umbra_engine::format::monitored::read_monitored_tree(&xml, &umbra_engine::Limits::default()).unwrap();
    assert_eq!(tree.nodes.len(), 1_000);
    let ctx = egui::Context::default();
    let mut app = StudioApp::with_document(tree.document.clone());
    app.perform(Action::ExpandAll, &ctx);
    app.perform(Action::FitView, &ctx);
    let log = BtLog { protocol: 1, tree, start_usec: 0, transitions: Vec::new(), trailing_bytes: 0 };
    app.monitor = Some(umbra_studio::monitor::MonitorSession::from_log("bench", &log));
    app.view.bottom_tab = umbra_studio::app::BottomTab::Run;
    for _ in 0..3 {
        frame(&ctx, &mut app);
    }
    let mut offset_usec = 0;
    let mut frame_transitions: Vec<Transition> = Vec::with_capacity(3_700);
    group.bench_function(BenchmarkId::new("monitor", 1_000), |b| {
        b.iter(|| {
            frame_transitions.clear();
            for index in 0..3_700_u64 {
                offset_usec += 4;
                let uid = u16::try_from(index % 1_000 + 1).unwrap();
                let status = if (index / 1_000) % 2 == 0 { Some(umbra_engine::Status::Success) } else { None };
                frame_transitions.push(Transition { offset_usec, uid, status });
            }
            app.monitor.as_mut().unwrap().push(&frame_transitions);
            black_box(frame(&ctx, &mut app))
        });
    });
    group.finish();
}

criterion_group!(benches, bench_layout, bench_frames, bench_diagnostics, bench_monitor);
criterion_main!(benches);
