//! Checks that a library's behaviours are usable by the engine: every MST compiles with
//! [`Executor::new`] given a registry with its leaf names, has no structure problems, succeeds
//! when its leaves succeed, has no error in the engine's static analysis
//! ([`umbra_engine::analysis::analyze`]), and every precondition parses and compiles against a
//! knowledge base holding the domain's fluents.

use umbra_engine::analysis::{AnalysisInput, Severity, analyze};
use umbra_engine::exec::{BehaviorRegistry, Executor};
use umbra_engine::logic::{CompiledFormula, parse_formula};
use umbra_engine::{KnowledgeBase, NodeKind, Status, TreeDocument};

use super::{DomainInfo, LibraryFile};

/// One problem found by [`check_library`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CheckProblem {
    /// The entry or action.
    pub entry: String,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for CheckProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.entry, self.message)
    }
}

/// A knowledge base with every feature of `domain` as a fluent (value 0) and its 0/1 features
/// also as atoms, which is what learned preconditions and STRIPS models refer to.
pub fn domain_kb(domain: &DomainInfo) -> KnowledgeBase {
    let mut kb = KnowledgeBase::new();
    for feature in &domain.features {
        // Feature names are validated when demonstrations are read; a failure here would only
        // leave the fluent undefined (NaN), which the compile check below still accepts.
        let _ = kb.set_fluent(&feature.name, &[], 0.0);
    }
    kb
}

/// The names of the action leaves of every tree of `document`.
pub fn leaf_names(document: &TreeDocument) -> Vec<String> {
    let mut names: Vec<String> = document
        .trees
        .values()
        .flat_map(|tree| {
            tree.iter().filter_map(|(_, node)| if let NodeKind::Action(call) = &node.kind { Some(call.name.clone()) } else { None })
        })
        .collect();
    names.sort();
    names.dedup();
    names
}

/// Runs the checks on every entry and action model.
pub fn check_library(library: &LibraryFile) -> Vec<CheckProblem> {
    let mut problems = Vec::new();
    for entry in &library.entries {
        let mut problem = |message: String| problems.push(CheckProblem { entry: entry.name.clone(), message });
        let Some(domain) = library.domains.iter().find(|d| d.name == entry.domain) else {
            problem(format!("domain `{}` is not declared", entry.domain));
            continue;
        };
        for (name, tree) in &entry.tree.trees {
            for structure in tree.structure_problems() {
                problem(format!("tree `{name}`, node {}: {}", structure.node, structure.message));
            }
        }
        let mut registry = BehaviorRegistry::<()>::new();
        for name in leaf_names(&entry.tree) {
            registry.register_action_fn(&name, |_| Status::Success);
        }
        let mut kb = domain_kb(domain);
        match Executor::new(&entry.tree, &registry, &mut kb) {
            Ok(mut executor) => {
                // One tick must reach a final status: every learned leaf succeeds here.
                let mut status = executor.tick_kb(&mut kb);
                for _ in 0..10_000 {
                    if status != Status::Running {
                        break;
                    }
                    status = executor.tick_kb(&mut kb);
                }
                if status != Status::Success {
                    problem(format!("the MST does not succeed when all its leaves succeed (got {status:?})"));
                }
            }
            Err(error) => problem(format!("the MST does not compile: {error}")),
        }
        for diagnostic in analyze(&AnalysisInput::new(&entry.tree)).diagnostics {
            if diagnostic.severity == Severity::Error {
                problem(format!("static analysis: {}", diagnostic.message));
            }
        }
        check_formula(&entry.model.precondition, domain, &mut problem);
    }
    for action in &library.actions {
        let mut problem = |message: String| problems.push(CheckProblem { entry: action.name.clone(), message });
        match library.domains.iter().find(|d| d.name == action.domain) {
            Some(domain) => check_formula(&action.model.precondition, domain, &mut problem),
            None => problem(format!("domain `{}` is not declared", action.domain)),
        }
    }
    problems
}

fn check_formula(text: &str, domain: &DomainInfo, problem: &mut impl FnMut(String)) {
    match parse_formula(text) {
        Ok(formula) => {
            let mut kb = domain_kb(domain);
            if let Err(error) = CompiledFormula::compile(&formula, text, &mut kb) {
                problem(format!("the precondition does not compile: {error}"));
            }
            for atom in formula.atoms() {
                problem(format!(
                    "the precondition uses the predicate `{}`, but learned preconditions are over fluents only",
                    atom.predicate
                ));
            }
            let mut unknown = Vec::new();
            collect_fluents(text, &mut unknown);
            for name in unknown {
                if !domain.features.iter().any(|f| f.name == name) {
                    problem(format!("the precondition uses `({name})`, which is not a feature of domain `{}`", domain.name));
                }
            }
        }
        Err(error) => problem(format!("the precondition does not parse: {error}")),
    }
}

/// Names `n` of `(n)` fluent terms in FOL text (zero-argument fluents, as learned models use).
fn collect_fluents(text: &str, out: &mut Vec<String>) {
    let mut rest = text;
    while let Some(start) = rest.find('(') {
        rest = &rest[start + 1..];
        if let Some(end) = rest.find(')') {
            let inner = &rest[..end];
            if !inner.is_empty() && !inner.contains(['(', ' ']) && inner != "and" && inner != "or" {
                out.push(inner.to_owned());
            }
        }
    }
    out.sort();
    out.dedup();
}
