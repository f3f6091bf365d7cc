//! The toolbar (menus, undo/redo, run controls, theme), the tree tabs over the canvas and the
//! canvas's node context menu.

use egui::{Button, RichText, Ui};
use umbra_engine::tree::{FallbackMode, SequenceMode};
use umbra_engine::{Node, NodeId, NodeKind, Status};

use super::StudioApp;
use crate::actions::{Action, shortcut_text};
use crate::editor::Editor;
use crate::{examples, visuals};

fn item(ui: &mut Ui, text: &str, shortcut: &str, enabled: bool) -> bool {
    let shortcut = shortcut_text(ui.ctx(), shortcut);
    ui.add_enabled(enabled, Button::new(text).shortcut_text(shortcut)).clicked()
}

/// The top toolbar.
pub fn toolbar(ui: &mut Ui, app: &StudioApp, actions: &mut Vec<Action>) {
    egui::MenuBar::new().ui(ui, |ui| {
        ui.label(RichText::new("◆ Umbra Studio").strong().color(visuals::INFO_COLOR));
        ui.separator();
        ui.menu_button("File", |ui| file_menu(ui, actions));
        ui.menu_button("🌐 Store", |ui| store_menu(ui, app, actions));
        ui.menu_button("Edit", |ui| edit_menu(ui, &app.editor, actions));
        ui.menu_button("View", |ui| {
            if item(ui, "⛶ Fit tree to view", "Fit the tree into view", true) {
                actions.push(Action::FitView);
            }
            if item(ui, "➕ Zoom in", "Zoom in", true) {
                actions.push(Action::ZoomIn);
            }
            if item(ui, "➖ Zoom out", "Zoom out", true) {
                actions.push(Action::ZoomOut);
            }
            if ui.button("Expand all").clicked() {
                actions.push(Action::ExpandAll);
            }
            ui.separator();
            let theme = if app.view.dark_mode { "☀ Light theme" } else { "🌙 Dark theme" };
            if ui.button(theme).clicked() {
                actions.push(Action::ToggleTheme);
            }
            if item(ui, "⌨ Keyboard shortcuts", "Show these shortcuts", true) {
                actions.push(Action::ShowShortcuts);
            }
        });
        ui.separator();
        let undo = app.editor.history().undo_label().map(|label| format!("Undo {label}"));
        let redo = app.editor.history().redo_label().map(|label| format!("Redo {label}"));
        if ui
            .add_enabled(undo.is_some(), Button::new("↶ Undo"))
            .on_hover_text(undo.unwrap_or_else(|| "Nothing to undo".to_owned()))
            .clicked()
        {
            actions.push(Action::Undo);
        }
        if ui
            .add_enabled(redo.is_some(), Button::new("↷ Redo"))
            .on_hover_text(redo.unwrap_or_else(|| "Nothing to redo".to_owned()))
            .clicked()
        {
            actions.push(Action::Redo);
        }
        ui.separator();
        run_controls(ui, app, actions);
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            let theme = if app.view.dark_mode { "☀" } else { "🌙" };
            if ui.button(theme).on_hover_text("Switch between the dark and the light theme").clicked() {
                actions.push(Action::ToggleTheme);
            }
            if ui.button("⌨").on_hover_text("Keyboard shortcuts (F1)").clicked() {
                actions.push(Action::ShowShortcuts);
            }
        });
    });
}

/// The World Wide Lab store: who the studio is signed in as, publish, open.
fn store_menu(ui: &mut Ui, app: &StudioApp, actions: &mut Vec<Action>) {
    use crate::remote::Connection;
    let Some(remote) = &app.remote else {
        ui.weak("No store: start the studio with `umbra serve` (or natively with --store URL).");
        return;
    };
    let signed_in = match &remote.connection {
        Connection::SignedIn(session) => {
            ui.label(format!("Signed in as {}", session.org));
            true
        }
        Connection::Connecting | Connection::Unknown => {
            ui.weak("Connecting…");
            false
        }
        Connection::SignedOut => {
            ui.weak("Not signed in");
            false
        }
        Connection::Offline(reason) => {
            ui.weak(format!("Offline: {reason}"));
            false
        }
    };
    ui.separator();
    if ui.add_enabled(signed_in, Button::new("📤 Publish…")).clicked() {
        actions.push(Action::OpenPublishDialog);
    }
    if ui.add_enabled(!matches!(remote.connection, Connection::Offline(_)), Button::new("📥 Open from store…")).clicked() {
        actions.push(Action::OpenStoreDialog);
    }
    if ui
        .add_enabled(signed_in, Button::new("◉ Attach to a running tree…"))
        .on_hover_text("Watch a running BehaviorTree.CPP process (its Groot2 publisher) live, through the server")
        .clicked()
    {
        actions.push(Action::OpenAttachDialog);
    }
    ui.separator();
    if signed_in {
        if ui.button("Sign out").clicked() {
            actions.push(Action::SignOut);
        }
    } else if ui.button("Sign in…").clicked() {
        actions.push(Action::SignIn);
    }
}

