//! The `umbra` command's file access: `umbra_files` (size-limited reads, tree files by extension
//! through the engine's readers and writers, atomic writes) plus the knowledge-base reader.

use std::path::Path;

use anyhow::{Context as _, Result};
use umbra_engine::analysis::{NodeLocations, NodeRef};
use umbra_engine::format::ReadDocument;
use umbra_engine::{KnowledgeBase, Limits};
pub use umbra_files::{read_text, read_tree, write_atomically, write_tree};

/// Reads a knowledge-base JSON file (`assets/kb/*.json`).
pub fn load_kb(path: &Path, limits: &Limits) -> Result<KnowledgeBase> {
    let text = read_text(path, limits)?;
    KnowledgeBase::from_json(&text, limits).with_context(|| path.display().to_string())
}

/// The node positions of a read document, keyed as the analysis reports nodes.
pub fn node_locations(read: &ReadDocument) -> NodeLocations {
    read.locations.iter().map(|((tree, node), location)| (NodeRef { tree: tree.clone(), node: *node }, location.clone())).collect()
}
