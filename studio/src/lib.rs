//! # Umbra Studio
//!
//! The visual behavior-tree editor of Umbra, one code base for the native app
//! (`cargo run -p umbra_studio`) and the browser (Trunk, `web/index.html`).
//!
//! - [`editor`]: the editing model — document, undo/redo commands, selection, clipboard.
//! - [`layout`]: the tidy top-down tree layout (a pure function) and its incremental cache.
//! - [`canvas`]: drawing and interacting with the laid-out tree.
//! - [`palette`], [`inspector`], [`diagnostics`], [`run`]: the panels around the canvas;
//!   [`learn`]: learning a node library from demonstrations (thesis ch. 5) off the UI thread;
//!   [`monitor`]: a BehaviorTree.CPP run (its `.btlog`) replayed on the canvas.
//! - [`remote`]: the server — `umbra serve` or a World Wide Lab store — behind one HTTP boundary;
//!   [`store_palette`]: the store's libraries and subtrees in the palette.
//! - [`StudioApp`]: everything together, as an `eframe::App`.
//!
//! The studio opens with embedded defaults ([`examples`]): the pick-and-place tree of thesis
//! Fig 2.5 and a conveyor knowledge base with scripted leaves to run it against.

pub mod actions;
pub mod app;
pub mod canvas;
pub mod diagnostics;
pub mod editor;
pub mod examples;
pub mod fonts;
pub mod inspector;
pub mod layout;
pub mod learn;
pub mod models;
pub mod monitor;
pub mod palette;
pub mod persist;
pub mod remote;
pub mod run;
pub mod store_palette;
pub mod visuals;

pub use app::StudioApp;

/// The stack the web build reserves (`.cargo/config.toml`): enough for trees of the default
/// `max_tree_depth`, which the studio's tests check on a thread of this size.
pub const WASM_STACK_BYTES: usize = 8 * 1024 * 1024;
