//! Per-tree checks that need no symbolic execution: structure (arity, SubTrees, DSN nesting,
//! PHAST shape, δ phases), conditions (syntax, unbound variables, quantified types), binding
//! to a PDDL domain, and the leaves against the runtime's behaviour catalogue.

use std::collections::{BTreeMap, BTreeSet};

use super::AnalysisInput;
use super::report::{Code, Diagnostic, Explanation, ExplanationSource, NodeRef, Severity, TextLocation};
use super::sliced::Pacer;
use crate::INITIAL_PHASE;
use crate::exec::{BehaviourKind, CatalogueMismatch};
use crate::logic::parse_formula;
use crate::model::ActionModel;
use crate::tree::{LeafCall, NodeId, NodeKind, Tree, TreeDocument};

/// `n` before a vowel sound: "an action", "a condition".
fn article(noun: &str) -> &'static str {
    if noun.starts_with(['a', 'e', 'i', 'o', 'u']) { "n" } else { "" }
}

/// What a runtime metadata value must be.
#[derive(Clone, Copy)]
enum Number {
    Positive,
    NonNegative,
    Flag,
}

struct Checker<'i, 'a> {
    input: &'i AnalysisInput<'a>,
    diagnostics: Vec<Diagnostic>,
    /// The entries something in the document or its libraries may write.
    written: BTreeSet<String>,
    /// The labels of the executed root's children (the phases δ nodes may wait for), per tree.
    phases: BTreeMap<String, BTreeSet<String>>,
}

/// Runs the structural and binding checks on every tree of the document, a unit of `pacer`'s
/// work per node.
pub(super) async fn check(input: &AnalysisInput<'_>, pacer: &mut Pacer) -> Vec<Diagnostic> {
    let phases = executed_phases(input);
    let written = super::blackboard::written_entries(std::iter::once(input.document).chain(input.libraries.iter().copied()));
    let mut checker = Checker { input, diagnostics: Vec::new(), written, phases };
    for (name, tree) in &input.document.trees {
        checker.tree(name, tree, pacer).await;
    }
    checker.recursion();
    if let Err(error) = crate::dispatch::dispatch_list(input.document) {
        checker.diagnostics.push(Diagnostic::about_document(Severity::Error, Code::Structure, error.to_string()));
    }
    checker.diagnostics
}

