//! [`TreeDocument`] → XML. Plain string building, iterative over the tree (no recursion).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use rustc_hash::{FxHashMap, FxHashSet};

use super::mapping::{self, ARGS, ARGS_JSON, Attr, BTCPP, Context, DESCRIPTION, GENERATED, META, MODEL, NAME, PORTS};
use crate::span::Span;
use crate::tree::{FallbackMode, LeafCall, Node, NodeCategory, NodeId, NodeKind, NodeModelDeclaration, SequenceMode, Tree, TreeDocument};

/// Indentation stops growing after this many levels (keeps pathological depths linear).
const MAX_INDENT_LEVELS: usize = 128;

/// An element to write: tag and attributes in output order.
struct Element {
    tag: String,
    attrs: Vec<(String, String)>,
}

impl Element {
    /// `head` attributes first (in the given order), then `rest` sorted by key, Umbra's own
    /// attributes (`_description`, `_umbra_*`) last.
    fn new(tag: impl Into<String>, head: Vec<(String, String)>, mut rest: Vec<(String, String)>) -> Self {
        rest.sort_by(|(a, _), (b, _)| (mapping::is_generic_reserved(a), a).cmp(&(mapping::is_generic_reserved(b), b)));
        let mut attrs = head;
        attrs.extend(rest);
        Self { tag: tag.into(), attrs }
    }
}

pub(super) fn export(document: &TreeDocument) -> String {
    let tree_names: FxHashSet<String> = document.trees.keys().cloned().collect();
    let generated = generated_declarations(document, &tree_names);
    let mut categories: FxHashMap<String, NodeCategory> = generated.iter().map(|(id, category)| (id.clone(), *category)).collect();
    for (id, declaration) in &document.node_models {
        categories.insert(id.clone(), declaration.category);
    }
    let context = Context { categories: &categories, trees: &tree_names };

    let mut out = String::with_capacity(256 + document.node_count() * 64);
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    open(&mut out, 0, &root_element(document), false);
    for (path, ros_pkg) in includes(document) {
        let mut head = vec![("path".to_owned(), path)];
        if let Some(package) = ros_pkg {
            head.push(("ros_pkg".to_owned(), package));
        }
        open(&mut out, 1, &Element::new("include", head, Vec::new()), true);
    }
    for (name, tree) in &document.trees {
        if tree.origin.is_none() {
            write_tree(&mut out, name, tree, &context);
        }
    }
    write_models(&mut out, &document.node_models, &generated);
    out.push_str("</root>\n");
    out
}

/// `<root>` with `BTCPP_format`, `main_tree_to_execute`, BT.CPP and Umbra attributes.
fn root_element(document: &TreeDocument) -> Element {
    let format = document.metadata.get("btcpp:BTCPP_format").cloned().unwrap_or_else(|| "4".to_owned());
    let mut head = vec![("BTCPP_format".to_owned(), format)];
    if let Some(main) = &document.main_tree {
        head.push(("main_tree_to_execute".to_owned(), main.clone()));
    }
    let mut rest = Vec::new();
    let mut meta = BTreeMap::new();
    for (key, value) in &document.metadata {
        match key.strip_prefix(BTCPP) {
            Some("BTCPP_format") => {}
            Some(attr) if writable_except(attr, &["main_tree_to_execute"]) => rest.push((attr.to_owned(), value.clone())),
            _ => {
                meta.insert(key.clone(), value.clone());
            }
        }
    }
    if let Some(domain) = &document.domain {
        rest.push(("_umbra_domain".to_owned(), domain.clone()));
    }
    if let Some(problem) = &document.problem {
        rest.push(("_umbra_problem".to_owned(), problem.clone()));
    }
    if !document.libraries.is_empty() {
        rest.push(("_umbra_libraries".to_owned(), serde_json::to_string(&document.libraries).unwrap_or_default()));
    }
    push_json(&mut rest, META, &meta);
    Element::new("root", head, rest)
}

/// The document's includes, plus one for every tree origin no include covers.
fn includes(document: &TreeDocument) -> Vec<(String, Option<String>)> {
    let mut list: Vec<(String, Option<String>)> =
        document.includes.iter().map(|include| (include.path.clone(), include.ros_pkg.clone())).collect();
    for tree in document.trees.values() {
        if let Some(origin) = &tree.origin
            && !list.iter().any(|(path, _)| path == origin)
        {
            list.push((origin.clone(), None));
        }
    }
    list
}

/// An attribute name the importer does not consume on its own.
fn writable(key: &str) -> bool {
    mapping::is_xml_name(key) && !mapping::is_generic_reserved(key)
}

/// A metadata key (without `btcpp:`) that can be written as an attribute of an element whose
/// importer consumes `consumed` (and every `_umbra_*` attribute).
fn writable_except(key: &str, consumed: &[&str]) -> bool {
    mapping::is_xml_name(key) && !key.starts_with("_umbra_") && !consumed.contains(&key)
}

