//! The tree canvas: the laid-out tree with pan and zoom, selection (click, Ctrl-click, box),
//! drag to reorder or re-parent, drops from the palette, collapse badges, run statuses and
//! diagnostic marks, a minimap and zoom controls.
//!
//! Drawing is culled to the visible area. Far zoomed out, or when thousands of nodes are on
//! screen, nodes are drawn as coloured blocks without text and hit-tested through the layout
//! instead of one widget per node, so a 10,000-node tree stays interactive.

mod minimap;
pub mod paint;

use std::collections::HashMap;

use egui::emath::TSTransform;
use egui::{Align2, Color32, FontId, Id, PointerButton, Pos2, Rect, Sense, Stroke, StrokeKind, Ui, Vec2, vec2};
use umbra_engine::{NodeId, Tree};

use crate::actions::{Action, PaletteDrag};
use crate::diagnostics::Severity;
use crate::editor::Editor;
use crate::editor::ops::{Placement, has_room};
use crate::layout::{LayoutCache, LayoutParams, TreeLayout};
use crate::run::ShownStatus;
use paint::{NodeLook, NodeText};

/// Smallest zoom factor.
pub const MIN_ZOOM: f32 = 0.03;
/// Largest zoom factor.
pub const MAX_ZOOM: f32 = 3.0;
/// Below this zoom nodes are drawn as blocks without text.
pub const DETAIL_ZOOM: f32 = 0.38;
/// The smallest zoom at which a node's label is drawn at least 10 px high: a tree opens at
/// this zoom or more.
pub const LEGIBLE_ZOOM: f32 = 10.0 / paint::BODY_SIZE;
/// With more nodes than this on screen, nodes are drawn as blocks.
pub const DETAIL_MAX_VISIBLE: usize = 2_500;

/// What the canvas shows besides the tree.
pub struct Overlay<'a> {
    /// Run statuses at the shown tick.
    pub statuses: &'a HashMap<NodeId, ShownStatus>,
    /// The worst diagnostic of each node.
    pub marks: &'a HashMap<NodeId, Severity>,
    /// Each child's place in its Dynamic Sequence Node's current order (a running cell).
    pub dsn_positions: &'a HashMap<NodeId, usize>,
    /// Dark theme.
    pub dark: bool,
}

/// Canvas state kept between frames.
pub struct Canvas {
    /// World (layout) → screen transform.
    to_screen: TSTransform,
    has_view: bool,
    fit_request: Option<Fit>,
    /// A tree just opened did not fit legibly with this many levels below its root shown.
    too_deep_to_fit: Option<u32>,
    center_request: Option<NodeId>,
    reveal_request: Option<NodeId>,
    cache: LayoutCache,
    /// The texts and measured size of each node's card by its id's index, with the node's
    /// stamp they were made for: after an edit only changed nodes are measured again.
    texts: Vec<Option<CardText>>,
    layout: TreeLayout,
    layout_key: Option<(u64, String)>,
    box_start: Option<Pos2>,
    dragged_node: Option<NodeId>,
    minimap: minimap::Minimap,
    last_rect: Rect,
    /// Nodes painted in the last frame (for the status bar and tests).
    pub painted_last_frame: usize,
    /// `true` if the last frame drew text (not blocks).
    pub detailed_last_frame: bool,
}

impl Default for Canvas {
    fn default() -> Self {
        Self {
            to_screen: TSTransform::IDENTITY,
            has_view: false,
            fit_request: None,
            too_deep_to_fit: None,
            center_request: None,
            reveal_request: None,
            cache: LayoutCache::default(),
            texts: Vec::new(),
            layout: TreeLayout::default(),
            layout_key: None,
            box_start: None,
            dragged_node: None,
            minimap: minimap::Minimap::default(),
            last_rect: Rect::NOTHING,
            painted_last_frame: 0,
            detailed_last_frame: false,
        }
    }
}

/// How the next frame fits the tree into the canvas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fit {
    /// All of it (the user asked).
    Whole,
    /// A tree just opened: all of it if its labels stay legible, else legibly from the root.
    Legible,
}

/// A node card's texts and size, and the stamp of the node they were made for
/// ([`Tree::stamp`]: stamps are unique across trees; a node's stamp also changes when its
/// subtree does, which re-measures the edited node's ancestors too).
struct CardText {
    stamp: u64,
    text: NodeText,
    size: Vec2,
}

