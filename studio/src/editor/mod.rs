//! The editing model: a [`TreeDocument`] plus undo/redo history, the tree being shown, the
//! selection and the dirty marker. Every change goes through [`Editor::execute`].
//!
//! This module has no GUI code; the canvas, palette and inspector turn user input into calls
//! of the operations in [`ops`].

pub mod clipboard;
pub mod command;
pub mod history;
pub mod ops;
pub mod path;

use std::collections::{BTreeSet, HashSet};
use std::rc::Rc;

use umbra_engine::format::TreeFormat;
use umbra_engine::{NodeId, Tree, TreeDocument};

pub use command::{Applied, Command, CommandError};
pub use history::History;
pub use path::NodePath;

/// A document being edited.
#[derive(Clone, Debug)]
pub struct Editor {
    /// Shared with a check running in slices, so starting one copies nothing; an edit
    /// meanwhile copies the document first ([`Rc::make_mut`]).
    document: Rc<TreeDocument>,
    history: History,
    current_tree: String,
    selection: BTreeSet<NodeId>,
    primary: Option<NodeId>,
    collapsed: HashSet<(String, NodeId)>,
    /// Counts changes of `collapsed`.
    collapse_revision: u64,
    revision: u64,
    document_revision: u64,
    saved_state: Option<u64>,
    /// The file the document was loaded from or last saved to (a name on the web).
    pub file_name: Option<String>,
    /// The format of that file.
    pub file_format: TreeFormat,
    /// The BehaviorTree.CPP XML the document was read from, kept so that an autosave restores
    /// how the file was written (its comments, spelling and order) and saving it again changes
    /// only what was edited; `None` for a document not opened from XML.
    pub xml_source: Option<Rc<str>>,
}

impl Default for Editor {
    fn default() -> Self {
        Self::new(TreeDocument::single("MainTree", Tree::new()))
    }
}

impl Editor {
    /// Starts editing `document` (clean: nothing to save yet), showing its main tree.
    pub fn new(document: TreeDocument) -> Self {
        let mut editor = Self {
            document: Rc::new(document),
            history: History::default(),
            current_tree: String::new(),
            selection: BTreeSet::new(),
            primary: None,
            collapsed: HashSet::new(),
            collapse_revision: 0,
            revision: 0,
            document_revision: 0,
            saved_state: Some(0),
            file_name: None,
            file_format: TreeFormat::Json,
            xml_source: None,
        };
        editor.ensure_current_tree();
        editor
    }

    /// The document.
    pub fn document(&self) -> &TreeDocument {
        &self.document
    }

    /// The document, shared (a check that runs across frames holds it).
    pub fn shared_document(&self) -> Rc<TreeDocument> {
        Rc::clone(&self.document)
    }

    /// The history (for menu labels and tests).
    pub fn history(&self) -> &History {
        &self.history
    }

    /// Replaces the document (open, new, recover); clears history and selection.
    pub fn replace_document(&mut self, document: TreeDocument, file_name: Option<String>, file_format: TreeFormat, dirty: bool) {
        self.document = Rc::new(document);
        self.history.clear();
        self.selection.clear();
        self.primary = None;
        self.collapsed.clear();
        self.collapse_revision += 1;
        self.current_tree.clear();
        self.file_name = file_name;
        self.file_format = file_format;
        self.xml_source = None;
        self.saved_state = if dirty { None } else { Some(0) };
        self.ensure_current_tree();
        self.revision += 1;
        self.document_revision += 1;
    }

    /// Counts every change of document, current tree or collapse state (for caches).
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Counts changes of the document itself (edits, undo/redo, loading), not of the view
    /// (collapse, shown tree): diagnostics and the run depend only on these.
    pub fn document_revision(&self) -> u64 {
        self.document_revision
    }

    /// `true` if there are changes since the last load or save.
    pub fn is_dirty(&self) -> bool {
        self.saved_state != Some(self.history.state())
    }