/// For every tree: the labels of the children of the root of the tree that executes it (the
/// main tree for the trees it reaches, else the tree itself) — what a δ node may wait for.
fn executed_phases(input: &AnalysisInput<'_>) -> BTreeMap<String, BTreeSet<String>> {
    let document = input.document;
    let labels = |tree: &Tree| -> BTreeSet<String> {
        tree.root().map(|root| tree.children(root).iter().filter_map(|&id| tree.get(id)?.label.clone()).collect()).unwrap_or_default()
    };
    let mut phases: BTreeMap<String, BTreeSet<String>> = document.trees.iter().map(|(name, tree)| (name.clone(), labels(tree))).collect();
    if let Some(main) = document.main_tree_name()
        && let Some(main_tree) = document.tree(main)
    {
        let main_phases = labels(main_tree);
        let mut reached = BTreeSet::from([main.to_owned()]);
        let mut pending = vec![main_tree];
        while let Some(tree) = pending.pop() {
            for (_, referenced) in tree.subtree_references() {
                if reached.insert(referenced.to_owned())
                    && let Some(next) = document.tree(referenced)
                {
                    pending.push(next);
                }
            }
        }
        for name in reached {
            phases.insert(name, main_phases.clone());
        }
    }
    phases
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

    async fn tree(&mut self, name: &str, tree: &Tree, pacer: &mut Pacer) {
        let is_phast = crate::phast::is_phast(tree);
        for id in tree.iter_depth_first_from_root() {
            pacer.unit().await;
            for problem in tree.node_structure_problems(id) {
                self.push(Severity::Error, Code::Structure, name, tree, problem.node, problem.message);
            }
            let Some(node) = tree.get(id) else { continue };
            self.scripts(name, tree, id, node);
            self.declared_ports(name, tree, id, &node.kind);
            let builtin = crate::exec::executes_builtin(&node.kind);
            if matches!(node.kind, NodeKind::HumanAction(_)) {
                let keys = [(crate::dispatch::DURATION_KEY, Number::NonNegative), (crate::dispatch::TIMEOUT_KEY, Number::NonNegative)];
                self.runtime_metadata(name, tree, id, node, &keys);
            }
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
                NodeKind::SubTree { tree: referenced, .. } if self.lookup(referenced).is_some_and(Tree::is_empty) => {
                    self.push(
                        Severity::Error,
                        Code::UnresolvedSubtree,
                        name,
                        tree,
                        id,
                        format!("SubTree `{referenced}` names an empty tree"),
                    );
                }
                NodeKind::Delta { phase } if !is_phast => self.delta_phase(name, tree, id, phase),
                NodeKind::Condition { formula } => self.condition(name, tree, id, formula),
                NodeKind::Action(call) | NodeKind::HumanAction(call) if !builtin => match self.input.catalog.model(call) {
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
                NodeKind::CustomControl(call) | NodeKind::CustomDecorator(call) if !crate::exec::is_scripting_node(&node.kind) => {
                    let message = if builtin {
                        format!("`{}` runs as in BehaviorTree.CPP, but the analysis knows nothing of what it does", call.name)
                    } else {
                        format!("`{}` is a node type Umbra keeps but cannot analyse or execute", call.name)
                    };
                    self.push(Severity::Info, Code::OpaqueNode, name, tree, id, message);
                }
                NodeKind::DynamicSequence => {
                    self.dsn_nesting(name, tree, id);
                    self.runtime_metadata(
                        name,
                        tree,
                        id,
                        node,
                        &[(crate::dsn::REACH_KEY, Number::Positive), (crate::dsn::WAIT_KEY, Number::Flag)],
                    );
                }
                _ => {}
            }
            if let Some((kind, call)) = BehaviourKind::of(&node.kind).filter(|_| !builtin) {
                self.behaviour(name, tree, id, kind, call, node.model.as_ref());
            }
        }
        if is_phast {
            self.phast(name, tree);
        }
    }

    /// BehaviorTree.CPP scripts: errors where one does not parse (or needs SKIPPED), and what
    /// the node's scripts do to the blackboard, which the analysis does not follow.
    fn scripts(&mut self, name: &str, tree: &Tree, id: NodeId, node: &crate::tree::Node) {
        let check = crate::exec::check_scripts(node);
        for problem in &check.problems {
            self.push(Severity::Error, Code::ScriptSyntax, name, tree, id, problem.clone());
        }
        for (severity, code, message) in super::blackboard::script_findings(&check, &self.written) {
            self.push(severity, code, name, tree, id, message);
        }
        let list = |keys: &[String]| keys.iter().map(|key| format!("`{key}`")).collect::<Vec<_>>().join(", ");
        let message = match (check.writes.is_empty(), check.reads.is_empty()) {
            (true, true) => return,
            (false, true) => format!("its scripts write {} on the blackboard", list(&check.writes)),
            (true, false) => format!("its scripts read {} from the blackboard", list(&check.reads)),
            (false, false) => format!("its scripts write {} and read {}", list(&check.writes), list(&check.reads)),
        };
        let message = format!("{message}; they run as in BehaviorTree.CPP, but the analysis does not follow the blackboard");
        self.push(Severity::Info, Code::BlackboardScript, name, tree, id, message);
    }

    /// A node of a type the document's `<TreeNodesModel>` declares, against that declaration.
    fn declared_ports(&mut self, name: &str, tree: &Tree, id: NodeId, kind: &NodeKind) {
        let (NodeKind::Action(call) | NodeKind::NamedCondition(call) | NodeKind::CustomDecorator(call) | NodeKind::CustomControl(call)) =
            kind
        else {
            return;
        };
        let Some(declaration) = self.input.document.node_models.get(&call.name) else { return };
        for problem in super::ports::declared_port_problems(call, declaration) {
            self.push(Severity::Warning, Code::DeclaredPorts, name, tree, id, problem);
        }
    }

    fn lookup(&self, name: &str) -> Option<&Tree> {
        self.input.document.tree(name).or_else(|| self.input.libraries.iter().find_map(|library| library.tree(name)))
    }

    /// δ_p(λ) waits for the root child labelled p of the executed tree (§6.4.4).
    fn delta_phase(&mut self, name: &str, tree: &Tree, id: NodeId, phase: &str) {
        let known = self.phases.get(name).is_some_and(|phases| phases.contains(phase));
        if phase != INITIAL_PHASE && !known {
            let message = format!("δ phase `{phase}` is neither `{INITIAL_PHASE}` nor the label of a child of the executed tree's root");
            self.push(Severity::Error, Code::DeltaPhase, name, tree, id, message);
        }
    }

    /// A leaf against the runtime's catalogue; a Human Action Node without a behaviour needs a
    /// model with the effects to wait for (eq 6.8).
    fn behaviour(&mut self, name: &str, tree: &Tree, id: NodeId, kind: BehaviourKind, call: &LeafCall, model: Option<&ActionModel>) {
        // A model with effects: the node's own, else its bound domain action's (the cells'
        // runner waits for those too).
        let has_effects = |model: &ActionModel| !model.add.is_empty() || !model.del.is_empty();
        let waits_for_effects = match model {
            Some(model) => has_effects(model),
            None => self.input.catalog.model(call).ok().flatten().is_some_and(|bound| has_effects(&bound.model)),
        };
        let Some(catalogue) = self.input.behaviours else {
            if kind == BehaviourKind::HumanAction && !waits_for_effects {
                let message = format!(
                    "human action `{}` has no model with effects to wait for: only a runtime with a `{}` behaviour can run it",
                    call.name, call.name
                );
                self.push(Severity::Warning, Code::HumanActionModel, name, tree, id, message);
            }
            return;
        };
        match catalogue.check(kind, call) {
            Ok(()) => {}
            Err(CatalogueMismatch::Unknown(_)) if kind == BehaviourKind::HumanAction && waits_for_effects => {}
            Err(CatalogueMismatch::Unknown(_)) if kind == BehaviourKind::HumanAction => {
                let message = format!(
                    "human action `{}` is not a behaviour of {} and has no model with effects to wait for",
                    call.name, catalogue.provider
                );
                self.push(Severity::Error, Code::HumanActionModel, name, tree, id, message);
            }
            // A node type the document declares (`<TreeNodesModel>`) belongs to the runtime the
            // file was written for; one it does not is worth knowing but no error until the
            // tree is run here (the executor refuses it then).
            Err(CatalogueMismatch::Unknown(_)) if self.input.document.node_models.contains_key(&call.name) => {}
            Err(mismatch @ CatalogueMismatch::Unknown(_)) => {
                let message = format!(
                    "`{}` is not a{} {} of {}; {mismatch} (a run there refuses the tree)",
                    call.name,
                    article(kind.noun()),
                    kind.noun(),
                    catalogue.provider
                );
                self.push(Severity::Info, Code::UnknownBehaviour, name, tree, id, message);
            }
            Err(mismatch @ CatalogueMismatch::Arity(_)) => {
                let message = format!("`{}` is given {} argument(s), but {mismatch}", call.name, call.args.len());
                self.push(Severity::Error, Code::BehaviourArity, name, tree, id, message);
            }
        }
    }

    fn condition(&mut self, name: &str, tree: &Tree, id: NodeId, formula: &str) {
        let parsed = match parse_formula(formula) {
            Ok(parsed) => parsed,
            Err(error) => {
                let index = self.push(Severity::Error, Code::ConditionSyntax, name, tree, id, format!("condition {formula:?}: {error}"));
                self.diagnostics[index].location = Some(TextLocation { file: None, at: error.location, span: Some(error.span) });
                return;
            }
        };
        for variable in parsed.unbound_variables() {
            let message = format!("condition {formula:?}: `{}` is not bound by a `forall` or `exists`", variable.name);
            let index = self.push(Severity::Error, Code::UnboundVariable, name, tree, id, message);
            let at = crate::LineCol::of_offset(formula, variable.span.start);
            self.diagnostics[index].location = Some(TextLocation { file: None, at, span: Some(variable.span) });
        }
        // The executor compiles quantifiers against the knowledge base's types.
        if let Some(kb) = self.input.initial_state {
            let mut reported = BTreeSet::new();
            for (ty, variable) in parsed.quantified_types() {
                if kb.type_symbol(ty).is_err() && reported.insert(ty) {
                    let message = format!(
                        "condition {formula:?}: `{}` ranges over `{ty}`, a type the knowledge base does not declare",
                        variable.name
                    );
                    let index = self.push(Severity::Error, Code::UnknownType, name, tree, id, message);
                    let at = crate::LineCol::of_offset(formula, variable.span.start);
                    self.diagnostics[index].location = Some(TextLocation { file: None, at, span: Some(variable.span) });
                }
            }
        }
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

    /// The metadata the runtime reads (a DSN's reach and waiting, a HAN's duration and timeout):
    /// a value it cannot use is a warning, since the runtime falls back to its default.
    fn runtime_metadata(&mut self, name: &str, tree: &Tree, id: NodeId, node: &crate::tree::Node, keys: &[(&str, Number)]) {
        for &(key, expected) in keys {
            let Some(value) = node.metadata.get(key) else { continue };
            let number = value.trim().parse::<f64>().ok().filter(|number| number.is_finite());
            let fits = match expected {
                Number::Positive => number.is_some_and(|number| number > 0.0),
                Number::NonNegative => number.is_some_and(|number| number >= 0.0),
                Number::Flag => value == "true" || value == "false",
            };
            if !fits {
                let wanted = match expected {
                    Number::Positive => "a positive number",
                    Number::NonNegative => "a number ≥ 0",
                    Number::Flag => "`true` or `false`",
                };
                let message = format!("metadata `{key}` is {value:?}; expected {wanted} (the runtime ignores it)");
                self.push(Severity::Warning, Code::Structure, name, tree, id, message);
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

    /// §6.4.2, Fig 6.11: a fallback root whose children are the phases — sequences labelled
    /// with their names, each a fallback of δ nodes then SCANs — and at the end, optionally, the
    /// fall-back phase p₀. The shape is what Alg 11 translates, so the check is the translation.
    fn phast(&mut self, name: &str, tree: &Tree) {
        match crate::phast::translate::tree_to_sct(self.input.document, name) {
            Err(error) => {
                if let Some(node) = error.node.or_else(|| tree.root()) {
                    self.push(Severity::Error, Code::PhastStructure, name, tree, node, error.message);
                }
            }
            Ok(_) => self.conforms_to_sct(name, tree),
        }
    }

    /// A PHAST tree that keeps the SCT it implements (`umbra:sct`) must stay bisimilar to it
    /// (Def 6.4.4); if not, the warning carries a shortest distinguishing trace.
    fn conforms_to_sct(&mut self, name: &str, tree: &Tree) {
        use crate::phast::{SCT_METADATA_KEY, bisim, scan::ScanLibrary, sct::Sct};
        let (Some(text), Some(root)) = (tree.metadata.get(SCT_METADATA_KEY), tree.root()) else { return };
        let verdict = Sct::from_json(text, &crate::Limits::default())
            .map_err(|error| error.to_string())
            .and_then(|sct| bisim::check(self.input.document, name, &sct, &ScanLibrary::new()).map_err(|error| error.to_string()));
        match verdict {
            Err(message) => {
                let message = format!("metadata `{SCT_METADATA_KEY}` cannot be checked: {message}");
                self.push(Severity::Warning, Code::PhastStructure, name, tree, root, message);
            }
            Ok(verdict) if !verdict.is_bisimilar() => {
                let described = verdict.describe();
                let steps: Vec<&str> = described.lines().collect();
                let message = format!(
                    "the tree is not bisimilar to the SCT it keeps in `{SCT_METADATA_KEY}` (Def 6.4.4): {} step(s) from p0 tell them apart",
                    steps.len()
                );
                let index = self.push(Severity::Warning, Code::PhastStructure, name, tree, root, message);
                self.diagnostics[index].explanation = steps
                    .into_iter()
                    .map(|step| Explanation { text: step.to_owned(), node: None, source: ExplanationSource::DistinguishingStep })
                    .collect();
            }
            Ok(_) => {}
        }
    }

    /// SubTree cycles across the document and its libraries: every tree of the document that
    /// lies on a cycle is reported at its SubTree node that starts the shortest way back, with
    /// that cycle. Linear in the references apart from the shortest-way searches, which run only
    /// inside the strongly connected components (at most [`CYCLE_PATHS_PER_COMPONENT`] each).
    fn recursion(&mut self) {
        let document: &TreeDocument = self.input.document;
        let graph = ReferenceGraph::new(document, &self.input.libraries);
        let components = graph.cyclic_components();
        let mut reported_in: Vec<usize> = vec![0; components.len()];
        for (name, tree) in &document.trees {
            let Some(&index) = graph.index.get(name.as_str()) else { continue };
            let Some(component) = components.iter().position(|members| members.contains(&index)) else { continue };
            let Some(&(first_node, _)) = graph.edges[index].first() else { continue };
            reported_in[component] += 1;
            let found = if reported_in[component] <= CYCLE_PATHS_PER_COMPONENT {
                graph.shortest_cycle(index, &components[component])
            } else {
                None
            };
            let (node, message) = match found {
                Some((node, cycle)) => {
                    let names: Vec<&str> = cycle.iter().map(|&tree| graph.names[tree]).collect();
                    (node, format!("SubTrees reference each other in a cycle: {}", names.join(" → ")))
                }
                None => (first_node, format!("SubTrees reference each other in a cycle of {} trees", components[component].len())),
            };
            self.push(Severity::Error, Code::RecursiveSubtree, name, tree, node, message);
        }
    }
}

/// How many trees of one SubTree cycle get the cycle spelled out (the others are reported
/// without it, so a ring of many trees stays linear to check).
const CYCLE_PATHS_PER_COMPONENT: usize = 256;

/// Trees as nodes, SubTree references as edges (in depth-first order of each tree).
struct ReferenceGraph<'a> {
    names: Vec<&'a str>,
    index: BTreeMap<&'a str, usize>,
    /// Per tree: (SubTree node, referenced tree).
    edges: Vec<Vec<(NodeId, usize)>>,
}

impl<'a> ReferenceGraph<'a> {
    fn new(document: &'a TreeDocument, libraries: &[&'a TreeDocument]) -> Self {
        let lookup = |name: &str| document.tree(name).or_else(|| libraries.iter().find_map(|library| library.tree(name)));
        let mut graph = Self { names: Vec::new(), index: BTreeMap::new(), edges: Vec::new() };
        let mut pending: Vec<(&'a str, &'a Tree)> = document.trees.iter().map(|(name, tree)| (name.as_str(), tree)).collect();
        for (name, _) in &pending {
            graph.intern(name);
        }
        while let Some((name, tree)) = pending.pop() {
            let from = graph.index[name];
            for (node, referenced) in tree.subtree_references() {
                let Some(target) = lookup(referenced) else { continue };
                let known = graph.index.contains_key(referenced);
                let to = graph.intern(referenced);
                if !known {
                    pending.push((referenced, target));
                }
                graph.edges[from].push((node, to));
            }
        }
        graph
    }

    fn intern(&mut self, name: &'a str) -> usize {
        if let Some(&index) = self.index.get(name) {
            return index;
        }
        self.names.push(name);
        self.edges.push(Vec::new());
        self.index.insert(name, self.names.len() - 1);
        self.names.len() - 1
    }

    /// The strongly connected components that contain a cycle (Tarjan's algorithm, with an
    /// explicit stack), each as a sorted list of trees.
    fn cyclic_components(&self) -> Vec<Vec<usize>> {
        const UNSEEN: usize = usize::MAX;
        let count = self.names.len();
        let (mut order, mut low, mut on_stack) = (vec![UNSEEN; count], vec![0; count], vec![false; count]);
        let (mut next, mut stack, mut components) = (0, Vec::new(), Vec::new());
        for start in 0..count {
            if order[start] != UNSEEN {
                continue;
            }
            let mut calls: Vec<(usize, usize)> = vec![(start, 0)];
            order[start] = next;
            low[start] = next;
            next += 1;
            stack.push(start);
            on_stack[start] = true;
            while let Some(&(tree, edge)) = calls.last() {
                if let Some(&(_, to)) = self.edges[tree].get(edge) {
                    if let Some(top) = calls.last_mut() {
                        top.1 += 1;
                    }
                    if order[to] == UNSEEN {
                        order[to] = next;
                        low[to] = next;
                        next += 1;
                        stack.push(to);
                        on_stack[to] = true;
                        calls.push((to, 0));
                    } else if on_stack[to] {
                        low[tree] = low[tree].min(order[to]);
                    }
                    continue;
                }
                calls.pop();
                if let Some(&(parent, _)) = calls.last() {
                    low[parent] = low[parent].min(low[tree]);
                }
                if low[tree] == order[tree] {
                    let mut members = Vec::new();
                    while let Some(member) = stack.pop() {
                        on_stack[member] = false;
                        members.push(member);
                        if member == tree {
                            break;
                        }
                    }
                    let self_loop = self.edges[tree].iter().any(|&(_, to)| to == tree);
                    if members.len() > 1 || self_loop {
                        members.sort_unstable();
                        components.push(members);
                    }
                }
            }
        }
        components
    }

    /// The shortest way from `start` back to itself inside `component` (breadth first), as the
    /// SubTree node of `start` it begins with and the trees passed, `start` first and last.
    fn shortest_cycle(&self, start: usize, component: &[usize]) -> Option<(NodeId, Vec<usize>)> {
        let mut came_from: BTreeMap<usize, (usize, NodeId)> = BTreeMap::new();
        let mut queue = std::collections::VecDeque::from([start]);
        while let Some(tree) = queue.pop_front() {
            for &(node, to) in &self.edges[tree] {
                if component.binary_search(&to).is_err() {
                    continue;
                }
                if to == start {
                    let mut path = vec![start, tree];
                    let mut first = node;
                    let mut current = tree;
                    while let Some(&(previous, via)) = came_from.get(&current) {
                        path.push(previous);
                        first = via;
                        current = previous;
                    }
                    path.reverse();
                    return Some((first, path));
                }
                if to != start && !came_from.contains_key(&to) {
                    came_from.insert(to, (tree, node));
                    queue.push_back(to);
                }
            }
        }
        None
    }
}
