//! Edit commands: every change the studio makes to a document, each with an exact inverse.
//!
//! A [`Command`] addresses nodes by [`NodePath`] and is applied atomically: it either changes the
//! document completely or leaves it untouched. Applying returns the inverse command, so the
//! history can undo and redo any number of steps.

use thiserror::Error;
use umbra_engine::dispatch::{DISPATCH_KEY, dispatch_names, dispatch_value, is_dispatchable_name};
use umbra_engine::tree::{EditError, NodeKind, Position};
use umbra_engine::{Node, NodeId, Tree, TreeDocument};

use super::path::NodePath;

/// Why a command could not be applied.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum CommandError {
    /// The tree model refused the edit.
    #[error(transparent)]
    Edit(#[from] EditError),
    /// The command names a tree the document does not have.
    #[error("the document has no tree named `{0}`")]
    NoSuchTree(String),
    /// The command names a node path that does not exist.
    #[error("tree `{tree}` has no node at {path}")]
    NoSuchNode {
        /// The tree.
        tree: String,
        /// The path.
        path: NodePath,
    },
    /// A tree of that name exists already.
    #[error("a tree named `{0}` exists already")]
    TreeExists(String),
    /// A tree name must not be empty.
    #[error("a tree needs a name")]
    EmptyName,
    /// The command makes no sense as given (explained).
    #[error("{0}")]
    Invalid(String),
}

/// A reversible change to a [`TreeDocument`].
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Inserts a copy of `subtree` as child `index` of `parent` (`usize::MAX` appends), or as
    /// the root of an empty tree when `parent` is `None`.
    Insert {
        /// The tree edited.
        tree: String,
        /// The parent, `None` for the root.
        parent: Option<NodePath>,
        /// The child index (`usize::MAX` appends).
        index: usize,
        /// What to insert (copied, so ids are fresh).
        subtree: Tree,
    },
    /// Removes the node at `path` with its descendants.
    Remove {
        /// The tree edited.
        tree: String,
        /// The node removed.
        path: NodePath,
    },
    /// Moves the node at `from` to be child number `index` of `to_parent` *after* the move.
    Move {
        /// The tree edited.
        tree: String,
        /// The node moved.
        from: NodePath,
        /// The new parent (as addressed before the move).
        to_parent: NodePath,
        /// The final index among the new parent's children.
        index: usize,
    },
    /// Wraps the adjacent siblings at `paths` in a new node (`wrapper`'s kind, label, model…).
    Wrap {
        /// The tree edited.
        tree: String,
        /// The siblings, in any order.
        paths: Vec<NodePath>,
        /// The wrapper's data (its children are ignored).
        wrapper: Node,
    },
    /// Removes the node at `path` but keeps its children in its place.
    Unwrap {
        /// The tree edited.
        tree: String,
        /// The node removed.
        path: NodePath,
    },
    /// Replaces the data of the node at `path` (kind, label, description, metadata, model).
    SetNode {
        /// The tree edited.
        tree: String,
        /// The node edited.
        path: NodePath,
        /// The new data (its children are ignored).
        data: Node,
    },
    /// Adds a named tree.
    AddTree {
        /// Its name.
        name: String,
        /// The tree.
        tree: Tree,
        /// Also make it the document's main tree.
        make_main: bool,
    },
    /// Removes a named tree.
    RemoveTree {
        /// Its name.
        name: String,
    },
    /// Renames a tree and every `SubTree` reference to it.
    RenameTree {
        /// The old name.
        from: String,
        /// The new name.
        to: String,
    },
    /// Sets (or clears) the document's main tree.
    SetMainTree {
        /// The new main tree.
        name: Option<String>,
    },
    /// Replaces the document's `libraries` (the node libraries and store versions it builds on).
    SetLibraries {
        /// The new list.
        libraries: Vec<String>,
    },
    /// Sets (`Some`) or removes (`None`) the document metadata entry `key`, e.g. the trees
    /// the dispatcher runs (`umbra:dispatch`).
    SetMetadata {
        /// The key.
        key: String,
        /// The new value.
        value: Option<String>,
    },
    /// Several commands applied in order, atomically.
    Batch(Vec<Command>),
}

/// What applying a command produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Applied {
    /// The command that undoes this one.
    pub inverse: Command,
    /// The tree and nodes the user should see afterwards (to select them).
    pub focus: Option<(String, Vec<NodePath>)>,
}

fn tree_mut<'a>(document: &'a mut TreeDocument, name: &str) -> Result<&'a mut Tree, CommandError> {
    document.trees.get_mut(name).ok_or_else(|| CommandError::NoSuchTree(name.to_owned()))
}

