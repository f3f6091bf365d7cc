//! The inspector: the selected node's parameters — label, kind parameters (sequence mode,
//! parallel threshold m, repeat/retry counts, timeout, δ phase), the FOL formula with inline
//! parse errors, call name/arguments/ports (actions, conditions, HAN, SCAN, CBF), the PDDL
//! action model (pre/add/del) and, while running, the node's status and h(x).

use std::sync::Arc;

use egui::text::{LayoutJob, TextFormat};
use egui::{Color32, FontId, Galley, RichText, Ui};
use umbra_engine::logic::parse_formula;
use umbra_engine::model::{Literal, ModelAtom};
use umbra_engine::tree::{FallbackMode, NodeClass, NodeModelDeclaration, SequenceMode};
use umbra_engine::{ActionModel, Node, NodeId, NodeKind, SourceError};

use crate::actions::Action;
use crate::editor::command::node_data;
use crate::editor::{Editor, NodePath};
use crate::models::{FALLBACK_STRATEGY_KEY, node_model};
use crate::run::RunSession;
use crate::visuals;
use ports::{declared_port, declared_ports_editor, ports_editor};
use umbra_engine::analysis::models::{FallbackStrategy, ModelOrigin, NodeModel};

mod ports;
mod sct_view;

/// Text buffers for fields whose text is parsed (arguments, model), so half-typed text is kept.
/// The inspector changes nothing itself: its edits are [`Action::EditNode`]s.
#[derive(Default)]
pub struct Inspector {
    node: Option<(String, NodeId)>,
    synced_revision: u64,
    /// Set when an edit of this inspector is on its way: the next revision is its own, so the
    /// text buffers (which may hold text that does not parse yet) are kept.
    own_edit_pending: bool,
    args: String,
    pre: String,
    add: String,
    del: String,
    model_error: Option<String>,
    inferred: Option<InferredModel>,
}

/// The model inferred for the selected node, and what it was inferred from: the node's
/// subtree (by its stamp) and, when the subtree holds SubTree nodes, every tree of the document
/// (by their roots' stamps), since the inference follows them.
struct InferredModel {
    tree: String,
    node: NodeId,
    stamp: u64,
    tree_stamps: Option<Vec<u64>>,
    model: Option<NodeModel>,
}

impl InferredModel {
    fn is_for(&self, editor: &Editor, node: NodeId, stamp: u64) -> bool {
        self.tree == editor.current_tree_name()
            && self.node == node
            && self.stamp == stamp
            && self.tree_stamps.as_ref().is_none_or(|stamps| *stamps == tree_stamps(editor))
    }
}

/// The stamp of each tree of the document (its root's), in name order.
fn tree_stamps(editor: &Editor) -> Vec<u64> {
    editor.document().trees.values().map(|tree| tree.root().and_then(|root| tree.stamp(root)).unwrap_or_default()).collect()
}

fn lines(items: impl Iterator<Item = String>) -> String {
    items.collect::<Vec<_>>().join("\n")
}

impl Inspector {
    fn sync(&mut self, editor: &Editor, id: NodeId, node: &Node) {
        let key = (editor.current_tree_name().to_owned(), id);
        // The edit pushed last frame has been performed (or refused) by now.
        let own_edit = std::mem::take(&mut self.own_edit_pending);
        if self.node.as_ref() == Some(&key) && self.synced_revision == editor.revision() {
            return;
        }
        if self.node.as_ref() == Some(&key) && own_edit {
            self.synced_revision = editor.revision();
            return;
        }
        self.node = Some(key);
        self.synced_revision = editor.revision();
        self.args = node.kind.call().map(|call| call.args.join(", ")).unwrap_or_default();
        let model = node.model.clone().unwrap_or_default();
        self.pre = lines(model.pre.iter().map(ToString::to_string));
        self.add = lines(model.add.iter().map(ToString::to_string));
        self.del = lines(model.del.iter().map(ToString::to_string));
        self.model_error = None;
    }

