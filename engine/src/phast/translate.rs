//! PHAST tree ⇄ SCT (thesis Alg 11 and Alg 12, corrected).
//!
//! The tree has the shape of Fig 6.11: a fallback root whose children are the phases, each a
//! sequence labelled with the phase's name holding a fallback of δ nodes `δ_p′(λ)` — one per
//! incoming edge ⟨p′, λ, p⟩ — and then its SCANs. Fig 6.11 puts the δs under a fallback; eq 6.9
//! lists them as direct children of the sequence, which would require *every* incoming edge's
//! label to hold at once, so the translations follow the figure. The root's last child may be
//! the fall-back phase p₀ (Alg 12 line 2): a sequence labelled `p0` of SCANs without δs (or a
//! bare SCAN), ticked when no other phase's guard holds.
//!
//! Corrections to the printed algorithms:
//! - Alg 11 never adds p₀ to P and its line 10 uses an undefined `p`: here p₀ is in P, and an
//!   edge's source is the δ node's phase parameter p′. p₀'s functions are those of the tree's
//!   fall-back child — `[𝓘]` for trees of Alg 12 — and none for a tree without one (such a tree
//!   does not move the frame when no guard holds, and neither does its SCT).
//! - Alg 12 adds p₀ as the fall-back child, not as a guarded phase: p₀ is the phase without
//!   incoming edges ([`super::sct::Sct::validate`]).

use thiserror::Error;

use super::PHAST_METADATA_KEY;
use super::sct::{Edge, Phase, Sct};
use crate::INITIAL_PHASE;
use crate::tree::build::{NodeSpec, decorate, fallback, sequence};
use crate::tree::{LeafCall, NodeId, NodeKind, Tree, TreeDocument};

/// Why a tree is not a PHAST tree Alg 11 can translate.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("tree `{tree}`{}: {message}", node.map(|node| format!(", node {node}")).unwrap_or_default())]
pub struct NotPhast {
    /// The tree.
    pub tree: String,
    /// The node at fault.
    pub node: Option<NodeId>,
    /// What is wrong.
    pub message: String,
}

/// Alg 11 (corrected): the SCT of PHAST tree `name` of `document`.
pub fn tree_to_sct(document: &TreeDocument, name: &str) -> Result<Sct, NotPhast> {
    let fail = |node: Option<NodeId>, message: String| NotPhast { tree: name.to_owned(), node, message };
    let tree = document.tree(name).ok_or_else(|| fail(None, "no such tree in the document".to_owned()))?;
    let root = tree.root().ok_or_else(|| fail(None, "the tree is empty".to_owned()))?;
    if !matches!(kind(tree, root), Some(NodeKind::Fallback { .. })) {
        return Err(fail(Some(root), "a PHAST tree's root must be a fallback (Fig 6.11)".to_owned()));
    }
    let children = tree.children(root);
    let mut initial = Phase { name: INITIAL_PHASE.to_owned(), functions: Vec::new() };
    let mut guarded = children;
    if let Some((&last, rest)) = children.split_last()
        && let Some(functions) = fall_back_functions(tree, last)
    {
        initial.functions = functions;
        guarded = rest;
    }
    let mut phases = vec![initial];
    let mut edges = Vec::new();
    let mut deltas = Vec::new();
    // Line 3: reversed, so the root's first child (the highest priority) is the last phase.
    for &child in guarded.iter().rev() {
        let phase_name = match (kind(tree, child), tree.get(child).and_then(|node| node.label.as_deref())) {
            (Some(NodeKind::Sequence { .. }), Some(label)) if !label.trim().is_empty() => label.to_owned(),
            (Some(NodeKind::Sequence { .. }), _) => {
                return Err(fail(Some(child), "a phase's sequence needs a label (the phase's name)".to_owned()));
            }
            _ => {
                return Err(fail(
                    Some(child),
                    "every child of a PHAST root must be a sequence (an activity phase), but for an unlabelled last child of SCANs (the fall-back p0)".to_owned(),
                ));
            }
        };
        if phase_name == INITIAL_PHASE {
            return Err(fail(
                Some(child),
                format!("only the root's last child, without δ nodes, may be the initial phase `{INITIAL_PHASE}`"),
            ));
        }
        if phases.iter().any(|phase: &Phase| phase.name == phase_name) {
            return Err(fail(Some(child), format!("two phases are labelled `{phase_name}`")));
        }
        let steps = tree.children(child);
        let Some((&guards, scans)) = steps.split_first() else {
            return Err(fail(Some(child), "a phase needs a fallback of δ nodes first".to_owned()));
        };
        if !matches!(kind(tree, guards), Some(NodeKind::Fallback { .. })) {
            return Err(fail(Some(guards), "a phase must start with a fallback of δ nodes (Fig 6.11)".to_owned()));
        }
        for &delta in tree.children(guards) {
            let Some(NodeKind::Delta { phase: from }) = kind(tree, delta) else {
                return Err(fail(Some(delta), "the guard fallback of a phase may only hold δ nodes".to_owned()));
            };
            let label = match tree.children(delta).first().map(|&condition| (condition, kind(tree, condition))) {
                Some((condition, Some(NodeKind::Condition { formula }))) => {
                    if let Err(error) = crate::logic::parse_formula(formula) {
                        return Err(fail(Some(condition), format!("the condition λ does not parse: {error}")));
                    }
                    formula.clone()
                }
                _ => return Err(fail(Some(delta), "a δ node's child must be a condition formula (λ)".to_owned())),
            };
            deltas.push((delta, from.clone()));
            // E is a set: a δ repeated in the tree is one edge.
            let edge = Edge { from: from.clone(), label, to: phase_name.clone() };
            if !edges.contains(&edge) {
                edges.push(edge);
            }
        }
        let functions = scans
            .iter()
            .map(|&scan| match kind(tree, scan) {
                Some(NodeKind::SharedControl(call)) => Ok(call.clone()),
                _ => Err(fail(Some(scan), "after its δ fallback a phase may only hold SCANs".to_owned())),
            })
            .collect::<Result<Vec<LeafCall>, NotPhast>>()?;
        phases.push(Phase { name: phase_name, functions });
    }
    // Each δ waits for a phase of the tree (said at the δ, before the SCT's own check).
    for (delta, from) in deltas {
        if from != INITIAL_PHASE && !phases.iter().any(|phase| phase.name == from) {
            return Err(fail(Some(delta), format!("δ phase `{from}` is neither `{INITIAL_PHASE}` nor the label of a phase")));
        }
    }
    let sct = Sct { name: name.to_owned(), phases, edges };
    sct.validate().map_err(|error| fail(None, error.to_string()))?;
    Ok(sct)
}

