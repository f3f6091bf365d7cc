//! Diagnostics: what is wrong with the document, gathered from the engine after each edit.
//!
//! Sources:
//! - the engine's static analysis ([`umbra_engine::analysis::analyze`]): structure, SubTree
//!   resolution, model inference, guard satisfiability, dead branches, precondition conflicts,
//!   with the run scenario's KB as the initial state (trees above [`ANALYSIS_MAX_NODES`] get
//!   only the checks below, which are linear);
//! - [`umbra_engine::Tree::structure_problems`] of every tree (controls without children, …)
//!   and `SubTree` references to missing trees, where the analysis did not report the node;
//! - FOL conditions that do not parse, with the line:col and span inside the formula;
//! - compile problems of the main tree: against the picked simulated cell's behaviours (leaves
//!   the cell does not know are errors), or else with the studio's permissive behaviours
//!   ([`crate::run::behaviors`]), so unregistered leaves are not reported but e.g. a δ phase
//!   that names no phase is;
//! - BehaviorTree.CPP import warnings of the last opened file.

use std::collections::HashSet;
use std::fmt;

use umbra_engine::analysis::domain::DomainContext;
use umbra_engine::analysis::{self, AnalysisInput, Code};
use umbra_engine::exec::Executor;
use umbra_engine::format::btcpp::ImportWarning;
use umbra_engine::logic::parse_formula;
use umbra_engine::pddl::Domain;
use umbra_engine::{KnowledgeBase, LineCol, NodeId, NodeKind, TreeDocument};

use crate::run::behaviors::{LeafScript, studio_registry};

/// How bad a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// The tree cannot run as it is.
    Error,
    /// The tree runs, but probably not as intended.
    Warning,
    /// Worth knowing.
    Info,
}

impl Severity {
    /// The word shown in the panel.
    pub fn label(self) -> &'static str {
        match self {
            Self::Error => "error",
            Self::Warning => "warning",
            Self::Info => "info",
        }
    }
}

/// Where in a text a diagnostic points: a file (or `None` for a node's own text such as its
/// formula) and a line:col.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct SourceLocation {
    /// The file, `None` for text inside the node (a formula).
    pub file: Option<String>,
    /// The position.
    pub position: LineCol,
    /// The byte range in that text, when known.
    pub span: Option<(usize, usize)>,
}

/// One problem, pointing at a tree, nodes and optionally a text position.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Diagnostic {
    /// How bad it is.
    pub severity: Severity,
    /// What is wrong.
    pub message: String,
    /// The tree concerned, if any.
    pub tree: Option<String>,
    /// The offending nodes (the first is focused when the diagnostic is clicked).
    pub nodes: Vec<NodeId>,
    /// Where in a text, if the problem is in text.
    pub location: Option<SourceLocation>,
    /// Which check found it (`structure`, `condition`, `compile`, `import`, or the analysis
    /// rule id such as `dead-branch`).
    pub source: &'static str,
    /// Why, one reason per line (the analysis's unsat core mapped back to literals and nodes).
    pub explanation: Vec<String>,
}

/// The largest document (in nodes) the studio runs the full static analysis on after each edit.
pub const ANALYSIS_MAX_NODES: usize = 5_000;

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.severity.label())?;
        if let Some(tree) = &self.tree {
            write!(f, "{tree}")?;
            if let Some(node) = self.nodes.first() {
                write!(f, " {node}")?;
            }
            f.write_str(": ")?;
        }
        if let Some(location) = &self.location {
            if let Some(file) = &location.file {
                write!(f, "{file}:")?;
            }
            write!(f, "{}: ", location.position)?;
        }
        f.write_str(&self.message)
    }
}

/// Everything the checks need besides the document.
pub struct CheckContext<'a> {
    /// The run's leaf script (decides which leaves have behaviours).
    pub leaves: &'a LeafScript,
    /// The run's initial KB (conditions compile against it).
    pub kb: KnowledgeBase,
    /// Warnings of the last BT.CPP import.
    pub import_warnings: &'a [ImportWarning],
    /// The PDDL domain action leaves bind to, if one is loaded.
    pub domain: Option<&'a Domain>,
    /// The simulated cell the tree runs in, if one is picked: its behaviours replace the
    /// permissive studio ones, so leaves the cell does not know are reported.
    pub cell: Option<&'static umbra_cells::CellEntry>,
}