    /// Shows the inspector for the editor's selection.
    pub fn show(&mut self, ui: &mut Ui, editor: &Editor, run: &RunSession, actions: &mut Vec<Action>) {
        let selection = editor.selection().len();
        let primary = editor.primary();
        match (selection, primary) {
            (0, _) => document_summary(ui, editor, actions),
            (1, Some(id)) => {
                let Some(node) = editor.current_tree().get(id).cloned() else { return };
                self.sync(editor, id, &node);
                egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
                    self.node_fields(ui, editor, run, id, &node, actions);
                });
            }
            _ => {
                ui.heading(format!("{selection} nodes selected"));
                ui.add_space(6.0);
                ui.label("Wrap them (they must be adjacent siblings):");
                ui.horizontal_wrapped(|ui| {
                    if ui.button("→ Sequence").clicked() {
                        actions.push(Action::Wrap(NodeKind::Sequence { mode: SequenceMode::Memory }));
                    }
                    if ui.button("? Fallback").clicked() {
                        actions.push(Action::Wrap(NodeKind::Fallback { mode: FallbackMode::Memory }));
                    }
                    if ui.button("⇉ Parallel").clicked() {
                        actions.push(Action::Wrap(NodeKind::Parallel { success_threshold: selection as u32 }));
                    }
                });
                ui.add_space(6.0);
                ui.horizontal_wrapped(|ui| {
                    if ui.button("📂 Extract as SubTree").clicked() {
                        actions.push(Action::ExtractSubTree);
                    }
                    if ui.button("🗑 Delete").clicked() {
                        actions.push(Action::Delete);
                    }
                });
            }
        }
        if !ui.ctx().text_edit_focused() && editor.history().is_merging() {
            actions.push(Action::SealHistory);
        }
    }

    fn node_fields(&mut self, ui: &mut Ui, editor: &Editor, run: &RunSession, id: NodeId, node: &Node, actions: &mut Vec<Action>) {
        let style = visuals::kind_style(&node.kind);
        ui.horizontal(|ui| {
            ui.label(RichText::new(style.icon).size(20.0).color(style.color));
            ui.heading(visuals::kind_title(&node.kind));
        });
        let path = NodePath::of(editor.current_tree(), id).map(|path| path.to_string()).unwrap_or_default();
        ui.weak(format!("{} node {id} · {path} · {}", visuals::class_name(node.kind.class()), editor.current_tree_name()));
        if let Some(status) = run.shown_statuses(editor.current_tree_name()).get(&id) {
            let tick = run.shown_record().map_or(0, |record| record.tick);
            ui.label(RichText::new(format!("● {} at tick {tick}", status.status)).color(visuals::status_color(status.status)));
        }
        ui.separator();
        let mut data = node_data(node);
        let mut field = "";

        egui::Grid::new("node_common").num_columns(2).spacing([8.0, 6.0]).show(ui, |ui| {
            ui.label("Label");
            let mut label = data.label.clone().unwrap_or_default();
            if ui.add(egui::TextEdit::singleline(&mut label).hint_text(node.kind.summary()).desired_width(f32::INFINITY)).changed() {
                data.label = (!label.is_empty()).then_some(label);
                field = "label";
            }
            ui.end_row();
            if kind_parameters(ui, &mut data.kind, editor, node) {
                field = "parameters";
            }
        });
        if let Some(new_field) = self.kind_text_fields(ui, &mut data, &editor.document().node_models) {
            field = new_field;
        }
        if matches!(node.kind, NodeKind::HumanAction(_))
            && run.is_paused()
            && run.cell().is_none()
            && run.shown_statuses(editor.current_tree_name()).contains_key(&id)
            && ui.button("👷 Mark the human task as done").on_hover_text("Applies the node's expected effects to the KB").clicked()
        {
            actions.push(Action::CompleteHumanAction(id));
        }
        if let NodeKind::Cbf(_) = node.kind
            && let Some(value) = run.barrier_value(editor.current_tree_name(), id)
            && !value.is_nan()
        {
            let color = if value >= 0.0 {
                visuals::status_color(umbra_engine::Status::Success)
            } else {
                visuals::status_color(umbra_engine::Status::Failure)
            };
            ui.label(RichText::new(format!("h(x) = {value:.4}")).color(color));
        }
        if matches!(node.kind, NodeKind::DynamicSequence)
            && let Some(order) = run.dsn_order(editor.current_tree_name(), id)
        {
            crate::app::panels::dsn_order(ui, order);
        }
        if let NodeKind::SubTree { tree, .. } = &node.kind
            && ui.button(format!("📂 Open {tree}")).clicked()
        {
            actions.push(Action::OpenTree(tree.clone()));
        }
        ui.add_space(6.0);
        if data.model.is_none() {
            let tree = editor.current_tree();
            let stamp = tree.stamp(id).unwrap_or_default();
            let current = self.inferred.as_ref().is_some_and(|inferred| inferred.is_for(editor, id, stamp));
            if !current {
                let model = node_model(editor.document(), editor.current_tree_name(), id, Some(run.initial_kb_ref()));
                let references_trees =
                    tree.depth_first(id).iter().any(|&node| matches!(tree.get(node).map(|n| &n.kind), Some(NodeKind::SubTree { .. })));
                let tree_stamps = references_trees.then(|| tree_stamps(editor));
                self.inferred = Some(InferredModel { tree: editor.current_tree_name().to_owned(), node: id, stamp, tree_stamps, model });
            }
        }
        if let NodeKind::Fallback { .. } = node.kind
            && fallback_strategy(ui, &mut data)
        {
            field = "inference strategy";
        }
        let inferred = self.inferred.as_ref().and_then(|inferred| if inferred.node == id { inferred.model.clone() } else { None });
        if self.model_section(ui, &mut data, node.kind.class(), inferred.as_ref()) {
            field = "model";
        }
        ui.add_space(6.0);
        ui.label("Description");
        let mut description = data.description.clone().unwrap_or_default();
        if ui.add(egui::TextEdit::multiline(&mut description).desired_rows(2).desired_width(f32::INFINITY)).changed() {
            data.description = (!description.is_empty()).then_some(description);
            field = "description";
        }
        if !node.metadata.is_empty() {
            egui::CollapsingHeader::new(format!("Metadata ({})", node.metadata.len())).show(ui, |ui| {
                for (key, value) in &node.metadata {
                    ui.label(format!("{key} = {value}"));
                }
            });
        }
        if !field.is_empty() && node_data(node) != data {
            self.own_edit_pending = true;
            actions.push(Action::EditNode { node: id, data: Box::new(data), field });
        }
    }

    /// Name, arguments, ports and formula; returns the edited field.
    fn kind_text_fields(
        &mut self,
        ui: &mut Ui,
        data: &mut Node,
        models: &std::collections::BTreeMap<String, NodeModelDeclaration>,
    ) -> Option<&'static str> {
        let mut field = None;
        if let NodeKind::Condition { formula } = &mut data.kind {
            ui.label("Formula (first-order logic over the KB)");
            let error = parse_formula(formula).err();
            let mut layouter = |ui: &Ui, text: &dyn egui::TextBuffer, wrap_width: f32| -> Arc<Galley> {
                let mut job = highlight_error(text.as_str(), error.as_ref(), ui.visuals().text_color());
                job.wrap.max_width = wrap_width;
                ui.painter().layout_job(job)
            };
            let edit =
                egui::TextEdit::multiline(formula).code_editor().desired_rows(2).desired_width(f32::INFINITY).layouter(&mut layouter);
            if ui.add(edit).changed() {
                field = Some("formula");
            }
            match parse_formula(formula) {
                Ok(_) => {
                    ui.weak("✔ parses");
                }
                Err(error) => {
                    ui.label(RichText::new(format!("⚠ {}: expected {}", error.location, error.expected)).color(visuals::ERROR_COLOR));
                }
            }
        }
        let name_label = call_name_label(&data.kind);
        let call = match &mut data.kind {
            NodeKind::Action(call)
            | NodeKind::NamedCondition(call)
            | NodeKind::HumanAction(call)
            | NodeKind::SharedControl(call)
            | NodeKind::Cbf(call)
            | NodeKind::CustomControl(call)
            | NodeKind::CustomDecorator(call) => Some(call),
            _ => None,
        };
        if let Some(call) = call {
            egui::Grid::new("node_call").num_columns(2).spacing([8.0, 6.0]).show(ui, |ui| {
                ui.label(name_label);
                if ui.add(egui::TextEdit::singleline(&mut call.name).desired_width(f32::INFINITY)).changed() {
                    field = Some("name");
                }
                ui.end_row();
                ui.label("Arguments");
                let response = ui.add(egui::TextEdit::singleline(&mut self.args).hint_text("red, belt").desired_width(f32::INFINITY));
                if response.changed() {
                    call.args = self.args.split(',').map(str::trim).filter(|arg| !arg.is_empty()).map(str::to_owned).collect();
                    field = Some("arguments");
                }
                ui.end_row();
            });
            let declaration = models.get(&call.name);
            if let Some(declaration) = declaration
                && declared_ports_editor(ui, &mut call.ports, declaration)
            {
                field = Some("ports");
            }
            // The ports the type's declaration does not name (all of them without one).
            let is_declared = |port: &str| declaration.is_some_and(|declaration| declared_port(declaration, port).is_some());
            let mut others: std::collections::BTreeMap<String, String> =
                call.ports.iter().filter(|(port, _)| !is_declared(port)).map(|(port, value)| (port.clone(), value.clone())).collect();
            if ports_editor(ui, &mut others, if declaration.is_some() { "Other ports" } else { "Ports" }) {
                call.ports.retain(|port, _| is_declared(port));
                call.ports.extend(others);
                field = Some("ports");
            }
        }
        if let NodeKind::SubTree { ports, .. } = &mut data.kind
            && ports_editor(ui, ports, "Ports")
        {
            field = Some("ports");
        }
        field
    }

    /// The action model editor; returns `true` if the model changed.
    fn model_section(&mut self, ui: &mut Ui, data: &mut Node, class: NodeClass, inferred: Option<&NodeModel>) -> bool {
        let title = if data.model.is_some() { "Action model (given)" } else { "Action model" };
        let mut changed = false;
        egui::CollapsingHeader::new(title).default_open(data.model.is_some() || class == NodeClass::Leaf).show(ui, |ui| {
            if data.model.is_none() {
                match inferred {
                    Some(model) if !model.opaque && model.origin != ModelOrigin::Unknown => {
                        ui.label(RichText::new("Inferred from the children (thesis §6.2.3):").small());
                        show_model(ui, &model.model);
                        if !model.uncertain.is_empty() {
                            let atoms: Vec<String> = model.uncertain.iter().map(ToString::to_string).collect();
                            ui.weak(format!("may also change: {}", atoms.join(" ")));
                        }
                    }
                    Some(model) if model.opaque && class != NodeClass::Leaf => {
                        ui.weak("No model can be inferred: a child has unknown effects (an action without a model, a parallel node or DSN without a given model).");
                    }
                    _ => {
                        ui.weak(if class == NodeClass::Leaf {
                            "No model: the action's preconditions are not checked and it changes nothing in the KB."
                        } else {
                            "No model given."
                        });
                    }
                }
                if ui.button("➕ Add a model").clicked() {
                    data.model = Some(ActionModel::default());
                    changed = true;
                }
                return;
            }
            ui.weak("One literal per line, e.g. (holding ?o) or (not (free)).");
            let mut edited = false;
            for (label, text) in [("Preconditions", &mut self.pre), ("Add effects", &mut self.add), ("Delete effects", &mut self.del)] {
                ui.label(label);
                edited |= ui.add(egui::TextEdit::multiline(text).code_editor().desired_rows(2).desired_width(f32::INFINITY)).changed();
            }
            if edited {
                match parse_model(&self.pre, &self.add, &self.del) {
                    Ok(model) => {
                        self.model_error = None;
                        data.model = Some(model);
                        changed = true;
                    }
                    Err(error) => self.model_error = Some(error),
                }
            }
            if let Some(error) = &self.model_error {
                ui.label(RichText::new(format!("⚠ {error}")).color(visuals::ERROR_COLOR));
            }
            if ui.button("🗑 Remove the model").clicked() {
                data.model = None;
                changed = true;
            }
        });
        changed
    }
}