/// The functions of the root's last child when it is the fall-back phase p₀: unlabelled (or
/// labelled `p0`), a bare SCAN or a sequence of SCANs only.
fn fall_back_functions(tree: &Tree, child: NodeId) -> Option<Vec<LeafCall>> {
    // A labelled child is a phase of its own (as the executor sees it), not the fall-back.
    if super::phase_of_label(tree.get(child)?.label.as_deref()).is_some() {
        return None;
    }
    match kind(tree, child)? {
        NodeKind::SharedControl(call) => Some(vec![call.clone()]),
        NodeKind::Sequence { .. } => tree
            .children(child)
            .iter()
            .map(|&scan| match kind(tree, scan) {
                Some(NodeKind::SharedControl(call)) => Some(call.clone()),
                _ => None,
            })
            .collect(),
        _ => None,
    }
}

fn kind(tree: &Tree, id: NodeId) -> Option<&NodeKind> {
    tree.get(id).map(|node| &node.kind)
}

/// Alg 12 (corrected): a PHAST tree for `sct`, as a document with one tree named after it
/// (`Phast` if it has no name), marked as PHAST (`umbra:phast`).
pub fn sct_to_tree(sct: &Sct) -> TreeDocument {
    let mut children: Vec<NodeSpec> = Vec::new();
    // Line 2: p₀ first, so that after the reversal it is the last resort.
    if let Some(initial) = sct.phase(INITIAL_PHASE)
        && !initial.functions.is_empty()
    {
        children.push(sequence(initial.functions.iter().map(scan)).label(INITIAL_PHASE));
    }
    for phase in sct.phases.iter().filter(|phase| phase.name != INITIAL_PHASE) {
        let deltas = sct.edges.iter().filter(|edge| edge.to == phase.name).map(|edge| {
            decorate(NodeKind::Delta { phase: edge.from.clone() }, NodeSpec::new(NodeKind::Condition { formula: edge.label.clone() }))
        });
        let steps = std::iter::once(fallback(deltas)).chain(phase.functions.iter().map(scan));
        children.push(sequence(steps).label(phase.name.clone()));
    }
    // Line 16.
    children.reverse();
    let name = if sct.name.trim().is_empty() { "Phast".to_owned() } else { sct.name.clone() };
    let mut tree = fallback(children).label(name.clone()).build();
    tree.metadata.insert(PHAST_METADATA_KEY.to_owned(), "true".to_owned());
    TreeDocument::single(name, tree)
}

fn scan(call: &LeafCall) -> NodeSpec {
    NodeSpec::new(NodeKind::SharedControl(call.clone()))
}
