//! Structural rules (issue item 7) and domain binding checks (item 3), per tree of the document.

use std::collections::BTreeSet;

use super::AnalysisInput;
use super::report::{Code, Diagnostic, NodeRef, Severity};
use crate::INITIAL_PHASE;
use crate::logic::parse_formula;
use crate::tree::{NodeClass, NodeId, NodeKind, Tree, TreeDocument};

/// Tree metadata marking a PHAST tree (§6.4.2).
pub const PHAST_METADATA_KEY: &str = "umbra:phast";

struct Checker<'i, 'a> {
    input: &'i AnalysisInput<'a>,
    diagnostics: Vec<Diagnostic>,
}

/// Runs the structural and binding checks on every tree of the document.
pub(super) fn check(input: &AnalysisInput<'_>) -> Vec<Diagnostic> {
    let mut checker = Checker { input, diagnostics: Vec::new() };
    for (name, tree) in &input.document.trees {
        checker.tree(name, tree);
    }
    checker.recursion();
    checker.diagnostics
}

impl Checker<'_, '_> {
    fn push(&mut self, severity: Severity, code: Code, tree_name: &str, tree: &Tree, node: NodeId, message: String) -> usize {
        let path = tree.path_to(node).into_iter().map(|id| NodeRef { tree: tree_name.to_owned(), node: id }).collect();
        self.diagnostics.push(Diagnostic::new(severity, code, message, NodeRef { tree: tree_name.to_owned(), node }, path));
        self.diagnostics.len() - 1
    }

    fn resolves(&self, name: &str) -> bool {
        self.input.document.tree(name).is_some() || self.input.libraries.iter().any(|library| library.tree(name).is_some())
    }

    fn tree(&mut self, name: &str, tree: &Tree) {
        for problem in tree.structure_problems() {
            self.push(Severity::Error, Code::Structure, name, tree, problem.node, problem.message);
        }
        for id in tree.depth_first_from_root() {
            let Some(node) = tree.get(id) else { continue };
            match &node.kind {
                NodeKind::SubTree { tree: referenced, .. } if !self.resolves(referenced) => {
                    self.push(
                        Severity::Error,
                        Code::UnresolvedSubtree,
                        name,
                        tree,
                        id,
                        format!("SubTree `{referenced}` names no tree of the document or its libraries"),
                    );
                }
                NodeKind::Condition { formula } => self.condition(name, tree, id, formula),
                NodeKind::Action(call) | NodeKind::HumanAction(call) => match self.input.catalog.model(call) {
                    Err(message) => {
                        self.push(Severity::Error, Code::ActionBinding, name, tree, id, message);
                    }
                    Ok(None) if self.input.catalog.has_actions() && node.model.is_none() => {
                        self.push(
                            Severity::Warning,
                            Code::UnknownAction,
                            name,
                            tree,
                            id,
                            format!(
                                "`{}` is not an action of the bound domain and has no model; the analysis forgets the state after it",
                                call.name
                            ),
                        );
                    }
                    Ok(_) => {}
                },
                NodeKind::CustomControl(call) | NodeKind::CustomDecorator(call) => {
                    self.push(
                        Severity::Info,
                        Code::OpaqueNode,
                        name,
                        tree,
                        id,
                        format!("`{}` is a node type Umbra keeps but cannot analyse or execute", call.name),
                    );
                }
                NodeKind::DynamicSequence => self.dsn_nesting(name, tree, id),
                _ => {}
            }
        }
        if tree.metadata.get(PHAST_METADATA_KEY).is_some_and(|value| value == "true") {
            self.phast(name, tree);
        }
    }

    fn condition(&mut self, name: &str, tree: &Tree, id: NodeId, formula: &str) {
        let parsed = match parse_formula(formula) {
            Ok(parsed) => parsed,
            Err(error) => {
                self.push(Severity::Error, Code::ConditionSyntax, name, tree, id, format!("condition {formula:?}: {error}"));
                return;
            }
        };
        if !self.input.catalog.has_actions() {
            return;
        }
        let mut seen = BTreeSet::new();
        for atom in parsed.atoms() {
            if !seen.insert((atom.predicate.clone(), atom.args.len())) {
                continue;
            }
            match self.input.catalog.predicate_arity(&atom.predicate) {
                Some(arity) if arity != atom.args.len() => {
                    let message = format!(
                        "predicate `{}` takes {arity} argument(s), the condition gives {}: {atom}",
                        atom.predicate,
                        atom.args.len()
                    );
                    let index = self.push(Severity::Error, Code::PredicateArity, name, tree, id, message);
                    self.diagnostics[index].literal = Some(atom.to_string());
                }
                None => {
                    let message = format!("predicate `{}` is not declared by the bound domain", atom.predicate);
                    let index = self.push(Severity::Warning, Code::UnknownPredicate, name, tree, id, message);
                    self.diagnostics[index].literal = Some(atom.to_string());
                }
                Some(_) => {}
            }
        }
    }