fn file_menu(ui: &mut Ui, actions: &mut Vec<Action>) {
    if item(ui, "📄 New", "New document", true) {
        actions.push(Action::New);
    }
    if item(ui, "📂 Open…", "Open a tree file (JSON or BT.CPP XML)", true) {
        actions.push(Action::Open);
    }
    ui.menu_button("📚 Examples", |ui| {
        for (index, example) in examples::TREES.iter().enumerate() {
            if ui.button(example.title).clicked() {
                actions.push(Action::LoadExample(index));
            }
        }
        ui.separator();
        for nodes in [1_000, 10_000] {
            if ui.button(format!("Generated work line, ~{nodes} nodes")).clicked() {
                actions.push(Action::LoadGenerated(nodes));
            }
        }
    });
    ui.separator();
    if item(ui, "📈 Learn from demonstrations…", "Learn a node library from demonstrations", true) {
        actions.push(Action::OpenLearnDialog);
    }
    ui.separator();
    if item(ui, "💾 Save", "Save", true) {
        actions.push(Action::Save);
    }
    if item(ui, "Save as…", "Save as…", true) {
        actions.push(Action::SaveAs);
    }
    if item(ui, "📤 Export BehaviorTree.CPP XML…", "Export BehaviorTree.CPP XML", true) {
        actions.push(Action::ExportXml);
    }
    if item(ui, "📤 Save the tree's SCT…", "Save the tree's shared control template", true) {
        actions.push(Action::ExportSct);
    }
    ui.weak("Open also imports BT.CPP XML and SCT files (as PHAST trees); drop files on the window.");
}

fn edit_menu(ui: &mut Ui, editor: &Editor, actions: &mut Vec<Action>) {
    let selected = !editor.selection().is_empty();
    if item(ui, "Undo", "Undo", editor.history().undo_len() > 0) {
        actions.push(Action::Undo);
    }
    if item(ui, "Redo", "Redo", editor.history().redo_len() > 0) {
        actions.push(Action::Redo);
    }
    ui.separator();
    if ui
        .add_enabled(
            selected,
            Button::new("Copy")
                .shortcut_text(ui.ctx().format_shortcut(&egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::C))),
        )
        .clicked()
    {
        actions.push(Action::Copy);
    }
    if ui
        .add_enabled(
            selected,
            Button::new("Cut")
                .shortcut_text(ui.ctx().format_shortcut(&egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::X))),
        )
        .clicked()
    {
        actions.push(Action::Cut);
    }
    if item(ui, "Duplicate", "Duplicate the selection", selected) {
        actions.push(Action::Duplicate);
    }
    if item(ui, "Delete", "Delete the selection", selected) {
        actions.push(Action::Delete);
    }
    if item(ui, "Select all", "Select all nodes", true) {
        actions.push(Action::SelectAll);
    }
    ui.separator();
    wrap_items(ui, selected, actions);
    if item(ui, "Unwrap", "Unwrap: remove the node, keep its children", selected) {
        actions.push(Action::Unwrap);
    }
    if item(ui, "📂 Extract as SubTree", "Extract the selection as a SubTree", selected) {
        actions.push(Action::ExtractSubTree);
    }
    ui.separator();
    if ui.button("➕ New tree in this document").clicked() {
        actions.push(Action::AddTree);
    }
    if ui.button("★ Make this the main tree").clicked() {
        actions.push(Action::SetMainTree);
    }
}

fn wrap_items(ui: &mut Ui, enabled: bool, actions: &mut Vec<Action>) {
    ui.add_enabled_ui(enabled, |ui| {
        ui.menu_button("Wrap in", |ui| {
            let kinds = [
                ("→ Sequence", NodeKind::Sequence { mode: SequenceMode::Memory }),
                ("→ Reactive sequence", NodeKind::Sequence { mode: SequenceMode::Reactive }),
                ("? Fallback", NodeKind::Fallback { mode: FallbackMode::Memory }),
                ("⇉ Parallel", NodeKind::Parallel { success_threshold: 1 }),
                ("🔀 Dynamic sequence", NodeKind::DynamicSequence),
                ("¬ Inverter", NodeKind::Inverter),
                ("🔁 Repeat ×3", NodeKind::Repeat { times: Some(3) }),
                ("↻ Retry ×3", NodeKind::RetryUntilSuccess { attempts: Some(3) }),
                ("⏱ Timeout", NodeKind::Timeout { ticks: 5000 }),
                ("δ Phase", NodeKind::Delta { phase: umbra_engine::INITIAL_PHASE.to_owned() }),
            ];
            for (title, kind) in kinds {
                if ui.button(title).clicked() {
                    actions.push(Action::Wrap(kind));
                }
            }
        });
    });
}

