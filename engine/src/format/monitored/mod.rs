//! The tree a running BehaviorTree.CPP process shows its monitors: the XML its
//! `WriteTreeToXML(tree, add_metadata = true, …)` writes, which Groot2's live monitor downloads
//! (`FULLTREE`) and `FileLogger2` embeds in every `.btlog` ([`super::btlog`]).
//!
//! That XML describes the *instantiated* tree: every node carries its run-time `_uid`, and there
//! is one `<BehaviorTree>` per tree *instance* — a tree used by two SubTree nodes appears twice,
//! with the same `ID`, each with the `_fullpath` of its instance (`Step::3`, or the SubTree's
//! `name`), and each SubTree node names its instance by the same `_fullpath`. The ordinary
//! reader refuses such a file (a tree name defined twice), and a monitor needs the other
//! direction anyway: from a uid to a node it can colour.
//!
//! [`read_monitored_tree`] therefore gives every instance a tree of its own in a
//! [`TreeDocument`]: the main tree keeps its `ID`, an instance is named by its `_fullpath`
//! (made unique if it collides with another name), and SubTree nodes point to their instance's
//! tree. The rewritten XML goes through the one BT.CPP reader ([`super::btcpp::import_xml`]), so
//! the monitored document is exactly what the studio shows and checks for any other file, and
//! each uid is matched to the node the reader made of its element by the element's position.

use std::collections::BTreeMap;

use quick_xml::Reader;
use quick_xml::Writer;
use quick_xml::events::{BytesStart, Event};
use rustc_hash::FxHashMap;
use thiserror::Error;

mod wire;
mod write;

pub use wire::{MonitorHook, MonitorPhase, MonitorUpdate, UnlockRequest};
pub use write::{InstanceRef, write_monitored_tree};

use super::btcpp::{NoIncludes, XmlError, import_xml};
use crate::limits::Limits;
use crate::span::LineCol;
use crate::tree::{NodeId, TreeDocument};

/// A monitored tree: the document made of the XML and where each uid is in it.
#[derive(Clone, Debug, PartialEq)]
pub struct MonitoredTree {
    /// The XML as the process sent or logged it.
    pub xml: String,
    /// One tree per tree instance (see the module documentation); the main tree is the first
    /// `<BehaviorTree>`.
    pub document: TreeDocument,
    /// Every node of the XML with a `_uid`, by uid.
    pub nodes: BTreeMap<u16, MonitoredNode>,
}

/// A node of the monitored tree, by its `_uid`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MonitoredNode {
    /// The element's tag (`Sequence`, `SubTree`, an action's ID, …; generic `<Action ID>`-style
    /// elements give their `ID`).
    pub kind: String,
    /// Its `name` attribute, if any.
    pub name: Option<String>,
    /// The `_fullpath` of the tree instance it belongs to (`""` for the main tree, `Step::3` for
    /// the instance of SubTree node 3).
    pub tree_path: String,
    /// The tree of [`MonitoredTree::document`] that holds it.
    pub tree: String,
    /// The node in that tree.
    pub node: NodeId,
}

/// Why a monitored tree could not be read.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum MonitoredTreeError {
    /// The XML is not well formed or breaks the monitor's conventions (a missing or repeated
    /// uid, a SubTree naming no instance).
    #[error("{0}")]
    Xml(String),
    /// The BT.CPP reader refused the rewritten tree.
    #[error(transparent)]
    Import(#[from] XmlError),
}

/// Reads the XML a BT.CPP process sends to monitors or logs (see the module documentation),
/// within `limits`.
pub fn read_monitored_tree(xml: &str, limits: &Limits) -> Result<MonitoredTree, MonitoredTreeError> {
    limits.check_bytes(|| "the monitored tree".to_owned(), xml.len()).map_err(|error| MonitoredTreeError::Xml(error.to_string()))?;
    let instances = instance_names(xml)?;
    let Rewritten { text, main_tree, elements } = rewrite(xml, &instances)?;
    let imported = import_xml(&text, None, &mut NoIncludes, limits)?;
    let mut document = imported.document;
    document.main_tree = main_tree;
    document.xml_form = None;
    let by_position: FxHashMap<LineCol, (String, NodeId)> =
        imported.locations.into_iter().map(|((tree, node), location)| (location.at, (tree, node))).collect();
    let mut nodes = BTreeMap::new();
    let positions = line_cols(&text, elements.iter().map(|element| element.offset));
    for (element, at) in elements.into_iter().zip(positions) {
        let Some((tree, node)) = by_position.get(&at).cloned() else {
            return Err(MonitoredTreeError::Xml(format!(
                "the node of uid {} (`<{}>`) is not a node of the tree",
                element.uid, element.kind
            )));
        };
        nodes.insert(element.uid, MonitoredNode { kind: element.kind, name: element.name, tree_path: element.tree_path, tree, node });
    }
    Ok(MonitoredTree { xml: xml.to_owned(), document, nodes })
}

