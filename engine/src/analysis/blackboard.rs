//! What the analysis learns from BehaviorTree.CPP scripts without following the blackboard
//! through the tree: conditions whose answer is fixed (they read no entry), and entries a
//! script reads that nothing in the document writes (a typo, or an entry only the application
//! sets). The scripts themselves are parsed by [`crate::exec::check_scripts`], the executor's
//! own compiler.

use std::collections::BTreeSet;

use super::report::{Code, Severity};
use crate::blackboard::port_entry;
use crate::exec::{ConstantCondition, ScriptCheck, check_scripts};
use crate::tree::{NodeKind, TreeDocument};

/// Every entry something in `documents` may write: what scripts assign, what `SetBlackboard`
/// sets, every `{key}` port (an output port of any node, or a SubTree's remapping), and the
/// ports of SubTree nodes (the entries they set or remap inside the subtree). Keys are given
/// without a leading `@`.
pub(super) fn written_entries<'d>(documents: impl IntoIterator<Item = &'d TreeDocument>) -> BTreeSet<String> {
    let mut written = BTreeSet::new();
    let root_key = |key: &str| key.strip_prefix('@').unwrap_or(key).to_owned();
    for document in documents {
        for (_, node) in document.trees.values().flat_map(crate::tree::Tree::iter) {
            written.extend(check_scripts(node).writes.iter().map(|key| root_key(key)));
            let ports = match &node.kind {
                NodeKind::SubTree { ports, .. } => {
                    written.extend(ports.keys().filter(|port| !port.starts_with('_')).cloned());
                    ports
                }
                kind => match kind.call() {
                    Some(call) => &call.ports,
                    None => continue,
                },
            };
            written.extend(ports.iter().filter_map(|(port, value)| port_entry(port, value)).map(root_key));
        }
    }
    written
}

/// The diagnostics of one node's scripts beyond their syntax: fixed conditions, and reads of
/// entries outside `written`.
pub(super) fn script_findings(check: &ScriptCheck, written: &BTreeSet<String>) -> Vec<(Severity, Code, String)> {
    let mut findings: Vec<(Severity, Code, String)> = check.constant_conditions.iter().filter_map(constant_condition).collect();
    let unwritten: Vec<String> =
        check.reads.iter().filter(|key| !written.contains(key.strip_prefix('@').unwrap_or(key))).map(|key| format!("`{key}`")).collect();
    if !unwritten.is_empty() {
        let message = format!(
            "its scripts read {}, which no script or port of the document writes: BehaviorTree.CPP fails the script unless the application sets the entry first (or registered an enum of that name)",
            unwritten.join(", ")
        );
        findings.push((Severity::Warning, Code::UnwrittenEntry, message));
    }
    findings
}

/// A condition script with a fixed answer, where that answer decides something.
fn constant_condition(condition: &ConstantCondition) -> Option<(Severity, Code, String)> {
    let ConstantCondition { script, holds } = *condition;
    let (code, consequence) = match (script, holds) {
        ("code", true) => (Code::TautologicalGuard, "the condition always succeeds"),
        ("code", false) => (Code::UnsatisfiableGuard, "the condition always fails"),
        ("_skipIf", true) | ("_while", false) => (Code::DeadBranch, "the node is always skipped and never ticked"),
        ("_failureIf", true) => (Code::DeadBranch, "the node always fails without being ticked"),
        ("_successIf", true) => (Code::DeadBranch, "the node always succeeds without being ticked"),
        ("if", false) => (Code::DeadBranch, "its child is never ticked: the node always returns its `else` status"),
        _ => return None,
    };
    let answer = if holds { "always holds" } else { "never holds" };
    Some((Severity::Warning, code, format!("`{script}` reads no blackboard entry and {answer}: {consequence}")))
}
