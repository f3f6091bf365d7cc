//! The bottom panel (diagnostics, run timeline with the KB at the shown tick, log) and the
//! status bar.

use std::fmt::Write as _;

use egui::{Color32, RichText, Ui};

use super::{BottomTab, StudioApp};
use crate::actions::Action;
use crate::canvas::paint::severity_color;
use crate::diagnostics::Severity;
use crate::visuals;

/// The one-line status bar.
pub fn status_bar(ui: &mut Ui, app: &StudioApp) {
    ui.horizontal(|ui| {
        let name = app.editor.file_name.as_deref().unwrap_or("untitled");
        if app.editor.is_dirty() {
            ui.label(RichText::new("●").color(visuals::WARNING_COLOR))
                .on_hover_text("Unsaved changes (autosaved; recovered after a crash or reload)");
        }
        ui.label(name);
        ui.separator();
        let tree = app.editor.current_tree();
        ui.weak(format!("{}: {} nodes", app.editor.current_tree_name(), tree.len()));
        let selected = app.editor.selection().len();
        if selected > 0 {
            ui.weak(format!("· {selected} selected"));
        }
        ui.separator();
        ui.weak(format!("zoom {:.0}%", app.canvas.zoom() * 100.0));
        if let Some(line) = app.log.last() {
            ui.separator();
            let color = if line.severity == Severity::Error { visuals::ERROR_COLOR } else { ui.visuals().weak_text_color() };
            ui.add(egui::Label::new(RichText::new(&line.text).color(color)).truncate());
        }
    });
}

/// The bottom panel with its tabs.
pub fn bottom_panel(ui: &mut Ui, app: &StudioApp, actions: &mut Vec<Action>) {
    let (errors, warnings, infos) = app.diagnostics.counts();
    ui.horizontal(|ui| {
        let mut diagnostics = if errors + warnings + infos == 0 {
            "✔ Diagnostics".to_owned()
        } else {
            format!("⚠ Diagnostics ({})", errors + warnings + infos)
        };
        if app.diagnostics.is_checking() {
            diagnostics.push_str(" (checking)");
        }
        let tabs = [
            (BottomTab::Diagnostics, diagnostics),
            (BottomTab::Run, if app.monitor.is_some() { "◉ BT.CPP run".to_owned() } else { "▶ Run & knowledge base".to_owned() }),
            (BottomTab::Log, format!("☰ Log ({})", app.log.len())),
        ];
        for (tab, text) in tabs {
            if ui.selectable_label(app.view.bottom_tab == tab, text).clicked() {
                actions.push(Action::ShowTab(tab));
            }
        }
    });
    ui.separator();
    match app.view.bottom_tab {
        BottomTab::Diagnostics => diagnostics_tab(ui, app, actions),
        BottomTab::Run => match &app.monitor {
            Some(monitor) => {
                let selected = app.editor.primary().map(|node| (app.editor.current_tree_name(), node));
                super::monitor_panel::monitor_tab(ui, monitor, selected, actions);
            }
            None => run_tab(ui, app, actions),
        },
        BottomTab::Log => log_tab(ui, app),
    }
}

fn diagnostics_tab(ui: &mut Ui, app: &StudioApp, actions: &mut Vec<Action>) {
    if app.diagnostics.all().is_empty() {
        ui.label(
            RichText::new("✔ No problems found: the static analysis, the structure checks and every condition are clean.")
                .color(visuals::status_color(umbra_engine::Status::Success)),
        );
        return;
    }
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        let document = app.editor.document();
        for diagnostic in app.diagnostics.all() {
            ui.horizontal(|ui| {
                let color = severity_color(diagnostic.severity);
                let icon = if diagnostic.severity == Severity::Info { "ℹ" } else { "⚠" };
                ui.label(RichText::new(format!("{icon} {}", diagnostic.severity.as_str())).color(color).strong());
                let mut place = String::new();
                if let Some(node) = &diagnostic.node {
                    let _ = write!(place, "{} › {}", node.tree, umbra_engine::analysis::describe_node(document, node));
                }
                // A position in a file (a position in the node's own text is in the message).
                if let Some(location) = &diagnostic.location
                    && let Some(file) = &location.file
                {
                    if !place.is_empty() {
                        place.push(' ');
                    }
                    let _ = write!(place, "{file}:{}", location.at);
                }
                let text = if place.is_empty() { diagnostic.message.clone() } else { format!("{place}: {}", diagnostic.message) };
                let mut hover = String::new();
                for reason in &diagnostic.explanation {
                    let at = reason
                        .node
                        .as_ref()
                        .map(|node| format!(" — {}", umbra_engine::analysis::describe_node(document, node)))
                        .unwrap_or_default();
                    let _ = writeln!(hover, "• {}{at}", reason.text);
                }
                let _ = write!(hover, "Rule: {}. Click to show the node.", diagnostic.code.as_str());
                let response = ui.add(egui::Label::new(text).sense(egui::Sense::click())).on_hover_text(hover);
                if response.clicked()
                    && let Some(node) = &diagnostic.node
                {
                    actions.push(Action::Focus(node.tree.clone(), node.node));
                }
            });
        }
    });
}

