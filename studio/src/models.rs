//! The model of a subtree as the inspector shows it: the engine's inference
//! ([`umbra_engine::analysis::models::infer_node_model`]) without a domain binding, so action
//! leaves without a given model stay opaque.

use umbra_engine::analysis::NoCatalog;
use umbra_engine::analysis::models::{NodeModel, infer_node_model};
use umbra_engine::{KnowledgeBase, NodeId, TreeDocument};

/// The metadata key choosing a fallback's inference strategy (as the engine's analysis reads it).
pub const FALLBACK_STRATEGY_KEY: &str = umbra_engine::analysis::FallbackStrategy::METADATA_KEY;

/// The model of node `id` of tree `tree`: given, or inferred; `None` if the node is unknown.
/// `state` is the initial KB for the real-time fallback strategy.
pub fn node_model(document: &TreeDocument, tree: &str, id: NodeId, state: Option<&KnowledgeBase>) -> Option<NodeModel> {
    infer_node_model(document, tree, id, &NoCatalog, state)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use umbra_engine::analysis::models::ModelOrigin;

    #[test]
    fn a_sequence_composes_its_childrens_models() {
        let document = crate::examples::default_document();
        let tree = document.main().unwrap();
        // "handle red": fallback of ¬(has red) and pick(red) → place.
        let red = tree.children(tree.root().unwrap())[0];
        let pick_place = tree.children(red)[1];
        let model = node_model(&document, "PickAndPlace", pick_place, None).unwrap();
        assert_eq!(model.origin, ModelOrigin::Inferred);
        let add: Vec<String> = model.model.add.iter().map(ToString::to_string).collect();
        assert!(add.contains(&"(placed red)".to_owned()) && add.contains(&"(free)".to_owned()), "{add:?}");
        let del: Vec<String> = model.model.del.iter().map(ToString::to_string).collect();
        assert!(del.contains(&"(has red)".to_owned()), "{del:?}");
        assert!(!del.contains(&"(free)".to_owned()), "place re-adds (free): {del:?}");
    }
}