fn call_name_label(kind: &NodeKind) -> &'static str {
    match kind {
        NodeKind::Cbf(_) => "Barrier function",
        NodeKind::SharedControl(_) => "Assistance function",
        NodeKind::HumanAction(_) => "Human task",
        NodeKind::NamedCondition(_) => "Condition",
        _ => "Behaviour",
    }
}

fn parse_lines<T>(text: &str, what: &str, parse: impl Fn(&str) -> Result<T, SourceError>) -> Result<Vec<T>, String> {
    text.lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(index, line)| parse(line.trim()).map_err(|error| format!("{what}, line {}: {error}", index + 1)))
        .collect()
}

fn show_model(ui: &mut Ui, model: &ActionModel) {
    let list = |items: Vec<String>| if items.is_empty() { "—".to_owned() } else { items.join(" ") };
    egui::Grid::new("inferred_model").num_columns(2).show(ui, |ui| {
        ui.weak("pre");
        ui.label(RichText::new(list(model.pre.iter().map(ToString::to_string).collect())).monospace());
        ui.end_row();
        ui.weak("add");
        ui.label(RichText::new(list(model.add.iter().map(ToString::to_string).collect())).monospace());
        ui.end_row();
        ui.weak("del");
        ui.label(RichText::new(list(model.del.iter().map(ToString::to_string).collect())).monospace());
        ui.end_row();
    });
}