fn run_tab(ui: &mut Ui, app: &StudioApp, actions: &mut Vec<Action>) {
    ui.horizontal_wrapped(|ui| {
        world_picker(ui, app, actions);
        if let Some(error) = &app.run.error {
            ui.label(RichText::new(error).color(visuals::ERROR_COLOR));
        }
    });
    if app.run.cell().is_some() {
        dispatch_picker(ui, app, actions);
    }
    for row in app.run.cell().map_or(&[][..], crate::run::cell::CellRun::dispatched_trees) {
        dispatched_tree(ui, row);
    }
    super::store_dialogs::served_run_ui(ui, app, actions);
    let count = app.run.history().len();
    ui.horizontal(|ui| {
        if count == 0 {
            ui.weak("Not run yet: press ▶ Run or ⏭ Step. Statuses appear on the canvas: S green, F red, R amber, P blue.");
            return;
        }
        ui.label("Timeline");
        let mut index = app.run.cursor.unwrap_or(count - 1);
        let slider = egui::Slider::new(&mut index, 0..=count - 1).custom_formatter(|value, _| {
            #[allow(clippy::cast_sign_loss)] // the slider's range starts at 0
            let index = value as usize;
            app.run.history().get(index).map_or_else(String::new, |record| format!("tick {}", record.tick))
        });
        if ui.add(slider).changed() {
            actions.push(Action::ShowTick(Some(index)));
        }
        if app.run.cursor.is_some() && ui.button("⏩ Live").clicked() {
            actions.push(Action::ShowTick(None));
        }
    });
    if count > 0 {
        timeline_strip(ui, app, actions);
    }
    if let Some(record) = app.run.shown_record()
        && !record.events.is_empty()
    {
        ui.horizontal_wrapped(|ui| {
            ui.label(RichText::new(format!("In the cell at tick {}:", record.tick)).small().strong());
            for event in &record.events {
                ui.label(RichText::new(event).small());
            }
        });
    }
    let (lines, previous) = app.run.shown_kb();
    ui.label(RichText::new("Knowledge base at the shown tick").small().strong());
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        ui.horizontal_wrapped(|ui| {
            for line in lines.iter() {
                let added = !previous.contains(line);
                let text = RichText::new(line).monospace();
                ui.label(if added { text.color(visuals::status_color(umbra_engine::Status::Success)).strong() } else { text });
            }
            for line in previous.iter().filter(|line| !lines.contains(line)) {
                ui.label(RichText::new(line).monospace().strikethrough().color(visuals::ERROR_COLOR));
            }
        });
    });
}

