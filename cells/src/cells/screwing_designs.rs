//! The three ways of writing the screwing task that thesis §6.3.5 compares:
//! - [`sequential`] (Fig 6.9, made runnable with HANs so the robot knows when the human is
//!   done): one tree, lamp then gearbox; while the human works the robot waits, since it can
//!   only switch tasks when the tree ends;
//! - [`han_trees`] (Fig 6.10a): a lamp tree and a gearbox tree, each pausing at its HANs, for
//!   the dispatcher — the robot fastens one product while the human prepares the other;
//! - [`parallel`] (Fig 6.10b): one tree whose parallel node runs both products' branches;
//! - with a human who works in any order without being asked (`human_in_any_order`, Fig 6.14):
//!   [`any_order_dsn`], a Dynamic Sequence Node that waits for the world and fastens whichever
//!   placed screw is cheapest to reach and farthest from the human's hand, against
//!   [`any_order_fixed`], the screws fastened in a fixed order as each is placed.

use umbra_engine::tree::NodeKind;
use umbra_engine::tree::build::{NodeSpec, action, condition, fallback, sequence};
use umbra_engine::{ActionModel, TreeDocument};

use super::screwing::SCREWS;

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

/// Fig 6.10a: the lamp tree (place, fasten ×3, remove) and the gearbox tree (place, fasten
/// ×3) of the shipped `screwing_dispatched.json`, in the order its `umbra:dispatch` metadata names
/// them (the lamp first when both are ready).
pub fn han_trees() -> Result<Vec<DispatchedTree>, CellError> {
    let document = load_reference_tree("screwing", include_str!("../../../assets/trees/cells/screwing_dispatched.json"))?;
    Ok(crate::hrc::dispatched_trees(&document)?)
}

/// `fasten(screw)` with its model from Table 6.2 (so a DSN can check and order it).
fn fasten(screw: &str) -> NodeSpec {
    let mut node = action("fasten", &[screw]).label(format!("fasten({screw})"));
    node.node.model =
        ActionModel::parse(&[&format!("(screw {screw})"), &format!("(in-place {screw})")], &[&format!("(fastened {screw})")], &[]).ok();
    node
}

fn any_order_document(name: &str, root: NodeSpec, source: &str) -> TreeDocument {
    super::design_document(name, root, source, "screwing")
}

/// Fig 6.14: one DSN over the six fastenings that waits for the human's screws
/// ([`umbra_engine::dsn::WAIT_KEY`]).
pub fn any_order_dsn() -> TreeDocument {
    let mut root = NodeSpec::new(NodeKind::DynamicSequence).with_children(SCREWS.map(fasten)).label("fasten all (DSN)");
    root.node.metadata.insert(umbra_engine::dsn::WAIT_KEY.to_owned(), "true".to_owned());
    any_order_document(
        "FastenAnyOrder",
        root,
        "thesis Fig 6.14: a DSN orders the robot's fastenings while the human places screws in any order",
    )
}

/// The baseline for Fig 6.14: the screws in a fixed order, each fastened once it is in place
/// (the tree fails while the next screw is missing and is ticked again).
pub fn any_order_fixed() -> TreeDocument {
    let step = |screw: &str| {
        fallback([
            condition(&format!("(fastened {screw})")).label(format!("{screw} fastened?")),
            sequence([condition(&format!("(in-place {screw})")).label(format!("{screw} in place?")), fasten(screw)]),
        ])
    };
    any_order_document("FastenFixedOrder", sequence(SCREWS.map(step)).label("fasten s1 … g3"), "the fixed-order baseline of Fig 6.14")
}