/// The fallback's model-inference strategy (Alg 4–6); returns `true` if it changed.
fn fallback_strategy(ui: &mut Ui, data: &mut Node) -> bool {
    let current = data
        .metadata
        .get(FALLBACK_STRATEGY_KEY)
        .and_then(|name| FallbackStrategy::from_name(name))
        .unwrap_or(FallbackStrategy::LeastResistance);
    let name = |strategy: FallbackStrategy| match strategy {
        FallbackStrategy::LeastResistance => "least resistance (Alg 4)",
        FallbackStrategy::MaximumUtility => "maximum utility (Alg 5)",
        FallbackStrategy::RealTime => "real time (Alg 6)",
    };
    let mut changed = false;
    ui.horizontal(|ui| {
        ui.label("Model inference");
        egui::ComboBox::from_id_salt("fallback_strategy").selected_text(name(current)).show_ui(ui, |ui| {
            for (strategy, key) in [
                (FallbackStrategy::LeastResistance, "least_resistance"),
                (FallbackStrategy::MaximumUtility, "maximum_utility"),
                (FallbackStrategy::RealTime, "real_time"),
            ] {
                if ui.selectable_label(current == strategy, name(strategy)).clicked() && current != strategy {
                    if strategy == FallbackStrategy::LeastResistance {
                        data.metadata.remove(FALLBACK_STRATEGY_KEY);
                    } else {
                        data.metadata.insert(FALLBACK_STRATEGY_KEY.to_owned(), key.to_owned());
                    }
                    changed = true;
                }
            }
        });
    });
    changed
}

