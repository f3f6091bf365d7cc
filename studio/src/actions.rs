//! Everything a user can ask the studio to do, as values: menus, toolbar buttons, keyboard
//! shortcuts, the canvas and the palette all produce [`Action`]s, and
//! [`crate::StudioApp::perform`] carries them out in one place.

use egui::{Key, KeyboardShortcut, Modifiers};
use umbra_engine::format::TreeFormat;
use umbra_engine::{Node, NodeId, NodeKind, Tree};

use crate::app::BottomTab;
use crate::editor::ops::Placement;

/// A palette entry being dragged onto the canvas.
#[derive(Clone, Debug, PartialEq)]
pub struct PaletteDrag {
    /// What the palette shows (for the log).
    pub title: String,
    /// The subtree inserted on drop.
    pub tree: Tree,
    /// Trees it references by SubTree, added to the document if it lacks them (library
    /// entries carry their sub-patterns).
    pub extra_trees: Vec<(String, Tree)>,
    /// The `libraries` entry it builds on (a pinned store version), added to the document if
    /// it lacks it.
    pub library: Option<String>,
}

/// Arrow-key navigation on the canvas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// To the parent.
    Up,
    /// To the first child.
    Down,
    /// To the previous sibling.
    Left,
    /// To the next sibling.
    Right,
}

/// A user intent.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Start an empty document.
    New,
    /// Open a file's text: picked, dropped or received from the browser (a tree, a PDDL
    /// domain or a node library, told apart by content).
    OpenText {
        /// The file's name (or path), for messages and relative includes.
        name: String,
        /// Its text.
        text: String,
    },
    /// Open a file's bytes: a BehaviorTree.CPP run log (`.btlog`, told apart by its magic
    /// bytes) to replay, else text as [`Action::OpenText`].
    OpenBytes {
        /// The file's name (or path).
        name: String,
        /// Its bytes.
        bytes: Vec<u8>,
    },
    /// Open the file at this path (native).
    OpenPath(String),
    /// Write the document to this path (native) or download it under this name (web).
    SaveTo(String, TreeFormat),
    /// Open a tree file (JSON or BT.CPP XML).
    Open,
    /// Save to the current file (asks for a name the first time).
    Save,
    /// Save under a new name.
    SaveAs,
    /// Export as BehaviorTree.CPP XML.
    ExportXml,
    /// Save the current PHAST tree's shared control template (Alg 11).
    ExportSct,
    /// Write the current PHAST tree's SCT to this path (native) or download it (web).
    SaveSctTo(String),
    /// Open an embedded example tree.
    LoadExample(usize),
    /// Open a generated tree of about this many nodes.
    LoadGenerated(usize),
    /// Open the reference tree of the simulated cell of this name.
    LoadCellTree(String),
    /// Undo the last edit.
    Undo,
    /// Redo the last undone edit.
    Redo,
    /// Copy the selection to the clipboard.
    Copy,
    /// Copy and delete the selection.
    Cut,
    /// Paste clipboard text.
    Paste(String),
    /// Duplicate the selection.
    Duplicate,
    /// Delete the selection.
    Delete,
    /// Select every node of the tree.
    SelectAll,
    /// Clear the selection.
    ClearSelection,
    /// Select only this node.
    Select(NodeId),
    /// Add or remove this node from the selection.
    ToggleSelect(NodeId),
    /// Replace the selection.
    SetSelection(Vec<NodeId>),
    /// Move the selection with the arrow keys.
    Navigate(Direction),
    /// Move the selected node among its siblings (negative = left).
    Shift(isize),
    /// Move a node (drag and drop).
    MoveNode(NodeId, Placement),
    /// Insert a palette entry (at the placement, or at the selection).
    Insert(PaletteDrag, Option<Placement>),
    /// Wrap the selection in a new node of this kind.
    Wrap(NodeKind),
    /// Remove the selected node but keep its children.
    Unwrap,
    /// Move the selection into a new tree referenced by a SubTree node.
    ExtractSubTree,
    /// Change a node's data (label, parameters, formula, model, description): the inspector's
    /// edits. `field` names the change in the undo history; edits of one field merge into one
    /// undo step until [`Action::SealHistory`].
    EditNode {
        /// The node of the shown tree.
        node: NodeId,
        /// Its new data (children and parent are ignored).
        data: Box<Node>,
        /// What changed (`label`, `formula`, `model`, …).
        field: &'static str,
    },
    /// End the current undo group (typing stopped).
    SealHistory,
    /// Show another tree of the document (opening a SubTree).
    OpenTree(String),
    /// Open the tree a SubTree node refers to.
    OpenSubTreeOf(NodeId),
    /// Go back to the tree shown before.
    Back,
    /// Create a new empty tree in the document.
    AddTree,
    /// Make the shown tree the main tree.
    SetMainTree,
    /// Collapse or expand a node.
    ToggleCollapse(NodeId),
    /// Expand every node.
    ExpandAll,
    /// Fit the tree into the canvas.
    FitView,
    /// Zoom in one step.
    ZoomIn,
    /// Zoom out one step.
    ZoomOut,
    /// Show a node on the canvas (diagnostic clicked).
    Focus(String, NodeId),
    /// Tick once.
    Step,
    /// Run or pause.
    TogglePlay,
    /// Tick the playing run on by this many seconds of frame time.
    AdvanceRun(f32),
    /// Reset the run.
    ResetRun,
    /// Set the tick rate of a playing run, in ticks per second.
    SetTickRate(f32),
    /// Show this recorded tick (an index into the run's history); `None` follows the latest.
    ShowTick(Option<usize>),
    /// Show the monitored run after this many transitions; `None` follows the latest.
    ShowTransition(Option<usize>),
    /// Stop showing the monitored run (the document stays; a live one is detached first).
    CloseMonitor,
    /// Open the dialog that attaches to a running BT.CPP process.
    OpenAttachDialog,
    /// Attach to the BT.CPP process at this `host:port` (through the server).
    Attach(String),
    /// Stop watching the live process (what arrived stays).
    Detach,
    /// Set a breakpoint or a status injection on a node of the live process.
    SetHook(umbra_engine::format::monitored::MonitorHook),
    /// Remove the hook of this node (uid) of the live process.
    RemoveHook(u16),
    /// Release the node waiting at its breakpoint in the live process.
    Unlock(umbra_engine::format::monitored::UnlockRequest),
    /// Run against the simulated cell `name` with `seed`.
    PickCell {
        /// The cell (`conveyor`, …).
        name: String,
        /// The seed of its random streams.
        seed: u64,
    },
    /// Run these trees of the document on the cell's robot through the dispatcher (thesis
    /// §6.3), the first with the highest priority; empty: the main tree alone. Kept in the
    /// document's `umbra:dispatch` metadata (an undoable edit).
    SetDispatched(Vec<String>),
    /// Run against the embedded knowledge base at this index of
    /// [`crate::examples::KNOWLEDGE_BASES`] with scripted leaves.
    PickKnowledgeBase(usize),
    /// Simulate the human finishing this Human Action Node.
    CompleteHumanAction(NodeId),
    /// Switch dark/light theme.
    ToggleTheme,
    /// Show a tab of the bottom panel.
    ShowTab(BottomTab),
    /// Put the cursor in the palette search field.
    FocusSearch,
    /// The palette's search field has the cursor.
    SearchFocused,
    /// Show the keyboard shortcut list.
    ShowShortcuts,
    /// Open the dialog that publishes the document to the World Wide Lab store.
    OpenPublishDialog,
    /// Open the dialog that finds and opens a tree from the store.
    OpenStoreDialog,
    /// Open the dialog that learns a node library from demonstrations.
    OpenLearnDialog,
    /// Learn from the demonstrations of the open learning dialog.
    StartLearning,
    /// Open the sign-in dialog (a token for a store that hands out no session).
    SignIn,
    /// Forget the store token.
    SignOut,
    /// Run the document in the picked cell on the server, watched in rerun's web viewer.
    RunInRerun,
    /// Stop the server's run.
    StopServedRun,
}

