//! Shared helpers of the studio's UI tests: the harness (wgpu renderer, offscreen on lavapipe in
//! CI) and the one snapshot tolerance every snapshot test uses.

#![allow(dead_code, clippy::unwrap_used)]

use egui::vec2;
use egui_kittest::{Harness, SnapshotOptions};
use umbra_studio::StudioApp;

/// The window size of every studio test.
pub const WINDOW: egui::Vec2 = vec2(1400.0, 860.0);

/// The snapshot tolerance, in one place: renders come from the same offscreen lavapipe driver,
/// so only anti-aliasing noise is tolerated (per-pixel YIQ distance 0.8, at most 60 pixels).
pub fn snapshot_options() -> SnapshotOptions {
    SnapshotOptions::new().threshold(0.8).max_failed_pixels(60)
}

/// A harness around `app` (rendering with wgpu).
pub fn harness(app: StudioApp) -> Harness<'static, StudioApp> {
    let mut harness = Harness::builder()
        .with_size(WINDOW)
        .with_pixels_per_point(1.0)
        .with_max_steps(40)
        .wgpu()
        .build_ui_state(|ui, app: &mut StudioApp| app.show(ui), app);
    harness.run_ok();
    harness
}

/// Steps a few frames (long enough for debounced diagnostics).
pub fn settle(harness: &mut Harness<'static, StudioApp>) {
    for _ in 0..3 {
        harness.run_ok();
        harness.step();
    }
    harness.run_ok();
}

/// Takes the snapshot `name` with the shared tolerance.
pub fn snapshot(harness: &mut Harness<'static, StudioApp>, name: &str) {
    harness.snapshot_options(name, &snapshot_options());
}

/// The text field (single- or multi-line) whose text is `value`.
pub fn text_field<'h>(harness: &'h Harness<'static, StudioApp>, value: &'h str) -> egui_kittest::Node<'h> {
    use egui_kittest::kittest::Queryable as _;
    harness.get_by(move |node| {
        matches!(node.role(), egui::Role::TextInput | egui::Role::MultilineTextInput) && node.value().as_deref() == Some(value)
    })
}