fn push_json(attrs: &mut Vec<(String, String)>, key: &str, map: &BTreeMap<String, String>) {
    if !map.is_empty() {
        attrs.push((key.to_owned(), serde_json::to_string(map).unwrap_or_default()));
    }
}

fn write_tree(out: &mut String, name: &str, tree: &Tree, context: &Context<'_>) {
    let mut rest = Vec::new();
    let mut meta = BTreeMap::new();
    for (key, value) in &tree.metadata {
        match key.strip_prefix(BTCPP) {
            Some(attr) if writable_except(attr, &["ID", DESCRIPTION]) => rest.push((attr.to_owned(), value.clone())),
            _ => {
                meta.insert(key.clone(), value.clone());
            }
        }
    }
    if let Some(description) = &tree.description {
        rest.push((DESCRIPTION.to_owned(), description.clone()));
    }
    push_json(&mut rest, META, &meta);
    let element = Element::new("BehaviorTree", vec![("ID".to_owned(), name.to_owned())], rest);
    let Some(root) = tree.root() else {
        open(out, 1, &element, true);
        return;
    };
    open(out, 1, &element, false);
    let mut stack = vec![Step::Open(root, 2)];
    while let Some(step) = stack.pop() {
        match step {
            Step::Open(id, depth) => {
                let Some(node) = tree.get(id) else { continue };
                let children = tree.children(id);
                let element = node_element(node, children.len(), context);
                if children.is_empty() {
                    open(out, depth, &element, true);
                } else {
                    open(out, depth, &element, false);
                    stack.push(Step::Close(element.tag, depth));
                    stack.extend(children.iter().rev().map(|&child| Step::Open(child, depth + 1)));
                }
            }
            Step::Close(tag, depth) => close(out, depth, &tag),
        }
    }
    close(out, 1, "BehaviorTree");
}

/// One step of the iterative tree writer.
enum Step {
    /// Write the node at this depth (and schedule its children).
    Open(NodeId, usize),
    /// Write the end tag at this depth.
    Close(String, usize),
}

/// The element of one node: tag, `ID`/`name` first, then parameters, ports and Umbra fields.
fn node_element(node: &Node, children: usize, context: &Context<'_>) -> Element {
    let mut head = Vec::new();
    let mut rest = Vec::new();
    let mut meta = BTreeMap::new();
    let label = node.label.as_ref().map(|label| (NAME.to_owned(), label.clone()));
    let tag: String = match &node.kind {
        NodeKind::SubTree { tree, ports } => {
            head.push(("ID".to_owned(), tree.clone()));
            rest.extend(port_attrs(ports, true, false));
            meta.clone_from(&node.metadata);
            "SubTree".to_owned()
        }
        NodeKind::HumanAction(call) | NodeKind::SharedControl(call) | NodeKind::Cbf(call) => {
            head.push(("ID".to_owned(), call.name.clone()));
            rest.extend(call_attrs(call, true));
            meta.clone_from(&node.metadata);
            match &node.kind {
                NodeKind::HumanAction(_) => "HumanAction",
                NodeKind::SharedControl(_) => "SharedControl",
                _ => "ControlBarrier",
            }
            .to_owned()
        }
        NodeKind::Action(call) | NodeKind::NamedCondition(call) | NodeKind::CustomDecorator(call) | NodeKind::CustomControl(call) => {
            meta.clone_from(&node.metadata);
            let short = call_attrs(call, false);
            if reads_back(&call.name, &short, children, &node.kind, context) {
                rest.extend(short);
                call.name.clone()
            } else {
                head.push(("ID".to_owned(), call.name.clone()));
                rest.extend(call_attrs(call, true));
                match &node.kind {
                    NodeKind::Action(_) => "Action",
                    NodeKind::NamedCondition(_) => "Condition",
                    NodeKind::CustomDecorator(_) => "Decorator",
                    _ => "Control",
                }
                .to_owned()
            }
        }
        kind => {
            let (tag, params) = modelled(kind, node, children);
            for (key, value) in &node.metadata {
                match key.strip_prefix(BTCPP) {
                    Some("failure_count") if tag == "Parallel" => {}
                    Some(attr) if writable(attr) && writable_except(attr, mapping::params_of(tag)) => {
                        rest.push((attr.to_owned(), value.clone()));
                    }
                    _ => {
                        meta.insert(key.clone(), value.clone());
                    }
                }
            }
            rest.extend(params);
            tag.to_owned()
        }
    };
    head.extend(label);
    if let Some(description) = &node.description {
        rest.push((DESCRIPTION.to_owned(), description.clone()));
    }
    if let Some(model) = &node.model {
        rest.push((MODEL.to_owned(), serde_json::to_string(model).unwrap_or_default()));
    }
    push_json(&mut rest, META, &meta);
    Element::new(tag, head, rest)
}