/// What the run ticks against: a simulated cell (with its seed, metrics and reference tree) or
/// a knowledge base with scripted leaves.
fn world_picker(ui: &mut Ui, app: &StudioApp, actions: &mut Vec<Action>) {
    ui.weak("Runs against:");
    let cell = app.run.cell().map(|cell| (cell.name(), cell.seed(), cell.entry().info().title));
    let scenario = app.run.scenario().clone();
    let shown = match cell {
        Some((name, _, _)) => format!("cell {name}"),
        None => format!("{} + {}", scenario.kb_name, scenario.script_name),
    };
    egui::ComboBox::from_id_salt("run_world").selected_text(shown).width(220.0).show_ui(ui, |ui| {
        ui.label(RichText::new("Simulated cells").small().strong());
        for (name, title) in crate::run::cell::available_cells() {
            let selected = cell.is_some_and(|(current, _, _)| current == name);
            if ui.selectable_label(selected, format!("{name} — {title}")).clicked() && !selected {
                let seed = cell.map_or(1, |(_, seed, _)| seed);
                actions.push(Action::PickCell { name: name.to_owned(), seed });
            }
        }
        ui.separator();
        ui.label(RichText::new("Knowledge base + scripted leaves").small().strong());
        for (index, kb) in crate::examples::KNOWLEDGE_BASES.iter().enumerate() {
            let selected = cell.is_none() && scenario.kb_name == kb.file_name;
            if ui.selectable_label(selected, kb.title).clicked() {
                actions.push(Action::PickKnowledgeBase(index));
            }
        }
    });
    if let Some((name, seed, title)) = cell {
        let mut new_seed = seed;
        ui.add(egui::DragValue::new(&mut new_seed).prefix("seed ").range(0..=u64::from(u32::MAX)))
            .on_hover_text("Seed of every random stream of the cell: the same seed gives the same run");
        if new_seed != seed {
            actions.push(Action::PickCell { name: name.to_owned(), seed: new_seed });
        }
        if ui.button("📂 Reference tree").on_hover_text(format!("Open the reference tree of the {title} cell")).clicked() {
            actions.push(Action::LoadCellTree(name.to_owned()));
        }
        if let Some(outcome) = app.run.outcome() {
            ui.label(RichText::new(format!("stopped: {}", crate::run::cell::describe_outcome(outcome))).strong());
        }
        let metrics = app.run.cell().map(crate::run::cell::CellRun::metrics).unwrap_or_default();
        if !metrics.is_empty() {
            ui.weak(metrics.join(" · "));
        }
        let phase = app.run.cell().map_or("", crate::run::cell::CellRun::phase);
        let is_phast = app.editor.document().main().is_some_and(umbra_engine::phast::is_phast);
        if is_phast && !phase.is_empty() {
            ui.label(RichText::new(format!("PHAST phase: {phase}")).small().strong())
                .on_hover_text("The phase whose sequence ran last (thesis §6.4.4); δ nodes wait for it");
        }
        for order in app.run.cell().map_or(&[][..], crate::run::cell::CellRun::dsn_orders) {
            dsn_order(ui, order);
        }
        for wait in app.run.cell().map_or(&[][..], crate::run::cell::CellRun::waiting_for_humans) {
            ui.horizontal_wrapped(|ui| {
                ui.label(RichText::new(format!("Waits for the human: {}", wait.task)).small().strong());
                ui.label(RichText::new(format!("needs {}", wait.unmet.join(" "))).small().monospace());
            });
        }
    }
}

/// Which of the document's trees run on the robot through the dispatcher (its `umbra:dispatch`
/// metadata), for a document of several trees: a checkbox per tree, numbered by priority.
fn dispatch_picker(ui: &mut Ui, app: &StudioApp, actions: &mut Vec<Action>) {
    let document = app.editor.document();
    if document.trees.len() < 2 {
        return;
    }
    ui.horizontal_wrapped(|ui| {
        ui.label(RichText::new("Dispatch:").small().strong()).on_hover_text(
            "Run the checked trees on one robot through the dispatcher (thesis §6.3): a tree paused at a Human Action Node \
             waits while the robot works on the next ready one, and resumes when the human's effects appear in the KB. \
             Checked first = highest priority. Unchecked all: the main tree runs alone.",
        );
        let chosen: Vec<&str> = match umbra_engine::dispatch::dispatch_list(document) {
            Ok(chosen) => chosen,
            Err(error) => {
                ui.label(RichText::new(error.to_string()).small().color(visuals::ERROR_COLOR));
                // Keep the names that are still trees, so the next click does not lose them.
                let listed = document.metadata.get(umbra_engine::dispatch::DISPATCH_KEY).map_or("", String::as_str);
                let mut known: Vec<&str> = Vec::new();
                for name in umbra_engine::dispatch::dispatch_names(listed) {
                    if document.trees.contains_key(name) && !known.contains(&name) {
                        known.push(name);
                    }
                }
                known
            }
        };
        for name in document.trees.keys() {
            let position = chosen.iter().position(|chosen| chosen == name);
            let mut checked = position.is_some();
            let text = position.map_or_else(|| name.clone(), |position| format!("{name} #{}", position + 1));
            if !umbra_engine::dispatch::is_dispatchable_name(name) {
                ui.add_enabled(false, egui::Checkbox::new(&mut checked, RichText::new(text).small()))
                    .on_disabled_hover_text("A dispatched tree's name cannot hold spaces or commas: rename the tree to dispatch it");
                continue;
            }
            if ui.checkbox(&mut checked, RichText::new(text).small()).changed() {
                let mut next: Vec<String> = chosen.iter().map(|&chosen| chosen.to_owned()).filter(|chosen| chosen != name).collect();
                if checked {
                    next.push(name.clone());
                }
                actions.push(Action::SetDispatched(next));
            }
        }
    });
}

