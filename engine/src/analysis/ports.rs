//! A node's ports against the `<TreeNodesModel>` declaration of its type: the check behind
//! [`Code::DeclaredPorts`](super::Code::DeclaredPorts). A BT.CPP file declares the ports of
//! the node types its runtime registers (Nav2's `ComputePathToPose goal="{goal}"`, …), so
//! Umbra can check a node of such a type without executing it: a port the type does not
//! declare (BT.CPP refuses the tree when it loads it), a required input that is not set, an
//! output that names no blackboard entry.

use crate::blackboard::entry_reference;
use crate::tree::{LeafCall, NodeModelDeclaration};

/// What is wrong with `call`'s ports, as its type's declaration says; warnings, in port order.
pub(crate) fn declared_port_problems(call: &LeafCall, declaration: &NodeModelDeclaration) -> Vec<String> {
    let declared: Vec<&str> = declaration.ports.iter().filter_map(|port| port.attributes.get("name").map(String::as_str)).collect();
    let mut problems = Vec::new();
    for (port, value) in &call.ports {
        // `_skipIf`, `_autoremap`, …: attributes of every node, not ports.
        if port.starts_with('_') {
            continue;
        }
        if !declared.contains(&port.as_str()) {
            let known = if declared.is_empty() { "it declares none".to_owned() } else { format!("its ports: {}", declared.join(", ")) };
            problems.push(format!("`{}` declares no port `{port}` ({known}); BehaviorTree.CPP refuses the tree", call.name));
            continue;
        }
        let Some(declaration) = declaration.ports.iter().find(|declared| declared.attributes.get("name") == Some(port)) else { continue };
        if declaration.direction != "input_port" && entry_reference(value).is_none() {
            problems.push(format!(
                "`{port}` is an {} of `{}`: it must name the blackboard entry to write (`{{{port}}}`), not {value:?}",
                direction_noun(&declaration.direction),
                call.name
            ));
        }
    }
    for port in &declaration.ports {
        let Some(name) = port.attributes.get("name") else { continue };
        if port.direction == "input_port" && !port.attributes.contains_key("default") && !call.ports.contains_key(name) {
            problems.push(format!("the input port `{name}` of `{}` is not set and has no default", call.name));
        }
    }
    problems
}

/// `output port` or `input/output port`.
fn direction_noun(direction: &str) -> &'static str {
    if direction == "output_port" { "output port" } else { "input/output port" }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::tree::{NodeCategory, PortDeclaration};

    fn port(direction: &str, attributes: &[(&str, &str)]) -> PortDeclaration {
        PortDeclaration {
            direction: direction.to_owned(),
            attributes: attributes.iter().map(|(key, value)| ((*key).to_owned(), (*value).to_owned())).collect(),
            description: String::new(),
        }
    }

    #[test]
    fn ports_are_checked_against_the_declaration() {
        let declaration = NodeModelDeclaration {
            category: NodeCategory::Action,
            attributes: BTreeMap::new(),
            ports: vec![
                port("input_port", &[("name", "goal")]),
                port("input_port", &[("name", "planner_id"), ("default", "GridBased")]),
                port("output_port", &[("name", "path")]),
            ],
        };
        let call =
            LeafCall::new("ComputePathToPose", &[]).with_port("goal", "{goal}").with_port("path", "{path}").with_port("_skipIf", "x");
        assert!(declared_port_problems(&call, &declaration).is_empty());
        let call = LeafCall::new("ComputePathToPose", &[]).with_port("goall", "{goal}").with_port("path", "out");
        assert_eq!(
            declared_port_problems(&call, &declaration),
            [
                "`ComputePathToPose` declares no port `goall` (its ports: goal, planner_id, path); BehaviorTree.CPP refuses the tree",
                "`path` is an output port of `ComputePathToPose`: it must name the blackboard entry to write (`{path}`), not \"out\"",
                "the input port `goal` of `ComputePathToPose` is not set and has no default",
            ]
        );
    }
}