/// A keyboard shortcut and what it does, for the help window and the key handler.
pub struct Shortcut {
    /// The keys.
    pub keys: KeyboardShortcut,
    /// What it does.
    pub description: &'static str,
    /// The action, given the selected node (`None` if it needs one and there is none).
    pub action: fn(Option<NodeId>) -> Option<Action>,
}

const fn shortcut(modifiers: Modifiers, key: Key, description: &'static str, action: fn(Option<NodeId>) -> Option<Action>) -> Shortcut {
    Shortcut { keys: KeyboardShortcut::new(modifiers, key), description, action }
}

const CMD: Modifiers = Modifiers::COMMAND;
const CMD_SHIFT: Modifiers = Modifiers { shift: true, ..Modifiers::COMMAND };
const NONE: Modifiers = Modifiers::NONE;
const ALT: Modifiers = Modifiers::ALT;
const SEQUENCE: NodeKind = NodeKind::Sequence { mode: umbra_engine::tree::SequenceMode::Memory };
const FALLBACK: NodeKind = NodeKind::Fallback { mode: umbra_engine::tree::FallbackMode::Memory };

/// Shortcuts that work everywhere except inside a text field. Longer modifier combinations come
/// first, so Ctrl+Shift+Z is not taken for Ctrl+Z.
pub const SHORTCUTS: &[Shortcut] = &[
    shortcut(CMD_SHIFT, Key::S, "Save as…", |_| Some(Action::SaveAs)),
    shortcut(CMD_SHIFT, Key::E, "Export BehaviorTree.CPP XML", |_| Some(Action::ExportXml)),
    shortcut(CMD_SHIFT, Key::Z, "Redo", |_| Some(Action::Redo)),
    shortcut(CMD_SHIFT, Key::G, "Wrap the selection in a Fallback", |_| Some(Action::Wrap(FALLBACK))),
    shortcut(CMD_SHIFT, Key::U, "Unwrap: remove the node, keep its children", |_| Some(Action::Unwrap)),
    shortcut(CMD, Key::N, "New document", |_| Some(Action::New)),
    shortcut(CMD, Key::O, "Open a tree file (JSON or BT.CPP XML)", |_| Some(Action::Open)),
    shortcut(CMD, Key::S, "Save", |_| Some(Action::Save)),
    shortcut(CMD, Key::Z, "Undo", |_| Some(Action::Undo)),
    shortcut(CMD, Key::Y, "Redo", |_| Some(Action::Redo)),
    shortcut(CMD, Key::D, "Duplicate the selection", |_| Some(Action::Duplicate)),
    shortcut(CMD, Key::A, "Select all nodes", |_| Some(Action::SelectAll)),
    shortcut(CMD, Key::G, "Wrap the selection in a Sequence", |_| Some(Action::Wrap(SEQUENCE))),
    shortcut(CMD, Key::E, "Extract the selection as a SubTree", |_| Some(Action::ExtractSubTree)),
    shortcut(CMD, Key::F, "Search the palette", |_| Some(Action::FocusSearch)),
    shortcut(CMD, Key::Plus, "Zoom in", |_| Some(Action::ZoomIn)),
    shortcut(CMD, Key::Equals, "Zoom in", |_| Some(Action::ZoomIn)),
    shortcut(CMD, Key::Minus, "Zoom out", |_| Some(Action::ZoomOut)),
    shortcut(ALT, Key::P, "Publish the document to the World Wide Lab store", |_| Some(Action::OpenPublishDialog)),
    shortcut(ALT, Key::O, "Open a tree from the World Wide Lab store", |_| Some(Action::OpenStoreDialog)),
    shortcut(ALT, Key::L, "Learn a node library from demonstrations", |_| Some(Action::OpenLearnDialog)),
    shortcut(ALT, Key::R, "Run in rerun: run the tree in the picked cell on the server", |_| Some(Action::RunInRerun)),
    shortcut(ALT, Key::ArrowLeft, "Move the node left (earlier in tick order)", |_| Some(Action::Shift(-1))),
    shortcut(ALT, Key::ArrowRight, "Move the node right (later in tick order)", |_| Some(Action::Shift(1))),
    shortcut(ALT, Key::ArrowUp, "Back to the previous tree", |_| Some(Action::Back)),
    shortcut(Modifiers::SHIFT, Key::F5, "Reset the run", |_| Some(Action::ResetRun)),
    shortcut(NONE, Key::Delete, "Delete the selection", |_| Some(Action::Delete)),
    shortcut(NONE, Key::Backspace, "Delete the selection", |_| Some(Action::Delete)),
    shortcut(NONE, Key::Escape, "Clear the selection", |_| Some(Action::ClearSelection)),
    shortcut(NONE, Key::ArrowUp, "Select the parent", |_| Some(Action::Navigate(Direction::Up))),
    shortcut(NONE, Key::ArrowDown, "Select the first child", |_| Some(Action::Navigate(Direction::Down))),
    shortcut(NONE, Key::ArrowLeft, "Select the previous sibling", |_| Some(Action::Navigate(Direction::Left))),
    shortcut(NONE, Key::ArrowRight, "Select the next sibling", |_| Some(Action::Navigate(Direction::Right))),
    shortcut(CMD, Key::Enter, "Learn from the demonstrations (in the learning dialog)", |_| Some(Action::StartLearning)),
    shortcut(NONE, Key::Enter, "Open the selected SubTree", |selected| selected.map(Action::OpenSubTreeOf)),
    shortcut(NONE, Key::Space, "Collapse or expand the selected node", |selected| selected.map(Action::ToggleCollapse)),
    shortcut(NONE, Key::F, "Fit the tree into view", |_| Some(Action::FitView)),
    shortcut(NONE, Key::F5, "Run / pause", |_| Some(Action::TogglePlay)),
    shortcut(NONE, Key::F10, "Tick once", |_| Some(Action::Step)),
    shortcut(NONE, Key::F1, "Show these shortcuts", |_| Some(Action::ShowShortcuts)),
];

/// The menu label of the first shortcut for `description` ("Ctrl+Z").
pub fn shortcut_text(ctx: &egui::Context, description: &str) -> String {
    SHORTCUTS
        .iter()
        .find(|shortcut| shortcut.description == description)
        .map(|shortcut| ctx.format_shortcut(&shortcut.keys))
        .unwrap_or_default()
}
