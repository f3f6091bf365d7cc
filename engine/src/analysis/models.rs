//! Action models of leaves and inferred models of subtrees (thesis §6.2.3, Alg 3–6 with their
//! errata corrected, as each function documents).

use std::collections::BTreeSet;

use crate::kb::KnowledgeBase;
use crate::logic::{Formula, FormulaKind, parse_formula};
use crate::model::{ActionModel, Literal, ModelAtom};
use crate::tree::{LeafCall, NodeId, NodeKind, TreeDocument};

/// How a fallback's model is inferred (node metadata `umbra:fallback_model`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FallbackStrategy {
    /// Alg 4 (corrected): the child with the fewest preconditions (first on ties).
    #[default]
    LeastResistance,
    /// Alg 5 (corrected): the child with the most add effects (first on ties, and by default).
    MaximumUtility,
    /// Alg 6 (corrected): the first child whose preconditions hold in the initial state.
    RealTime,
}

impl FallbackStrategy {
    /// The metadata key selecting the strategy.
    pub const METADATA_KEY: &'static str = "umbra:fallback_model";

    /// Parses the metadata value (`least_resistance`, `maximum_utility`, `real_time`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "least_resistance" => Some(Self::LeastResistance),
            "maximum_utility" => Some(Self::MaximumUtility),
            "real_time" => Some(Self::RealTime),
            _ => None,
        }
    }
}

/// Where a node's model came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ModelOrigin {
    /// The designer gave it on the node.
    Given,
    /// The leaf is bound to this PDDL action (name and arguments).
    Domain(String),
    /// A condition: its formula's literals are the preconditions.
    Condition,
    /// Inferred from the children.
    Inferred,
    /// Nothing is known.
    Unknown,
}

/// A node's model for the analysis: STRIPS sets plus what is only possibly changed.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeModel {
    /// Preconditions, add and delete effects.
    pub model: ActionModel,
    /// The full precondition formula when it is more than a conjunction of literals.
    pub precondition: Option<Formula>,
    /// Atoms (and fluents) the node may change without the model saying how (conditional or
    /// numeric effects).
    pub uncertain: BTreeSet<ModelAtom>,
    /// Where the model came from.
    pub origin: ModelOrigin,
    /// The node may change anything (an action without a model, a parallel node without a
    /// given model, a node type Umbra cannot analyse).
    pub opaque: bool,
}

impl NodeModel {
    /// A model from STRIPS sets.
    pub fn from_action_model(model: ActionModel, origin: ModelOrigin) -> Self {
        Self { model, precondition: None, uncertain: BTreeSet::new(), origin, opaque: false }
    }

    /// The model of a node whose effects are unknown.
    pub fn unknown(origin: ModelOrigin) -> Self {
        Self { model: ActionModel::default(), precondition: None, uncertain: BTreeSet::new(), origin, opaque: true }
    }

    /// Every atom the node may change.
    pub fn touched(&self) -> impl Iterator<Item = &ModelAtom> {
        self.model.add.iter().chain(&self.model.del).chain(&self.uncertain)
    }
}

/// What the analysis knows of an action leaf beyond its node: a PDDL domain binding.
pub trait ActionCatalog {
    /// The model of `call`, `Ok(None)` if the catalog does not know the action, or a binding
    /// problem (wrong arity, wrong object types) as a message.
    fn model(&self, call: &LeafCall) -> Result<Option<NodeModel>, String>;

    /// The declared parameter count of a predicate, if the catalog declares it.
    fn predicate_arity(&self, predicate: &str) -> Option<usize>;

    /// `true` if the catalog declares any action at all (a domain is bound).
    fn has_actions(&self) -> bool;
}

/// An empty catalog (no domain).
pub struct NoCatalog;

impl ActionCatalog for NoCatalog {
    fn model(&self, _call: &LeafCall) -> Result<Option<NodeModel>, String> {
        Ok(None)
    }

    fn predicate_arity(&self, _predicate: &str) -> Option<usize> {
        None
    }

    fn has_actions(&self) -> bool {
        false
    }
}

/// The literals of a formula that is a conjunction of ground literals, else `None`.
pub fn conjunctive_literals(formula: &Formula) -> Option<BTreeSet<Literal>> {
    let mut literals = BTreeSet::new();
    let mut stack = vec![(formula, true)];
    while let Some((formula, positive)) = stack.pop() {
        match &formula.kind {
            FormulaKind::And(items) if positive => stack.extend(items.iter().map(|item| (item, true))),
            FormulaKind::Not(inner) => stack.push((inner, !positive)),
            FormulaKind::Atom(atom) if atom.args.iter().all(|term| !term.is_variable()) => {
                let atom = ModelAtom { predicate: atom.predicate.clone(), args: atom.args.iter().map(|t| t.name.clone()).collect() };
                literals.insert(Literal { positive, atom });
            }
            _ => return None,
        }
    }
    Some(literals)
}

