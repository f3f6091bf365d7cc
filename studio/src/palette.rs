//! The palette: every kind of node the user can add — built-in controls, decorators and leaves,
//! the thesis extensions (DSN, HAN, SCAN, δ, CBF), the actions and predicates of the document's
//! domain, SubTree references to the document's other trees — with type-to-search. Click an
//! entry to add it at the selection, or drag it onto the canvas or onto a node.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use egui::{Color32, Id, LayerId, Order, RichText, Sense, Ui};
use rustc_hash::{FxHashMap, FxHashSet};
use umbra_engine::tree::{FallbackMode, LeafCall, SequenceMode};
use umbra_engine::{ActionModel, KnowledgeBase, Node, NodeKind, Tree, TreeDocument};

use crate::actions::{Action, PaletteDrag};
use crate::visuals;

/// The id of the palette's search field (for Ctrl+F).
pub const SEARCH_ID: &str = "umbra_palette_search";

/// Palette sections.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Category {
    /// Sequence, fallback, parallel.
    Control,
    /// Inverter, repeat, retry, …
    Decorator,
    /// Conditions and actions.
    Leaf,
    /// Thesis extensions: DSN, HAN, SCAN, δ, CBF.
    Extension,
    /// Actions and predicates of the document's domain.
    Domain,
    /// References to the document's other trees.
    SubTree,
    /// Behaviours of a learned node-library file.
    Library,
    /// Libraries, subtrees and trees of the World Wide Lab store.
    Store,
}

impl Category {
    fn title(self) -> &'static str {
        match self {
            Self::Control => "Control",
            Self::Decorator => "Decorators",
            Self::Leaf => "Conditions & actions",
            Self::Extension => "Human–robot & safety (thesis)",
            Self::Domain => "Domain: actions & predicates",
            Self::SubTree => "SubTrees of this document",
            Self::Library => "Learned node library",
            Self::Store => "WWL store: libraries & subtrees",
        }
    }
}

/// One palette entry.
#[derive(Clone, Debug, PartialEq)]
pub struct PaletteEntry {
    /// Its section.
    pub category: Category,
    /// The button text.
    pub title: String,
    /// The tooltip: what the node does, its model or its reliability.
    pub detail: String,
    /// What is inserted.
    pub tree: Tree,
    /// Trees `tree` references, added with it.
    pub extra_trees: Vec<(String, Tree)>,
    /// The `libraries` entry `tree` builds on (a store version), added to the document with it.
    pub library: Option<String>,
}

impl PaletteEntry {
    /// An entry inserting `node`.
    pub fn new(category: Category, title: &str, detail: &str, node: Node) -> Self {
        let mut tree = Tree::new();
        let _ = tree.set_root(node);
        Self { category, title: title.to_owned(), detail: detail.to_owned(), tree, extra_trees: Vec::new(), library: None }
    }

    /// What clicking or dragging the entry inserts.
    pub fn drag(&self) -> PaletteDrag {
        PaletteDrag {
            title: self.title.clone(),
            tree: self.tree.clone(),
            extra_trees: self.extra_trees.clone(),
            library: self.library.clone(),
        }
    }

    fn kind(&self) -> Option<&NodeKind> {
        self.tree.root().and_then(|root| self.tree.get(root)).map(|node| &node.kind)
    }

    /// `true` if every word of `query` occurs in the title or detail (case-insensitive).
    pub fn matches(&self, query: &str) -> bool {
        let haystack = format!("{} {} {}", self.title, self.detail, self.kind().map_or("", NodeKind::type_name)).to_lowercase();
        query.to_lowercase().split_whitespace().all(|word| haystack.contains(word))
    }
}

fn call(name: &str) -> LeafCall {
    LeafCall::new(name, &[])
}

