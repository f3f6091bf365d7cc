//! Painting nodes and edges in canvas coordinates.

use std::sync::Arc;

use egui::text::{LayoutJob, TextFormat};
use egui::{Align2, Color32, CornerRadius, FontId, Galley, Painter, Pos2, Rect, Shape, Stroke, StrokeKind, Vec2, pos2, vec2};
use umbra_engine::Node;

use crate::diagnostics::Severity;
use crate::run::ShownStatus;
use crate::visuals::{self, KindStyle, NodeShape};

/// Height of every node card.
pub const NODE_HEIGHT: f32 = 50.0;
/// Narrowest node card.
pub const MIN_NODE_WIDTH: f32 = 96.0;
/// Widest node card (longer text is elided with "…").
pub const MAX_NODE_WIDTH: f32 = 280.0;
const PADDING: f32 = 10.0;
const HEADER_SIZE: f32 = 11.5;
pub(crate) const BODY_SIZE: f32 = 13.5;

/// The two text lines of a node card.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct NodeText {
    /// Icon and kind (or call) in the small header line.
    pub header: String,
    /// The label or what the node does.
    pub body: String,
}

/// The texts shown on the card of `node`.
pub fn node_text(node: &Node) -> NodeText {
    let style = visuals::kind_style(&node.kind);
    let title = visuals::kind_title(&node.kind);
    let content = visuals::kind_content(&node.kind);
    let (header, body) = match (&node.label, content) {
        (Some(label), Some(content)) if *label != content => (content, label.clone()),
        (Some(label), _) => (title, label.clone()),
        (None, Some(content)) => (title, content),
        // Nothing but the kind to say: one line, in the body font.
        (None, None) => (String::new(), format!("{}  {title}", style.icon)),
    };
    let header = if header.is_empty() { header } else { format!("{}  {header}", style.icon) };
    NodeText { header, body }
}

/// The horizontal text inset of a shape (pills and hexagons have slanted or round ends).
fn inset(shape: NodeShape) -> f32 {
    match shape {
        NodeShape::Hexagon => 14.0,
        NodeShape::Pill => 18.0,
        _ => PADDING,
    }
}

/// The size of a node card for its texts.
pub fn measure(painter: &Painter, node: &Node, text: &NodeText) -> Vec2 {
    let inset = inset(visuals::kind_style(&node.kind).shape);
    let (header, body) = painter.fonts_mut(|fonts| {
        (
            fonts.layout_no_wrap(text.header.clone(), FontId::proportional(HEADER_SIZE), Color32::WHITE).size().x,
            fonts.layout_no_wrap(text.body.clone(), FontId::proportional(BODY_SIZE), Color32::WHITE).size().x,
        )
    });
    vec2((header.max(body) + 2.0 * inset + 12.0).clamp(MIN_NODE_WIDTH, MAX_NODE_WIDTH), NODE_HEIGHT)
}

/// What, besides its kind, decides how a node is drawn.
#[derive(Clone, Copy, Debug)]
pub struct NodeLook {
    /// Selected by the user.
    pub selected: bool,
    /// Under the pointer.
    pub hovered: bool,
    /// Its run status at the shown tick.
    pub status: Option<ShownStatus>,
    /// The worst diagnostic on it.
    pub mark: Option<Severity>,
    /// Descendants hidden by collapsing.
    pub hidden_descendants: u32,
    /// Its place in its Dynamic Sequence Node's current order, while a cell runs.
    pub dsn_position: Option<usize>,
    /// Dark theme.
    pub dark: bool,
}

fn elided(painter: &Painter, text: &str, size: f32, color: Color32, max_width: f32) -> Arc<Galley> {
    let mut job = LayoutJob::single_section(text.to_owned(), TextFormat::simple(FontId::proportional(size), color));
    job.wrap.max_width = max_width;
    job.wrap.max_rows = 1;
    job.wrap.break_anywhere = true;
    painter.layout_job(job)
}

/// A font size at zoom `scale`, rounded to quarter points so zooming reuses glyphs.
fn font_size(size: f32, scale: f32) -> f32 {
    ((size * scale) * 4.0).round().max(1.0) / 4.0
}

#[allow(clippy::cast_sign_loss)] // clamped to 0..=127
fn corner(radius: f32) -> u8 {
    radius.round().clamp(0.0, 127.0) as u8
}

fn outline(rect: Rect, shape: NodeShape, scale: f32) -> Vec<Pos2> {
    let chamfer = 11.0 * scale;
    let (left, right, top, bottom, middle) = (rect.left(), rect.right(), rect.top(), rect.bottom(), rect.center().y);
    match shape {
        NodeShape::Hexagon => vec![
            pos2(left + chamfer, top),
            pos2(right - chamfer, top),
            pos2(right, middle),
            pos2(right - chamfer, bottom),
            pos2(left + chamfer, bottom),
            pos2(left, middle),
        ],
        _ => Vec::new(),
    }
}

