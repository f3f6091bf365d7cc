//! The named parts of [`super::StudioApp`]'s state besides the editor, the run and the
//! diagnostics: what the document refers to ([`Sources`]), the view settings ([`View`]), the
//! panels' own widget state ([`Panels`]) and the log.

use std::rc::Rc;
use std::sync::Arc;

use umbra_engine::format::btcpp::ImportWarning;
use umbra_engine::pddl::{Domain, Problem};

use super::files::Dialogs;
use crate::diagnostics::Severity;
use crate::inspector::Inspector;
use crate::palette::{Palette, PaletteEntry};

/// A PDDL domain the studio loaded: action leaves bind to it and the palette offers its actions.
pub struct LoadedDomain {
    /// The file it came from.
    pub file_name: String,
    /// Its text (kept for the autosave).
    pub text: String,
    /// The parsed domain.
    pub domain: Arc<Domain>,
}

/// A PDDL problem the studio loaded: with the domain, it is the initial state the document is
/// checked in (its invariants inferred by h²), as `umbra check` does.
pub struct LoadedProblem {
    /// The file it came from.
    pub file_name: String,
    /// Its text (kept for the autosave).
    pub text: String,
    /// The parsed problem.
    pub problem: Problem,
}

/// A learned node library the palette offers.
pub struct LoadedLibrary {
    /// The file it came from.
    pub file_name: String,
    /// Its entries as palette entries.
    pub entries: Vec<PaletteEntry>,
}

/// A store version the document builds on (a `wwl:` entry of its `libraries`), pulled.
pub struct StoreLibrary {
    /// What it is to a tree that builds on it: a node library or a subtree document.
    pub role: umbra_store::DependencyRole,
    /// Its trees (a library's behaviours as one document).
    pub document: Arc<umbra_engine::TreeDocument>,
}

/// What the document refers to and came with, besides itself.
#[derive(Default)]
pub struct Sources {
    /// The loaded PDDL domain.
    pub domain: Option<LoadedDomain>,
    /// The loaded PDDL problem.
    pub problem: Option<LoadedProblem>,
    /// The loaded node library.
    pub library: Option<LoadedLibrary>,
    /// Warnings of the BT.CPP import that produced the document.
    pub import_warnings: Vec<ImportWarning>,
    /// What the palette's store section lists, by `org/name@version`.
    pub store_items: std::collections::BTreeMap<String, crate::store_palette::StoreItem>,
    /// The pulled store versions documents build on, by `org/name@version`.
    pub store_libraries: std::collections::BTreeMap<String, StoreLibrary>,
    /// Bumped on every change above (part of what diagnostics and the palette depend on).
    pub revision: u64,
}

/// The bottom panel's tabs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BottomTab {
    /// The diagnostics list.
    Diagnostics,
    /// Run timeline and KB view.
    Run,
    /// Messages.
    Log,
}

/// How the studio looks, independently of the document.
pub struct View {
    /// Dark theme?
    pub dark_mode: bool,
    /// The bottom panel's tab.
    pub bottom_tab: BottomTab,
    /// The trees shown before the current one (for Back).
    pub tree_history: Vec<String>,
    /// Is the keyboard-shortcut window open?
    pub show_shortcuts: bool,
    /// Put the cursor in the palette's search field on the next frame.
    pub focus_search: bool,
}

impl Default for View {
    fn default() -> Self {
        Self { dark_mode: true, bottom_tab: BottomTab::Diagnostics, tree_history: Vec::new(), show_shortcuts: false, focus_search: false }
    }
}

/// What the palette entries depend on: (document revision, shown tree, run world revision,
/// sources revision).
pub(super) type PaletteKey = (u64, String, u64, u64);

/// The panels' own widget state: what a widget keeps between frames that is not the studio's
/// state (search text, text being typed, open dialogs, caches, what was applied to egui).
#[derive(Default)]
pub(super) struct Panels {
    pub palette: Palette,
    pub inspector: Inspector,
    pub dialogs: Dialogs,
    pub store: super::store_ui::StoreUi,
    pub attach: super::attach::AttachUi,
    pub palette_cache: Option<(PaletteKey, Rc<Vec<PaletteEntry>>)>,
    pub theme_applied: Option<bool>,
    pub fonts_installed: bool,
}

/// One line of the log panel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogLine {
    /// Error, warning or info.
    pub severity: Severity,
    /// The text.
    pub text: String,
}