/// A dispatched tree's row: its list, whether the robot works on it, and for a paused tree
/// each awaited human action with the literals of its rule that do not hold yet.
fn dispatched_tree(ui: &mut Ui, row: &umbra_cells::hrc::TreeRow) {
    use umbra_engine::Status;
    use umbra_engine::dispatch::TreeList;
    ui.horizontal_wrapped(|ui| {
        let (state, status) = match row.list {
            TreeList::Ready if row.current => ("ready · the robot works on it".to_owned(), Status::Running),
            TreeList::Ready => ("ready".to_owned(), Status::Running),
            TreeList::Paused => ("paused".to_owned(), Status::Paused),
            TreeList::Finished(status) => (format!("finished: {status:?}"), status),
        };
        let name = RichText::new(&row.name).small().strong();
        ui.label(if row.current { name.underline() } else { name });
        ui.label(RichText::new(state).small().color(visuals::status_color(status)));
        for (task, unmet) in &row.waiting {
            ui.label(RichText::new(format!("waits for the human: {task}")).small());
            ui.label(RichText::new(format!("needs {}", unmet.join(" "))).small().monospace());
        }
    });
}

/// A Dynamic Sequence Node's live order: what ran, what runs, what comes, its cost and method,
/// or why no order was feasible (the Run tab and the inspector).
pub(crate) fn dsn_order(ui: &mut Ui, order: &umbra_cells::DsnOrder) {
    ui.horizontal_wrapped(|ui| {
        ui.label(RichText::new("Dynamic sequence:").small().strong());
        if let Some(failure) = &order.failure {
            if order.waits_for_world {
                ui.label(RichText::new(format!("waiting for the world: {failure}")).small().weak());
            } else {
                ui.label(RichText::new(failure).small().color(visuals::ERROR_COLOR));
            }
            return;
        }
        for (position, name) in order.done.iter().enumerate() {
            ui.label(
                RichText::new(format!("{}. {name}", position + 1)).small().color(visuals::status_color(umbra_engine::Status::Success)),
            );
        }
        for (offset, name) in order.planned.iter().enumerate() {
            let text = RichText::new(format!("{}. {name}", order.done.len() + offset + 1)).small();
            ui.label(if offset == 0 { text.strong() } else { text.weak() });
        }
        if let Some(method) = order.method {
            ui.weak(format!("· cost {:.3} · {method}", order.cost));
        }
    });
}

/// A strip with one coloured cell per recorded tick (the root status); click to replay it.
fn timeline_strip(ui: &mut Ui, app: &StudioApp, actions: &mut Vec<Action>) {
    let history = app.run.history();
    let width = ui.available_width();
    let (rect, response) = ui.allocate_exact_size(egui::vec2(width, 12.0), egui::Sense::click_and_drag());
    let count = history.len();
    let cell = (width / count as f32).max(1.0);
    let painter = ui.painter_at(rect);
    let shown = app.run.cursor.unwrap_or(count - 1);
    for (index, record) in history.iter().enumerate() {
        let x = rect.left() + index as f32 * cell;
        if x > rect.right() {
            break;
        }
        let cell_rect = egui::Rect::from_min_size(egui::pos2(x, rect.top()), egui::vec2((cell - 1.0).max(1.0), rect.height()));
        let mut color = visuals::status_color(record.root);
        if index != shown {
            color = color.gamma_multiply(0.55);
        }
        painter.rect_filled(cell_rect, 1.0, color);
    }
    let marker = egui::Rect::from_min_size(
        egui::pos2(rect.left() + shown as f32 * cell, rect.top() - 1.0),
        egui::vec2(cell.max(2.0), rect.height() + 2.0),
    );
    painter.rect_stroke(marker, 1.0, egui::Stroke::new(1.5, Color32::WHITE), egui::StrokeKind::Outside);
    if (response.clicked() || response.dragged())
        && let Some(pointer) = response.interact_pointer_pos()
    {
        #[allow(clippy::cast_sign_loss)] // clamped at 0
        let index = (((pointer.x - rect.left()).max(0.0) / cell) as usize).min(count - 1);
        actions.push(Action::ShowTick(Some(index)));
    }
}

fn log_tab(ui: &mut Ui, app: &StudioApp) {
    egui::ScrollArea::vertical().auto_shrink([false, false]).stick_to_bottom(true).show(ui, |ui| {
        if app.log.is_empty() {
            ui.weak("Messages about opening, saving, editing and running appear here.");
        }
        for line in &app.log {
            let color = match line.severity {
                Severity::Error => visuals::ERROR_COLOR,
                Severity::Warning => visuals::WARNING_COLOR,
                Severity::Info => ui.visuals().text_color(),
            };
            ui.label(RichText::new(&line.text).color(color));
        }
    });
}
