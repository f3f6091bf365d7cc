//! Diagnostics of the static analysis and their renderings: readable text, JSON, and SARIF 2.1.0
//! (so CI systems can display them).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;

use crate::span::{LineCol, SourceLocation, Span};
use crate::tree::{NodeId, TreeDocument};

/// How bad a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    /// The tree is wrong: it cannot run as designed.
    Error,
    /// Probably a mistake: dead branches, interfering parallel children, …
    Warning,
    /// For information.
    Info,
}

impl Severity {
    /// `error`, `warning` or `info`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Error => "error",
            Self::Warning => "warning",
            Self::Info => "info",
        }
    }
}

/// What kind of problem a diagnostic reports (its stable rule id).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Code {
    /// A decorator without exactly one child, an empty control node, a bad parallel threshold.
    Structure,
    /// A SubTree names no tree.
    UnresolvedSubtree,
    /// SubTrees reference each other in a cycle.
    RecursiveSubtree,
    /// A DSN or parallel node under a DSN without a designer-given model (§6.2.3).
    DsnNesting,
    /// A tree marked PHAST does not have the PHAST structure (§6.4.2).
    PhastStructure,
    /// A condition's formula does not parse.
    ConditionSyntax,
    /// An action leaf names no action of the bound domain.
    UnknownAction,
    /// An action leaf's arguments do not fit its PDDL action (arity or types).
    ActionBinding,
    /// A condition uses a predicate the domain does not declare.
    UnknownPredicate,
    /// A condition uses a predicate with the wrong number of arguments.
    PredicateArity,
    /// A node type of another tool that Umbra keeps but cannot analyse or execute.
    OpaqueNode,
    /// A BehaviorTree.CPP script (`Script`, `_successIf`, …) does not parse, or needs what the
    /// executor does not have.
    ScriptSyntax,
    /// Scripts read or write blackboard entries, which the analysis does not follow.
    BlackboardScript,
    /// A node's ports disagree with its type's `<TreeNodesModel>` declaration.
    DeclaredPorts,
    /// A script reads an entry that nothing in the document writes.
    UnwrittenEntry,
    /// A condition can never succeed where it is ticked.
    UnsatisfiableGuard,
    /// A condition always succeeds where it is ticked.
    TautologicalGuard,
    /// Nodes that can never be ticked.
    DeadBranch,
    /// A subtree that can never succeed.
    NeverSucceeds,
    /// (a) An action needs a literal an earlier sibling undid.
    PreconditionUndone,
    /// (b) A precondition nothing establishes.
    PreconditionUnestablished,
    /// An action whose precondition can never hold where it is ticked.
    PreconditionImpossible,
    /// (c) Parallel children that interfere.
    ParallelInterference,
    /// (d) An action undoes an effect the parent's model promises.
    UndoesPromisedEffect,
    /// A parallel node or DSN needs a designer-given model for inference.
    MissingModel,
    /// Alg 6: no child of a real-time fallback is applicable in the initial state.
    NoApplicableChild,
    /// An input is over a resource limit ([`crate::limits`]); the checks that needed it were
    /// skipped.
    LimitExceeded,
    /// A leaf names no behaviour of the runtime's catalogue.
    UnknownBehaviour,
    /// A leaf gives a different number of arguments than its behaviour takes.
    BehaviourArity,
    /// A Human Action Node with neither a behaviour nor a model with effects to wait for.
    HumanActionModel,
    /// A δ node waits for a phase the executed tree does not have (§6.4.4).
    DeltaPhase,
    /// A condition uses a variable no quantifier binds.
    UnboundVariable,
    /// A quantifier ranges over a type the knowledge base does not declare.
    UnknownType,
    /// The BehaviorTree.CPP importer accepted something the user should know about.
    ImportWarning,
}