fn radius(rect: Rect, shape: NodeShape, scale: f32) -> CornerRadius {
    match shape {
        NodeShape::Pill => CornerRadius::same(corner(rect.height() / 2.0)),
        NodeShape::Card => CornerRadius::same(corner(4.0 * scale)),
        _ => CornerRadius::same(corner(7.0 * scale)),
    }
}

fn fill_shape(painter: &Painter, rect: Rect, shape: NodeShape, scale: f32, fill: Color32, stroke: Stroke) {
    if shape == NodeShape::Hexagon {
        painter.add(Shape::convex_polygon(outline(rect, shape, scale), fill, stroke));
    } else {
        painter.rect(rect, radius(rect, shape, scale), fill, stroke, StrokeKind::Inside);
    }
}

fn stroke_shape(painter: &Painter, rect: Rect, shape: NodeShape, scale: f32, stroke: Stroke) {
    if shape == NodeShape::Hexagon {
        let mut points = outline(rect, shape, scale);
        if let Some(first) = points.first().copied() {
            points.push(first);
        }
        painter.add(Shape::line(points, stroke));
    } else {
        painter.rect_stroke(rect, radius(rect, shape, scale), stroke, StrokeKind::Outside);
    }
}

/// A line width at zoom `scale`, never thinner than a hairline.
fn width(points: f32, scale: f32) -> f32 {
    (points * scale).max(0.8)
}

/// Paints a node card (`rect` in screen coordinates, drawn at zoom `scale`) with its texts,
/// status, diagnostics badge and selection.
pub fn paint_node(painter: &Painter, rect: Rect, scale: f32, node: &Node, text: &NodeText, look: NodeLook) {
    let s = scale;
    let style: KindStyle = visuals::kind_style(&node.kind);
    let fill = visuals::node_fill(style.color, look.dark);
    let text_color = if look.dark { Color32::from_gray(235) } else { Color32::from_gray(25) };
    let accent_text =
        if look.dark { visuals::mix(style.color, Color32::WHITE, 0.35) } else { visuals::mix(style.color, Color32::BLACK, 0.25) };

    // Status halo first, so the card sits on top of it.
    if let Some(status) = look.status {
        let color = visuals::status_color(status.status).gamma_multiply(if status.fresh { 1.0 } else { 0.45 });
        let halo = Stroke::new(width(if status.fresh { 3.5 } else { 2.0 }, s), color);
        stroke_shape(painter, rect.expand(2.5 * s), style.shape, s, halo);
    }
    let border =
        if look.hovered { Stroke::new(width(2.0, s), style.color) } else { Stroke::new(width(1.3, s), style.color.gamma_multiply(0.9)) };
    fill_shape(painter, rect, style.shape, s, fill, border);

    let mut header_color = accent_text;
    let band = if text.header.is_empty() { 7.0 * s } else { 19.0 * s };
    let header_rect = Rect::from_min_max(rect.min, pos2(rect.max.x, rect.min.y + band));
    match style.shape {
        NodeShape::Box => {
            let r = corner(7.0 * s);
            let radius = CornerRadius { nw: r, ne: r, sw: 0, se: 0 };
            painter.rect_filled(header_rect, radius, style.color.gamma_multiply(if look.dark { 0.85 } else { 0.95 }));
            header_color = Color32::WHITE;
        }
        NodeShape::Card => {
            let band = Rect::from_min_max(rect.min, pos2(rect.min.x + 5.0 * s, rect.max.y));
            let r = corner(4.0 * s);
            painter.rect_filled(band, CornerRadius { nw: r, sw: r, ne: 0, se: 0 }, style.color);
        }
        NodeShape::DoubleBox => {
            let stroke = Stroke::new(width(1.0, s), style.color.gamma_multiply(0.8));
            painter.rect_stroke(rect.shrink(3.5 * s), CornerRadius::same(corner(5.0 * s)), stroke, StrokeKind::Inside);
        }
        NodeShape::Hexagon | NodeShape::Pill => {}
    }
    let text_width = (rect.width() - 2.0 * inset(style.shape) * s).max(10.0 * s);
    let (header_size, body_size) = (font_size(HEADER_SIZE, s), font_size(BODY_SIZE, s));
    if text.header.is_empty() {
        let color = if style.shape == NodeShape::Box { text_color } else { accent_text };
        let body = elided(painter, &text.body, body_size, color, text_width);
        let top = if style.shape == NodeShape::Box {
            rect.min.y + band + (rect.height() - band - body.size().y) / 2.0
        } else {
            rect.center().y - body.size().y / 2.0
        };
        painter.galley(pos2(rect.center().x - body.size().x / 2.0, top), body, color);
    } else {
        let header = elided(painter, &text.header, header_size, header_color, text_width);
        painter.galley(pos2(rect.center().x - header.size().x / 2.0, rect.min.y + 3.0 * s), header, header_color);
        let body = elided(painter, &text.body, body_size, text_color, text_width);
        painter.galley(pos2(rect.center().x - body.size().x / 2.0, rect.min.y + 23.0 * s), body, text_color);
    }

    if look.selected {
        let selection = Color32::from_rgb(0x2f, 0x8c, 0xff);
        stroke_shape(painter, rect.expand(1.0 * s), style.shape, s, Stroke::new(width(2.5, s), selection));
    }
    let badge = 9.0 * s;
    if let Some(status) = look.status {
        let center = pos2(rect.right() - 2.0 * s, rect.top() + 2.0 * s);
        let color = visuals::status_color(status.status).gamma_multiply(if status.fresh { 1.0 } else { 0.55 });
        painter.circle(center, badge, color, Stroke::new(width(1.5, s), fill));
        painter.text(center, Align2::CENTER_CENTER, status.status.letter(), FontId::proportional(font_size(11.0, s)), Color32::WHITE);
    }
    if let Some(severity) = look.mark {
        let color = severity_color(severity);
        let center = pos2(rect.left() + 2.0 * s, rect.top() + 2.0 * s);
        painter.circle(center, badge, color, Stroke::new(width(1.5, s), fill));
        painter.text(center, Align2::CENTER_CENTER, "!", FontId::proportional(font_size(12.0, s)), Color32::WHITE);
        if !look.selected {
            stroke_shape(painter, rect.expand(1.0 * s), style.shape, s, Stroke::new(width(1.8, s), color));
        }
    }
    if let Some(position) = look.dsn_position {
        // The DSN's live order: a numbered tab on the card's bottom-left corner.
        let galley = painter.layout_no_wrap(format!("#{position}"), FontId::proportional(font_size(11.0, s)), Color32::WHITE);
        let size = galley.size() + vec2(8.0, 2.0) * s;
        let tab = Rect::from_min_size(pos2(rect.left() - 2.0 * s, rect.bottom() - size.y / 2.0), size);
        let dsn_color = visuals::kind_style(&umbra_engine::NodeKind::DynamicSequence).color;
        painter.rect_filled(tab, CornerRadius::same(corner(5.0 * s)), dsn_color);
        painter.galley(tab.center() - galley.size() / 2.0, galley, Color32::WHITE);
    }
    if look.hidden_descendants > 0 {
        let label = format!("+{}", look.hidden_descendants);
        let galley = painter.layout_no_wrap(label, FontId::proportional(font_size(11.0, s)), Color32::WHITE);
        let size = galley.size() + vec2(12.0, 4.0) * s;
        let pill = Rect::from_center_size(pos2(rect.center().x, rect.bottom() + size.y / 2.0 + 3.0 * s), size);
        painter.rect_filled(pill, CornerRadius::same(corner(8.0 * s)), style.color);
        painter.galley(pill.center() - galley.size() / 2.0, galley, Color32::WHITE);
    }
}