/// The model of a condition leaf: its formula's literals are its preconditions, no effects.
pub fn condition_model(formula_text: &str) -> Option<NodeModel> {
    let formula = parse_formula(formula_text).ok()?;
    let literals = conjunctive_literals(&formula);
    let precondition = if literals.is_some() { None } else { Some(formula) };
    let model = ActionModel { pre: literals.unwrap_or_default(), ..ActionModel::default() };
    Some(NodeModel { model, precondition, uncertain: BTreeSet::new(), origin: ModelOrigin::Condition, opaque: false })
}

/// A precondition literal a child needs that an earlier sibling deleted (or, for a negative
/// literal, added) — conflict (a) of the analysis and the corrected Alg 3 line 5.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SequenceConflict {
    /// Index of the child that needs the literal.
    pub child: usize,
    /// Index of the earlier child that last undid it.
    pub undone_by: usize,
    /// The literal.
    pub literal: Literal,
}

/// Alg 3 (corrected) — the model of a sequence from its children's models, in order:
/// `pre_s ← pre_s ∪ (pre_c \ add_s)` with `add_s` as it was *before* c (a child cannot satisfy
/// its own precondition), then `add_s ← (add_s \ del_c) ∪ add_c`, `del_s ← (del_s \ add_c) ∪
/// del_c`. A precondition an earlier sibling undid is reported as a conflict, not added to
/// `pre_s`.
pub fn sequence_model(children: &[&NodeModel]) -> (NodeModel, Vec<SequenceConflict>) {
    let mut add: BTreeSet<ModelAtom> = BTreeSet::new();
    let mut del: BTreeSet<ModelAtom> = BTreeSet::new();
    let mut pre: BTreeSet<Literal> = BTreeSet::new();
    let mut uncertain: BTreeSet<ModelAtom> = BTreeSet::new();
    let mut last_change: std::collections::BTreeMap<ModelAtom, usize> = std::collections::BTreeMap::new();
    let mut conflicts = Vec::new();
    let mut opaque = false;
    for (index, child) in children.iter().enumerate() {
        if opaque {
            // After a node that may change anything, nothing more is known.
            break;
        }
        for literal in &child.model.pre {
            let established = if literal.positive { add.contains(&literal.atom) } else { del.contains(&literal.atom) };
            let undone = if literal.positive { del.contains(&literal.atom) } else { add.contains(&literal.atom) };
            if undone {
                let undone_by = last_change.get(&literal.atom).copied().unwrap_or(0);
                conflicts.push(SequenceConflict { child: index, undone_by, literal: literal.clone() });
            } else if !established && !uncertain.contains(&literal.atom) {
                pre.insert(literal.clone());
            }
        }
        for atom in &child.model.del {
            add.remove(atom);
            del.insert(atom.clone());
            last_change.insert(atom.clone(), index);
        }
        for atom in &child.model.add {
            del.remove(atom);
            add.insert(atom.clone());
            last_change.insert(atom.clone(), index);
        }
        for atom in &child.uncertain {
            add.remove(atom);
            del.remove(atom);
            uncertain.insert(atom.clone());
            last_change.insert(atom.clone(), index);
        }
        opaque |= child.opaque;
    }
    let model = NodeModel { model: ActionModel { pre, add, del }, precondition: None, uncertain, origin: ModelOrigin::Inferred, opaque };
    (model, conflicts)
}

/// The outcome of fallback inference.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FallbackChoice {
    /// The index of the child whose model the fallback takes.
    Child(usize),
    /// Alg 6: no child's preconditions hold in the given state.
    NoApplicableChild,
}

/// Alg 4–6 (corrected) — which child's model a fallback takes. Alg 4 starts from the first child
/// (the printed `pre_f ← ∅` never changes) and keeps the first of equally small precondition
/// sets; Alg 5 defaults to the first child when no child adds anything; Alg 6 takes the *first*
/// child whose preconditions hold in `state` (a fallback stops at the first success).
pub fn fallback_choice(children: &[&NodeModel], strategy: FallbackStrategy, state: Option<&KnowledgeBase>) -> FallbackChoice {
    if children.is_empty() {
        return FallbackChoice::NoApplicableChild;
    }
    match strategy {
        FallbackStrategy::LeastResistance => {
            let mut best = 0;
            for (index, child) in children.iter().enumerate().skip(1) {
                if child.model.pre.len() < children[best].model.pre.len() {
                    best = index;
                }
            }
            FallbackChoice::Child(best)
        }
        FallbackStrategy::MaximumUtility => {
            let mut best = 0;
            for (index, child) in children.iter().enumerate().skip(1) {
                if child.model.add.len() > children[best].model.add.len() {
                    best = index;
                }
            }
            FallbackChoice::Child(best)
        }
        FallbackStrategy::RealTime => {
            let holds = |literal: &Literal| {
                let args: Vec<&str> = literal.atom.args.iter().map(String::as_str).collect();
                state.is_some_and(|kb| kb.holds(&literal.atom.predicate, &args) == literal.positive)
            };
            children
                .iter()
                .position(|child| child.model.pre.iter().all(holds))
                .map_or(FallbackChoice::NoApplicableChild, FallbackChoice::Child)
        }
    }
}