/// The built-in entries (controls, decorators, leaves, thesis extensions).
pub fn builtin_entries() -> Vec<PaletteEntry> {
    use Category::{Control, Decorator, Extension, Leaf};
    let entry = |category, title: &str, detail: &str, kind| PaletteEntry::new(category, title, detail, Node::new(kind));
    vec![
        entry(
            Control,
            "Sequence",
            "Ticks children in order; succeeds when all succeed (resumes a running child)",
            NodeKind::Sequence { mode: SequenceMode::Memory },
        ),
        entry(
            Control,
            "Reactive sequence",
            "Re-checks every child from the first on each tick; halts a running child when an earlier one fails",
            NodeKind::Sequence { mode: SequenceMode::Reactive },
        ),
        entry(
            Control,
            "Sequence with memory",
            "Like Sequence, but a failed child is retried instead of restarting from the first",
            NodeKind::Sequence { mode: SequenceMode::MemoryAcrossFailure },
        ),
        entry(Control, "Fallback", "Tries children in order until one does not fail", NodeKind::Fallback { mode: FallbackMode::Memory }),
        entry(
            Control,
            "Reactive fallback",
            "Re-tries from the first child on every tick",
            NodeKind::Fallback { mode: FallbackMode::Reactive },
        ),
        entry(Control, "Parallel", "Ticks all children; succeeds when at least m succeed", NodeKind::Parallel { success_threshold: 1 }),
        entry(Decorator, "Inverter", "Swaps SUCCESS and FAILURE", NodeKind::Inverter),
        entry(Decorator, "Repeat", "Repeats the child until it succeeded n times", NodeKind::Repeat { times: Some(3) }),
        entry(
            Decorator,
            "Retry until success",
            "Re-ticks a failing child up to n times",
            NodeKind::RetryUntilSuccess { attempts: Some(3) },
        ),
        entry(Decorator, "Force success", "Turns FAILURE into SUCCESS", NodeKind::ForceSuccess),
        entry(Decorator, "Force failure", "Turns SUCCESS into FAILURE", NodeKind::ForceFailure),
        entry(Decorator, "Timeout", "Fails and halts the child if it still runs after n milliseconds", NodeKind::Timeout { ticks: 5000 }),
        entry(
            Leaf,
            "Condition (logic)",
            "A first-order-logic condition over the knowledge base, e.g. (and (free) (has red))",
            NodeKind::Condition { formula: "(and)".to_owned() },
        ),
        entry(
            Leaf,
            "Condition (named)",
            "A condition computed by a registered behaviour (BehaviorTree.CPP style)",
            NodeKind::NamedCondition(call("IsReady")),
        ),
        entry(Leaf, "Action", "A robot action: a registered behaviour, optionally with a PDDL model", NodeKind::Action(call("do_task"))),
        entry(Leaf, "Always success", "An action that succeeds at once", NodeKind::Action(call("AlwaysSuccess"))),
        entry(Leaf, "Always failure", "An action that fails at once", NodeKind::Action(call("AlwaysFailure"))),
        entry(
            Extension,
            "Dynamic sequence (DSN)",
            "A sequence whose children are reordered at run time from their action models (thesis §6.2)",
            NodeKind::DynamicSequence,
        ),
        entry(
            Extension,
            "Human action (HAN)",
            "Waits (PAUSED) while the human co-worker does a task, until its expected effects appear (thesis §6.3.3)",
            NodeKind::HumanAction(call("human_task")),
        ),
        entry(
            Extension,
            "Shared control (SCAN)",
            "Applies an assistance function to the operator's input: identity, restrict_axes(x z), project_to(target), rotate_around(pivot, axis), scale(k) (thesis §6.4.3)",
            NodeKind::SharedControl(call("identity")),
        ),
        phase_template(),
        entry(
            Extension,
            "δ phase decorator",
            "Succeeds while the task is in the given phase and the child condition holds (PHAST trees, thesis §6.4.4)",
            NodeKind::Delta { phase: umbra_engine::INITIAL_PHASE.to_owned() },
        ),
        entry(
            Extension,
            "Safety barrier (CBF)",
            "Succeeds while the control barrier function h(x) ≥ 0 (thesis §4.3.2)",
            NodeKind::Cbf(call("barrier")),
        ),
    ]
}