/// Parses the model editor's three fields (one literal or atom per line).
pub fn parse_model(pre: &str, add: &str, del: &str) -> Result<ActionModel, String> {
    Ok(ActionModel {
        pre: parse_lines(pre, "preconditions", Literal::parse)?.into_iter().collect(),
        add: parse_lines(add, "add effects", ModelAtom::parse)?.into_iter().collect(),
        del: parse_lines(del, "delete effects", ModelAtom::parse)?.into_iter().collect(),
    })
}

/// A layout of `text` with the error's span underlined in red.
fn highlight_error(text: &str, error: Option<&SourceError>, color: Color32) -> LayoutJob {
    let font = FontId::monospace(13.0);
    let normal = TextFormat::simple(font.clone(), color);
    let mut job = LayoutJob::default();
    let Some(error) = error else {
        job.append(text, 0.0, normal);
        return job;
    };
    let start = error.span.start.min(text.len());
    let mut end = error.span.end.clamp(start, text.len());
    if end == start {
        end = text[start..].char_indices().nth(1).map_or(text.len(), |(offset, _)| start + offset);
    }
    let (Some(before), Some(bad), Some(after)) = (text.get(..start), text.get(start..end), text.get(end..)) else {
        job.append(text, 0.0, normal);
        return job;
    };
    job.append(before, 0.0, normal.clone());
    let mut marked = TextFormat::simple(font, visuals::ERROR_COLOR);
    marked.underline = egui::Stroke::new(2.0, visuals::ERROR_COLOR);
    marked.background = visuals::ERROR_COLOR.gamma_multiply(0.18);
    job.append(if bad.is_empty() { " " } else { bad }, 0.0, marked);
    job.append(after, 0.0, normal);
    job
}

