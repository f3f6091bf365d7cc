//! The SCT view of a PHAST tree (thesis Alg 11): its phases, each with the functions it applies
//! and the labelled edges into it, shown with the document — so an author sees the transition
//! system the tree stands for, or why it is not one.

use egui::{RichText, Ui};
use umbra_engine::TreeDocument;
use umbra_engine::phast::PHAST_METADATA_KEY;
use umbra_engine::phast::translate::tree_to_sct;

use crate::visuals;

/// For every tree marked PHAST, its SCT: per phase (highest priority first) the functions it
/// applies and the edges that enter it; or the reason Alg 11 refuses the tree.
pub fn show(ui: &mut Ui, document: &TreeDocument) {
    for (name, tree) in &document.trees {
        if tree.metadata.get(PHAST_METADATA_KEY).is_none_or(|value| value != "true") {
            continue;
        }
        ui.add_space(8.0);
        ui.label(RichText::new(format!("{name} as a shared control template (Alg 11)")).strong());
        match tree_to_sct(document, name) {
            Ok(sct) => {
                for phase in sct.phases.iter().rev() {
                    let functions = if phase.functions.is_empty() {
                        "no function: the frame stays".to_owned()
                    } else {
                        phase.functions.iter().map(ToString::to_string).collect::<Vec<_>>().join(" → ")
                    };
                    ui.label(RichText::new(format!("{}: {functions}", phase.name)).small().strong());
                    for edge in sct.edges.iter().filter(|edge| edge.to == phase.name) {
                        ui.label(RichText::new(format!("    ← {} when {}", edge.from, edge.label)).small().monospace());
                    }
                }
                ui.weak("When no edge from the current phase holds, the activity falls back to p0.");
            }
            Err(error) => {
                ui.label(RichText::new(error.message).small().color(visuals::ERROR_COLOR));
            }
        }
    }
}