/// Tag and parameter attributes of the kinds that are not calls or subtrees.
fn modelled(kind: &NodeKind, node: &Node, children: usize) -> (&'static str, Vec<(String, String)>) {
    let count = |value: Option<u32>| value.map_or_else(|| "-1".to_owned(), |n| n.to_string());
    match kind {
        NodeKind::Sequence { mode: SequenceMode::Memory } => ("Sequence", Vec::new()),
        NodeKind::Sequence { mode: SequenceMode::Reactive } => ("ReactiveSequence", Vec::new()),
        NodeKind::Sequence { mode: SequenceMode::MemoryAcrossFailure } => ("SequenceWithMemory", Vec::new()),
        NodeKind::Fallback { mode: FallbackMode::Memory } => ("Fallback", Vec::new()),
        NodeKind::Fallback { mode: FallbackMode::Reactive } => ("ReactiveFallback", Vec::new()),
        NodeKind::Parallel { success_threshold } => {
            let failure = node.metadata.get("btcpp:failure_count").cloned().unwrap_or_else(|| {
                let n = i64::try_from(children).unwrap_or(i64::MAX);
                (n - i64::from(*success_threshold) + 1).to_string()
            });
            ("Parallel", vec![("success_count".to_owned(), success_threshold.to_string()), ("failure_count".to_owned(), failure)])
        }
        NodeKind::Inverter => ("Inverter", Vec::new()),
        NodeKind::ForceSuccess => ("ForceSuccess", Vec::new()),
        NodeKind::ForceFailure => ("ForceFailure", Vec::new()),
        NodeKind::Repeat { times } => ("Repeat", vec![("num_cycles".to_owned(), count(*times))]),
        NodeKind::RetryUntilSuccess { attempts } => ("RetryUntilSuccessful", vec![("num_attempts".to_owned(), count(*attempts))]),
        NodeKind::Timeout { ticks } => ("Timeout", vec![("msec".to_owned(), ticks.to_string())]),
        NodeKind::Delta { phase } => ("Delta", vec![("phase".to_owned(), phase.clone())]),
        NodeKind::Condition { formula } => ("FolCondition", vec![("formula".to_owned(), formula.clone())]),
        _ => ("DynamicSequence", Vec::new()),
    }
}

/// Attributes of a leaf call: `args` (or `_umbra_args`), ports (or `_umbra_ports`).
fn call_attrs(call: &LeafCall, uses_id: bool) -> Vec<(String, String)> {
    let mut attrs = port_attrs(&call.ports, uses_id, true);
    if !call.args.is_empty() {
        if (call.args.len() == 1 && call.args.first().is_some_and(String::is_empty)) || call.args.iter().any(|a| a.contains(';')) {
            attrs.push((ARGS_JSON.to_owned(), serde_json::to_string(&call.args).unwrap_or_default()));
        } else {
            attrs.push((ARGS.to_owned(), call.args.join(";")));
        }
    }
    attrs
}

/// Ports as attributes; those whose names are reserved or not XML names go to `_umbra_ports`.
fn port_attrs(ports: &BTreeMap<String, String>, uses_id: bool, is_call: bool) -> Vec<(String, String)> {
    let mut attrs = Vec::with_capacity(ports.len());
    let mut extra = BTreeMap::new();
    for (key, value) in ports {
        if writable(key) && !(uses_id && key == "ID") && !(is_call && key == ARGS) {
            attrs.push((key.clone(), value.clone()));
        } else {
            extra.insert(key.clone(), value.clone());
        }
    }
    push_json(&mut attrs, PORTS, &extra);
    attrs
}

/// `true` if `<name attrs…>` with `children` children imports as `kind` again.
fn reads_back(name: &str, attrs: &[(String, String)], children: usize, kind: &NodeKind, context: &Context<'_>) -> bool {
    if !mapping::is_xml_name(name) || mapping::is_structural_tag(name) {
        return false;
    }
    let attrs: Vec<Attr<'_>> =
        attrs.iter().map(|(key, value)| Attr { key: key.as_str(), value: value.clone(), span: Span::default() }).collect();
    mapping::build_kind(name, attrs, children, context).is_ok_and(|built| built.kind == *kind && built.metadata.is_empty())
}