/// Kind parameters as grid rows; returns `true` if the kind changed.
fn kind_parameters(ui: &mut Ui, kind: &mut NodeKind, editor: &Editor, node: &Node) -> bool {
    let mut changed = false;
    match kind {
        NodeKind::Sequence { mode } => {
            ui.label("Mode");
            egui::ComboBox::from_id_salt("sequence_mode").selected_text(visuals::kind_title(&NodeKind::Sequence { mode: *mode })).show_ui(
                ui,
                |ui| {
                    for option in [SequenceMode::Memory, SequenceMode::Reactive, SequenceMode::MemoryAcrossFailure] {
                        changed |= ui.selectable_value(mode, option, visuals::kind_title(&NodeKind::Sequence { mode: option })).changed();
                    }
                },
            );
            ui.end_row();
        }
        NodeKind::Fallback { mode } => {
            ui.label("Mode");
            egui::ComboBox::from_id_salt("fallback_mode").selected_text(visuals::kind_title(&NodeKind::Fallback { mode: *mode })).show_ui(
                ui,
                |ui| {
                    for option in [FallbackMode::Memory, FallbackMode::Reactive] {
                        changed |= ui.selectable_value(mode, option, visuals::kind_title(&NodeKind::Fallback { mode: option })).changed();
                    }
                },
            );
            ui.end_row();
        }
        NodeKind::Parallel { success_threshold } => {
            let children = node.children().len().max(1) as u32;
            ui.label("Success threshold m");
            ui.horizontal(|ui| {
                changed |= ui.add(egui::DragValue::new(success_threshold).range(1..=children)).changed();
                ui.weak(format!("of N = {} children", node.children().len()));
            });
            ui.end_row();
        }
        NodeKind::Repeat { times: count } | NodeKind::RetryUntilSuccess { attempts: count } => {
            ui.label(if matches!(node.kind, NodeKind::Repeat { .. }) { "Times" } else { "Attempts" });
            ui.horizontal(|ui| {
                let mut forever = count.is_none();
                if ui.checkbox(&mut forever, "forever").changed() {
                    *count = if forever { None } else { Some(3) };
                    changed = true;
                }
                if let Some(n) = count {
                    changed |= ui.add(egui::DragValue::new(n).range(1..=1_000_000)).changed();
                }
            });
            ui.end_row();
        }
        NodeKind::Timeout { ticks } => {
            ui.label("Timeout (ms)").on_hover_text("Of the cell's simulated time; one tick is one millisecond in a run without a cell");
            changed |= ui.add(egui::DragValue::new(ticks).range(1..=10_000_000)).changed();
            ui.end_row();
        }
        NodeKind::Delta { phase } => {
            ui.label("Phase p");
            ui.horizontal(|ui| {
                changed |= ui.add(egui::TextEdit::singleline(phase).desired_width(110.0)).changed();
                let tree = editor.current_tree();
                let mut phases = vec![umbra_engine::INITIAL_PHASE.to_owned()];
                if let Some(root) = tree.root() {
                    phases.extend(tree.children(root).iter().filter_map(|&child| tree.get(child)?.label.clone()));
                }
                egui::ComboBox::from_id_salt("delta_phase").selected_text("pick").show_ui(ui, |ui| {
                    for option in phases {
                        if ui.selectable_label(*phase == option, &option).clicked() {
                            *phase = option;
                            changed = true;
                        }
                    }
                });
            });
            ui.end_row();
        }
        NodeKind::SubTree { tree, .. } => {
            ui.label("Tree");
            egui::ComboBox::from_id_salt("subtree_name").selected_text(tree.as_str()).show_ui(ui, |ui| {
                for name in editor.document().trees.keys() {
                    if ui.selectable_label(tree == name, name).clicked() {
                        name.clone_into(tree);
                        changed = true;
                    }
                }
            });
            ui.end_row();
        }
        _ => {}
    }
    changed
}

fn document_summary(ui: &mut Ui, editor: &Editor, actions: &mut Vec<Action>) {
    let document = editor.document();
    ui.heading("Document");
    ui.weak("Select a node to edit it. Ctrl-click or drag a box to select several.");
    ui.add_space(8.0);
    ui.label(RichText::new("Trees").strong());
    for (name, tree) in &document.trees {
        ui.horizontal(|ui| {
            let main = document.main_tree_name() == Some(name.as_str());
            let text = format!("{}{name} ({} nodes)", if main { "★ " } else { "" }, tree.len());
            if ui.selectable_label(editor.current_tree_name() == name, text).clicked() {
                actions.push(Action::OpenTree(name.clone()));
            }
        });
    }
    ui.horizontal(|ui| {
        if ui.button("➕ New tree").clicked() {
            actions.push(Action::AddTree);
        }
        if document.main_tree_name() != Some(editor.current_tree_name()) && ui.button("★ Make this the main tree").clicked() {
            actions.push(Action::SetMainTree);
        }
    });
    if let Some(domain) = &document.domain {
        ui.label(format!("Domain: {domain}"));
    }
    if let Some(problem) = &document.problem {
        ui.label(format!("Problem: {problem}"));
    }
    if let Some(source) = document.metadata.get("source") {
        ui.add_space(8.0);
        ui.weak(source);
    }
    sct_view::show(ui, document);
}