/// Paints a node as a plain coloured block (far zoomed out, or very many nodes on screen).
pub fn paint_node_block(painter: &Painter, rect: Rect, node: &Node, look: NodeLook) {
    let style = visuals::kind_style(&node.kind);
    let color = match look.status {
        Some(status) => visuals::status_color(status.status),
        None => style.color,
    };
    painter.rect_filled(rect, CornerRadius::same(2), color.gamma_multiply(if look.dark { 0.8 } else { 0.9 }));
    if look.selected {
        painter.rect_stroke(
            rect.expand(1.5),
            CornerRadius::same(2),
            Stroke::new(2.5, Color32::from_rgb(0x2f, 0x8c, 0xff)),
            StrokeKind::Outside,
        );
    } else if let Some(severity) = look.mark {
        painter.rect_stroke(rect.expand(1.5), CornerRadius::same(2), Stroke::new(2.5, severity_color(severity)), StrokeKind::Outside);
    }
}

/// The colour of a severity.
pub fn severity_color(severity: Severity) -> Color32 {
    match severity {
        Severity::Error => visuals::ERROR_COLOR,
        Severity::Warning => visuals::WARNING_COLOR,
        Severity::Info => visuals::INFO_COLOR,
    }
}

/// Paints the elbow connectors from a parent to its children (screen coordinates): a stem
/// down from the parent, a bar over the children and a drop to each child (coloured and
/// thicker if the child was just ticked).
pub fn paint_edges(painter: &Painter, parent: Rect, children: &[(Rect, Option<Color32>)], base: Stroke) {
    let Some(first) = children.first() else { return };
    let last = children.last().map_or(first.0, |child| child.0);
    let bar_y = parent.bottom() + (first.0.top() - parent.bottom()) / 2.0;
    painter.line_segment([parent.center_bottom(), pos2(parent.center().x, bar_y)], base);
    let left = first.0.center().x.min(parent.center().x);
    let right = last.center().x.max(parent.center().x);
    painter.line_segment([pos2(left, bar_y), pos2(right, bar_y)], base);
    for (rect, color) in children {
        let stroke = color.map_or(base, |color| Stroke::new(base.width * 2.0, color));
        painter.line_segment([pos2(rect.center().x, bar_y), rect.center_top()], stroke);
    }
}
