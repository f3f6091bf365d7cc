//! Writing the tree an executor runs as BT.CPP writes it for monitors: the inverse of
//! [`super::read_monitored_tree`], for Umbra runs published with the Groot2 protocol.

use quick_xml::events::{BytesStart, Event};
use quick_xml::{Reader, Writer};
use rustc_hash::FxHashMap;

use super::{MonitoredTreeError, attributes, xml_error};
use crate::limits::Limits;
use crate::tree::{NodeId, TreeDocument};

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
        // The path of the tree instance this node is in: a new one under a SubTree node.
        let new_path = match (starts_instance, parent, parent_node) {
            (true, Some(parent), Some(subtree)) => Some(instance_path(
                &trees[placed[parent].0].1,
                subtree.label.as_deref(),
                instance.tree,
                u16::try_from(parent + 1).unwrap_or(u16::MAX),
            )),
            (true, _, _) => Some(String::new()),
            (false, _, _) => None,
        };
        if let crate::tree::NodeKind::SubTree { tree, .. } = &mut node.kind {
            // Points at the instance tree it opens.
            let own_path = new_path.as_deref().or_else(|| parent.map(|parent| trees[placed[parent].0].1.as_str())).unwrap_or("");
            *tree = instance_path(own_path, node.label.as_deref(), tree, uid);
        }
        let (tree_index, id) = match (new_path, parent) {
            (Some(path), _) => {
                let mut copy = crate::tree::Tree::new();
                let id = copy.set_root(node).map_err(|error| broken(error.to_string()))?;
                trees.push((instance.tree.to_owned(), path, copy, FxHashMap::default()));
                (trees.len() - 1, id)
            }
            (None, Some(parent)) => {
                let (tree_index, parent_id) = placed[parent];
                let position = crate::tree::Position { parent: parent_id, index: usize::MAX };
                let id = trees[tree_index].2.insert(position, node).map_err(|error| broken(error.to_string()))?;
                (tree_index, id)
            }
            (None, None) => return Err(broken(format!("instance {index} has no parent and is not the root"))),
        };
        trees[tree_index].3.insert(id, uid);
        placed.push((tree_index, id));
    }
    let mut copy = TreeDocument { node_models: document.node_models.clone(), ..TreeDocument::default() };
    let instance_name = |source: &str, path: &str| if path.is_empty() { source.to_owned() } else { path.to_owned() };
    for (source, path, tree, _) in &trees {
        let name = instance_name(source, path);
        if copy.trees.insert(name.clone(), tree.clone()).is_some() {
            return Err(broken(format!("two tree instances are both named `{name}` (a SubTree named like a tree)")));
        }
    }
    copy.main_tree = Some(main.to_owned());
    let exported = crate::format::btcpp::export_xml(&copy, limits).map_err(|error| broken(error.to_string()))?;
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::super::tests::XML;
    use super::super::{MonitoredTree, read_monitored_tree};
    use super::*;
    use crate::format::btcpp::NoIncludes;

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
    fn a_subtree_whose_root_is_a_subtree_opens_its_own_instance() {
        let document = crate::format::btcpp::import_xml(
            r#"<root BTCPP_format="4" main_tree_to_execute="Main">
                <BehaviorTree ID="Main"><Sequence><SubTree ID="Wrap"/></Sequence></BehaviorTree>
                <BehaviorTree ID="Wrap"><SubTree ID="Inner"/></BehaviorTree>
                <BehaviorTree ID="Inner"><AlwaysSuccess/></BehaviorTree></root>"#,
            None,
            &mut NoIncludes,
            &Limits::default(),
        )
        .unwrap()
        .document;
        let root = |tree: &str| document.tree(tree).unwrap().root().unwrap();
        let main: Vec<NodeId> = document.tree("Main").unwrap().iter_depth_first_from_root().collect();
        let instances = [
            InstanceRef { tree: "Main", node: main[0], parent: None },
            InstanceRef { tree: "Main", node: main[1], parent: Some(0) },
            InstanceRef { tree: "Wrap", node: root("Wrap"), parent: Some(1) },
            InstanceRef { tree: "Inner", node: root("Inner"), parent: Some(2) },
        ];
        let xml = write_monitored_tree(&document, &instances, &Limits::default()).unwrap();
        let read = read_monitored_tree(&xml, &Limits::default()).unwrap();
        let paths: Vec<(u16, &str)> = read.nodes.iter().map(|(uid, node)| (*uid, node.tree_path.as_str())).collect();
        assert_eq!(paths, [(1, ""), (2, ""), (3, "Wrap::2"), (4, "Wrap::2/Inner::3")], "{xml}");
    }
}