impl Code {
    /// The rule id (kebab-case), as in JSON and SARIF.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Structure => "structure",
            Self::UnresolvedSubtree => "unresolved-subtree",
            Self::RecursiveSubtree => "recursive-subtree",
            Self::DsnNesting => "dsn-nesting",
            Self::PhastStructure => "phast-structure",
            Self::ConditionSyntax => "condition-syntax",
            Self::UnknownAction => "unknown-action",
            Self::ActionBinding => "action-binding",
            Self::UnknownPredicate => "unknown-predicate",
            Self::PredicateArity => "predicate-arity",
            Self::OpaqueNode => "opaque-node",
            Self::ScriptSyntax => "script-syntax",
            Self::BlackboardScript => "blackboard-script",
            Self::DeclaredPorts => "declared-ports",
            Self::UnwrittenEntry => "unwritten-entry",
            Self::UnsatisfiableGuard => "unsatisfiable-guard",
            Self::TautologicalGuard => "tautological-guard",
            Self::DeadBranch => "dead-branch",
            Self::NeverSucceeds => "never-succeeds",
            Self::PreconditionUndone => "precondition-undone",
            Self::PreconditionUnestablished => "precondition-unestablished",
            Self::PreconditionImpossible => "precondition-impossible",
            Self::ParallelInterference => "parallel-interference",
            Self::UndoesPromisedEffect => "undoes-promised-effect",
            Self::MissingModel => "missing-model",
            Self::NoApplicableChild => "no-applicable-child",
            Self::LimitExceeded => "limit-exceeded",
            Self::UnknownBehaviour => "unknown-behaviour",
            Self::BehaviourArity => "behaviour-arity",
            Self::HumanActionModel => "human-action-model",
            Self::DeltaPhase => "delta-phase",
            Self::UnboundVariable => "unbound-variable",
            Self::UnknownType => "unknown-type",
            Self::ImportWarning => "import-warning",
        }
    }

    /// One sentence describing the rule (SARIF `shortDescription`).
    pub fn description(self) -> &'static str {
        match self {
            Self::Structure => "A node has the wrong number of children or a bad parameter.",
            Self::UnresolvedSubtree => "A SubTree names no tree of the document or its libraries.",
            Self::RecursiveSubtree => "SubTrees reference each other in a cycle.",
            Self::DsnNesting => "A DSN or parallel node under a DSN needs a designer-given model.",
            Self::PhastStructure => "A PHAST tree must be a fallback of sequences, each a fallback of δ nodes followed by SCANs.",
            Self::ConditionSyntax => "A condition's formula does not parse.",
            Self::UnknownAction => "An action names no action of the bound PDDL domain.",
            Self::ActionBinding => "An action's arguments do not fit its PDDL action.",
            Self::UnknownPredicate => "A condition uses a predicate the domain does not declare.",
            Self::PredicateArity => "A condition applies a predicate to the wrong number of arguments.",
            Self::OpaqueNode => "A node type of another tool that Umbra cannot analyse.",
            Self::ScriptSyntax => "A BehaviorTree.CPP script does not parse, or needs what Umbra's executor does not have.",
            Self::BlackboardScript => "Scripts read or write blackboard entries, which the analysis does not follow.",
            Self::DeclaredPorts => "A node's ports disagree with its type's TreeNodesModel declaration.",
            Self::UnwrittenEntry => "A script reads a blackboard entry that nothing in the document writes.",
            Self::UnsatisfiableGuard => "A condition can never succeed where it is ticked.",
            Self::TautologicalGuard => "A condition always succeeds where it is ticked.",
            Self::DeadBranch => "Nodes that can never be ticked.",
            Self::NeverSucceeds => "A subtree that can never succeed.",
            Self::PreconditionUndone => "An action needs a literal that an earlier sibling undid.",
            Self::PreconditionUnestablished => "A precondition established by neither the initial state, earlier siblings nor a guard.",
            Self::PreconditionImpossible => "An action's precondition can never hold where it is ticked.",
            Self::ParallelInterference => "Parallel children interfere: one undoes what another needs or adds.",
            Self::UndoesPromisedEffect => "An action undoes an effect that the parent's model promises.",
            Self::MissingModel => "A parallel node or DSN has no designer-given model but inference needs one.",
            Self::NoApplicableChild => "No child of a real-time fallback is applicable in the initial state.",
            Self::LimitExceeded => "An input is over a resource limit; the checks that needed it were skipped.",
            Self::UnknownBehaviour => "A leaf names no behaviour of the runtime it is checked against.",
            Self::BehaviourArity => "A leaf gives a different number of arguments than its behaviour takes.",
            Self::HumanActionModel => "A Human Action Node has neither a behaviour nor a model with effects to wait for.",
            Self::DeltaPhase => "A δ node waits for a phase the executed tree does not have.",
            Self::UnboundVariable => "A condition uses a variable that no quantifier binds.",
            Self::UnknownType => "A quantifier ranges over a type the knowledge base does not declare.",
            Self::ImportWarning => "The BehaviorTree.CPP importer accepted something worth knowing.",
        }
    }
}

/// A node of a document: tree name and id.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub struct NodeRef {
    /// The tree.
    pub tree: String,
    /// The node.
    pub node: NodeId,
}

/// Where one piece of an explanation comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ExplanationSource {
    /// A condition that succeeded earlier on the path.
    GuardSucceeded,
    /// A condition that failed earlier on the path.
    GuardFailed,
    /// The precondition of an earlier action.
    Precondition,
    /// The effect of an earlier action.
    Effect,
    /// The node under test.
    Query,
    /// An invariant inferred from the domain (h² mutex, unreachable or always-true atom).
    InferredInvariant,
    /// An invariant declared by the designer.
    DeclaredInvariant,
    /// The order of the real numbers between two comparisons of one quantity.
    NumericOrder,
    /// A step of a trace that tells a PHAST tree from its SCT (Def 6.4.4).
    DistinguishingStep,
}