/// The model of a fallback: the chosen child's model, with every atom another child may change
/// marked uncertain (which branch runs is not known at design time).
pub fn fallback_model(children: &[&NodeModel], choice: usize) -> NodeModel {
    let chosen = children[choice];
    let mut uncertain = chosen.uncertain.clone();
    for (index, child) in children.iter().enumerate() {
        if index != choice {
            uncertain
                .extend(child.touched().filter(|atom| !chosen.model.add.contains(*atom) && !chosen.model.del.contains(*atom)).cloned());
        }
    }
    let opaque = children.iter().any(|child| child.opaque);
    NodeModel { model: chosen.model.clone(), precondition: chosen.precondition.clone(), uncertain, origin: ModelOrigin::Inferred, opaque }
}

/// The model of an inverter: it succeeds when its child fails, so no effect is certain; a single
/// literal condition's precondition is negated.
pub fn inverter_model(child: &NodeModel) -> NodeModel {
    let mut model = ActionModel::default();
    if child.model.add.is_empty() && child.model.del.is_empty() && child.model.pre.len() == 1 && child.precondition.is_none() {
        model.pre = child.model.pre.iter().map(Literal::negated).collect();
    }
    let uncertain = child.touched().cloned().collect();
    NodeModel { model, precondition: None, uncertain, origin: ModelOrigin::Inferred, opaque: child.opaque }
}

/// The model of node `id` of tree `tree` as a designer or a consumer of the tree sees it: the
/// designer-given model, or the one inferred from the children (thesis §6.2.3, Alg 3–6
/// corrected): sequences compose their children, fallbacks take one child's model by the node's
/// strategy ([`FallbackStrategy::METADATA_KEY`], default least resistance), inverters negate a
/// single-literal condition, other decorators pass their child's model through, SubTrees use the
/// referenced tree (a SubTree cycle is opaque), action leaves take `catalog`'s model (a bound
/// PDDL action). `state` is the initial KB for the real-time strategy. `None` if the node is
/// unknown.
pub fn infer_node_model(
    document: &TreeDocument,
    tree: &str,
    id: NodeId,
    catalog: &dyn ActionCatalog,
    state: Option<&KnowledgeBase>,
) -> Option<NodeModel> {
    let mut stack = Vec::new();
    infer(document, tree, id, catalog, state, &mut stack)
}