fn run_controls(ui: &mut Ui, app: &StudioApp, actions: &mut Vec<Action>) {
    let playing = app.run.playing;
    let play = if playing { "⏸ Pause" } else { "▶ Run" };
    if ui.button(play).on_hover_text("Tick continuously at the tick rate (F5)").clicked() {
        actions.push(Action::TogglePlay);
    }
    if ui.button("⏭ Step").on_hover_text("Tick once (F10)").clicked() {
        actions.push(Action::Step);
    }
    if ui.button("⟲ Reset").on_hover_text("Back to the initial knowledge base (Shift+F5)").clicked() {
        actions.push(Action::ResetRun);
    }
    let mut rate = app.run.tick_rate_hz;
    let response = ui.add(egui::DragValue::new(&mut rate).range(0.5..=60.0).speed(0.1).suffix(" Hz"));
    if response.changed() {
        actions.push(Action::SetTickRate(rate));
    }
    response.on_hover_text("Ticks per second while running");
    match app.run.shown_record() {
        Some(record) => {
            let color = visuals::status_color(record.root);
            ui.label(RichText::new(format!("tick {} · {}", record.tick, record.root)).color(color).strong());
        }
        None => {
            ui.weak("idle");
        }
    }
    if app.run.is_paused() {
        ui.label(RichText::new("waiting for the human").color(visuals::status_color(Status::Paused)));
    }
}

/// The tabs of the document's trees over the canvas, with a back button after opening a SubTree.
pub fn tree_tabs(ui: &mut Ui, app: &StudioApp, actions: &mut Vec<Action>) {
    let document = app.editor.document();
    egui::Frame::new().inner_margin(egui::Margin::symmetric(8, 4)).show(ui, |ui| {
        ui.horizontal(|ui| {
            if !app.view.tree_history.is_empty() && ui.button("⬅").on_hover_text("Back to the previous tree (Alt+↑)").clicked() {
                actions.push(Action::Back);
            }
            for name in document.trees.keys() {
                let main = document.main_tree_name() == Some(name.as_str());
                let text = if main { format!("★ {name}") } else { name.clone() };
                let selected = app.editor.current_tree_name() == name;
                let response = ui.selectable_label(selected, text);
                let response = if main { response.on_hover_text("The main tree (the one that runs)") } else { response };
                if response.clicked() {
                    actions.push(Action::OpenTree(name.clone()));
                }
            }
            if ui.small_button("➕").on_hover_text("New tree in this document").clicked() {
                actions.push(Action::AddTree);
            }
        });
    });
}

/// The right-click menu of a node on the canvas.
pub fn node_context_menu(ui: &mut Ui, node: &Node, id: NodeId, editor: &Editor, actions: &mut Vec<Action>) {
    ui.label(RichText::new(node.display_name()).strong());
    ui.separator();
    if let NodeKind::SubTree { tree, .. } = &node.kind
        && ui.button(format!("📂 Open {tree}")).clicked()
    {
        actions.push(Action::OpenTree(tree.clone()));
    }
    if !node.children().is_empty() {
        let text = if editor.is_collapsed(id) { "Expand" } else { "Collapse" };
        if ui.button(text).clicked() {
            actions.push(Action::ToggleCollapse(id));
        }
    }
    wrap_items(ui, true, actions);
    if !node.children().is_empty() && ui.button("Unwrap").clicked() {
        actions.push(Action::Unwrap);
    }
    if ui.button("📂 Extract as SubTree").clicked() {
        actions.push(Action::ExtractSubTree);
    }
    ui.separator();
    if ui.button("Copy").clicked() {
        actions.push(Action::Copy);
    }
    if ui.button("Cut").clicked() {
        actions.push(Action::Cut);
    }
    if ui.button("Duplicate").clicked() {
        actions.push(Action::Duplicate);
    }
    if ui.button("🗑 Delete").clicked() {
        actions.push(Action::Delete);
    }
    if node.parent().is_some() {
        ui.separator();
        ui.horizontal(|ui| {
            if ui.button("◀ Move left").clicked() {
                actions.push(Action::Shift(-1));
            }
            if ui.button("Move right ▶").clicked() {
                actions.push(Action::Shift(1));
            }
        });
    }
}
