//! The Run tab while a BehaviorTree.CPP run is shown ([`crate::monitor`]): the timeline of its
//! transitions (scrub with the slider or the strip), the transition at the cursor, and the
//! nodes running at that moment (click one to show it on the canvas).

use egui::{Color32, RichText, Ui};

use crate::actions::Action;
use crate::monitor::{MonitorSession, describe};
use crate::visuals;

/// The tab's contents.
pub fn monitor_tab(ui: &mut Ui, monitor: &MonitorSession, actions: &mut Vec<Action>) {
    ui.horizontal_wrapped(|ui| {
        match &monitor.live {
            Some(live) => live_header(ui, &monitor.source, live, actions),
            None => {
                ui.label(RichText::new(format!("BehaviorTree.CPP run log {}", monitor.source)).strong());
            }
        }
        ui.weak(format!("· {} transitions", monitor.len()));
        if monitor.dropped_transitions > 0 {
            ui.weak(format!("· the oldest {} dropped to save memory", monitor.dropped_transitions));
        }
        if monitor.unknown_transitions > 0 {
            ui.label(
                RichText::new(format!("· {} transitions of nodes the tree does not have", monitor.unknown_transitions))
                    .color(visuals::WARNING_COLOR),
            );
        }
        if ui.button("✖ Close the run").on_hover_text("Stop showing the run's statuses; the tree stays open").clicked() {
            actions.push(Action::CloseMonitor);
        }
    });
    if monitor.is_empty() {
        ui.weak("The log holds no transitions: the tree was not ticked while it was logged.");
        return;
    }
    let count = monitor.len();
    let shown = monitor.shown_count();
    ui.horizontal(|ui| {
        ui.label("Timeline");
        let mut at = shown;
        let slider = egui::Slider::new(&mut at, 0..=count).custom_formatter(|value, _| {
            #[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)] // the slider's range starts at 0
            let at = value as usize;
            #[allow(clippy::cast_precision_loss)] // a display of milliseconds
            let millis = monitor.offset_usec_at(at) as f64 / 1000.0;
            format!("{millis:.3} ms ({at}/{count})")
        });
        if ui.add(slider).changed() {
            actions.push(Action::ShowTransition(Some(at)));
        }
        if monitor.cursor.is_some() && ui.button("⏩ End").on_hover_text("Show the end of the run").clicked() {
            actions.push(Action::ShowTransition(None));
        }
    });
    strip(ui, monitor, actions);
    if let Some((offset, uid, node, status)) = shown.checked_sub(1).and_then(|index| monitor.transition(index)) {
        ui.label(RichText::new(describe(offset, uid, node, status)).monospace());
    } else {
        ui.weak("Before the first transition: every node is IDLE.");
    }
    if let Some(live) = monitor.live.as_ref().filter(|live| !live.blackboards.is_empty()) {
        blackboards(ui, &live.blackboards);
    }
    let running = monitor.running_nodes();
    ui.horizontal_wrapped(|ui| {
        ui.label(RichText::new(format!("Running at this moment ({}):", running.len())).small().strong());
        for (uid, node) in running {
            let title = node
                .name
                .as_deref()
                .filter(|name| *name != node.kind)
                .map_or_else(|| node.kind.clone(), |name| format!("{} \"{name}\"", node.kind));
            let instance = if node.tree_path.is_empty() { String::new() } else { format!(" in {}", node.tree_path) };
            if ui.small_button(format!("#{uid} {title}{instance}")).on_hover_text("Show this node on the canvas").clicked() {
                actions.push(Action::Focus(node.tree.clone(), node.node));
            }
        }
    });
}