    /// §6.2.3: model inference cannot see through a DSN or parallel node below a DSN unless the
    /// designer gives its model.
    fn dsn_nesting(&mut self, name: &str, tree: &Tree, dsn: NodeId) {
        for id in tree.depth_first(dsn).into_iter().skip(1) {
            let Some(node) = tree.get(id) else { continue };
            if node.model.is_none() && matches!(node.kind, NodeKind::DynamicSequence | NodeKind::Parallel { .. }) {
                let what = if matches!(node.kind, NodeKind::DynamicSequence) { "a DSN" } else { "a parallel node" };
                let index = self.push(
                    Severity::Error,
                    Code::DsnNesting,
                    name,
                    tree,
                    id,
                    format!("{what} below the DSN {dsn} needs a designer-given model: its children's order is not known (§6.2.3)"),
                );
                self.diagnostics[index].related.push(NodeRef { tree: name.to_owned(), node: dsn });
            }
        }
    }

    /// §6.4.2, Fig 6.11, eq 6.9: F(S₁(δ…, η…) … Sₙ(δ…, η…)): a fallback root whose children are
    /// sequences, each a fallback of δ nodes followed by SCANs; at most four levels (a δ node and
    /// its condition count as one, the δ_p(λ) shorthand).
    fn phast(&mut self, name: &str, tree: &Tree) {
        let Some(root) = tree.root() else { return };
        let kind = |id: NodeId| tree.get(id).map(|node| &node.kind);
        if !matches!(kind(root), Some(NodeKind::Fallback { .. })) {
            self.push(Severity::Error, Code::PhastStructure, name, tree, root, "a PHAST tree's root must be a fallback".to_owned());
            return;
        }
        let phases: BTreeSet<&str> = tree.children(root).iter().filter_map(|&id| tree.get(id)?.label.as_deref()).collect();
        for &phase in tree.children(root) {
            if !matches!(kind(phase), Some(NodeKind::Sequence { .. })) {
                self.push(
                    Severity::Error,
                    Code::PhastStructure,
                    name,
                    tree,
                    phase,
                    "every child of a PHAST root must be a sequence (an activity phase)".to_owned(),
                );
                continue;
            }
            let steps = tree.children(phase);
            let Some((&guards, scans)) = steps.split_first() else { continue };
            if matches!(kind(guards), Some(NodeKind::Fallback { .. })) {
                for &delta in tree.children(guards) {
                    match kind(delta) {
                        Some(NodeKind::Delta { phase: from }) => {
                            if from != INITIAL_PHASE && !phases.contains(from.as_str()) {
                                self.push(
                                    Severity::Error,
                                    Code::PhastStructure,
                                    name,
                                    tree,
                                    delta,
                                    format!("δ phase `{from}` is neither `{INITIAL_PHASE}` nor the label of a phase"),
                                );
                            }
                            let child = tree.children(delta).first().copied();
                            if child.is_some_and(|c| tree.get(c).is_some_and(|n| n.kind.class() != NodeClass::Leaf)) {
                                self.push(
                                    Severity::Error,
                                    Code::PhastStructure,
                                    name,
                                    tree,
                                    delta,
                                    "a δ node's child must be a condition (λ)".to_owned(),
                                );
                            }
                        }
                        _ => {
                            self.push(
                                Severity::Error,
                                Code::PhastStructure,
                                name,
                                tree,
                                delta,
                                "the guard fallback of a PHAST phase may only hold δ nodes".to_owned(),
                            );
                        }
                    }
                }
            } else {
                self.push(
                    Severity::Error,
                    Code::PhastStructure,
                    name,
                    tree,
                    guards,
                    "a PHAST phase must start with a fallback of δ nodes".to_owned(),
                );
            }
            for &scan in scans {
                if !matches!(kind(scan), Some(NodeKind::SharedControl(_))) {
                    self.push(
                        Severity::Error,
                        Code::PhastStructure,
                        name,
                        tree,
                        scan,
                        "after its δ fallback a PHAST phase may only hold SCANs".to_owned(),
                    );
                }
            }
        }
    }

    /// SubTree cycles across the document and its libraries.
    fn recursion(&mut self) {
        let document: &TreeDocument = self.input.document;
        for (name, tree) in &document.trees {
            let mut stack = vec![name.clone()];
            if let Some((node, cycle)) = self.find_cycle(tree, &mut stack) {
                self.push(
                    Severity::Error,
                    Code::RecursiveSubtree,
                    name,
                    tree,
                    node,
                    format!("SubTrees reference each other in a cycle: {cycle}"),
                );
            }
        }
    }

    fn find_cycle(&self, tree: &Tree, stack: &mut Vec<String>) -> Option<(NodeId, String)> {
        for (node, referenced) in tree.subtree_references() {
            if stack.first().is_some_and(|first| first == referenced) {
                return Some((node, format!("{} → {referenced}", stack.join(" → "))));
            }
            if stack.iter().any(|name| name == referenced) || stack.len() > 64 {
                continue;
            }
            let next = self.input.document.tree(referenced).or_else(|| self.input.libraries.iter().find_map(|l| l.tree(referenced)));
            if let Some(next) = next {
                stack.push(referenced.to_owned());
                let found = self.find_cycle(next, stack).map(|(_, cycle)| (node, cycle));
                stack.pop();
                if found.is_some() {
                    return found;
                }
            }
        }
        None
    }
}