fn infer(
    document: &TreeDocument,
    tree_name: &str,
    id: NodeId,
    catalog: &dyn ActionCatalog,
    state: Option<&KnowledgeBase>,
    stack: &mut Vec<String>,
) -> Option<NodeModel> {
    let tree = document.tree(tree_name)?;
    let node = tree.get(id)?;
    if let Some(model) = &node.model {
        return Some(NodeModel::from_action_model(model.clone(), ModelOrigin::Given));
    }
    let children: Vec<NodeModel> =
        node.children().iter().filter_map(|&child| infer(document, tree_name, child, catalog, state, stack)).collect();
    let refs: Vec<&NodeModel> = children.iter().collect();
    let model = match &node.kind {
        NodeKind::Condition { formula } => condition_model(formula).unwrap_or_else(|| NodeModel::unknown(ModelOrigin::Condition)),
        NodeKind::Sequence { .. } => sequence_model(&refs).0,
        NodeKind::Fallback { .. } => {
            let strategy = node
                .metadata
                .get(FallbackStrategy::METADATA_KEY)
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
            let model = infer(document, referenced, root, catalog, state, stack);
            stack.pop();
            model?
        }
        NodeKind::Action(call) | NodeKind::HumanAction(call) => {
            catalog.model(call).ok().flatten().unwrap_or_else(|| NodeModel::unknown(ModelOrigin::Unknown))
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

    fn node(pre: &[&str], add: &[&str], del: &[&str]) -> NodeModel {
        NodeModel::from_action_model(ActionModel::parse(pre, add, del).unwrap(), ModelOrigin::Given)
    }

    fn atoms(list: &BTreeSet<ModelAtom>) -> Vec<String> {
        list.iter().map(ToString::to_string).collect()
    }

    #[test]
    fn alg3_composes_strips_effects_in_order() {
        let pick = node(&["(free)", "(at p l)"], &["(holding p)"], &["(at p l)", "(free)"]);
        let place = node(&["(holding p)"], &["(free)", "(at p m)"], &["(holding p)"]);
        let (model, conflicts) = sequence_model(&[&pick, &place]);
        assert!(conflicts.is_empty());
        assert_eq!(atoms(&model.model.add), ["(at p m)", "(free)"]);
        assert_eq!(atoms(&model.model.del), ["(at p l)", "(holding p)"]);
        assert_eq!(
            model.model.pre.iter().map(ToString::to_string).collect::<Vec<_>>(),
            ["(at p l)", "(free)"],
            "(holding p) is established by pick"
        );
    }

    #[test]
    fn alg3_erratum_an_atom_deleted_and_re_added_by_one_child_stays_added() {
        // Printed line 3: add_s ← (add_s ∪ add_c) \ (del_c ∩ add_s) drops (p) here.
        let first = node(&[], &["(p)"], &[]);
        let toggle = node(&[], &["(p)"], &["(p)"]);
        let (model, _) = sequence_model(&[&first, &toggle]);
        assert_eq!(atoms(&model.model.add), ["(p)"]);
        assert!(model.model.del.is_empty());
    }

    #[test]
    fn alg3_erratum_a_child_cannot_satisfy_its_own_precondition() {
        // Printed line 5 uses add_s after line 3 already added c's own effects: (p) would vanish.
        let needs_and_adds = node(&["(p)"], &["(p)", "(q)"], &[]);
        let (model, _) = sequence_model(&[&needs_and_adds]);
        assert_eq!(model.model.pre.iter().map(ToString::to_string).collect::<Vec<_>>(), ["(p)"]);
    }

    #[test]
    fn alg3_erratum_a_precondition_an_earlier_sibling_deleted_is_a_conflict() {
        let consume = node(&["(free)"], &[], &["(free)"]);
        let (model, conflicts) = sequence_model(&[&consume, &consume]);
        assert_eq!(conflicts, [SequenceConflict { child: 1, undone_by: 0, literal: Literal::parse("(free)").unwrap() }]);
        assert_eq!(model.model.pre.len(), 1, "only the first child's (free) is a precondition of the sequence");
    }

    #[test]
    fn alg4_erratum_least_resistance_picks_the_first_smallest_precondition_set() {
        // Printed: pre_f ← ∅ makes |pre_c| < |pre_f| never true — no child is ever chosen.
        let two = node(&["(a)", "(b)"], &["(x)"], &[]);
        let one = node(&["(a)"], &["(y)"], &[]);
        let also_one = node(&["(b)"], &["(z)"], &[]);
        assert_eq!(fallback_choice(&[&two, &one, &also_one], FallbackStrategy::LeastResistance, None), FallbackChoice::Child(1));
    }

    #[test]
    fn alg5_erratum_maximum_utility_defaults_to_the_first_child() {
        let none = node(&["(a)"], &[], &[]);
        assert_eq!(fallback_choice(&[&none, &none], FallbackStrategy::MaximumUtility, None), FallbackChoice::Child(0));
        let more = node(&[], &["(x)", "(y)"], &[]);
        assert_eq!(fallback_choice(&[&none, &more], FallbackStrategy::MaximumUtility, None), FallbackChoice::Child(1));
    }

    #[test]
    fn alg6_erratum_real_time_takes_the_first_applicable_child() {
        let mut kb = KnowledgeBase::new();
        kb.assert_atom("a", &[]);
        kb.assert_atom("b", &[]);
        let needs_c = node(&["(c)"], &[], &[]);
        let needs_a = node(&["(a)"], &["(x)"], &[]);
        let needs_b = node(&["(b)"], &["(y)"], &[]);
        // Printed: keeps the last applicable child (needs_b).
        assert_eq!(fallback_choice(&[&needs_c, &needs_a, &needs_b], FallbackStrategy::RealTime, Some(&kb)), FallbackChoice::Child(1));
        assert_eq!(fallback_choice(&[&needs_c], FallbackStrategy::RealTime, Some(&kb)), FallbackChoice::NoApplicableChild);
    }

    #[test]
    fn fallback_model_marks_other_branches_effects_uncertain() {
        let a = node(&[], &["(x)"], &[]);
        let b = node(&["(q)"], &["(y)"], &["(z)"]);
        let model = fallback_model(&[&a, &b], 0);
        assert_eq!(atoms(&model.model.add), ["(x)"]);
        assert_eq!(atoms(&model.uncertain), ["(y)", "(z)"]);
    }
}