/// One reason in an explanation (an element of the unsat core, mapped back).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Explanation {
    /// The literal or formula.
    pub text: String,
    /// The node it comes from (none for invariants).
    pub node: Option<NodeRef>,
    /// What kind of fact it is.
    pub source: ExplanationSource,
}

/// Where in a text a diagnostic points, when it is about text rather than (only) a node: a
/// position in a file (an import warning) or inside the node's own text (its formula).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct TextLocation {
    /// The file; `None` for the node's own text.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Line and column.
    pub at: LineCol,
    /// The byte range in that text, when known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub span: Option<Span>,
}

/// One finding.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Diagnostic {
    /// How bad.
    pub severity: Severity,
    /// The rule.
    pub code: Code,
    /// What is wrong, in a sentence.
    pub message: String,
    /// The node it is about (`None` for findings about a file, such as import warnings).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub node: Option<NodeRef>,
    /// Where in a text, when the finding is about text.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub location: Option<TextLocation>,
    /// Other nodes involved (the sibling that deleted a literal, the parent, …).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub related: Vec<NodeRef>,
    /// Nodes that can never be ticked because of this finding (dead branches).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub dead: Vec<NodeRef>,
    /// The path from the root of the analysed tree to the node (SubTrees expanded).
    pub path: Vec<NodeRef>,
    /// The literal concerned, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub literal: Option<String>,
    /// Why (for unsatisfiable queries: the unsat core mapped back to literals and nodes).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub explanation: Vec<Explanation>,
}

impl Diagnostic {
    /// A finding about `node` at `path`, with no related nodes, dead branches, literal or
    /// explanation yet (the checks fill those in where they have them).
    pub fn new(severity: Severity, code: Code, message: String, node: NodeRef, path: Vec<NodeRef>) -> Self {
        Self {
            severity,
            code,
            message,
            node: Some(node),
            location: None,
            related: Vec::new(),
            dead: Vec::new(),
            path,
            literal: None,
            explanation: Vec::new(),
        }
    }

    /// A finding about a place in a file, not about a node.
    pub fn in_file(severity: Severity, code: Code, message: String, location: TextLocation) -> Self {
        Self { location: Some(location), ..Self::about_document(severity, code, message) }
    }

    /// A finding about the document as a whole (its metadata), not about a node or a text.
    pub fn about_document(severity: Severity, code: Code, message: String) -> Self {
        Self {
            severity,
            code,
            message,
            node: None,
            location: None,
            related: Vec::new(),
            dead: Vec::new(),
            path: Vec::new(),
            literal: None,
            explanation: Vec::new(),
        }
    }

    /// The tree the finding is about, if it is about a node.
    pub fn tree(&self) -> Option<&str> {
        self.node.as_ref().map(|node| node.tree.as_str())
    }

    /// Every node of the finding's tree it involves, itself first: related nodes and dead
    /// branches (what an editor marks).
    pub fn nodes_in_tree(&self) -> Vec<NodeId> {
        let Some(node) = &self.node else { return Vec::new() };
        let mut nodes = vec![node.node];
        for other in self.related.iter().chain(&self.dead) {
            if other.tree == node.tree && !nodes.contains(&other.node) {
                nodes.push(other.node);
            }
        }
        nodes
    }
}

/// Source positions of nodes, when the document came from a file.
pub type NodeLocations = BTreeMap<NodeRef, SourceLocation>;

/// The result of an analysis.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Report {
    /// Every diagnostic, errors first, then by tree and node.
    pub diagnostics: Vec<Diagnostic>,
}

impl Report {
    /// Number of diagnostics of a severity.
    pub fn count(&self, severity: Severity) -> usize {
        self.diagnostics.iter().filter(|d| d.severity == severity).count()
    }

    /// `true` if any diagnostic is an error.
    pub fn has_errors(&self) -> bool {
        self.count(Severity::Error) > 0
    }

