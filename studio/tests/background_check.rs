//! Natively the studio checks a document on a worker thread: the frame after the debounce only
//! hands the document over, the last report stays shown (marked as being checked), and the
//! report that arrives is the one the check in the frame gives — before and after an edit.

#![allow(clippy::unwrap_used)]

use std::sync::mpsc;
use std::time::Duration;

use egui::{Pos2, RawInput, Rect, vec2};
use umbra_engine::NodeKind;
use umbra_engine::analysis::Code;
use umbra_engine::tree::Position;
use umbra_studio::StudioApp;
use umbra_studio::actions::Action;
use umbra_studio::examples::generated_document;

/// One frame at `time_secs` (the debounce of the diagnostics follows the input's clock).
fn frame(ctx: &egui::Context, app: &mut StudioApp, time_secs: f64) {
    let input =
        RawInput { screen_rect: Some(Rect::from_min_size(Pos2::ZERO, vec2(1400.0, 860.0))), time: Some(time_secs), ..RawInput::default() };
    let mut output = ctx.run_ui(input, |ui| app.show(ui));
    output.textures_delta.clear();
}

/// The report the check in the frame gives for `app`'s document.
fn checked_in_the_frame(app: &StudioApp) -> Vec<umbra_studio::diagnostics::Diagnostic> {
    let mut fresh = StudioApp::with_document(app.editor.document().clone());
    fresh.refresh_diagnostics();
    fresh.diagnostics.all().to_vec()
}

#[test]
fn the_worker_thread_reports_what_the_check_in_the_frame_reports() {
    let ctx = egui::Context::default();
    let mut document = generated_document(2_000);
    let tree = document.trees.values_mut().next().unwrap();
    let root = tree.root().unwrap();
    let formula = "(and (ready station0) (not (ready station0)))".to_owned();
    tree.insert_kind(Position::append(root), NodeKind::Condition { formula }).unwrap();
    let mut app = StudioApp::with_document(document);
    let (wake, woken) = mpsc::channel();
    app.diagnostics
        .start_worker(app.limits.stack_bytes(), move || {
            let _ = wake.send(());
        })
        .unwrap();

    frame(&ctx, &mut app, 0.0);
    assert!(app.diagnostics.is_checking(), "the first frame hands the document to the worker");
    woken.recv_timeout(Duration::from_mins(2)).expect("the worker finishes the check");
    frame(&ctx, &mut app, 0.1);
    assert!(!app.diagnostics.is_checking());
    assert_eq!(app.diagnostics.checked_revision(), Some(app.editor.document_revision()));
    let first = app.diagnostics.all().to_vec();
    assert!(first.iter().any(|d| d.code == Code::UnsatisfiableGuard), "{first:?}");
    assert_eq!(first, checked_in_the_frame(&app));

    // An edit: nothing is handed over until the debounce has passed, then the new report
    // arrives; the old one is shown meanwhile.
    let moved = app.editor.current_tree().depth_first_from_root()[2];
    app.editor.select(moved);
    app.perform(Action::Shift(1), &ctx);
    frame(&ctx, &mut app, 1.0);
    assert!(!app.diagnostics.is_checking(), "debounced");
    assert_eq!(app.diagnostics.all(), first.as_slice(), "the last report stays shown");
    frame(&ctx, &mut app, 1.5);
    assert!(app.diagnostics.is_checking());
    woken.recv_timeout(Duration::from_mins(2)).expect("the worker finishes the second check");
    frame(&ctx, &mut app, 1.6);
    assert!(!app.diagnostics.is_checking());
    assert_eq!(app.diagnostics.checked_revision(), Some(app.editor.document_revision()));
    assert_eq!(app.diagnostics.all(), checked_in_the_frame(&app).as_slice());
}
