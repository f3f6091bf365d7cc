//! The three ways of writing the screwing task that thesis §6.3.5 compares:
//! - [`sequential`] (Fig 6.9, made runnable with HANs so the robot knows when the human is
//!   done): one tree, lamp then gearbox; while the human works the robot waits, since it can
//!   only switch tasks when the tree ends;
//! - [`han_trees`] (Fig 6.10a): a lamp tree and a gearbox tree, each pausing at its HANs, for
//!   the dispatcher — the robot fastens one product while the human prepares the other;
//! - [`parallel`] (Fig 6.10b): one tree whose parallel node runs both products' branches.

use umbra_engine::TreeDocument;
use umbra_engine::tree::build::{NodeSpec, action, human_action, sequence};

use crate::cell::{CellError, load_reference_tree};
use crate::hrc::DispatchedTree;

/// Fig 6.9: the shipped `screwing_sequential.json`.
pub fn sequential() -> Result<TreeDocument, CellError> {
    load_reference_tree("screwing", include_str!("../../../assets/trees/cells/screwing_sequential.json"))
}

/// Fig 6.10b: the shipped `screwing_parallel.json`.
pub fn parallel() -> Result<TreeDocument, CellError> {
    load_reference_tree("screwing", include_str!("../../../assets/trees/cells/screwing_parallel.json"))
}

fn product(screws: [&str; 3], remove: bool) -> NodeSpec {
    let mut children = vec![human_action("place-screws", &screws).label(format!("human places {}", screws.join(", ")))];
    children.extend(screws.map(|screw| action("fasten", &[screw]).label(format!("fasten({screw})"))));
    if remove {
        children.push(human_action("remove-lamp", &[]).label("human removes the lamp"));
    }
    sequence(children)
}

/// Fig 6.10a: the lamp tree (place, fasten ×3, remove) and the gearbox tree (place, fasten
/// ×3), the lamp first when both are ready.
pub fn han_trees() -> Vec<DispatchedTree> {
    let tree = |name: &str, root: NodeSpec, priority| {
        let mut document = TreeDocument::single(name, root.label(name.to_lowercase()).build());
        document.metadata.insert("source".to_owned(), "thesis Fig 6.10a: one HAN tree per product, dispatched".to_owned());
        DispatchedTree { name: name.to_lowercase(), document, priority }
    };
    vec![tree("Lamp", product(["s1", "s2", "s3"], true), 1), tree("Gearbox", product(["g1", "g2", "g3"], false), 0)]
}