    /// The readable form: one block per diagnostic with the node path and explanation.
    pub fn to_text(&self, document: &TreeDocument, file: Option<&str>, locations: &NodeLocations) -> String {
        let mut out = String::new();
        for diagnostic in &self.diagnostics {
            let node_location = diagnostic.node.as_ref().and_then(|node| locations.get(node));
            let location = match (node_location, &diagnostic.location) {
                (_, Some(TextLocation { file: Some(text_file), at, .. })) => format!("{text_file}:{at}: "),
                (Some(SourceLocation { file: Some(node_file), at }), _) => format!("{node_file}:{at}: "),
                (Some(SourceLocation { file: None, at }), _) => format!("{}:{at}: ", file.unwrap_or("<document>")),
                (None, _) => file.map(|file| format!("{file}: ")).unwrap_or_default(),
            };
            let _ = writeln!(out, "{location}{}[{}]: {}", diagnostic.severity.as_str(), diagnostic.code.as_str(), diagnostic.message);
            if !diagnostic.path.is_empty() {
                let _ = writeln!(out, "  at {}", describe_path(document, &diagnostic.path));
            }
            for reason in &diagnostic.explanation {
                let at = reason
                    .node
                    .as_ref()
                    .filter(|node| Some(*node) != diagnostic.node.as_ref())
                    .map(|node| format!(" ({})", describe_node(document, node)))
                    .unwrap_or_default();
                let _ = writeln!(out, "  because {}{at}", reason.text);
            }
            if !diagnostic.dead.is_empty() {
                let dead: Vec<String> = diagnostic.dead.iter().map(|node| describe_node(document, node)).collect();
                let _ = writeln!(out, "  dead: {}", dead.join(", "));
            }
            if !diagnostic.related.is_empty() {
                let related: Vec<String> = diagnostic.related.iter().map(|node| describe_node(document, node)).collect();
                let _ = writeln!(out, "  see {}", related.join(", "));
            }
        }
        let _ = writeln!(
            out,
            "{} error(s), {} warning(s), {} info",
            self.count(Severity::Error),
            self.count(Severity::Warning),
            self.count(Severity::Info)
        );
        out
    }

    /// The JSON form (pretty-printed).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// SARIF 2.1.0: one run of the `umbra` tool, a rule per code, a result per diagnostic with
    /// a physical location (when known) and a logical location `tree/#id`.
    pub fn to_sarif(&self, document: &TreeDocument, file: Option<&str>, locations: &NodeLocations, tool_version: &str) -> String {
        let mut codes: Vec<Code> = self.diagnostics.iter().map(|d| d.code).collect();
        codes.sort();
        codes.dedup();
        let rules: Vec<serde_json::Value> = codes
            .iter()
            .map(|code| {
                serde_json::json!({
                    "id": code.as_str(),
                    "shortDescription": { "text": code.description() },
                })
            })
            .collect();
        let results: Vec<serde_json::Value> = self
            .diagnostics
            .iter()
            .map(|diagnostic| {
                let mut location = serde_json::json!({});
                if let Some(node) = &diagnostic.node {
                    location["logicalLocations"] = serde_json::json!([{
                        "fullyQualifiedName": format!("{}/{}", node.tree, node.node),
                        "name": describe_node(document, node),
                        "kind": "object",
                    }]);
                }
                let known = diagnostic.node.as_ref().and_then(|node| locations.get(node));
                let in_file = diagnostic.location.as_ref().filter(|location| location.file.is_some());
                let uri = in_file.and_then(|l| l.file.as_deref()).or_else(|| known.and_then(|l| l.file.as_deref())).or(file);
                if let Some(uri) = uri {
                    let mut physical = serde_json::json!({ "artifactLocation": { "uri": uri } });
                    let at = in_file.map(|location| location.at).or_else(|| known.map(|location| location.at));
                    if let Some(at) = at {
                        physical["region"] = serde_json::json!({ "startLine": at.line, "startColumn": at.col });
                    }
                    location["physicalLocation"] = physical;
                }
                let level = match diagnostic.severity {
                    Severity::Error => "error",
                    Severity::Warning => "warning",
                    Severity::Info => "note",
                };
                serde_json::json!({
                    "ruleId": diagnostic.code.as_str(),
                    "level": level,
                    "message": { "text": diagnostic.message },
                    "locations": [location],
                })
            })
            .collect();
        let sarif = serde_json::json!({
            "$schema": "https://json.schemastore.org/sarif-2.1.0.json",
            "version": "2.1.0",
            "runs": [{
                "tool": { "driver": {
                    "name": "umbra",
                    "version": tool_version,
                    "informationUri": "https://github.com/umbra-bt/umbra",
                    "rules": rules,
                }},
                "results": results,
            }],
        });
        serde_json::to_string_pretty(&sarif).unwrap_or_default()
    }
}

/// `label (#id)` or the kind summary of a node.
pub fn describe_node(document: &TreeDocument, node: &NodeRef) -> String {
    let name = document.tree(&node.tree).and_then(|tree| tree.get(node.node)).map(crate::Node::display_name);
    match name {
        Some(name) => format!("{name} {}", node.node),
        None => format!("{}/{}", node.tree, node.node),
    }
}

/// `Tree: Sequence #0 › Fallback #1 › …`.
pub fn describe_path(document: &TreeDocument, path: &[NodeRef]) -> String {
    let Some(first) = path.first() else { return String::new() };
    let steps: Vec<String> = path.iter().map(|node| describe_node(document, node)).collect();
    format!("{}: {}", first.tree, steps.join(" › "))
}
