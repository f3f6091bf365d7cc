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
    for element in elements {
        let at = LineCol::of_offset(&text, element.offset);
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
    let mut taken: Vec<String> = Vec::new();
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
        taken.push(name);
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

fn attributes(reader: &Reader<&[u8]>, element: &BytesStart<'_>) -> Result<Vec<(String, String)>, MonitoredTreeError> {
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

fn xml_error(reader: &Reader<&[u8]>, error: &quick_xml::Error) -> MonitoredTreeError {
    MonitoredTreeError::Xml(format!("the tree XML at byte {}: {error}", reader.error_position()))
}

/// One node instance of a running tree, as the executor lists them (`Executor::instances`): the
/// instance's uid is its index + 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InstanceRef<'a> {
    /// The tree the node belongs to.
    pub tree: &'a str,
    /// The node within that tree.
    pub node: NodeId,
    /// The parent instance's index (`None` for the root).
    pub parent: Option<u32>,
}

/// Writes the tree an executor runs as BT.CPP writes it for monitors (the inverse of
/// [`read_monitored_tree`]): one `<BehaviorTree>` per tree instance with its `_fullpath` (as
/// BT.CPP names instances: the SubTree's `name`, else `Tree::uid`), every node with the
/// `_uid` of its instance (index + 1). `instances` must list parents before children, in child
/// order, as the executor does.
pub fn write_monitored_tree(document: &TreeDocument, instances: &[InstanceRef<'_>], limits: &Limits) -> Result<String, MonitoredTreeError> {
    let broken = |message: String| MonitoredTreeError::Xml(message);
    if instances.len() > usize::from(u16::MAX) {
        return Err(broken(format!("{} node instances; BT.CPP's monitors number them in 16 bits (65,535)", instances.len())));
    }
    let main = document.main_tree_name().ok_or_else(|| broken("the document has no main tree".to_owned()))?;
    // Per instance: its tree instance (index into `trees`) and its node there.
    let mut placed: Vec<(usize, NodeId)> = Vec::with_capacity(instances.len());
    // Per tree instance: (document tree it copies, `_fullpath`, the copy, uids in the copy's node order).
    let mut trees: Vec<(String, String, crate::tree::Tree, FxHashMap<NodeId, u16>)> = Vec::new();
    for (index, instance) in instances.iter().enumerate() {
        let source = document.tree(instance.tree).and_then(|tree| tree.get(instance.node));
        let mut node = source.cloned().ok_or_else(|| broken(format!("instance {index} names a node `{}` does not have", instance.tree)))?;
        let uid = u16::try_from(index + 1).unwrap_or(u16::MAX);
        let parent = instance.parent.map(|parent| parent as usize).filter(|&parent| parent < index);
        let parent_node = parent.and_then(|parent| document.tree(instances[parent].tree).and_then(|tree| tree.get(instances[parent].node)));
        let starts_instance = parent.is_none() || matches!(parent_node.map(|node| &node.kind), Some(crate::tree::NodeKind::SubTree { .. }));
        let own_path = placed.get(parent.unwrap_or(usize::MAX)).map_or("", |&(tree_index, _)| trees[tree_index].1.as_str());
        if let crate::tree::NodeKind::SubTree { tree, .. } = &mut node.kind {
            // Points at the instance tree it opens.
            *tree = instance_path(own_path, node.label.as_deref(), tree, uid);
        }
        let (tree_index, id) = if starts_instance {
            let path = match (parent, parent_node) {
                (Some(parent), Some(subtree)) => {
                    let grandparent = placed[parent].0;
                    instance_path(
                        &trees[grandparent].1,
                        subtree.label.as_deref(),
                        instance.tree,
                        u16::try_from(parent + 1).unwrap_or(u16::MAX),
                    )
                }
                _ => String::new(),
            };
            let mut copy = crate::tree::Tree::new();
            let id = copy.set_root(node).map_err(|error| broken(error.to_string()))?;
            trees.push((instance.tree.to_owned(), path, copy, FxHashMap::default()));
            (trees.len() - 1, id)
        } else {
            let Some(parent) = parent else { unreachable!("an instance that starts no tree instance has a parent") };
            let (tree_index, parent_id) = placed[parent];
            let position = crate::tree::Position { parent: parent_id, index: usize::MAX };
            let id = trees[tree_index].2.insert(position, node).map_err(|error| broken(error.to_string()))?;
            (tree_index, id)
        };
        trees[tree_index].3.insert(id, uid);
        placed.push((tree_index, id));
    }
    let mut copy = TreeDocument { node_models: document.node_models.clone(), ..TreeDocument::default() };
    let instance_name = |source: &str, path: &str| if path.is_empty() { source.to_owned() } else { path.to_owned() };
    for (source, path, tree, _) in &trees {
        copy.trees.insert(instance_name(source, path), tree.clone());
    }
    copy.main_tree = Some(main.to_owned());
    let exported = super::btcpp::export_xml(&copy, limits).map_err(|error| broken(error.to_string()))?;
    // The exporter writes each tree's nodes depth-first, one element each: number them so.
    let mut uids_by_tree: FxHashMap<String, (String, String, Vec<u16>)> = FxHashMap::default();
    for (source, path, tree, uids) in &trees {
        let order = tree.iter_depth_first_from_root().map(|id| uids.get(&id).copied().unwrap_or_default()).collect();
        uids_by_tree.insert(instance_name(source, path), (source.clone(), path.clone(), order));
    }
    annotate(&exported, &uids_by_tree)
}

/// BT.CPP's `_fullpath` of the tree instance a SubTree node opens: its `name` if it has one,
/// else `ID::uid`, after the path of the instance it is in (`a/b`).
fn instance_path(parent_path: &str, name: Option<&str>, tree: &str, uid: u16) -> String {
    let own = name.map_or_else(|| format!("{tree}::{uid}"), str::to_owned);
    if parent_path.is_empty() { own } else { format!("{parent_path}/{own}") }
}

/// Adds `_fullpath` and `_uid` to the exported instance trees and names them by their source
/// trees again, as BT.CPP does.
fn annotate(exported: &str, trees: &FxHashMap<String, (String, String, Vec<u16>)>) -> Result<String, MonitoredTreeError> {
    let mut reader = Reader::from_str(exported);
    let mut writer = Writer::new(Vec::with_capacity(exported.len() * 5 / 4));
    let mut current: Option<(&[u16], usize)> = None;
    loop {
        let event = reader.read_event().map_err(|error| xml_error(&reader, &error))?;
        let (element, empty) = match event {
            Event::Start(element) => (element, false),
            Event::Empty(element) => (element, true),
            Event::End(end) => {
                if end.name().as_ref() == b"BehaviorTree" {
                    current = None;
                }
                writer.write_event(Event::End(end)).map_err(|error| MonitoredTreeError::Xml(error.to_string()))?;
                continue;
            }
            Event::Eof => break,
            other => {
                writer.write_event(other).map_err(|error| MonitoredTreeError::Xml(error.to_string()))?;
                continue;
            }
        };
        let tag = String::from_utf8_lossy(element.name().as_ref()).into_owned();
        let attributes = attributes(&reader, &element)?;
        let mut copy = BytesStart::new(tag.clone());
        let id = attributes.iter().find(|(key, _)| key == "ID").map(|(_, id)| id.clone()).unwrap_or_default();
        if tag == "BehaviorTree" {
            let (source, path, uids) =
                trees.get(&id).ok_or_else(|| MonitoredTreeError::Xml(format!("the exporter wrote a tree `{id}` of no instance")))?;
            copy.push_attribute(("ID", source.as_str()));
            copy.push_attribute(("_fullpath", path.as_str()));
            current = Some((uids.as_slice(), 0));
        } else if let Some((uids, next)) = current.as_mut() {
            let uid = uids
                .get(*next)
                .ok_or_else(|| MonitoredTreeError::Xml(format!("the exporter wrote more elements than `{id}` has nodes")))?;
            *next += 1;
            if tag == "SubTree" {
                let (source, path, _) =
                    trees.get(&id).ok_or_else(|| MonitoredTreeError::Xml(format!("a SubTree names `{id}`, no instance")))?;
                copy.push_attribute(("ID", source.as_str()));
                copy.push_attribute(("_fullpath", path.as_str()));
            }
            copy.push_attribute(("_uid", uid.to_string().as_str()));
        }
        // BT.CPP names every node (its type when the file gives no name) except SubTrees, whose
        // name is their instance's `_fullpath`.
        let node = tag != "BehaviorTree" && current.is_some();
        if node && tag != "SubTree" && !attributes.iter().any(|(key, _)| key == "name") {
            let generic = matches!(tag.as_str(), "Action" | "Condition" | "Decorator" | "Control");
            copy.push_attribute(("name", if generic && !id.is_empty() { id.as_str() } else { tag.as_str() }));
        }
        for (key, value) in &attributes {
            let rewritten = key == "ID" && (tag == "BehaviorTree" || (tag == "SubTree" && current.is_some()));
            let subtree_name = key == "name" && tag == "SubTree" && node;
            if !rewritten && !subtree_name {
                copy.push_attribute((key.as_str(), value.as_str()));
            }
        }
        let event = if empty { Event::Empty(copy) } else { Event::Start(copy) };
        writer.write_event(event).map_err(|error| MonitoredTreeError::Xml(error.to_string()))?;
    }
    String::from_utf8(writer.into_inner()).map_err(|_| MonitoredTreeError::Xml("the written tree is not UTF-8".to_owned()))
}

/// Where a monitor of a running process is (`umbra serve`'s `/api/monitors`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MonitorPhase {
    /// Connecting and downloading the tree.
    Attaching,
    /// Receiving statuses and transitions.
    Attached,
    /// The process went away, refused, or broke the protocol ([`MonitorUpdate::error`] says
    /// which); nothing more will arrive.
    Lost,
    /// Stopped by the user.
    Stopped,
}

/// What `umbra serve` sends a studio watching a process: the one wire format of the browser
/// bridge (`GET /api/monitors/{id}/updates?after=N`), written by the server and read by the
/// studio.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MonitorUpdate {
    /// The process's `host:port`.
    pub address: String,
    /// Where the monitor is.
    pub phase: MonitorPhase,
    /// Why it was lost.
    pub error: Option<String>,
    /// The tree XML ([`read_monitored_tree`]), in the first update that has it (`after=0`).
    pub tree_xml: Option<String>,
    /// The process's clock when recording started, µs since the Unix epoch.
    pub started_usec: i64,
    /// The index of the first transition in `transitions` (transitions the server no longer
    /// keeps are skipped: then it is more than `after`).
    pub first: u64,
    /// Transitions as `[µs since started, uid, status byte]` (BT.CPP's bytes: 0 IDLE … 4
    /// SKIPPED).
    pub transitions: Vec<[u64; 3]>,
    /// Every node's status as last polled: `[uid, status byte]` (10 + s: IDLE after s).
    pub statuses: Vec<[u16; 2]>,
    /// The blackboards by tree instance, as last polled.
    pub blackboards: serde_json::Map<String, serde_json::Value>,
    /// Requests for transitions that came back with BT.CPP's whole buffer (1,000): some
    /// transitions before them may be missing (the statuses are right regardless).
    #[serde(default)]
    pub full_buffers: u64,
}