impl Canvas {
    /// Fits the tree into the canvas on the next frame.
    pub fn request_fit(&mut self) {
        self.fit_request = Some(Fit::Whole);
    }

    /// Shows a tree just opened on the next frame: fitted into the canvas when its labels stay
    /// legible that way, else at [`LEGIBLE_ZOOM`] with the root at the top centre (the
    /// minimap and *Fit tree to view* show the rest).
    pub fn request_open_fit(&mut self) {
        self.fit_request = Some(Fit::Legible);
    }

    /// Ends collapsing a tree just opened to fit ([`Canvas::request_open_fit`]): a pending
    /// fit shows the whole tree instead.
    pub fn keep_expanded(&mut self) {
        if self.fit_request == Some(Fit::Legible) || !self.has_view {
            self.fit_request = Some(Fit::Whole);
        }
        self.too_deep_to_fit = None;
    }

    /// When a tree just opened did not fit legibly: how many levels below its root were shown
    /// (the app collapses one level and asks again, until it fits or only the root's children
    /// are left). Taken once.
    pub fn take_too_deep_to_fit(&mut self) -> Option<u32> {
        self.too_deep_to_fit.take()
    }

    /// The height of a node label's text on screen, in points, at the current zoom.
    pub fn label_text_height(&self) -> f32 {
        paint::BODY_SIZE * self.to_screen.scaling
    }

    /// Centres `node` on the next frame.
    pub fn request_center(&mut self, node: NodeId) {
        self.center_request = Some(node);
    }

    /// Scrolls `node` into view on the next frame if it is not fully visible.
    pub fn request_reveal(&mut self, node: NodeId) {
        self.reveal_request = Some(node);
    }

    /// Multiplies the zoom around the canvas centre.
    pub fn zoom_by(&mut self, factor: f32, canvas_center: Option<Pos2>) {
        let center = canvas_center.unwrap_or(self.last_rect.center());
        let zoom = (self.to_screen.scaling * factor).clamp(MIN_ZOOM, MAX_ZOOM);
        let world = self.to_screen.inverse() * center;
        self.to_screen = TSTransform::new(center.to_vec2() - world.to_vec2() * zoom, zoom);
    }

    /// The current zoom factor.
    pub fn zoom(&self) -> f32 {
        self.to_screen.scaling
    }

    /// The layout drawn last.
    pub fn layout(&self) -> &TreeLayout {
        &self.layout
    }

    /// Recomputes the layout if the tree or the collapse state changed.
    pub fn update_layout(&mut self, painter: &egui::Painter, editor: &Editor) {
        let key = (editor.revision(), editor.current_tree_name().to_owned());
        if self.layout_key.as_ref() == Some(&key) {
            return;
        }
        let tree = editor.current_tree();
        let mut texts = std::mem::take(&mut self.texts);
        texts.resize_with(texts.len().max(tree.id_bound() as usize), || None);
        // Only the stamps are read for unchanged nodes (a large tree does not fit in the CPU's
        // caches; its nodes are not touched again after an edit).
        for index in 0..tree.id_bound() {
            let id = NodeId(index);
            let Some(stamp) = tree.stamp(id) else { continue };
            let entry = &mut texts[id.index()];
            if entry.as_ref().is_none_or(|entry| entry.stamp != stamp)
                && let Some(node) = tree.get(id)
            {
                let text = paint::node_text(node);
                let size = paint::measure(painter, node, &text);
                *entry = Some(CardText { stamp, text, size });
            }
        }
        let collapsed = editor.collapsed_in_current();
        let size_of = |id: NodeId| {
            texts.get(id.index()).and_then(Option::as_ref).map_or(vec2(paint::MIN_NODE_WIDTH, paint::NODE_HEIGHT), |entry| entry.size)
        };
        // Card sizes follow the nodes' stamps; only collapsing changes the view of an unchanged node.
        self.layout = self.cache.layout(tree, editor.collapse_revision(), &size_of, &|id| collapsed.contains(&id), LayoutParams::default());
        self.texts = texts;
        if self.layout_key.as_ref().is_none_or(|(_, tree)| *tree != key.1) && self.fit_request.is_none() {
            self.request_open_fit();
        }
        self.layout_key = Some(key);
    }

