//! The tree model: nodes in an arena with stable ids, validated edits, and documents holding
//! several named trees (thesis Definition 2.3.1).

mod arena;
pub mod build;
mod document;
mod edit;
mod node;

pub use arena::{StructureProblem, Tree};
pub use document::{FORMAT_VERSION, Include, NodeCategory, NodeModelDeclaration, PortDeclaration, TreeDocument};
pub use edit::{EditError, Position};
pub use node::{FallbackMode, LeafCall, Node, NodeClass, NodeId, NodeKind, SequenceMode};