impl MonitorUpdate {
    /// The transitions decoded (statuses outside BT.CPP's bytes are dropped).
    pub fn decoded_transitions(&self) -> Vec<super::btlog::Transition> {
        self.transitions
            .iter()
            .filter_map(|&[offset_usec, uid, status]| {
                let uid = u16::try_from(uid).ok()?;
                let status = super::btlog::status_from_byte(u8::try_from(status).ok()?).ok()?;
                Some(super::btlog::Transition { offset_usec, uid, status })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::tree::NodeKind;

    /// What BT.CPP 4.8.2 sends for a tree that uses `Step` twice (abridged: no `<TreeNodesModel>`).
    const XML: &str = r#"<root BTCPP_format="4">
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
    fn a_running_tree_is_written_as_btcpp_writes_it_and_reads_back() {
        let original = read_monitored_tree(XML, &Limits::default()).unwrap();
        // The executor's view of the original (BT.CPP's) document: `Main` using `Step` twice.
        let document = crate::format::btcpp::import_xml(
            r#"<root BTCPP_format="4" main_tree_to_execute="Main">
                <BehaviorTree ID="Main"><Sequence name="main"><Script code="x:=1"/><SubTree ID="Step" v="{x}"/><SubTree ID="Step" name="again"/><AlwaysFailure/></Sequence></BehaviorTree>
                <BehaviorTree ID="Step"><Sequence><AlwaysSuccess name="step"/><Sleep msec="50"/></Sequence></BehaviorTree></root>"#,
            None,
            &mut NoIncludes,
            &Limits::default(),
        )
        .unwrap()
        .document;
        let main = document.tree("Main").unwrap();
        let step = document.tree("Step").unwrap();
        let (main_ids, step_ids): (Vec<NodeId>, Vec<NodeId>) =
            (main.iter_depth_first_from_root().collect(), step.iter_depth_first_from_root().collect());
        let at = |tree: &'static str, node: NodeId, parent: Option<u32>| InstanceRef { tree, node, parent };
        let instances = [
            at("Main", main_ids[0], None),
            at("Main", main_ids[1], Some(0)),
            at("Main", main_ids[2], Some(0)),
            at("Step", step_ids[0], Some(2)),
            at("Step", step_ids[1], Some(3)),
            at("Step", step_ids[2], Some(3)),
            at("Main", main_ids[3], Some(0)),
            at("Step", step_ids[0], Some(6)),
            at("Step", step_ids[1], Some(7)),
            at("Step", step_ids[2], Some(7)),
            at("Main", main_ids[4], Some(0)),
        ];
        let xml = write_monitored_tree(&document, &instances, &Limits::default()).unwrap();
        assert!(xml.contains(r#"<BehaviorTree ID="Step" _fullpath="Step::3">"#), "{xml}");
        let written = read_monitored_tree(&xml, &Limits::default()).unwrap();
        let shape = |tree: &MonitoredTree| -> Vec<(u16, String, Option<String>)> {
            tree.nodes.iter().map(|(uid, node)| (*uid, node.kind.clone(), node.name.clone())).collect()
        };
        assert_eq!(written.nodes.len(), 11);
        assert_eq!(shape(&written), shape(&original), "the same node at every uid as BT.CPP numbers and names them");
        for uid in 1..=11 {
            assert_eq!(written.nodes[&uid].tree_path, original.nodes[&uid].tree_path, "uid {uid} is in the instance BT.CPP puts it in");
        }
        let too_many = vec![instances[0]; 70_000];
        assert!(write_monitored_tree(&document, &too_many, &Limits::default()).unwrap_err().to_string().contains("16 bits"));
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