    fn fit(&mut self, canvas: Rect, fit: Fit) {
        let bounds = self.layout.bounds;
        if !bounds.is_positive() {
            self.to_screen = TSTransform::new(canvas.center().to_vec2(), 1.0);
            return;
        }
        let margin = 24.0;
        let available = (canvas.size() - Vec2::splat(2.0 * margin)).max(Vec2::splat(50.0));
        let zoom = (available.x / bounds.width()).min(available.y / bounds.height()).clamp(MIN_ZOOM, 1.2);
        let root = self.layout.nodes.first().map(|node| node.rect);
        if let Some(root) = root.filter(|_| fit == Fit::Legible && zoom < LEGIBLE_ZOOM) {
            let depth = self.layout.nodes.iter().map(|node| node.depth).max().unwrap_or(0);
            self.too_deep_to_fit = (depth > 1).then_some(depth);
            let offset = vec2(canvas.center().x - root.center().x * LEGIBLE_ZOOM, canvas.top() + margin - root.top() * LEGIBLE_ZOOM);
            self.to_screen = TSTransform::new(offset, LEGIBLE_ZOOM);
            return;
        }
        let offset = canvas.center().to_vec2() - bounds.center().to_vec2() * zoom;
        self.to_screen = TSTransform::new(offset, zoom);
    }

    fn center_on(&mut self, canvas: Rect, id: NodeId) {
        if let Some(node) = self.layout.get(id) {
            let zoom = self.to_screen.scaling.max(0.8);
            self.to_screen = TSTransform::new(canvas.center().to_vec2() - node.rect.center().to_vec2() * zoom, zoom);
        }
    }