    /// Marks the current state as saved.
    pub fn mark_saved(&mut self, file_name: Option<String>, file_format: TreeFormat) {
        self.saved_state = Some(self.history.state());
        if file_name.is_some() {
            self.file_name = file_name;
        }
        self.file_format = file_format;
    }

    /// The name of the tree on the canvas.
    pub fn current_tree_name(&self) -> &str {
        &self.current_tree
    }

    /// The tree on the canvas (an empty tree if the document has none).
    pub fn current_tree(&self) -> &Tree {
        static EMPTY: std::sync::OnceLock<Tree> = std::sync::OnceLock::new();
        self.document.trees.get(&self.current_tree).unwrap_or_else(|| EMPTY.get_or_init(Tree::new))
    }

    /// Shows the tree `name` on the canvas.
    pub fn set_current_tree(&mut self, name: &str) -> bool {
        if !self.document.trees.contains_key(name) || self.current_tree == name {
            return false;
        }
        name.clone_into(&mut self.current_tree);
        self.selection.clear();
        self.primary = None;
        self.revision += 1;
        true
    }

    fn ensure_current_tree(&mut self) {
        if self.document.trees.contains_key(&self.current_tree) {
            return;
        }
        let name = self.document.main_tree_name().map(str::to_owned).or_else(|| self.document.trees.keys().next().cloned());
        if let Some(name) = name {
            self.current_tree = name;
        } else {
            let document = Rc::make_mut(&mut self.document);
            document.trees.insert("MainTree".to_owned(), Tree::new());
            document.main_tree = Some("MainTree".to_owned());
            "MainTree".clone_into(&mut self.current_tree);
        }
    }

    // ---- selection ------------------------------------------------------------------------

    /// The selected nodes of the current tree.
    pub fn selection(&self) -> &BTreeSet<NodeId> {
        &self.selection
    }

    /// The node the inspector shows: the last one clicked, if still selected.
    pub fn primary(&self) -> Option<NodeId> {
        self.primary.filter(|id| self.selection.contains(id))
    }

    /// Selects only `id`.
    pub fn select(&mut self, id: NodeId) {
        self.selection.clear();
        if self.current_tree().contains(id) {
            self.selection.insert(id);
            self.primary = Some(id);
        }
    }

    /// Adds or removes `id` from the selection.
    pub fn toggle_selected(&mut self, id: NodeId) {
        if !self.selection.remove(&id) && self.current_tree().contains(id) {
            self.selection.insert(id);
            self.primary = Some(id);
        }
    }

    /// Replaces the selection.
    pub fn set_selection(&mut self, ids: impl IntoIterator<Item = NodeId>) {
        let tree = self.current_tree();
        let selection: BTreeSet<NodeId> = ids.into_iter().filter(|&id| tree.contains(id)).collect();
        self.primary = selection.iter().next().copied();
        self.selection = selection;
    }

    /// Clears the selection.
    pub fn clear_selection(&mut self) {
        self.selection.clear();
        self.primary = None;
    }

    /// The selected nodes' paths, without nodes whose ancestor is selected too, in tree order.
    pub fn selected_top_paths(&self) -> Vec<NodePath> {
        let tree = self.current_tree();
        let mut paths: Vec<NodePath> = self.selection.iter().filter_map(|&id| NodePath::of(tree, id)).collect();
        paths.sort();
        let mut top: Vec<NodePath> = Vec::new();
        for path in paths {
            if !top.iter().any(|ancestor| ancestor.is_ancestor_of(&path)) {
                top.push(path);
            }
        }
        top
    }

    // ---- collapse -------------------------------------------------------------------------

    /// `true` if the node's children are hidden on the canvas.
    pub fn is_collapsed(&self, id: NodeId) -> bool {
        self.collapsed.contains(&(self.current_tree.clone(), id))
    }