fn resolve(tree: &Tree, name: &str, path: &NodePath) -> Result<NodeId, CommandError> {
    path.resolve(tree).ok_or_else(|| CommandError::NoSuchNode { tree: name.to_owned(), path: path.clone() })
}

fn path_of(tree: &Tree, name: &str, id: NodeId) -> Result<NodePath, CommandError> {
    NodePath::of(tree, id).ok_or_else(|| CommandError::Invalid(format!("node {id} of tree `{name}` is detached")))
}

/// A detached copy of a node's data (kind, label, description, metadata, model).
pub fn node_data(node: &Node) -> Node {
    let mut data = Node::new(node.kind.clone());
    data.label.clone_from(&node.label);
    data.description.clone_from(&node.description);
    data.metadata.clone_from(&node.metadata);
    data.model.clone_from(&node.model);
    data
}

fn write_data(tree: &mut Tree, id: NodeId, data: &Node) -> Result<(), CommandError> {
    tree.replace_kind(id, data.kind.clone())?;
    let node = tree.get_mut(id).ok_or(EditError::UnknownNode(id))?;
    node.label.clone_from(&data.label);
    node.description.clone_from(&data.description);
    node.metadata.clone_from(&data.metadata);
    node.model.clone_from(&data.model);
    Ok(())
}

#[allow(clippy::unnecessary_wraps)] // builds the `Applied::focus` field as it is
fn focus(tree: &str, paths: Vec<NodePath>) -> Option<(String, Vec<NodePath>)> {
    Some((tree.to_owned(), paths))
}

impl Command {
    /// Applies the command; on error the document is unchanged.
    pub fn apply(&self, document: &mut TreeDocument) -> Result<Applied, CommandError> {
        match self {
            Self::Insert { tree, parent, index, subtree } => apply_insert(document, tree, parent.as_ref(), *index, subtree),
            Self::Remove { tree, path } => apply_remove(document, tree, path),
            Self::Move { tree, from, to_parent, index } => apply_move(document, tree, from, to_parent, *index),
            Self::Wrap { tree, paths, wrapper } => apply_wrap(document, tree, paths, wrapper),
            Self::Unwrap { tree, path } => apply_unwrap(document, tree, path),
            Self::SetNode { tree: name, path, data } => {
                let tree = tree_mut(document, name)?;
                let id = resolve(tree, name, path)?;
                let old = tree.get(id).map(node_data).ok_or(EditError::UnknownNode(id))?;
                write_data(tree, id, data)?;
                Ok(Applied {
                    inverse: Self::SetNode { tree: name.clone(), path: path.clone(), data: old },
                    focus: focus(name, vec![path.clone()]),
                })
            }
            Self::AddTree { name, tree, make_main } => {
                if name.trim().is_empty() {
                    return Err(CommandError::EmptyName);
                }
                if document.trees.contains_key(name) {
                    return Err(CommandError::TreeExists(name.clone()));
                }
                document.trees.insert(name.clone(), tree.clone());
                let mut inverse = Self::RemoveTree { name: name.clone() };
                if *make_main {
                    inverse = Self::Batch(vec![Self::SetMainTree { name: document.main_tree.clone() }, inverse]);
                    document.main_tree = Some(name.clone());
                }
                Ok(Applied { inverse, focus: focus(name, vec![NodePath::root()]) })
            }
            Self::RemoveTree { name } => {
                let tree = document.trees.remove(name).ok_or_else(|| CommandError::NoSuchTree(name.clone()))?;
                let was_main = document.main_tree.as_deref() == Some(name.as_str());
                if was_main {
                    document.main_tree = None;
                }
                let add_back = Self::AddTree { name: name.clone(), tree, make_main: was_main };
                // A removed tree leaves the dispatch list; undo puts both back.
                let inverse = match rewrite_dispatch_list(document, name, None) {
                    Some(old) => Self::Batch(vec![add_back, Self::SetMetadata { key: DISPATCH_KEY.to_owned(), value: Some(old) }]),
                    None => add_back,
                };
                Ok(Applied { inverse, focus: None })
            }
            Self::RenameTree { from, to } => apply_rename(document, from, to),
            Self::SetMainTree { name } => {
                if let Some(name) = name
                    && !document.trees.contains_key(name)
                {
                    return Err(CommandError::NoSuchTree(name.clone()));
                }
                let old = std::mem::replace(&mut document.main_tree, name.clone());
                Ok(Applied { inverse: Self::SetMainTree { name: old }, focus: None })
            }
            Self::SetLibraries { libraries } => {
                let old = std::mem::replace(&mut document.libraries, libraries.clone());
                Ok(Applied { inverse: Self::SetLibraries { libraries: old }, focus: None })
            }
            Self::SetMetadata { key, value } => {
                let old = match value {
                    Some(value) => document.metadata.insert(key.clone(), value.clone()),
                    None => document.metadata.remove(key),
                };
                Ok(Applied { inverse: Self::SetMetadata { key: key.clone(), value: old }, focus: None })
            }
            Self::Batch(commands) => apply_batch(document, commands),
        }
    }

