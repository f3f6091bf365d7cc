//! The Run tab while a BehaviorTree.CPP run is shown ([`crate::monitor`]): the timeline of its
//! transitions (scrub with the slider or the strip), the transition at the cursor, and the
//! nodes running at that moment (click one to show it on the canvas).

use egui::{Color32, RichText, Ui};

use crate::actions::Action;
use crate::monitor::{MonitorSession, describe};
use crate::visuals;

/// The tab's contents.
pub fn monitor_tab(ui: &mut Ui, monitor: &MonitorSession, selected: Option<(&str, umbra_engine::NodeId)>, actions: &mut Vec<Action>) {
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
        if monitor.live.is_none() {
            ui.weak("The log holds no transitions: the tree was not ticked while it was logged.");
            return;
        }
        ui.weak("No status has changed since attaching: the process has not ticked its tree.");
    } else {
        timeline(ui, monitor, actions);
    }
    if let Some(live) = monitor.live.as_ref() {
        hooks(ui, monitor, live, selected, actions);
        if !live.blackboards.is_empty() {
            blackboards(ui, &live.blackboards);
        }
    }
    let running = monitor.running_nodes();
    ui.horizontal_wrapped(|ui| {
        ui.label(RichText::new(format!("Running at this moment ({}):", running.len())).small().strong());
        for (uid, node) in running {
            node_button(ui, uid, node, actions);
        }
    });
    find_nodes(ui, monitor, actions);
}

/// The slider and strip over the run's transitions, and the transition at the cursor.
fn timeline(ui: &mut Ui, monitor: &MonitorSession, actions: &mut Vec<Action>) {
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
}

/// A button naming a monitored node (uid, type, name, instance) that shows it on the canvas.
fn node_button(ui: &mut Ui, uid: u16, node: &umbra_engine::format::monitored::MonitoredNode, actions: &mut Vec<Action>) {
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

/// The most matches listed by the node search.
const MAX_FOUND: usize = 24;

/// Finding a node of the monitored tree by type, name or instance, in every tree instance.
fn find_nodes(ui: &mut Ui, monitor: &MonitorSession, actions: &mut Vec<Action>) {
    let id = egui::Id::unique("monitor_find");
    let mut query: String = ui.data_mut(|data| data.get_temp(id)).unwrap_or_default();
    ui.horizontal_wrapped(|ui| {
        ui.label(RichText::new("Find a node:").small().strong());
        ui.add(egui::TextEdit::singleline(&mut query).hint_text("type, name or instance").desired_width(180.0).id_salt(id));
        let found = monitor.find(&query);
        if !query.trim().is_empty() {
            ui.weak(format!("{} found", found.len()));
        }
        for (uid, node) in found.iter().take(MAX_FOUND) {
            node_button(ui, *uid, node, actions);
        }
        if found.len() > MAX_FOUND {
            ui.weak(format!("… and {} more", found.len() - MAX_FOUND));
        }
    });
    ui.data_mut(|data| data.insert_temp(id, query));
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

/// Breakpoints and status injection (BT.CPP acts on them before it ticks the node): the
/// node waiting at its breakpoint with the buttons that release it, and for the selected node
/// the hooks it may get.
fn hooks(
    ui: &mut Ui,
    monitor: &MonitorSession,
    live: &crate::monitor::Live,
    selected: Option<(&str, umbra_engine::NodeId)>,
    actions: &mut Vec<Action>,
) {
    use umbra_engine::Status;
    use umbra_engine::format::monitored::{MonitorHook, MonitorPhase, UnlockRequest};
    if live.phase != MonitorPhase::Attached {
        return;
    }
    if let Some(uid) = live.waiting_at {
        ui.horizontal_wrapped(|ui| {
            ui.label(RichText::new(format!("⏸ The process waits at the breakpoint of #{uid}:")).color(visuals::WARNING_COLOR).strong());
            for (text, status, remove) in [("▶ Continue", Status::Skipped, false), ("▶ Continue and remove it", Status::Skipped, true)]
            {
                if ui.small_button(text).clicked() {
                    actions.push(Action::Unlock(UnlockRequest { uid, status, remove }));
                }
            }
            for status in [Status::Success, Status::Failure] {
                if ui.small_button(format!("Return {status} instead")).clicked() {
                    actions.push(Action::Unlock(UnlockRequest { uid, status, remove: false }));
                }
            }
        });
    }
    let Some(uid) = selected.and_then(|(tree, node)| monitor.uid_of(tree, node)) else {
        if !live.hooks.is_empty() {
            ui.weak(format!("{} hooks set; select a node to change its own.", live.hooks.len()));
        }
        return;
    };
    ui.horizontal_wrapped(|ui| {
        ui.label(RichText::new(format!("Selected node #{uid}:")).small().strong());
        if let Some(hook) = live.hooks.iter().find(|hook| hook.uid == uid) {
            let what = if hook.breakpoint { "a breakpoint".to_owned() } else { format!("returns {} instead of running", hook.status) };
            ui.label(RichText::new(what).color(visuals::WARNING_COLOR));
            if ui.small_button("✖ Remove").clicked() {
                actions.push(Action::RemoveHook(uid));
            }
        } else {
            if ui.small_button("⏸ Break before it").on_hover_text("The process's tick waits before this node until you continue").clicked()
            {
                actions.push(Action::SetHook(MonitorHook { uid, breakpoint: true, status: Status::Skipped, once: false }));
            }
            for status in [Status::Success, Status::Failure] {
                if ui
                    .small_button(format!("Return {status} instead"))
                    .on_hover_text("The node returns this without running, every tick, until removed")
                    .clicked()
                {
                    actions.push(Action::SetHook(MonitorHook { uid, breakpoint: false, status, once: false }));
                }
            }
        }
    });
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