/// Declarations for node types used in written trees that are neither built in nor declared.
fn generated_declarations(document: &TreeDocument, tree_names: &FxHashSet<String>) -> BTreeMap<String, NodeCategory> {
    let mut generated = BTreeMap::new();
    for tree in document.trees.values().filter(|tree| tree.origin.is_none()) {
        for id in tree.depth_first_from_root() {
            let Some(node) = tree.get(id) else { continue };
            let (name, category) = match &node.kind {
                NodeKind::HumanAction(_) => ("HumanAction", NodeCategory::Action),
                NodeKind::SharedControl(_) => ("SharedControl", NodeCategory::Action),
                NodeKind::Cbf(_) => ("ControlBarrier", NodeCategory::Action),
                NodeKind::DynamicSequence => ("DynamicSequence", NodeCategory::Control),
                NodeKind::Delta { .. } => ("Delta", NodeCategory::Decorator),
                NodeKind::Condition { .. } => ("FolCondition", NodeCategory::Condition),
                kind => match (kind.call(), mapping::call_category(kind)) {
                    (Some(call), Some(category))
                        if mapping::is_xml_name(&call.name)
                            && !mapping::is_special_tag(&call.name)
                            && !mapping::is_structural_tag(&call.name)
                            && mapping::builtin_category(&call.name).is_none()
                            && !tree_names.contains(&call.name) =>
                    {
                        (call.name.as_str(), category)
                    }
                    _ => continue,
                },
            };
            if !document.node_models.contains_key(name) && !generated.contains_key(name) {
                generated.insert(name.to_owned(), category);
            }
        }
    }
    generated
}

fn write_models(out: &mut String, models: &BTreeMap<String, NodeModelDeclaration>, generated: &BTreeMap<String, NodeCategory>) {
    if models.is_empty() && generated.is_empty() {
        return;
    }
    open(out, 1, &Element::new("TreeNodesModel", Vec::new(), Vec::new()), false);
    let mut ids: Vec<&String> = models.keys().chain(generated.keys()).collect();
    ids.sort();
    ids.dedup();
    for id in ids {
        let head = vec![("ID".to_owned(), id.clone())];
        if let Some(declaration) = models.get(id) {
            let rest: Vec<(String, String)> = declaration
                .attributes
                .iter()
                .filter(|(key, _)| mapping::is_xml_name(key) && *key != "ID" && *key != GENERATED)
                .map(|(key, value)| (key.clone(), value.clone()))
                .collect();
            let element = Element::new(declaration.category.element_name(), head, rest);
            let ports: Vec<_> = declaration.ports.iter().filter(|port| mapping::is_xml_name(&port.direction)).collect();
            if ports.is_empty() {
                open(out, 2, &element, true);
                continue;
            }
            open(out, 2, &element, false);
            for port in ports {
                let name = port.attributes.get(NAME).map(|name| (NAME.to_owned(), name.clone()));
                let rest = port
                    .attributes
                    .iter()
                    .filter(|(key, _)| mapping::is_xml_name(key) && *key != NAME)
                    .map(|(key, value)| (key.clone(), value.clone()))
                    .collect();
                let element = Element::new(port.direction.clone(), name.into_iter().collect(), rest);
                if port.description.is_empty() {
                    open(out, 3, &element, true);
                } else {
                    indent(out, 3);
                    start_tag(out, &element);
                    out.push('>');
                    escape_into(out, &port.description, false);
                    let _ = writeln!(out, "</{}>", element.tag);
                }
            }
            close(out, 2, declaration.category.element_name());
        } else if let Some(category) = generated.get(id) {
            let element = Element::new(category.element_name(), head, vec![(GENERATED.to_owned(), "true".to_owned())]);
            open(out, 2, &element, true);
        }
    }
    close(out, 1, "TreeNodesModel");
}

fn indent(out: &mut String, depth: usize) {
    for _ in 0..depth.min(MAX_INDENT_LEVELS) {
        out.push_str("  ");
    }
}

fn start_tag(out: &mut String, element: &Element) {
    out.push('<');
    out.push_str(&element.tag);
    for (key, value) in &element.attrs {
        out.push(' ');
        out.push_str(key);
        out.push_str("=\"");
        escape_into(out, value, true);
        out.push('"');
    }
}

fn open(out: &mut String, depth: usize, element: &Element, self_closing: bool) {
    indent(out, depth);
    start_tag(out, element);
    out.push_str(if self_closing { "/>\n" } else { ">\n" });
}

fn close(out: &mut String, depth: usize, tag: &str) {
    indent(out, depth);
    let _ = writeln!(out, "</{tag}>");
}

/// Escapes `&`, `<`, `>` (and in attributes `"` and whitespace other than space, which XML
/// parsers would normalise) and control characters as references.
fn escape_into(out: &mut String, text: &str, attribute: bool) {
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' if attribute => out.push_str("&quot;"),
            '\n' | '\t' if !attribute => out.push(c),
            c if u32::from(c) < 0x20 || c == '\u{7f}' => {
                let _ = write!(out, "&#{};", u32::from(c));
            }
            c => out.push(c),
        }
    }
}
