//! The inspector's port editors: a node's ports as key = value rows, and the ports its type's
//! `<TreeNodesModel>` declaration names.

use std::collections::BTreeMap;

use egui::Ui;
use umbra_engine::tree::{NodeModelDeclaration, PortDeclaration};

/// The declaration of `port` in a `<TreeNodesModel>` entry.
pub(super) fn declared_port<'a>(declaration: &'a NodeModelDeclaration, port: &str) -> Option<&'a PortDeclaration> {
    declaration.ports.iter().find(|declared| declared.attributes.get("name").is_some_and(|name| name == port))
}

/// The ports a node's type declares (`<TreeNodesModel>`), one row each: direction, name and a
/// value field (empty: not set; the hint is the default, or that it is required); the type,
/// default and documentation on hover. Returns `true` if a value changed. The analysis checks
/// them (`declared-ports`).
pub(super) fn declared_ports_editor(ui: &mut Ui, ports: &mut BTreeMap<String, String>, declaration: &NodeModelDeclaration) -> bool {
    let mut changed = false;
    egui::CollapsingHeader::new(format!("Declared ports ({})", declaration.ports.len())).default_open(true).show(ui, |ui| {
        egui::Grid::new("declared_ports").num_columns(2).spacing([8.0, 4.0]).show(ui, |ui| {
            for port in &declaration.ports {
                let Some(name) = port.attributes.get("name") else { continue };
                let arrow = match port.direction.as_str() {
                    "input_port" => "→",
                    "output_port" => "←",
                    _ => "↔",
                };
                let mut about = vec![port.direction.replace('_', " ")];
                if let Some(ty) = port.attributes.get("type") {
                    about.push(format!("type {ty}"));
                }
                if let Some(default) = port.attributes.get("default") {
                    about.push(format!("default {default:?}"));
                }
                if !port.description.trim().is_empty() {
                    about.push(port.description.trim().to_owned());
                }
                ui.label(format!("{arrow} {name}")).on_hover_text(about.join("\n"));
                let mut value = ports.get(name).cloned().unwrap_or_default();
                let hint = match (port.direction.as_str(), port.attributes.get("default")) {
                    (_, Some(default)) => default.clone(),
                    ("input_port", None) => "required".to_owned(),
                    _ => format!("{{{name}}}"),
                };
                if ui.add(egui::TextEdit::singleline(&mut value).hint_text(hint).desired_width(f32::INFINITY)).changed() {
                    if value.is_empty() {
                        ports.remove(name);
                    } else {
                        ports.insert(name.clone(), value);
                    }
                    changed = true;
                }
                ui.end_row();
            }
        });
    });
    changed
}

/// Editable key = value rows under `title`; returns `true` if something changed.
pub(super) fn ports_editor(ui: &mut Ui, ports: &mut BTreeMap<String, String>, title: &str) -> bool {
    let mut changed = false;
    egui::CollapsingHeader::new(format!("{title} ({})", ports.len())).id_salt(title).default_open(!ports.is_empty()).show(ui, |ui| {
        let mut remove = None;
        let mut rename = None;
        for (key, value) in ports.iter_mut() {
            ui.horizontal(|ui| {
                let mut name = key.clone();
                if ui.add(egui::TextEdit::singleline(&mut name).desired_width(90.0)).changed() && !name.is_empty() {
                    rename = Some((key.clone(), name));
                }
                ui.label("=");
                // The button first, from the right, so the value takes exactly what is left: a
                // row wider than the panel would widen the panel frame after frame.
                ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                    if ui.small_button("✖").on_hover_text("Remove this port").clicked() {
                        remove = Some(key.clone());
                    }
                    changed |= ui.add(egui::TextEdit::singleline(value).desired_width(ui.available_width())).changed();
                });
            });
        }
        if let Some((old, new)) = rename
            && !ports.contains_key(&new)
            && let Some(value) = ports.remove(&old)
        {
            ports.insert(new, value);
            changed = true;
        }
        if let Some(key) = remove {
            ports.remove(&key);
            changed = true;
        }
        if ui.small_button("➕ Add port").clicked() {
            let name = (1..=ports.len() + 1).map(|n| format!("port{n}")).find(|name| !ports.contains_key(name)).unwrap_or_default();
            ports.insert(name, String::new());
            changed = true;
        }
    });
    changed
}
