//! # Umbra engine
//!
//! The core every other Umbra crate stands on: the behavior-tree model ([`tree`]), the tick
//! executor with the PAUSED status of Human Action Nodes ([`exec`]), the knowledge base
//! ([`kb`]), first-order-logic conditions ([`logic`]), STRIPS action models ([`model`]), PDDL
//! domains, problems, grounding and plan validation ([`pddl`]) and the tree file formats
//! ([`mod@format`]: canonical JSON and BehaviorTree.CPP v4 XML). Every resource budget — file
//! sizes, tree depth, SubTree expansion, grounding, SAT clauses — is one table in [`limits`].
//!
//! This crate has no GUI, no threads and no file-system access, and compiles to
//! `wasm32-unknown-unknown`; readers of included files are supplied by the caller.

pub mod analysis;
pub mod blackboard;
pub mod dispatch;
pub mod dsn;
pub mod exec;
pub mod format;
pub mod hash;
pub mod kb;
pub mod limits;
pub mod logic;
pub mod model;
pub mod order;
pub mod pddl;
pub mod phast;
pub mod sexpr;
pub mod span;
mod status;
pub mod tree;

pub use exec::INITIAL_PHASE;
pub use kb::KnowledgeBase;
pub use limits::{Limit, LimitExceeded, Limits};
pub use model::ActionModel;
pub use span::{LineCol, SourceError, SourceLocation, Span};
pub use status::Status;
pub use tree::{Node, NodeId, NodeKind, Tree, TreeDocument};