    /// Shows the canvas; returns what the user asked for.
    pub fn show(&mut self, ui: &mut Ui, editor: &Editor, overlay: &Overlay<'_>) -> Vec<Action> {
        let mut actions = Vec::new();
        let canvas = ui.available_rect_before_wrap();
        self.last_rect = canvas;
        let background = ui.interact(canvas, ui.scope_id().with("canvas_background"), Sense::click_and_drag());
        background.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Canvas, true, "Tree canvas"));
        ui.painter().rect_filled(canvas, 0.0, crate::visuals::canvas_background(overlay.dark));
        self.update_layout(ui.painter(), editor);
        if let Some(fit) = self.fit_request.take().or((!self.has_view).then_some(Fit::Legible)) {
            self.fit(canvas, fit);
            self.has_view = true;
        }
        if let Some(id) = self.center_request.take() {
            self.center_on(canvas, id);
        }
        if let Some(id) = self.reveal_request.take()
            && let Some(node) = self.layout.get(id)
        {
            // Scroll just enough to bring the node into view.
            let area = canvas.shrink(24.0);
            let rect = self.to_screen * node.rect;
            let dx = (area.left() - rect.left()).max(0.0) + (area.right() - rect.right()).min(0.0);
            let dy = (area.top() - rect.top()).max(0.0) + (area.bottom() - rect.bottom()).min(0.0);
            self.to_screen.translation += vec2(dx, dy);
        }
        self.pan_and_zoom(ui, &background);
        self.paint_grid(ui, canvas, overlay.dark);

        // Layout coordinates are mapped to the screen here (not by a layer transform), so text
        // is rasterised at its on-screen size and hit tests and AccessKit bounds are exact.
        let visible = self.to_screen.inverse() * canvas;
        let painter = ui.painter_at(canvas);
        let scale = self.to_screen.scaling;
        let tree = editor.current_tree();
        let visible_nodes: Vec<usize> =
            self.layout.nodes.iter().enumerate().filter(|(_, node)| node.rect.expand(30.0).intersects(visible)).map(|(i, _)| i).collect();
        let detailed = self.to_screen.scaling >= DETAIL_ZOOM && visible_nodes.len() <= DETAIL_MAX_VISIBLE;
        self.painted_last_frame = visible_nodes.len();
        self.detailed_last_frame = detailed;
        self.paint_edges(&painter, visible, tree, &visible_nodes, overlay);

        let pointer_world = ui.input(|input| input.pointer.interact_pos()).map(|pos| self.to_screen.inverse() * pos);
        let mut hovered_node = None;
        for &slot in &visible_nodes {
            let placed = self.layout.nodes[slot];
            let Some(node) = tree.get(placed.id) else { continue };
            let mut look = NodeLook {
                selected: editor.selection().contains(&placed.id),
                hovered: false,
                status: overlay.statuses.get(&placed.id).copied(),
                mark: overlay.marks.get(&placed.id).copied(),
                hidden_descendants: placed.hidden_descendants,
                dsn_position: overlay.dsn_positions.get(&placed.id).copied(),
                dark: overlay.dark,
            };
            if detailed {
                let screen_rect = self.to_screen * placed.rect;
                let id = Id::unique(("tree_node", editor.current_tree_name(), placed.id));
                let response = ui.interact(screen_rect.intersect(canvas), id, Sense::click_and_drag());
                let text = self
                    .texts
                    .get(placed.id.index())
                    .and_then(Option::as_ref)
                    .map_or_else(|| paint::node_text(node), |entry| entry.text.clone());
                let title = crate::visuals::kind_title(&node.kind);
                let label = if text.header.is_empty() { format!("{title} node") } else { format!("{} ({title})", text.body) };
                response.widget_info(|| egui::WidgetInfo::selected(egui::Role::Button, true, look.selected, &label));
                look.hovered = response.hovered();
                if response.hovered() {
                    hovered_node = Some(placed.id);
                }
                self.node_response(&response, placed.id, node, editor, &mut actions);
                paint::paint_node(&painter, screen_rect, scale, node, &text, look);
            } else {
                paint::paint_node_block(&painter, self.to_screen * placed.rect, node, look);
            }
        }
        if !detailed {
            hovered_node = pointer_world.filter(|_| background.hovered()).and_then(|pos| self.layout.node_at(pos));
            self.block_clicks(ui, &background, pointer_world, &mut actions);
        }
        self.box_select(ui, &painter, &background, pointer_world, &mut actions);
        self.drops(ui, &painter, editor, pointer_world, &mut actions);
        if let Some(id) = hovered_node
            && let Some(node) = tree.get(id)
            && !detailed
        {
            background.clone().on_hover_text_at_pointer(node.display_name());
        }
        if tree.is_empty() {
            let hint = "Drag a node from the palette here, or click one to start the tree";
            ui.painter().text(canvas.center(), Align2::CENTER_CENTER, hint, FontId::proportional(15.0), ui.visuals().weak_text_color());
        }
        self.minimap.show(ui, canvas, &self.layout, &mut self.to_screen, overlay.dark);
        actions
    }

    fn node_response(
        &mut self,
        response: &egui::Response,
        id: NodeId,
        node: &umbra_engine::Node,
        editor: &Editor,
        actions: &mut Vec<Action>,
    ) {
        if response.clicked() {
            let toggle = response.ctx.input(|input| input.modifiers.command || input.modifiers.shift);
            actions.push(if toggle { Action::ToggleSelect(id) } else { Action::Select(id) });
        }
        if response.double_clicked() {
            if let umbra_engine::NodeKind::SubTree { tree, .. } = &node.kind {
                actions.push(Action::OpenTree(tree.clone()));
            } else if !node.children().is_empty() || editor.is_collapsed(id) {
                actions.push(Action::ToggleCollapse(id));
            }
        }
        if response.drag_started_by(PointerButton::Primary) && node.parent().is_some() {
            self.dragged_node = Some(id);
        }
        response.context_menu(|ui| {
            if !editor.selection().contains(&id) {
                actions.push(Action::Select(id));
            }
            crate::app::menus::node_context_menu(ui, node, id, editor, actions);
        });
        if let Some(text) = node.description.as_deref().filter(|text| !text.is_empty()) {
            response.clone().on_hover_text(text);
        }
    }

    fn pan_and_zoom(&mut self, ui: &Ui, background: &egui::Response) {
        let drag_pan = background.dragged_by(PointerButton::Middle) || background.dragged_by(PointerButton::Secondary);
        if drag_pan {
            self.to_screen.translation += background.drag_delta();
        }
        let pointer = ui.input(|input| input.pointer.hover_pos());
        let Some(pointer) = pointer.filter(|pos| background.rect.contains(*pos)) else { return };
        if ui.ctx().layer_id_at(pointer).is_some_and(|layer| layer.order != ui.layer_id().order) {
            return; // a popup or window is above the canvas
        }
        let (zoom_delta, scroll) = ui.input(|input| (input.zoom_delta(), input.smooth_scroll_delta));
        if (zoom_delta - 1.0).abs() > f32::EPSILON {
            let zoom = (self.to_screen.scaling * zoom_delta).clamp(MIN_ZOOM, MAX_ZOOM);
            let world = self.to_screen.inverse() * pointer;
            self.to_screen = TSTransform::new(pointer.to_vec2() - world.to_vec2() * zoom, zoom);
        }
        if scroll != Vec2::ZERO {
            self.to_screen.translation += scroll;
        }
    }

    fn paint_grid(&self, ui: &Ui, canvas: Rect, dark: bool) {
        let spacing = 48.0 * self.to_screen.scaling;
        if spacing < 12.0 {
            return;
        }
        let color = if dark { Color32::from_rgba_unmultiplied(255, 255, 255, 9) } else { Color32::from_rgba_unmultiplied(0, 0, 0, 12) };
        let stroke = Stroke::new(1.0, color);
        let origin = self.to_screen * Pos2::ZERO;
        let first_x = origin.x + ((canvas.left() - origin.x) / spacing).ceil() * spacing;
        let first_y = origin.y + ((canvas.top() - origin.y) / spacing).ceil() * spacing;
        let painter = ui.painter_at(canvas);
        let mut x = first_x;
        while x < canvas.right() {
            painter.vline(x, canvas.y_range(), stroke);
            x += spacing;
        }
        let mut y = first_y;
        while y < canvas.bottom() {
            painter.hline(canvas.x_range(), y, stroke);
            y += spacing;
        }
    }

    fn paint_edges(&self, painter: &egui::Painter, visible: Rect, tree: &Tree, visible_nodes: &[usize], overlay: &Overlay<'_>) {
        let width = (1.5 * self.to_screen.scaling).clamp(0.6, 2.5);
        let base = Stroke::new(width, if overlay.dark { Color32::from_gray(110) } else { Color32::from_gray(150) });
        let mut parents: Vec<NodeId> = Vec::new();
        for &slot in visible_nodes {
            let placed = &self.layout.nodes[slot];
            if !placed.rect.intersects(visible.expand(200.0)) {
                continue;
            }
            if !tree.children(placed.id).is_empty() && placed.hidden_descendants == 0 {
                parents.push(placed.id);
            }
            if let Some(parent) = placed.parent
                && self.layout.get(parent).is_some_and(|p| !p.rect.intersects(visible))
            {
                parents.push(parent);
            }
        }
        parents.sort_unstable();
        parents.dedup();
        for parent in parents {
            let Some(parent_rect) = self.layout.get(parent).map(|p| p.rect) else { continue };
            let children: Vec<(Rect, Option<Color32>)> = tree
                .children(parent)
                .iter()
                .filter_map(|child| {
                    let rect = self.to_screen * self.layout.get(*child)?.rect;
                    let color = overlay.statuses.get(child).filter(|s| s.fresh).map(|s| crate::visuals::status_color(s.status));
                    Some((rect, color))
                })
                .collect();
            paint::paint_edges(painter, self.to_screen * parent_rect, &children, base);
        }
    }

    fn block_clicks(&mut self, ui: &Ui, background: &egui::Response, pointer: Option<Pos2>, actions: &mut Vec<Action>) {
        let Some(pointer) = pointer else { return };
        let Some(id) = self.layout.node_at(pointer) else { return };
        if background.clicked() {
            let toggle = ui.input(|input| input.modifiers.command || input.modifiers.shift);
            actions.push(if toggle { Action::ToggleSelect(id) } else { Action::Select(id) });
        }
        if background.double_clicked() {
            actions.push(Action::ToggleCollapse(id));
        }
    }

    fn box_select(
        &mut self,
        ui: &Ui,
        screen: &egui::Painter,
        background: &egui::Response,
        pointer: Option<Pos2>,
        actions: &mut Vec<Action>,
    ) {
        let over_node = pointer.and_then(|pos| self.layout.node_at(pos)).is_some();
        if background.drag_started_by(PointerButton::Primary) && (self.detailed_last_frame || !over_node) {
            self.box_start = pointer;
        }
        if background.clicked() && !over_node && !ui.input(|input| input.modifiers.command || input.modifiers.shift) {
            actions.push(Action::ClearSelection);
        }
        let Some(start) = self.box_start else { return };
        let Some(current) = pointer else { return };
        let area = Rect::from_two_pos(start, current);
        let stroke = Stroke::new(1.0, Color32::from_rgb(0x2f, 0x8c, 0xff));
        screen.rect(self.to_screen * area, 0.0, Color32::from_rgba_unmultiplied(0x2f, 0x8c, 0xff, 30), stroke, StrokeKind::Inside);
        if background.drag_stopped() || !ui.input(|input| input.pointer.primary_down()) {
            self.box_start = None;
            let ids: Vec<NodeId> = self.layout.visible_in(area).map(|node| node.id).collect();
            if ui.input(|input| input.modifiers.command || input.modifiers.shift) {
                for id in ids {
                    actions.push(Action::ToggleSelect(id));
                }
            } else {
                actions.push(Action::SetSelection(ids));
            }
        }
    }

    /// Where a drop at `pointer` puts a node, and the rectangle to highlight.
    fn placement_at(&self, tree: &Tree, pointer: Pos2, moving: Option<NodeId>) -> Option<(Placement, Rect)> {
        let target = self.layout.nodes.iter().rev().find(|node| {
            node.rect.expand2(vec2(10.0, 14.0)).contains(pointer) && moving.is_none_or(|moving| !tree.is_ancestor_or_self(moving, node.id))
        })?;
        let rect = target.rect;
        let relative = (pointer.x - rect.left()) / rect.width();
        let has_parent = target.parent.is_some();
        let before = Rect::from_min_max(rect.left_top() - vec2(9.0, 0.0), rect.left_bottom() - vec2(5.0, 0.0));
        let after = Rect::from_min_max(rect.right_top() + vec2(5.0, 0.0), rect.right_bottom() + vec2(9.0, 0.0));
        if relative < 0.25 && has_parent {
            Some((Placement::Before(target.id), before))
        } else if relative > 0.75 && has_parent {
            Some((Placement::After(target.id), after))
        } else if has_room(tree, target.id) {
            Some((Placement::AppendTo(target.id), rect.expand(4.0)))
        } else if has_parent {
            Some(if relative < 0.5 { (Placement::Before(target.id), before) } else { (Placement::After(target.id), after) })
        } else {
            None
        }
    }

    fn drops(&mut self, ui: &Ui, screen: &egui::Painter, editor: &Editor, pointer: Option<Pos2>, actions: &mut Vec<Action>) {
        let tree = editor.current_tree();
        let released = ui.input(|input| input.pointer.primary_released() || !input.pointer.primary_down());
        let palette = egui::DragAndDrop::payload::<PaletteDrag>(ui.ctx());
        let moving = self.dragged_node;
        if palette.is_none() && moving.is_none() {
            return;
        }
        let over_canvas = ui.input(|input| input.pointer.hover_pos()).is_some_and(|pos| self.last_rect.contains(pos));
        let placement = pointer.filter(|_| over_canvas).and_then(|pointer| {
            if tree.is_empty() && palette.is_some() {
                Some((Placement::Root, Rect::from_center_size(pointer, vec2(120.0, 50.0))))
            } else {
                self.placement_at(tree, pointer, moving)
            }
        });
        if let Some((_, highlight)) = placement {
            let stroke = Stroke::new(2.5, Color32::from_rgb(0x2f, 0x8c, 0xff));
            screen.rect(
                self.to_screen * highlight,
                4.0,
                Color32::from_rgba_unmultiplied(0x2f, 0x8c, 0xff, 40),
                stroke,
                StrokeKind::Outside,
            );
        }
        if let (Some(id), Some(pointer), false) = (moving, pointer, released)
            && let Some(placed) = self.layout.get(id)
        {
            let ghost = Rect::from_center_size(pointer, placed.rect.size() * 0.9);
            screen.rect(
                self.to_screen * ghost,
                6.0,
                Color32::from_rgba_unmultiplied(0x2f, 0x8c, 0xff, 50),
                Stroke::NONE,
                StrokeKind::Inside,
            );
        }
        if !released {
            return;
        }
        if let Some(id) = self.dragged_node.take()
            && let Some((placement, _)) = placement
        {
            actions.push(Action::MoveNode(id, placement));
        }
        if palette.is_some()
            && let Some(payload) = egui::DragAndDrop::take_payload::<PaletteDrag>(ui.ctx())
            && let Some((placement, _)) = placement
        {
            actions.push(Action::Insert((*payload).clone(), Some(placement)));
        }
    }
}