/// Runs every check; the result is sorted by severity, then tree and node.
pub fn check_document(document: &TreeDocument, context: &CheckContext<'_>) -> Vec<Diagnostic> {
    let mut diagnostics =
        if document.node_count() <= ANALYSIS_MAX_NODES { static_analysis(document, &context.kb, context.domain) } else { Vec::new() };
    // Nodes the analysis already reported structurally; the linear checks skip them.
    let analysed: HashSet<(String, NodeId)> = diagnostics
        .iter()
        .filter(|d| matches!(d.source, "structure" | "unresolved-subtree" | "recursive-subtree" | "condition-syntax"))
        .filter_map(|d| Some((d.tree.clone()?, *d.nodes.first()?)))
        .collect();
    let mut nodes_with_text_errors: HashSet<(String, NodeId)> = HashSet::new();
    for (name, tree) in &document.trees {
        for problem in tree.structure_problems().into_iter().filter(|p| !analysed.contains(&(name.clone(), p.node))) {
            diagnostics.push(Diagnostic {
                severity: Severity::Error,
                message: problem.message,
                tree: Some(name.clone()),
                nodes: vec![problem.node],
                location: None,
                source: "structure",
                explanation: Vec::new(),
            });
        }
        for id in tree.depth_first_from_root() {
            let Some(node) = tree.get(id) else { continue };
            match &node.kind {
                NodeKind::Condition { formula } => {
                    if let Err(error) = parse_formula(formula) {
                        nodes_with_text_errors.insert((name.clone(), id));
                        let found = if error.found.is_empty() { "end of input".to_owned() } else { format!("`{}`", error.found) };
                        diagnostics.push(Diagnostic {
                            severity: Severity::Error,
                            message: format!("condition: expected {}, found {found}", error.expected),
                            tree: Some(name.clone()),
                            nodes: vec![id],
                            location: Some(SourceLocation {
                                file: None,
                                position: error.location,
                                span: Some((error.span.start, error.span.end)),
                            }),
                            source: "condition",
                            explanation: Vec::new(),
                        });
                    }
                }
                NodeKind::SubTree { tree: referenced, .. }
                    if !document.trees.contains_key(referenced) && !analysed.contains(&(name.clone(), id)) =>
                {
                    nodes_with_text_errors.insert((name.clone(), id));
                    diagnostics.push(Diagnostic {
                        severity: Severity::Error,
                        message: format!("SubTree `{referenced}` names no tree of this document"),
                        tree: Some(name.clone()),
                        nodes: vec![id],
                        location: None,
                        source: "structure",
                        explanation: Vec::new(),
                    });
                }
                _ => {}
            }
        }
    }
    diagnostics.retain(|d| {
        !(d.source == "condition-syntax"
            && d.tree.as_ref().zip(d.nodes.first()).is_some_and(|(t, n)| nodes_with_text_errors.contains(&(t.clone(), *n))))
    });
    let reported: HashSet<(String, NodeId)> = diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .filter_map(|d| Some((d.tree.clone()?, *d.nodes.first()?)))
        .chain(nodes_with_text_errors)
        .collect();
    compile_main(document, context, &reported, &mut diagnostics);
    for warning in context.import_warnings {
        diagnostics.push(Diagnostic {
            severity: Severity::Warning,
            message: warning.message.clone(),
            tree: None,
            nodes: Vec::new(),
            location: Some(SourceLocation { file: warning.file.clone(), position: warning.location, span: None }),
            source: "import",
            explanation: Vec::new(),
        });
    }
    let mut seen = HashSet::new();
    diagnostics.retain(|diagnostic| seen.insert((diagnostic.tree.clone(), diagnostic.nodes.clone(), diagnostic.message.clone())));
    diagnostics.sort_by(|a, b| (a.severity, &a.tree, &a.nodes).cmp(&(b.severity, &b.tree, &b.nodes)));
    diagnostics
}

