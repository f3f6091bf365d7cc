//! Copy and paste as text: copied nodes become an Umbra JSON document (one tree per copied
//! node), so they paste into another document, another studio window or a text editor. Pasting
//! also accepts any Umbra JSON document (its main tree) and BehaviorTree.CPP XML.

use umbra_engine::Limits;
use umbra_engine::format::btcpp::{NoIncludes, import_xml};
use umbra_engine::format::json::{from_json, to_json};
use umbra_engine::{NodeId, Tree, TreeDocument};

/// The document metadata key that marks clipboard content.
pub const CLIPBOARD_MARKER: &str = "umbra:clipboard";

/// The clipboard text for the subtrees rooted at `ids` (in the given order).
pub fn to_text(tree: &Tree, ids: &[NodeId]) -> String {
    let mut document = TreeDocument::default();
    document.metadata.insert(CLIPBOARD_MARKER.to_owned(), ids.len().to_string());
    for (index, &id) in ids.iter().enumerate() {
        document.trees.insert(format!("clip_{index:05}"), tree.extract(id));
    }
    to_json(&document)
}

/// The subtrees in clipboard text, in order. Errors say why the text is not a tree.
pub fn parse(text: &str) -> Result<Vec<Tree>, String> {
    let trimmed = text.trim_start();
    if trimmed.starts_with('<') {
        let imported = import_xml(text, Some("clipboard"), &mut NoIncludes, &Limits::default())
            .map_err(|error| format!("the clipboard holds XML that is not a BehaviorTree.CPP tree: {error}"))?;
        return main_or_all(imported.document);
    }
    if trimmed.starts_with('{') {
        let document = from_json(text).map_err(|error| format!("the clipboard holds JSON that is not an Umbra tree: {error}"))?;
        if document.metadata.contains_key(CLIPBOARD_MARKER) {
            let trees: Vec<Tree> = document.trees.into_values().filter(|tree| !tree.is_empty()).collect();
            if trees.is_empty() {
                return Err("the copied selection is empty".to_owned());
            }
            return Ok(trees);
        }
        return main_or_all(document);
    }
    Err("the clipboard holds no tree (expected Umbra JSON or BehaviorTree.CPP XML)".to_owned())
}

fn main_or_all(mut document: TreeDocument) -> Result<Vec<Tree>, String> {
    let main = document.main_tree_name().map(str::to_owned);
    let tree = match main {
        Some(name) => document.trees.remove(&name),
        None => document.trees.into_values().find(|tree| !tree.is_empty()),
    };
    match tree {
        Some(tree) if !tree.is_empty() => Ok(vec![tree]),
        _ => Err("the pasted document has no tree to insert".to_owned()),
    }
}
