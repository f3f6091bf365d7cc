//! The model of a subtree as the inspector shows it: the designer-given model, or the one
//! inferred from the children with the engine's inference rules (thesis §6.2.3, Alg 3–6
//! corrected, [`umbra_engine::analysis::models`]): sequences compose their children, fallbacks
//! take one child's model by the node's strategy (`umbra:fallback_model` metadata, default least
//! resistance), inverters negate a single-literal condition, other decorators pass their child's
//! model through, SubTrees use the referenced tree.

use umbra_engine::analysis::models::{
    FallbackChoice, FallbackStrategy, ModelOrigin, NodeModel, condition_model, fallback_choice, fallback_model, inverter_model,
    sequence_model,
};
use umbra_engine::{KnowledgeBase, NodeId, NodeKind, TreeDocument};

/// The metadata key choosing a fallback's inference strategy (as the engine's analysis reads it).
pub const FALLBACK_STRATEGY_KEY: &str = "umbra:fallback_model";

/// The model of node `id` of tree `tree`: given, or inferred; `None` if the node is unknown.
/// `state` is the initial KB for the real-time fallback strategy.
pub fn node_model(document: &TreeDocument, tree: &str, id: NodeId, state: Option<&KnowledgeBase>) -> Option<NodeModel> {
    let mut stack = Vec::new();
    infer(document, tree, id, state, &mut stack)
}

fn infer(
    document: &TreeDocument,
    tree_name: &str,
    id: NodeId,
    state: Option<&KnowledgeBase>,
    stack: &mut Vec<String>,
) -> Option<NodeModel> {
    let tree = document.tree(tree_name)?;
    let node = tree.get(id)?;
    if let Some(model) = &node.model {
        return Some(NodeModel::from_action_model(model.clone(), ModelOrigin::Given));
    }
    let children: Vec<NodeModel> = node.children().iter().filter_map(|&child| infer(document, tree_name, child, state, stack)).collect();
    let refs: Vec<&NodeModel> = children.iter().collect();
    let model = match &node.kind {
        NodeKind::Condition { formula } => condition_model(formula).unwrap_or_else(|| NodeModel::unknown(ModelOrigin::Condition)),
        NodeKind::Sequence { .. } => sequence_model(&refs).0,
        NodeKind::Fallback { .. } => {
            let strategy = node
                .metadata
                .get(FALLBACK_STRATEGY_KEY)
                .and_then(|name| FallbackStrategy::from_name(name))
                .unwrap_or(FallbackStrategy::LeastResistance);
            match fallback_choice(&refs, strategy, state) {
                FallbackChoice::Child(choice) => fallback_model(&refs, choice),
                FallbackChoice::NoApplicableChild => NodeModel::unknown(ModelOrigin::Inferred),
            }
        }
        NodeKind::Inverter => refs.first().map_or_else(|| NodeModel::unknown(ModelOrigin::Inferred), |child| inverter_model(child)),
        NodeKind::Repeat { .. }
        | NodeKind::RetryUntilSuccess { .. }
        | NodeKind::Timeout { .. }
        | NodeKind::Delta { .. }
        | NodeKind::ForceSuccess => children.first().cloned().map_or_else(
            || NodeModel::unknown(ModelOrigin::Inferred),
            |mut model| {
                model.origin = ModelOrigin::Inferred;
                model
            },
        ),
        NodeKind::SubTree { tree: referenced, .. } => {
            if stack.iter().any(|name| name == referenced) {
                return Some(NodeModel::unknown(ModelOrigin::Inferred));
            }
            let root = document.tree(referenced)?.root()?;
            stack.push(referenced.clone());
            let model = infer(document, referenced, root, state, stack);
            stack.pop();
            model?
        }
        // Parallel nodes and DSNs need a designer-given model (§6.2.3); actions without a model,
        // HAN, SCAN, CBF and foreign nodes are opaque.
        _ => NodeModel::unknown(ModelOrigin::Unknown),
    };
    Some(model)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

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