/// The live process: where, how it goes, and a button to detach.
fn live_header(ui: &mut Ui, address: &str, live: &crate::monitor::Live, actions: &mut Vec<Action>) {
    use umbra_engine::format::monitored::MonitorPhase;
    ui.label(RichText::new(format!("Live: BehaviorTree.CPP process at {address}")).strong());
    let (text, color) = match live.phase {
        MonitorPhase::Attaching => ("attaching…".to_owned(), visuals::WARNING_COLOR),
        MonitorPhase::Attached => ("● receiving".to_owned(), visuals::status_color(umbra_engine::Status::Success)),
        MonitorPhase::Lost => (format!("lost: {}", live.error.as_deref().unwrap_or("the process went away")), visuals::ERROR_COLOR),
        MonitorPhase::Stopped => ("detached".to_owned(), ui.visuals().weak_text_color()),
    };
    ui.label(RichText::new(text).color(color));
    if live.full_buffers > 0 {
        ui.label(RichText::new(format!("· {} polls found BT.CPP's buffer of 1,000 transitions full: some transitions may be missing", live.full_buffers)).color(visuals::WARNING_COLOR))
            .on_hover_text("The process changes more than 1,000 statuses between two polls (BT.CPP keeps no more); the nodes' current statuses are still polled ten times a second");
    }
    if live.skipped > 0 {
        ui.label(
            RichText::new(format!("· {} transitions were dropped by the server before they were fetched", live.skipped))
                .color(visuals::WARNING_COLOR),
        );
    }
    if matches!(live.phase, MonitorPhase::Attaching | MonitorPhase::Attached)
        && ui.button("⏏ Detach").on_hover_text("Stop watching; what arrived stays").clicked()
    {
        actions.push(Action::Detach);
    }
}

/// The blackboards the process reported last, one line per tree instance (read-only: the
/// Groot2 protocol of BT.CPP 4.8 has no request that writes an entry).
fn blackboards(ui: &mut Ui, blackboards: &serde_json::Map<String, serde_json::Value>) {
    for (instance, entries) in blackboards {
        ui.horizontal_wrapped(|ui| {
            ui.label(RichText::new(format!("Blackboard of {instance}:")).small().strong());
            match entries.as_object() {
                Some(entries) if !entries.is_empty() => {
                    for (key, value) in entries {
                        let value = value.as_str().map_or_else(|| value.to_string(), str::to_owned);
                        ui.label(RichText::new(format!("{key} = {value}")).monospace());
                    }
                }
                _ => {
                    ui.weak("no entries");
                }
            }
        });
    }
}

/// One column per slice of the run, coloured by the root's status at its end; the cursor
/// is marked. Click or drag to move it.
fn strip(ui: &mut Ui, monitor: &MonitorSession, actions: &mut Vec<Action>) {
    let count = monitor.len();
    let width = ui.available_width().max(1.0);
    let (rect, response) = ui.allocate_exact_size(egui::vec2(width, 12.0), egui::Sense::click_and_drag());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 1.0, ui.visuals().faint_bg_color);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // a pixel count
    let columns = (width as usize).clamp(1, count);
    let per_column = count.div_ceil(columns);
    #[allow(clippy::cast_precision_loss)] // pixel positions
    let column_width = width / count.div_ceil(per_column) as f32;
    // The root's status carries over columns without a transition of the root.
    let mut root = None;
    for (column, start) in (0..count).step_by(per_column).enumerate() {
        let slice = start..(start + per_column).min(count);
        if let Some(status) = slice.rev().find_map(|index| monitor.root_status_at(index)) {
            root = status;
        }
        let Some(status) = root else { continue };
        #[allow(clippy::cast_precision_loss)]
        let x = rect.left() + column as f32 * column_width;
        let cell = egui::Rect::from_min_size(egui::pos2(x, rect.top()), egui::vec2(column_width.max(1.0), rect.height()));
        painter.rect_filled(cell, 0.0, visuals::status_color(status).gamma_multiply(0.8));
    }
    #[allow(clippy::cast_precision_loss)]
    let marker_x = rect.left() + monitor.shown_count() as f32 / count as f32 * width;
    painter.line_segment(
        [egui::pos2(marker_x, rect.top() - 1.0), egui::pos2(marker_x, rect.bottom() + 1.0)],
        egui::Stroke::new(2.0, Color32::WHITE),
    );
    if (response.clicked() || response.dragged())
        && let Some(pointer) = response.interact_pointer_pos()
    {
        let fraction = ((pointer.x - rect.left()) / width).clamp(0.0, 1.0);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss, clippy::cast_precision_loss)] // clamped to 0..=count
        let at = (fraction * count as f32).round() as usize;
        actions.push(Action::ShowTransition(Some(at)));
    }
}
