//! The resource limits in the studio: the deepest tree the limits allow is opened, checked,
//! laid out, drawn and run on a thread with the stack the web build reserves (debug builds use
//! bigger frames than the optimised wasm, so this bounds the browser from above); one level
//! more is refused with a clear message, and nothing the user had open is lost.

#![allow(clippy::unwrap_used)]

use egui::{Pos2, RawInput, Rect, vec2};
use umbra_engine::format::json::to_json;
use umbra_studio::actions::Action;
use umbra_studio::{StudioApp, WASM_STACK_BYTES};

#[path = "../../tests/support/hostile_inputs.rs"]
mod hostile_inputs;

fn frame(ctx: &egui::Context, app: &mut StudioApp) {
    let input = RawInput { screen_rect: Some(Rect::from_min_size(Pos2::ZERO, vec2(1400.0, 860.0))), ..RawInput::default() };
    let mut output = ctx.run_ui(input, |ui| app.show(ui));
    output.textures_delta.clear();
    let _ = ctx.tessellate(output.shapes, output.pixels_per_point);
}

#[test]
fn the_deepest_allowed_tree_fits_the_web_builds_stack() {
    let worker = std::thread::Builder::new().stack_size(WASM_STACK_BYTES).spawn(|| {
        let ctx = egui::Context::default();
        let mut app = StudioApp::new();
        let depth = app.limits.max_tree_depth;
        let text = to_json(&hostile_inputs::inverter_chain(depth));
        app.perform(Action::OpenText { name: "deep.json".to_owned(), text }, &ctx);
        assert_eq!(app.editor.current_tree().len(), depth, "{:?}", app.log);
        app.perform(Action::ExpandAll, &ctx);
        for _ in 0..3 {
            frame(&ctx, &mut app);
        }
        app.refresh_diagnostics();
        assert_eq!(app.diagnostics.counts().0, 0, "{:?}", app.diagnostics.all());
        assert_eq!(app.canvas.layout().nodes.len(), depth, "every level laid out");
        app.perform(Action::Step, &ctx);
        assert_eq!(app.run.history().len(), 1, "{:?}", app.log);

        // One level more: refused, the open document stays.
        let text = to_json(&hostile_inputs::inverter_chain(depth + 1));
        app.perform(Action::OpenText { name: "deeper.json".to_owned(), text }, &ctx);
        assert_eq!(app.editor.file_name.as_deref(), Some("deep.json"));
        let last = &app.log.last().unwrap().text;
        assert!(last.starts_with("Could not open deeper.json: deeper.json: tree `Chain` has 1025 levels"), "{last}");
        assert!(last.contains("(max_tree_depth)"), "{last}");
    });
    worker.unwrap().join().unwrap();
}

/// The stack size the test uses is the one the web build is linked with.
#[test]
fn the_web_builds_stack_is_the_one_tested() {
    let config = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../.cargo/config.toml")).unwrap();
    assert!(config.contains(&format!("link-arg=-zstack-size={WASM_STACK_BYTES}")), "{config}");
}