    /// Hides or shows a node's children.
    pub fn set_collapsed(&mut self, id: NodeId, collapsed: bool) {
        let key = (self.current_tree.clone(), id);
        let changed = if collapsed { self.collapsed.insert(key) } else { self.collapsed.remove(&key) };
        if changed {
            self.revision += 1;
            self.collapse_revision += 1;
        }
    }

    /// Counts changes of which nodes are collapsed (in any tree).
    pub fn collapse_revision(&self) -> u64 {
        self.collapse_revision
    }

    /// Collapses every node of the current tree at `depth` that has children (an overview of a
    /// large tree).
    pub fn collapse_at_depth(&mut self, depth: usize) {
        let tree = self.current_tree();
        let Some(root) = tree.root() else { return };
        let mut frontier = vec![root];
        for _ in 0..depth {
            frontier = frontier.iter().flat_map(|&id| tree.children(id).iter().copied()).collect();
        }
        let targets: Vec<NodeId> = frontier.into_iter().filter(|&id| !tree.children(id).is_empty()).collect();
        for id in targets {
            self.set_collapsed(id, true);
        }
    }

    /// The collapsed nodes of the current tree.
    pub fn collapsed_in_current(&self) -> HashSet<NodeId> {
        self.collapsed.iter().filter(|(tree, _)| *tree == self.current_tree).map(|(_, id)| *id).collect()
    }

    // ---- editing --------------------------------------------------------------------------

    /// Applies `command`, records it for undo and selects what it focuses on.
    pub fn execute(&mut self, label: &str, command: Command) -> Result<(), CommandError> {
        self.execute_merging(label, command, None)
    }

    /// Like [`Editor::execute`], merging into the previous step if it has the same `merge_key`.
    pub fn execute_merging(&mut self, label: &str, command: Command, merge_key: Option<String>) -> Result<(), CommandError> {
        let applied = command.apply(Rc::make_mut(&mut self.document))?;
        self.history.record(label, command, applied.inverse, merge_key);
        self.after_change(applied.focus);
        Ok(())
    }

    /// Ends merging of consecutive edits (a text field lost focus).
    pub fn seal_history(&mut self) {
        self.history.seal();
    }

    /// Undoes the last step; returns its label.
    pub fn undo(&mut self) -> Result<Option<String>, CommandError> {
        let Some(entry) = self.history.pop_undo() else { return Ok(None) };
        match entry.inverse.apply(Rc::make_mut(&mut self.document)) {
            Ok(applied) => {
                let label = entry.label.clone();
                self.history.undone(entry);
                self.after_change(applied.focus);
                Ok(Some(label))
            }
            Err(error) => {
                self.history.restore_undo(entry);
                Err(error)
            }
        }
    }

    /// Redoes the last undone step; returns its label.
    pub fn redo(&mut self) -> Result<Option<String>, CommandError> {
        let Some(entry) = self.history.pop_redo() else { return Ok(None) };
        match entry.forward.apply(Rc::make_mut(&mut self.document)) {
            Ok(applied) => {
                let label = entry.label.clone();
                self.history.redone(entry);
                self.after_change(applied.focus);
                Ok(Some(label))
            }
            Err(error) => {
                self.history.restore_redo(entry);
                Err(error)
            }
        }
    }

    fn after_change(&mut self, focus: Option<(String, Vec<NodePath>)>) {
        self.revision += 1;
        self.document_revision += 1;
        self.ensure_current_tree();
        if let Some((tree_name, paths)) = focus
            && let Some(tree) = self.document.trees.get(&tree_name)
        {
            let ids: Vec<NodeId> = paths.iter().filter_map(|path| path.resolve(tree)).collect();
            if tree_name != self.current_tree {
                self.current_tree = tree_name;
            }
            self.set_selection(ids);
            return;
        }
        let tree = self.document.trees.get(&self.current_tree);
        self.selection.retain(|&id| tree.is_some_and(|tree| tree.contains(id)));
    }
}
