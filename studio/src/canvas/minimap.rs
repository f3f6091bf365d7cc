//! The minimap in the canvas corner: every node as a dot-sized block, the visible area as a frame;
//! click or drag in it to move the view.

use std::sync::Arc;

use egui::emath::TSTransform;
use egui::{Color32, CornerRadius, Id, Mesh, Pos2, Rect, Sense, Shape, Stroke, StrokeKind, Ui, Vec2, vec2};

use crate::layout::TreeLayout;
use crate::visuals;

/// Size of the minimap.
const SIZE: Vec2 = vec2(190.0, 120.0);

/// The minimap's cached mesh.
#[derive(Default)]
pub struct Minimap {
    mesh: Option<(MeshKey, Arc<Mesh>)>,
}

#[derive(Clone, Copy, PartialEq)]
struct MeshKey {
    nodes: usize,
    bounds: Rect,
    area: Rect,
    dark: bool,
}

impl Minimap {
    /// Shows the minimap in the bottom-right corner of `canvas`; moves the view on click/drag.
    pub fn show(&mut self, ui: &mut Ui, canvas: Rect, layout: &TreeLayout, to_screen: &mut TSTransform, dark: bool) {
        let bounds = layout.bounds;
        if layout.nodes.len() < 2 || !bounds.is_positive() || canvas.width() < 2.5 * SIZE.x || canvas.height() < 2.5 * SIZE.y {
            return;
        }
        if canvas.contains_rect(*to_screen * bounds) {
            return; // everything is in view
        }
        let frame = Rect::from_min_size(canvas.right_bottom() - SIZE - vec2(12.0, 12.0), SIZE);
        let scale = ((frame.width() - 12.0) / bounds.width()).min((frame.height() - 12.0) / bounds.height());
        let offset = frame.center().to_vec2() - bounds.center().to_vec2() * scale;
        let map = TSTransform::new(offset, scale);
        let response = ui.interact(frame, Id::unique("umbra_minimap"), Sense::click_and_drag());
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Image, true, "Minimap"));
        let painter = ui.painter_at(frame);
        let fill =
            if dark { Color32::from_rgba_unmultiplied(20, 22, 26, 230) } else { Color32::from_rgba_unmultiplied(255, 255, 255, 235) };
        painter.rect(
            frame,
            CornerRadius::same(6),
            fill,
            Stroke::new(1.0, ui.visuals().widgets.noninteractive.bg_stroke.color),
            StrokeKind::Inside,
        );
        let key = MeshKey { nodes: layout.nodes.len(), bounds, area: frame, dark };
        let mesh = match &self.mesh {
            Some((cached, mesh)) if *cached == key => Arc::clone(mesh),
            _ => {
                let mut mesh = Mesh::default();
                let color = if dark { Color32::from_gray(150) } else { Color32::from_gray(120) };
                for node in &layout.nodes {
                    let rect = map * node.rect;
                    let rect = Rect::from_center_size(rect.center(), rect.size().max(Vec2::splat(1.5)));
                    mesh.add_colored_rect(rect, color);
                }
                let mesh = Arc::new(mesh);
                self.mesh = Some((key, Arc::clone(&mesh)));
                mesh
            }
        };
        painter.add(Shape::mesh(mesh));
        let view = map * (to_screen.inverse() * canvas);
        painter.rect_stroke(view.intersect(frame), CornerRadius::same(2), Stroke::new(1.5, visuals::INFO_COLOR), StrokeKind::Inside);
        if (response.clicked() || response.dragged())
            && let Some(pointer) = response.interact_pointer_pos()
        {
            let world: Pos2 = map.inverse() * pointer;
            let zoom = to_screen.scaling;
            *to_screen = TSTransform::new(canvas.center().to_vec2() - world.to_vec2() * zoom, zoom);
        }
    }
}
