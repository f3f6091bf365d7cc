//! The SCT view of a PHAST tree (thesis Alg 11): its phases, each with the functions it applies
//! and the labelled edges into it, shown with the document — so an author sees the transition
//! system the tree stands for, or why it is not one.

use egui::{Align2, Color32, FontId, Pos2, RichText, Sense, Shape, Stroke, Ui, Vec2, pos2, vec2};
use umbra_engine::TreeDocument;
use umbra_engine::phast::sct::Sct;
use umbra_engine::phast::translate::tree_to_sct;

use crate::visuals;

/// For every tree marked PHAST, its SCT: per phase (highest priority first) the functions it
/// applies and the edges that enter it; or the reason Alg 11 refuses the tree.
pub fn show(ui: &mut Ui, document: &TreeDocument) {
    for (name, tree) in &document.trees {
        if !umbra_engine::phast::is_phast(tree) {
            continue;
        }
        ui.add_space(8.0);
        ui.label(RichText::new(format!("{name} as a shared control template (Alg 11)")).strong());
        match tree_to_sct(document, name) {
            Ok(sct) => {
                graph(ui, &sct);
                for phase in sct.phases.iter().rev() {
                    let functions = if phase.functions.is_empty() {
                        "no function: the frame stays".to_owned()
                    } else {
                        phase.functions.iter().map(ToString::to_string).collect::<Vec<_>>().join(" → ")
                    };
                    ui.label(RichText::new(format!("{}: {functions}", phase.name)).small().strong());
                    for (number, edge) in sct.edges.iter().enumerate().filter(|(_, edge)| edge.to == phase.name) {
                        ui.label(RichText::new(format!("  {}: ← {} when {}", number + 1, edge.from, edge.label)).small().monospace());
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

/// The SCT as a small graph: the phases left to right in priority order (p0 first), each edge
/// an arc — forward edges above the row, backward ones and a phase's edge into itself below —
/// numbered as in the list of conditions.
fn graph(ui: &mut Ui, sct: &Sct) {
    let count = sct.phases.len().max(1);
    let width = ui.available_width().max(120.0);
    let (rect, _) = ui.allocate_exact_size(vec2(width, 130.0), Sense::hover());
    let painter = ui.painter_at(rect);
    let text_color = ui.visuals().text_color();
    let edge_color = ui.visuals().weak_text_color();
    let step = width / count as f32;
    let row_y = rect.top() + 62.0;
    let centre = |index: usize| pos2(rect.left() + step * (index as f32 + 0.5), row_y);
    let half = vec2((step * 0.5 - 3.0).clamp(10.0, 40.0), 11.0);
    let small = FontId::proportional(10.0);
    for (number, edge) in sct.edges.iter().enumerate() {
        let (Some(from), Some(to)) =
            (sct.phases.iter().position(|phase| phase.name == edge.from), sct.phases.iter().position(|phase| phase.name == edge.to))
        else {
            continue;
        };
        let (start, end) = (centre(from), centre(to));
        let (curve, label_at) = if from == to {
            // A loop below the phase.
            let bottom = start + vec2(0.0, half.y);
            let points = [bottom + vec2(-6.0, 0.0), bottom + vec2(-14.0, 26.0), bottom + vec2(14.0, 26.0), bottom + vec2(6.0, 0.0)];
            (points, bottom + vec2(0.0, 28.0))
        } else {
            // Forward edges arc above the row, backward ones below.
            let up = if to > from { -1.0 } else { 1.0 };
            let bend = up * (16.0 + 8.0 * (to as f32 - from as f32).abs()).min(48.0);
            let (a, b) = (start + vec2(0.0, up * half.y), end + vec2(0.0, up * half.y));
            let points = [a, a + vec2(0.0, bend), b + vec2(0.0, bend), b];
            (points, Pos2::new(f32::midpoint(a.x, b.x), a.y + bend * 0.75 + up * 5.0))
        };
        let stroke = Stroke::new(1.2, edge_color);
        painter.add(Shape::CubicBezier(egui::epaint::CubicBezierShape::from_points_stroke(curve, false, Color32::TRANSPARENT, stroke)));
        let tip = curve[3];
        let direction = (curve[3] - curve[2]).normalized();
        let side = Vec2::new(-direction.y, direction.x) * 3.5;
        painter.add(Shape::convex_polygon(vec![tip, tip - direction * 7.0 + side, tip - direction * 7.0 - side], edge_color, Stroke::NONE));
        // Numbered; the list below gives each number's condition.
        painter.text(label_at, Align2::CENTER_CENTER, format!("{}", number + 1), small.clone(), text_color);
    }
    for (index, phase) in sct.phases.iter().enumerate() {
        let initial = phase.name == umbra_engine::INITIAL_PHASE;
        let fill = if initial { ui.visuals().faint_bg_color } else { ui.visuals().selection.bg_fill };
        let text = if initial { text_color } else { ui.visuals().selection.stroke.color };
        let node = egui::Rect::from_center_size(centre(index), half * 2.0);
        painter.rect(node, 6.0, fill, Stroke::new(1.0, text_color), egui::StrokeKind::Inside);
        painter.text(centre(index), Align2::CENTER_CENTER, &phase.name, FontId::proportional(11.0), text);
    }
}