/// A PHAST phase to fill in (Fig 6.11): a sequence labelled with the phase's name, a fallback
/// of δ nodes (here one, entered from p0 while its condition holds) and its SCANs.
fn phase_template() -> PaletteEntry {
    use umbra_engine::tree::build::{NodeSpec, decorate, fallback, sequence};
    let delta = decorate(
        NodeKind::Delta { phase: umbra_engine::INITIAL_PHASE.to_owned() },
        NodeSpec::new(NodeKind::Condition { formula: "(and)".to_owned() }),
    );
    let tree = sequence([fallback([delta]), NodeSpec::new(NodeKind::SharedControl(call("identity")))]).label("phase").build();
    PaletteEntry {
        category: Category::Extension,
        title: "PHAST phase (template)".to_owned(),
        detail: "A phase of a PHAST tree (thesis Fig 6.11): rename it, give each δ the phase it comes from and its condition, then its SCANs; put phases under a fallback root marked umbra:phast".to_owned(),
        tree,
        extra_trees: Vec::new(),
        library: None,
    }
}

fn model_text(model: &ActionModel) -> String {
    let list = |items: Vec<String>| if items.is_empty() { "—".to_owned() } else { items.join(" ") };
    format!(
        "pre: {}\nadd: {}\ndel: {}",
        list(model.pre.iter().map(ToString::to_string).collect()),
        list(model.add.iter().map(ToString::to_string).collect()),
        list(model.del.iter().map(ToString::to_string).collect()),
    )
}

/// With more distinct action calls than this, the palette offers each action name once.
pub const MAX_GROUND_ACTIONS: usize = 40;

/// Entries for the document's domain (actions with their models, predicates of models and of
/// the KB) and SubTree references to its other trees.
pub fn document_entries(document: &TreeDocument, kb: &KnowledgeBase, current_tree: &str) -> Vec<PaletteEntry> {
    // One pass without formatting: the studio rebuilds these after every edit.
    let mut distinct_calls: FxHashSet<&LeafCall> = FxHashSet::default();
    let mut first_of_call: Vec<(&LeafCall, &Node)> = Vec::new();
    let mut first_of_name: FxHashMap<&str, &Node> = FxHashMap::default();
    let mut model_predicates: BTreeSet<(&str, usize)> = BTreeSet::new();
    for tree in document.trees.values() {
        for (_, node) in tree.iter() {
            if let NodeKind::Action(call) = &node.kind {
                if distinct_calls.len() <= MAX_GROUND_ACTIONS && distinct_calls.insert(call) {
                    first_of_call.push((call, node));
                }
                first_of_name.entry(call.name.as_str()).or_insert(node);
            }
            if let Some(model) = &node.model {
                for atom in model.pre.iter().map(|literal| &literal.atom).chain(&model.add).chain(&model.del) {
                    model_predicates.insert((atom.predicate.as_str(), atom.args.len()));
                }
            }
        }
    }
    let mut predicates: BTreeSet<(String, usize)> = model_predicates.into_iter().map(|(name, arity)| (name.to_owned(), arity)).collect();
    for (predicate, args) in kb.true_atoms() {
        predicates.insert((predicate, args.len()));
    }
    // A large tree has many ground calls of few actions: then offer each action once, as it is
    // first used.
    let actions: BTreeMap<String, &Node> = if distinct_calls.len() > MAX_GROUND_ACTIONS {
        first_of_name.into_iter().map(|(name, node)| (name.to_owned(), node)).collect()
    } else {
        let mut by_call = BTreeMap::new();
        for (call, node) in first_of_call {
            by_call.entry(call.to_string()).or_insert(node);
        }
        by_call
    };
    let actions = actions.into_iter().map(|(title, node)| {
        let mut copy = Node::new(node.kind.clone());
        copy.label.clone_from(&node.label);
        copy.description.clone_from(&node.description);
        copy.model.clone_from(&node.model);
        (title, copy)
    });
    let mut entries = Vec::new();
    for (title, node) in actions {
        let detail = match &node.model {
            Some(model) => format!("{}\n{}", node.description.clone().unwrap_or_default(), model_text(model)).trim().to_owned(),
            None => node.description.clone().unwrap_or_else(|| "no model".to_owned()),
        };
        entries.push(PaletteEntry::new(Category::Domain, &title, &detail, node));
    }
    for (predicate, arity) in predicates {
        let args: Vec<String> = (0..arity).map(|i| format!("?x{}", i + 1)).collect();
        let formula = if args.is_empty() { format!("({predicate})") } else { format!("({predicate} {})", args.join(" ")) };
        let node = Node::new(NodeKind::Condition { formula: formula.clone() });
        entries.push(PaletteEntry::new(Category::Domain, &formula, "a condition on this predicate; replace the ?variables", node));
    }
    for name in document.trees.keys().filter(|name| *name != current_tree) {
        let node = Node::new(NodeKind::SubTree { tree: name.clone(), ports: BTreeMap::new() });
        entries.push(PaletteEntry::new(Category::SubTree, &format!("SubTree {name}"), "runs the tree of this name here", node));
    }
    entries
}