/// The line and column of each of `offsets` (ascending, at characters) in `text`, in one pass:
/// the rewritten tree may be one long line, so no position is counted from its line's start.
fn line_cols(text: &str, offsets: impl Iterator<Item = usize>) -> Vec<LineCol> {
    let mut positions = Vec::new();
    let (mut at, mut line, mut col) = (0, 1, 1);
    for offset in offsets {
        let Some(between) = text.get(at..offset) else {
            positions.push(LineCol::of_offset(text, offset));
            continue;
        };
        for character in between.chars() {
            if character == '\n' {
                line += 1;
                col = 1;
            } else {
                col += 1;
            }
        }
        at = offset;
        positions.push(LineCol { line, col });
    }
    positions
}

/// The document tree name of each instance `_fullpath`: the main tree (`""`) keeps its `ID`, an
/// instance is named by its path, suffixed with `#2`, `#3`, … where that is taken.
fn instance_names(xml: &str) -> Result<BTreeMap<String, String>, MonitoredTreeError> {
    let mut reader = Reader::from_str(xml);
    let mut paths: Vec<(String, String)> = Vec::new();
    loop {
        match reader.read_event().map_err(|error| xml_error(&reader, &error))? {
            Event::Start(element) | Event::Empty(element) if element.name().as_ref() == b"BehaviorTree" => {
                let attributes = attributes(&reader, &element)?;
                let id = attributes.iter().find(|(key, _)| key == "ID").map(|(_, value)| value.clone()).unwrap_or_default();
                let path = attributes.iter().find(|(key, _)| key == "_fullpath").map(|(_, value)| value.clone()).unwrap_or_default();
                paths.push((path, id));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    let mut names = BTreeMap::new();
    let mut taken = rustc_hash::FxHashSet::default();
    for (path, id) in paths {
        let base = if path.is_empty() { id } else { path.clone() };
        let mut name = base.clone();
        let mut suffix = 2;
        while taken.contains(&name) {
            name = format!("{base}#{suffix}");
            suffix += 1;
        }
        if names.insert(path.clone(), name.clone()).is_some() {
            return Err(MonitoredTreeError::Xml(format!("two `<BehaviorTree>` elements have the `_fullpath` {path:?}")));
        }
        taken.insert(name);
    }
    Ok(names)
}

/// A node element of the rewritten XML: where its start tag begins and what it was.
struct Element {
    offset: usize,
    uid: u16,
    kind: String,
    name: Option<String>,
    tree_path: String,
}

struct Rewritten {
    text: String,
    main_tree: Option<String>,
    elements: Vec<Element>,
}

/// Copies the XML with `<BehaviorTree ID>` and `<SubTree ID>` naming instance trees and without
/// the `_uid` / `_fullpath` attributes, noting where each node element starts.
fn rewrite(xml: &str, instances: &BTreeMap<String, String>) -> Result<Rewritten, MonitoredTreeError> {
    let mut reader = Reader::from_str(xml);
    let mut writer = Writer::new(Vec::with_capacity(xml.len()));
    let mut elements = Vec::new();
    let mut main_tree = None;
    let mut tree_path = String::new();
    let mut seen_uids = rustc_hash::FxHashSet::default();
    loop {
        let event = reader.read_event().map_err(|error| xml_error(&reader, &error))?;
        let (element, empty) = match event {
            Event::Start(element) => (element, false),
            Event::Empty(element) => (element, true),
            Event::Eof => break,
            other => {
                writer.write_event(other).map_err(|error| MonitoredTreeError::Xml(error.to_string()))?;
                continue;
            }
        };
        let tag = String::from_utf8_lossy(element.name().as_ref()).into_owned();
        let mut attributes = attributes(&reader, &element)?;
        let take = |attributes: &mut Vec<(String, String)>, key: &str| {
            attributes.iter().position(|(name, _)| name == key).map(|index| attributes.remove(index).1)
        };
        let mut copy = BytesStart::new(tag.clone());
        if tag == "BehaviorTree" {
            tree_path = take(&mut attributes, "_fullpath").unwrap_or_default();
            let name = instances.get(&tree_path).cloned().unwrap_or_default();
            main_tree.get_or_insert_with(|| name.clone());
            take(&mut attributes, "ID");
            copy.push_attribute(("ID", name.as_str()));
        } else if let Some(uid) = take(&mut attributes, "_uid") {
            let uid: u16 = uid.parse().map_err(|_| {
                MonitoredTreeError::Xml(format!(
                    "`<{tag}>` has the uid {uid:?} (byte {}); expected a number up to 65535",
                    reader.buffer_position()
                ))
            })?;
            if !seen_uids.insert(uid) {
                return Err(MonitoredTreeError::Xml(format!("the uid {uid} is used by two nodes (byte {})", reader.buffer_position())));
            }
            if tag == "SubTree" {
                let path = take(&mut attributes, "_fullpath").unwrap_or_default();
                let Some(name) = instances.get(&path) else {
                    return Err(MonitoredTreeError::Xml(format!(
                        "the SubTree of uid {uid} names the instance {path:?}, which has no `<BehaviorTree>`"
                    )));
                };
                take(&mut attributes, "ID");
                copy.push_attribute(("ID", name.as_str()));
            }
            let generic = matches!(tag.as_str(), "Action" | "Condition" | "Decorator" | "Control");
            let kind = if generic {
                attributes.iter().find(|(key, _)| key == "ID").map_or(tag.clone(), |(_, id)| id.clone())
            } else {
                tag.clone()
            };
            let name = attributes.iter().find(|(key, _)| key == "name").map(|(_, name)| name.clone());
            elements.push(Element { offset: writer.get_ref().len(), uid, kind, name, tree_path: tree_path.clone() });
        }
        for (key, value) in &attributes {
            copy.push_attribute((key.as_str(), value.as_str()));
        }
        let event = if empty { Event::Empty(copy) } else { Event::Start(copy) };
        writer.write_event(event).map_err(|error| MonitoredTreeError::Xml(error.to_string()))?;
    }
    let text = String::from_utf8(writer.into_inner()).map_err(|_| MonitoredTreeError::Xml("the tree XML is not UTF-8".to_owned()))?;
    Ok(Rewritten { text, main_tree, elements })
}

pub(super) fn attributes(reader: &Reader<&[u8]>, element: &BytesStart<'_>) -> Result<Vec<(String, String)>, MonitoredTreeError> {
    let mut attributes = Vec::new();
    for attribute in element.attributes() {
        let attribute = attribute.map_err(|error| MonitoredTreeError::Xml(format!("at byte {}: {error}", reader.buffer_position())))?;
        let value = attribute
            .unescape_value()
            .map_err(|error| MonitoredTreeError::Xml(format!("at byte {}: {error}", reader.buffer_position())))?;
        attributes.push((String::from_utf8_lossy(attribute.key.as_ref()).into_owned(), value.into_owned()));
    }
    Ok(attributes)
}

pub(super) fn xml_error(reader: &Reader<&[u8]>, error: &quick_xml::Error) -> MonitoredTreeError {
    MonitoredTreeError::Xml(format!("the tree XML at byte {}: {error}", reader.error_position()))
}

#[cfg(test)]
pub(super) mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::tree::NodeKind;

    /// What BT.CPP 4.8.2 sends for a tree that uses `Step` twice (abridged: no `<TreeNodesModel>`).
    pub(super) const XML: &str = r#"<root BTCPP_format="4">
    <BehaviorTree ID="Main" _fullpath="">
        <Sequence name="main" _uid="1">
            <Script name="Script" _uid="2" code="x:=1"/>
            <SubTree ID="Step" _fullpath="Step::3" _uid="3" v="{x}"/>
            <SubTree ID="Step" _fullpath="again" _uid="7"/>
            <AlwaysFailure name="AlwaysFailure" _uid="11"/>
        </Sequence>
    </BehaviorTree>
    <BehaviorTree ID="Step" _fullpath="Step::3">
        <Sequence name="Sequence" _uid="4"><AlwaysSuccess name="step" _uid="5"/><Sleep name="Sleep" _uid="6" msec="50"/></Sequence>
    </BehaviorTree>
    <BehaviorTree ID="Step" _fullpath="again">
        <Sequence name="Sequence" _uid="8"><AlwaysSuccess name="step" _uid="9"/><Sleep name="Sleep" _uid="10" msec="50"/></Sequence>
    </BehaviorTree>
</root>"#;

    #[test]
    fn every_instance_is_a_tree_and_every_uid_a_node() {
        let monitored = read_monitored_tree(XML, &Limits::default()).unwrap();
        let names: Vec<&str> = monitored.document.trees.keys().map(String::as_str).collect();
        assert_eq!(names, ["Main", "Step::3", "again"]);
        assert_eq!(monitored.document.main_tree_name(), Some("Main"));
        assert_eq!(monitored.nodes.len(), 11);
        let subtree = &monitored.nodes[&7];
        let tree = &monitored.document.trees[&subtree.tree];
        assert!(matches!(&tree.get(subtree.node).unwrap().kind, NodeKind::SubTree { tree, .. } if tree == "again"));
        let sleep = &monitored.nodes[&10];
        assert_eq!((sleep.tree.as_str(), sleep.tree_path.as_str(), sleep.kind.as_str()), ("again", "again", "Sleep"));
        let step = &monitored.nodes[&5];
        assert_eq!(monitored.document.trees[&step.tree].get(step.node).unwrap().label.as_deref(), Some("step"));
        let exported = crate::format::btcpp::export_xml(&monitored.document, &Limits::default()).unwrap();
        assert!(!exported.contains("_uid") && !exported.contains("_fullpath"), "{exported}");
    }

    #[test]
    fn broken_monitor_xml_is_refused_with_what_was_expected() {
        let error = |xml: &str| read_monitored_tree(xml, &Limits::default()).unwrap_err().to_string();
        assert!(error(&XML.replace("_uid=\"9\"", "_uid=\"5\"")).contains("the uid 5 is used by two nodes"));
        assert!(error(&XML.replace("_uid=\"9\"", "_uid=\"x\"")).contains("expected a number up to 65535"));
        assert!(error(&XML.replace("_fullpath=\"again\" _uid", "_fullpath=\"lost\" _uid")).contains("names the instance \"lost\""));
        assert!(error("<root><BehaviorTree").contains("the tree XML at byte"));
    }
}