    /// A short description for menus and the log ("Undo remove").
    pub fn describe(&self) -> &'static str {
        match self {
            Self::Insert { .. } => "insert",
            Self::Remove { .. } => "delete",
            Self::Move { .. } => "move",
            Self::Wrap { .. } => "wrap",
            Self::Unwrap { .. } => "unwrap",
            Self::SetNode { .. } => "edit node",
            Self::AddTree { .. } => "add tree",
            Self::RemoveTree { .. } => "delete tree",
            Self::RenameTree { .. } => "rename tree",
            Self::SetMainTree { .. } => "set main tree",
            Self::SetLibraries { .. } => "set libraries",
            Self::SetMetadata { .. } => "set document metadata",
            Self::Batch(_) => "edit",
        }
    }
}

fn apply_insert(
    document: &mut TreeDocument,
    name: &str,
    parent: Option<&NodePath>,
    index: usize,
    subtree: &Tree,
) -> Result<Applied, CommandError> {
    if subtree.is_empty() {
        return Err(CommandError::Invalid("nothing to insert".to_owned()));
    }
    let tree = tree_mut(document, name)?;
    let new_root = match parent {
        None => tree.insert_tree(None, subtree)?,
        Some(parent) => {
            let parent_id = resolve(tree, name, parent)?;
            tree.insert_tree(Some(Position::at(parent_id, index)), subtree)?
        }
    };
    let id = new_root.ok_or_else(|| CommandError::Invalid("nothing to insert".to_owned()))?;
    let path = path_of(tree, name, id)?;
    Ok(Applied { inverse: Command::Remove { tree: name.to_owned(), path: path.clone() }, focus: focus(name, vec![path]) })
}

fn apply_remove(document: &mut TreeDocument, name: &str, path: &NodePath) -> Result<Applied, CommandError> {
    let tree = tree_mut(document, name)?;
    let id = resolve(tree, name, path)?;
    let detached = tree.remove(id)?;
    let (parent, index, focus_path) = match path.split_last() {
        Some((parent, index)) => {
            let siblings = parent.resolve(tree).map_or(0, |p| tree.children(p).len());
            let focus_path = if siblings == 0 { parent.clone() } else { parent.child(index.min(siblings - 1)) };
            (Some(parent), index, focus_path)
        }
        None => (None, 0, NodePath::root()),
    };
    let focus_paths = if tree.is_empty() { Vec::new() } else { vec![focus_path] };
    Ok(Applied { inverse: Command::Insert { tree: name.to_owned(), parent, index, subtree: detached }, focus: focus(name, focus_paths) })
}

fn apply_move(
    document: &mut TreeDocument,
    name: &str,
    from: &NodePath,
    to_parent: &NodePath,
    index: usize,
) -> Result<Applied, CommandError> {
    let tree = tree_mut(document, name)?;
    let id = resolve(tree, name, from)?;
    let target = resolve(tree, name, to_parent)?;
    let old_parent = tree.parent(id).ok_or_else(|| CommandError::Invalid("the root cannot be moved".to_owned()))?;
    let old_index = tree.index_in_parent(id).unwrap_or(0);
    // The engine's index counts positions before the node is taken out.
    let engine_index = if old_parent == target {
        let last = tree.children(target).len() - 1;
        if index > last {
            return Err(EditError::IndexOutOfRange { node: target, index, len: last + 1 }.into());
        }
        if index > old_index { index + 1 } else { index }
    } else {
        index
    };
    tree.move_node(id, Position::at(target, engine_index))?;
    let new_path = path_of(tree, name, id)?;
    let old_parent_path = path_of(tree, name, old_parent)?;
    Ok(Applied {
        inverse: Command::Move { tree: name.to_owned(), from: new_path.clone(), to_parent: old_parent_path, index: old_index },
        focus: focus(name, vec![new_path]),
    })
}

fn apply_wrap(document: &mut TreeDocument, name: &str, paths: &[NodePath], wrapper: &Node) -> Result<Applied, CommandError> {
    let tree = tree_mut(document, name)?;
    let ids = paths.iter().map(|path| resolve(tree, name, path)).collect::<Result<Vec<_>, _>>()?;
    let wrapper_id = tree.wrap(&ids, wrapper.kind.clone())?;
    // Cannot fail: the kind was just set by `wrap`.
    write_data(tree, wrapper_id, wrapper)?;
    let path = path_of(tree, name, wrapper_id)?;
    Ok(Applied { inverse: Command::Unwrap { tree: name.to_owned(), path: path.clone() }, focus: focus(name, vec![path]) })
}