fn reliability_text(reliability: &umbra_library::library::Reliability) -> String {
    let mut text = format!(
        "reliability: {} occurrences in {} demonstrations; precondition learned from {} positive / {} negative samples, effects from {}",
        reliability.occurrences,
        reliability.demonstrations,
        reliability.precondition_samples[0],
        reliability.precondition_samples[1],
        reliability.effect_samples
    );
    if let Some(accuracy) = reliability.precondition_balanced_accuracy {
        let _ = write!(text, "; precondition balanced accuracy {accuracy:.2}");
    }
    if let Some(r2) = reliability.effect_r2_mean {
        let _ = write!(text, "; effect R² {r2:.2}");
    }
    text
}

/// Entries for a learned node library: its behaviours (trees, with the sub-patterns they
/// reference) and its atomic actions, each with its model and reliability.
pub fn library_entries(library: &umbra_library::library::LibraryFile) -> Vec<PaletteEntry> {
    let mut entries = Vec::new();
    for entry in &library.entries {
        let mut document = entry.tree.clone();
        let Some(main) = document.main_tree_name().map(str::to_owned) else { continue };
        let Some(tree) = document.trees.remove(&main) else { continue };
        let detail = format!(
            "{} ({:?} of domain {})\nprecondition: {}\n{}\n{}",
            entry.name,
            entry.kind,
            entry.domain,
            entry.model.precondition,
            model_text(&entry.model.strips),
            reliability_text(&entry.reliability)
        );
        let extra_trees = document.trees.into_iter().collect();
        entries.push(PaletteEntry { category: Category::Library, title: entry.title.clone(), detail, tree, extra_trees, library: None });
    }
    for action in &library.actions {
        let node = Node::new(NodeKind::Action(LeafCall::new(&action.name, &[]))).with_model(action.model.strips.clone());
        let detail = format!(
            "atomic action of domain {}\nprecondition: {}\n{}\n{}",
            action.domain,
            action.model.precondition,
            model_text(&action.model.strips),
            reliability_text(&action.reliability)
        );
        entries.push(PaletteEntry::new(Category::Library, &action.name, &detail, node));
    }
    entries
}

/// Entries for a PDDL domain: each action (its parameters as `?variables` to replace, and its
/// STRIPS model when it has one) and each predicate as a condition.
pub fn domain_entries(domain: &umbra_engine::pddl::Domain) -> Vec<PaletteEntry> {
    let mut entries = Vec::new();
    let typed = |parameters: &[umbra_engine::logic::TypedVariable]| -> String {
        parameters
            .iter()
            .map(|p| if p.types.is_empty() { p.name.clone() } else { format!("{} - {}", p.name, p.types.join("|")) })
            .collect::<Vec<_>>()
            .join(" ")
    };
    let names =
        domain.actions.iter().map(|a| (&a.name, &a.parameters)).chain(domain.durative_actions.iter().map(|a| (&a.name, &a.parameters)));
    for (name, parameters) in names {
        let args: Vec<&str> = parameters.iter().map(|p| p.name.as_str()).collect();
        let mut node = Node::new(NodeKind::Action(LeafCall::new(name, &args)));
        let model = umbra_engine::pddl::schema_model(domain, name).ok();
        let detail = match &model {
            Some(model) => format!("PDDL action of `{}` ({})\n{}", domain.name, typed(parameters), model_text(model)),
            None => format!(
                "PDDL action of `{}` ({}); its model is not STRIPS, so the analysis reads it from the domain",
                domain.name,
                typed(parameters)
            ),
        };
        node.model = model;
        let title = if args.is_empty() { name.clone() } else { format!("{name}({})", args.join(", ")) };
        entries.push(PaletteEntry::new(Category::Domain, &title, &detail, node));
    }
    for predicate in &domain.predicates {
        let args: Vec<&str> = predicate.parameters.iter().map(|p| p.name.as_str()).collect();
        let formula = if args.is_empty() { format!("({})", predicate.name) } else { format!("({} {})", predicate.name, args.join(" ")) };
        let detail =
            format!("predicate of `{}` ({}); a condition on it — replace the ?variables", domain.name, typed(&predicate.parameters));
        entries.push(PaletteEntry::new(Category::Domain, &formula, &detail, Node::new(NodeKind::Condition { formula: formula.clone() })));
    }
    entries
}