/// The engine's static analysis, with the run's KB as the initial state.
fn static_analysis(document: &TreeDocument, kb: &KnowledgeBase, domain: Option<&Domain>) -> Vec<Diagnostic> {
    let report = if let Some(domain) = domain {
        let context = DomainContext::with_kb(domain, Some(kb.clone()));
        analysis::analyze(&context.input(document))
    } else {
        let mut input = AnalysisInput::new(document);
        input.initial_state = Some(kb);
        analysis::analyze(&input)
    };
    report
        .diagnostics
        .into_iter()
        .map(|finding| {
            let tree = finding.node.tree.clone();
            let mut nodes = vec![finding.node.node];
            for other in finding.related.iter().chain(&finding.dead) {
                if other.tree == tree && !nodes.contains(&other.node) {
                    nodes.push(other.node);
                }
            }
            let mut message = finding.message;
            if let Some(literal) = &finding.literal
                && !message.contains(literal.as_str())
            {
                message = format!("{message} ({literal})");
            }
            let explanation = finding
                .explanation
                .iter()
                .map(|reason| match &reason.node {
                    Some(node) => format!("{} — {}", reason.text, analysis::describe_node(document, node)),
                    None => reason.text.clone(),
                })
                .collect();
            Diagnostic {
                severity: match finding.severity {
                    analysis::Severity::Error => Severity::Error,
                    analysis::Severity::Warning => Severity::Warning,
                    analysis::Severity::Info => Severity::Info,
                },
                message,
                tree: Some(tree),
                nodes,
                location: None,
                source: code_name(finding.code),
                explanation,
            }
        })
        .collect()
}

fn code_name(code: Code) -> &'static str {
    code.as_str()
}

fn compile_main(document: &TreeDocument, context: &CheckContext<'_>, skip: &HashSet<(String, NodeId)>, diagnostics: &mut Vec<Diagnostic>) {
    if document.trees.values().all(umbra_engine::Tree::is_empty) {
        return;
    }
    let (problems, source) = if let Some(cell) = context.cell {
        match cell.build(None, Some(document.clone()), umbra_cells::RunOptions::default()) {
            Ok(_) => return,
            Err(umbra_cells::CellError::Compile(error)) => (error.problems, "cell"),
            Err(error) => {
                diagnostics.push(Diagnostic {
                    severity: Severity::Error,
                    message: format!("cell `{}`: {error}", cell.info().name),
                    tree: None,
                    nodes: Vec::new(),
                    location: None,
                    source: "cell",
                    explanation: Vec::new(),
                });
                return;
            }
        }
    } else {
        let registry = studio_registry(document, context.leaves);
        let mut kb = context.kb.clone();
        let Err(error) = Executor::new(document, &registry, &mut kb) else { return };
        (error.problems, "compile")
    };
    let structural: HashSet<(Option<String>, Vec<NodeId>, String)> =
        diagnostics.iter().map(|d| (d.tree.clone(), d.nodes.clone(), d.message.clone())).collect();
    for problem in problems {
        let tree = (!problem.tree.is_empty()).then(|| problem.tree.clone());
        let nodes: Vec<NodeId> = problem.node.into_iter().collect();
        if let Some(node) = problem.node
            && skip.contains(&(problem.tree.clone(), node))
        {
            continue;
        }
        if structural.contains(&(tree.clone(), nodes.clone(), problem.message.clone())) {
            continue;
        }
        diagnostics.push(Diagnostic {
            severity: Severity::Error,
            message: problem.message,
            tree,
            nodes,
            location: None,
            source,
            explanation: Vec::new(),
        });
    }
}

/// Counts by severity: (errors, warnings, infos).
pub fn counts(diagnostics: &[Diagnostic]) -> (usize, usize, usize) {
    diagnostics.iter().fold((0, 0, 0), |(e, w, i), d| match d.severity {
        Severity::Error => (e + 1, w, i),
        Severity::Warning => (e, w + 1, i),
        Severity::Info => (e, w, i + 1),
    })
}