fn apply_unwrap(document: &mut TreeDocument, name: &str, path: &NodePath) -> Result<Applied, CommandError> {
    let tree = tree_mut(document, name)?;
    let id = resolve(tree, name, path)?;
    if tree.children(id).is_empty() {
        return Err(CommandError::Invalid("the node has no children to keep; delete it instead".to_owned()));
    }
    let data = tree.get(id).map(node_data).ok_or(EditError::UnknownNode(id))?;
    let children = tree.unwrap_node(id)?;
    let paths = children.iter().map(|&child| path_of(tree, name, child)).collect::<Result<Vec<_>, _>>()?;
    Ok(Applied { inverse: Command::Wrap { tree: name.to_owned(), paths: paths.clone(), wrapper: data }, focus: focus(name, paths) })
}

fn apply_rename(document: &mut TreeDocument, from: &str, to: &str) -> Result<Applied, CommandError> {
    if to.trim().is_empty() {
        return Err(CommandError::EmptyName);
    }
    if from == to {
        return Err(CommandError::Invalid("the new name is the old name".to_owned()));
    }
    if document.trees.contains_key(to) {
        return Err(CommandError::TreeExists(to.to_owned()));
    }
    if !document.trees.contains_key(from) {
        return Err(CommandError::NoSuchTree(from.to_owned()));
    }
    let dispatched = document.metadata.get(DISPATCH_KEY).is_some_and(|value| dispatch_names(value).any(|name| name == from));
    if dispatched && !is_dispatchable_name(to) {
        return Err(CommandError::Invalid(format!(
            "`{from}` runs through the dispatcher (`{DISPATCH_KEY}`), whose list separates names by spaces and commas: `{to}` cannot be listed"
        )));
    }
    // Renaming back (the inverse) rewrites the list back.
    rewrite_dispatch_list(document, from, Some(to));
    let tree = document.trees.remove(from).ok_or_else(|| CommandError::NoSuchTree(from.to_owned()))?;
    document.trees.insert(to.to_owned(), tree);
    if document.main_tree.as_deref() == Some(from) {
        document.main_tree = Some(to.to_owned());
    }
    for tree in document.trees.values_mut() {
        let references: Vec<NodeId> = tree.subtree_references().into_iter().filter(|(_, name)| *name == from).map(|(id, _)| id).collect();
        for id in references {
            if let Some(node) = tree.get_mut(id)
                && let NodeKind::SubTree { tree: referenced, .. } = &mut node.kind
            {
                to.clone_into(referenced);
            }
        }
    }
    Ok(Applied { inverse: Command::RenameTree { from: to.to_owned(), to: from.to_owned() }, focus: focus(to, vec![NodePath::root()]) })
}

/// Renames (`Some`) or drops (`None`) tree `name` in the document's dispatch list; returns the
/// list as it was if it named the tree (the key is removed when the list becomes empty).
fn rewrite_dispatch_list(document: &mut TreeDocument, name: &str, to: Option<&str>) -> Option<String> {
    let old = document.metadata.get(DISPATCH_KEY)?.clone();
    if !dispatch_names(&old).any(|listed| listed == name) {
        return None;
    }
    let names: Vec<&str> = dispatch_names(&old).filter_map(|listed| if listed == name { to } else { Some(listed) }).collect();
    if names.is_empty() {
        document.metadata.remove(DISPATCH_KEY);
    } else {
        document.metadata.insert(DISPATCH_KEY.to_owned(), dispatch_value(names));
    }
    Some(old)
}

fn apply_batch(document: &mut TreeDocument, commands: &[Command]) -> Result<Applied, CommandError> {
    let mut inverses = Vec::with_capacity(commands.len());
    let mut last_focus: Option<(String, Vec<NodePath>)> = None;
    for command in commands {
        match command.apply(document) {
            Ok(applied) => {
                inverses.push(applied.inverse);
                last_focus = match (last_focus, applied.focus) {
                    (Some((tree, mut paths)), Some((new_tree, new_paths))) if tree == new_tree => {
                        paths.extend(new_paths);
                        Some((tree, paths))
                    }
                    (previous, None) => previous,
                    (_, new) => new,
                };
            }
            Err(error) => {
                // Roll back what was applied so the batch is atomic.
                for inverse in inverses.iter().rev() {
                    let _ = inverse.apply(document);
                }
                return Err(error);
            }
        }
    }
    inverses.reverse();
    Ok(Applied { inverse: Command::Batch(inverses), focus: last_focus })
}