/// Palette state kept between frames.
#[derive(Default)]
pub struct Palette {
    /// The search text.
    pub query: String,
}

impl Palette {
    /// Shows the palette; returns insert actions.
    pub fn show(&mut self, ui: &mut Ui, entries: &[PaletteEntry], actions: &mut Vec<Action>) {
        ui.add_space(4.0);
        let response = ui
            .horizontal(|ui| {
                let label = ui.label("🔍");
                let search = egui::TextEdit::singleline(&mut self.query)
                    .id(Id::unique(SEARCH_ID))
                    .hint_text("Search nodes (Ctrl+F)")
                    .desired_width(f32::INFINITY);
                ui.add(search).labelled_by(label.id)
            })
            .inner;
        if response.has_focus() && ui.input(|input| input.key_pressed(egui::Key::Escape)) {
            self.query.clear();
        }
        let query = self.query.trim().to_owned();
        let matching: Vec<&PaletteEntry> = entries.iter().filter(|entry| query.is_empty() || entry.matches(&query)).collect();
        if response.lost_focus()
            && ui.input(|input| input.key_pressed(egui::Key::Enter))
            && let Some(first) = matching.first()
        {
            actions.push(Action::Insert(first.drag(), None));
        }
        ui.add_space(4.0);
        egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
            if matching.is_empty() {
                ui.weak(format!("No node matches “{query}”."));
            }
            let mut category = None;
            for entry in matching {
                if category != Some(entry.category) {
                    category = Some(entry.category);
                    ui.add_space(6.0);
                    ui.label(RichText::new(entry.category.title()).small().strong().color(ui.visuals().weak_text_color()));
                }
                entry_button(ui, entry, actions);
            }
            ui.add_space(8.0);
        });
        if let Some(payload) = egui::DragAndDrop::payload::<PaletteDrag>(ui.ctx())
            && let Some(pointer) = ui.input(|input| input.pointer.hover_pos())
        {
            let painter = ui.ctx().layer_painter(LayerId::new(Order::Tooltip, Id::unique("palette_drag")));
            let galley = painter.layout_no_wrap(format!("➕ {}", payload.title), egui::FontId::proportional(13.0), Color32::WHITE);
            let rect = egui::Rect::from_min_size(pointer + egui::vec2(14.0, 10.0), galley.size() + egui::vec2(12.0, 6.0));
            painter.rect_filled(rect, 4.0, Color32::from_rgba_unmultiplied(0x2f, 0x6f, 0xd6, 230));
            painter.galley(rect.min + egui::vec2(6.0, 3.0), galley, Color32::WHITE);
        }
    }
}

fn entry_button(ui: &mut Ui, entry: &PaletteEntry, actions: &mut Vec<Action>) {
    let style = entry.kind().map(visuals::kind_style);
    let (icon, color) = style.map_or(("•", ui.visuals().text_color()), |style| (style.icon, style.color));
    let text = egui::text::LayoutJob::default();
    let mut job = text;
    job.append(&format!("{icon}  "), 0.0, egui::TextFormat::simple(egui::FontId::proportional(14.0), color));
    job.append(&entry.title, 0.0, egui::TextFormat::simple(egui::FontId::proportional(14.0), ui.visuals().text_color()));
    let button = egui::Button::new(job).frame(false).min_size(egui::vec2(ui.available_width(), 22.0));
    let response = ui.add(button).interact(Sense::click_and_drag());
    response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, &entry.title));
    let response = response.on_hover_ui(|ui| {
        ui.set_max_width(320.0);
        ui.strong(&entry.title);
        ui.label(&entry.detail);
        ui.weak("Click to add at the selection, or drag onto the canvas.");
    });
    if response.drag_started() {
        egui::DragAndDrop::set_payload(ui.ctx(), entry.drag());
    }
    if response.clicked() {
        actions.push(Action::Insert(entry.drag(), None));
    }
}
