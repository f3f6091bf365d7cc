//! The cells. Each module holds one world, its configuration and its behaviours.

pub mod conveyor;
pub mod drawer;
pub mod forging;
pub mod lamp;
pub mod lamp_designs;
pub mod nut_bolt;
pub mod pouring;
pub mod screwing;
pub mod screwing_designs;

/// A generated design as a one-tree document: its source (where it comes from in the thesis) and
/// the cell it runs in as metadata.
pub(crate) fn design_document(
    name: &str,
    root: umbra_engine::tree::build::NodeSpec,
    source: &str,
    cell: &str,
) -> umbra_engine::TreeDocument {
    let mut document = umbra_engine::TreeDocument::single(name, root.build());
    document.metadata.insert("source".to_owned(), source.to_owned());
    document.metadata.insert("umbra:cell".to_owned(), cell.to_owned());
    document
}
