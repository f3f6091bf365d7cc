//! BehaviorTree.CPP 4's nodes about blackboard entries, with BT.CPP 4.8's semantics (checked
//! against BT.CPP by the differential harness):
//!
//! | Node | Kind | Tick |
//! |---|---|---|
//! | `WasEntryUpdated entry="k"` | condition | SUCCESS iff a value was stored in `k` since this node last looked (or ever, the first time); FAILURE without such an entry |
//! | `SkipUnlessUpdated entry="k"` | decorator | ticks its child iff `k` was written since the node last looked, else SKIPPED; a running child is ticked on without looking |
//! | `WaitValueUpdate entry="k"` | decorator | the same, RUNNING instead of SKIPPED |
//! | `UnsetBlackboard key="k"` | action | removes the entry `k` of its own tree's scope (not one it sees through remapping, not `@k`); SUCCESS |
//! | `LoopInt`, `LoopDouble`, `LoopString`, `LoopBool` `queue="1;2;3" value="{v}" if_empty="SUCCESS"` | decorator | while the child is not running, takes the next element of the queue into `value` and ticks the child: RUNNING until the queue is empty, then `if_empty`; FAILURE when the child fails. A queue in an entry (`queue="{q}"`) is the entry's text, whose first element each step takes out |
//!
//! "Written" counts every value stored, equal or not (BT.CPP's `sequence_id`,
//! [`Blackboard::updates`]). An entry named in a port as `{key}` exists from the start, without
//! a value, as BT.CPP creates the entries of its built-ins' ports when it builds the tree
//! ([`declare_port_entries`]).
//!
//! Two differences, both where BT.CPP's typed blackboard holds what Umbra's cannot: BT.CPP
//! holds a queue in an entry as a C++ queue (it prints nothing for it, and converts the text
//! when a script assigns it); Umbra holds the text of the elements left (`2;3`), which it
//! reads element by element as the loop takes them, so a text that is no queue of the loop's
//! type fails at the step that reads it. And an entry holding just one empty string element
//! is the empty text, which is the empty queue.

use super::builtins::{leading_integer, leading_real, parse_status_name};
use super::plan::{Plan, PlanIndex, PlanNode, PlanOp};
use super::tick::{NodeState, Ticker};
use crate::blackboard::{Blackboard, PortText, ScopeId, Value, entry_reference, parse_flag, port_entry};
use crate::status::Status;
use crate::tree::{LeafCall, NodeKind};

/// The leaves of this module: a condition and an action.
pub(crate) const WAS_ENTRY_UPDATED: &str = "WasEntryUpdated";
pub(crate) const UNSET_BLACKBOARD: &str = "UnsetBlackboard";

/// The decorators of this module.
pub(crate) const DECORATORS: [&str; 6] = ["SkipUnlessUpdated", "WaitValueUpdate", "LoopInt", "LoopDouble", "LoopString", "LoopBool"];

/// Whether `kind` is a node of this module.
pub(crate) fn is_entry_node(kind: &NodeKind) -> bool {
    match kind {
        NodeKind::NamedCondition(call) => call.name == WAS_ENTRY_UPDATED,
        NodeKind::Action(call) => call.name == UNSET_BLACKBOARD,
        NodeKind::CustomDecorator(call) => DECORATORS.contains(&call.name.as_str()),
        _ => false,
    }
}

/// The operation of a node of this module, its ports read into `plan`.
pub(crate) fn entry_op(kind: &NodeKind, plan: &mut Plan) -> Result<PlanOp, String> {
    let index = |length: usize| (length - 1) as u32;
    match kind {
        NodeKind::NamedCondition(call) => {
            plan.entry_keys.push(watched_entry(call)?);
            Ok(PlanOp::WasEntryUpdated(index(plan.entry_keys.len())))
        }
        NodeKind::Action(call) => {
            plan.unset_keys.push(unset_key(call)?);
            Ok(PlanOp::UnsetBlackboard(index(plan.unset_keys.len())))
        }
        NodeKind::CustomDecorator(call) if call.name == "SkipUnlessUpdated" || call.name == "WaitValueUpdate" => {
            plan.entry_keys.push(watched_entry(call)?);
            let otherwise = if call.name == "SkipUnlessUpdated" { Status::Skipped } else { Status::Running };
            Ok(PlanOp::EntryUpdated(index(plan.entry_keys.len()), otherwise))
        }
        NodeKind::CustomDecorator(call) => {
            plan.loops.push(loop_spec(call)?);
            Ok(PlanOp::Loop(index(plan.loops.len())))
        }
        _ => Err("not a BehaviorTree.CPP entry node".to_owned()),
    }
}

/// The type of a loop's elements, from the node's name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Element {
    Int,
    Double,
    Text,
    Bool,
}

impl Element {
    fn of(name: &str) -> Option<Self> {
        Some(match name {
            "LoopInt" => Self::Int,
            "LoopDouble" => Self::Double,
            "LoopString" => Self::Text,
            "LoopBool" => Self::Bool,
            _ => return None,
        })
    }

    /// One element as BT.CPP's `convertFromString` reads it: an integer from the start of the
    /// text (`1.5` is 1), a real from the start after spaces, the text, or a boolean flag.
    fn read(self, text: &str) -> Option<Value> {
        match self {
            Self::Int => leading_integer(text).map(Value::Int),
            Self::Double => leading_real(text).map(Value::Real),
            Self::Text => Some(Value::Str(text.to_owned())),
            Self::Bool => parse_flag(text).map(|flag| Value::Int(i64::from(flag))),
        }
    }

    fn noun(self) -> &'static str {
        match self {
            Self::Int => "an integer",
            Self::Double => "a real",
            Self::Text => "a text",
            Self::Bool => "true or false",
        }
    }
}

/// BT.CPP's `splitString(text, ';')`: no element in the empty text, an empty element between
/// two `;`, none after a last `;`.
fn split_queue(text: &str) -> Vec<&str> {
    if text.is_empty() {
        return Vec::new();
    }
    let mut parts: Vec<&str> = text.split(';').collect();
    if text.ends_with(';') {
        parts.pop();
    }
    parts
}

/// Where a loop takes its elements from.
#[derive(Clone, Debug)]
enum Queue {
    /// Written in the port, read when the tree was compiled.
    Fixed(Vec<Value>),
    /// The text in this entry.
    Entry(String),
}

/// A `LoopInt` … `LoopBool` from its ports.
#[derive(Clone, Debug)]
pub(crate) struct LoopSpec {
    element: Element,
    queue: Queue,
    if_empty: Status,
    /// The entry `value` writes (`None`: the port is missing or names no entry).
    value: Option<String>,
}

/// A loop decorator's spec from its call; a fixed queue is read here, so an element of the
/// wrong type is a compile problem.
fn loop_spec(call: &LeafCall) -> Result<LoopSpec, String> {
    let element = Element::of(&call.name).ok_or_else(|| format!("`{}` is not a loop", call.name))?;
    let text = call.ports.get("queue").ok_or_else(|| format!("`{}` needs its elements in a `queue` port", call.name))?;
    let queue = match entry_reference(text) {
        Some(key) => Queue::Entry(key.to_owned()),
        None => Queue::Fixed(
            split_queue(text)
                .into_iter()
                .map(|part| element.read(part).ok_or_else(|| format!("`queue` element {part:?} is not {}", element.noun())))
                .collect::<Result<_, _>>()?,
        ),
    };
    let if_empty = match call.ports.get("if_empty") {
        None => Status::Success,
        Some(text) => {
            parse_status_name(text).ok_or_else(|| format!("`if_empty` is {text:?}; expected SUCCESS, FAILURE, RUNNING or SKIPPED"))?
        }
    };
    let value = call.ports.get("value").and_then(|text| port_entry("value", text)).map(str::to_owned);
    Ok(LoopSpec { element, queue, if_empty, value })
}

/// The key an entry-updated node watches: its `entry` port, with or without braces.
fn watched_entry(call: &LeafCall) -> Result<String, String> {
    match call.ports.get("entry").map(String::as_str) {
        None | Some("") => Err(format!("`{}` needs the entry to watch in an `entry` port", call.name)),
        Some(text) => Ok(entry_reference(text).unwrap_or(text).to_owned()),
    }
}

/// `UnsetBlackboard`'s `key` port.
fn unset_key(call: &LeafCall) -> Result<PortText, String> {
    call.ports
        .get("key")
        .map(|text| PortText::of(text))
        .ok_or_else(|| "`UnsetBlackboard` needs the entry to remove in a `key` port".to_owned())
}

/// Creates, without a value, every entry a BT.CPP built-in names in a port as `{key}` (BT.CPP
/// does so when it builds the tree); attributes starting with `_` are scripts, not ports.
pub(crate) fn declare_port_entries(board: &mut Blackboard, scope: ScopeId, call: &LeafCall) {
    for (port, value) in call.ports.iter().filter(|(port, _)| !port.starts_with('_')) {
        if let Some(key) = port_entry(port, value) {
            board.create(scope, key);
        }
    }
}

impl<W> Ticker<'_, W> {
    /// Whether the entry `key` was written since node `index` last looked; remembers the count.
    fn entry_was_updated(&mut self, index: PlanIndex, key: &str) -> bool {
        let scope = self.plan.nodes[index as usize].scope;
        let Some(current) = self.blackboard.updates(scope, key) else { return false };
        let seen = std::mem::replace(&mut self.state[index as usize].updates_seen, current);
        seen != current
    }

    /// `WasEntryUpdated`.
    pub(super) fn was_entry_updated(&mut self, index: PlanIndex, key: u32) -> Status {
        let key = &self.plan.entry_keys[key as usize];
        if self.entry_was_updated(index, key) { Status::Success } else { Status::Failure }
    }

    /// `SkipUnlessUpdated` (`otherwise` SKIPPED) and `WaitValueUpdate` (RUNNING): `counter` is 1
    /// while the child runs.
    pub(super) fn entry_updated(&mut self, index: PlanIndex, node: PlanNode, key: u32, otherwise: Status, previous: NodeState) -> Status {
        if previous.counter == 0 {
            let key = &self.plan.entry_keys[key as usize];
            if !self.entry_was_updated(index, key) {
                return otherwise;
            }
        }
        let status = self.tick_only_child(node);
        self.state[index as usize].counter = u32::from(status.is_active());
        status
    }

    /// `UnsetBlackboard`: FAILURE only when `key="{k}"` names an entry without a value.
    pub(super) fn unset_blackboard(&mut self, index: PlanIndex, key: u32) -> Status {
        let scope = self.plan.nodes[index as usize].scope;
        let Some(key) = self.plan.unset_keys[key as usize].read(self.blackboard, scope) else {
            self.keep_error(index, "key", "the entry naming the key to remove has no value".to_owned());
            return Status::Failure;
        };
        self.blackboard.unset(scope, &key);
        Status::Success
    }

    /// A loop decorator: `child_index` is the next element of a fixed queue, `counter` is 1 while
    /// the child runs. A loop that is not running starts its queue again.
    pub(super) fn loop_node(&mut self, index: PlanIndex, node: PlanNode, spec: u32, previous: NodeState) -> Status {
        if !previous.is_active() {
            self.state[index as usize].child_index = 0;
            self.state[index as usize].counter = 0;
        }
        let child_running = self.state[index as usize].counter == 1;
        if !child_running {
            match self.next_element(index, spec) {
                Ok(Some(value)) => {
                    if let Err(message) = self.write_loop_value(index, spec, value) {
                        self.keep_error(index, "value", message);
                        return Status::Failure;
                    }
                }
                Ok(None) => return self.plan.loops[spec as usize].if_empty,
                Err(message) => {
                    self.keep_error(index, "queue", message);
                    return Status::Failure;
                }
            }
        }
        let status = self.tick_only_child(node);
        self.state[index as usize].counter = u32::from(status.is_active());
        if status == Status::Failure { Status::Failure } else { Status::Running }
    }

    /// Takes the loop's next element: from its fixed queue, or out of its entry's text.
    fn next_element(&mut self, index: PlanIndex, spec: u32) -> Result<Option<Value>, String> {
        let spec = &self.plan.loops[spec as usize];
        let key = match &spec.queue {
            Queue::Fixed(elements) => {
                let state = &mut self.state[index as usize];
                let element = elements.get(state.child_index as usize).cloned();
                state.child_index += u32::from(element.is_some());
                return Ok(element);
            }
            Queue::Entry(key) => key,
        };
        let scope = self.plan.nodes[index as usize].scope;
        let location = self.blackboard.create(scope, key);
        let text = match self.blackboard.value_at(&location) {
            Some(Value::Str(text)) => text.clone(),
            Some(other) => {
                return Err(format!(
                    "the queue entry `{key}` holds the {} {other}, not a text of elements separated by `;`",
                    other.type_name()
                ));
            }
            None => return Err(format!("the queue entry `{key}` has no value")),
        };
        let mut parts = split_queue(&text);
        if parts.is_empty() {
            return Ok(None);
        }
        let first = parts.remove(0);
        let element =
            spec.element.read(first).ok_or_else(|| format!("the queue entry `{key}`: {first:?} is not {}", spec.element.noun()))?;
        self.blackboard.rewrite(&location, Value::Str(parts.join(";")));
        Ok(Some(element))
    }

    fn write_loop_value(&mut self, index: PlanIndex, spec: u32, value: Value) -> Result<(), String> {
        let Some(key) = &self.plan.loops[spec as usize].value else { return Ok(()) };
        let scope = self.plan.nodes[index as usize].scope;
        let location = self.blackboard.create(scope, key);
        self.blackboard.store_output(&location, value).map_err(|error| error.message)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn queues_split_as_in_behaviortree_cpp() {
        assert!(split_queue("").is_empty());
        assert_eq!(split_queue("a;b;;c"), ["a", "b", "", "c"]);
        assert_eq!(split_queue(";a"), ["", "a"]);
        assert_eq!(split_queue("7;"), ["7"]);
    }

    #[test]
    fn elements_are_read_as_behaviortree_cpp_converts_them() {
        assert_eq!(Element::Int.read("1.5"), Some(Value::Int(1)));
        assert_eq!(Element::Int.read("0x10"), Some(Value::Int(0)));
        assert_eq!(Element::Int.read(" 2"), None);
        assert_eq!(Element::Int.read("+4"), None);
        assert_eq!(Element::Int.read("2147483648"), None);
        assert_eq!(Element::Double.read(" 2.5"), Some(Value::Real(2.5)));
        assert_eq!(Element::Double.read("1,5"), Some(Value::Real(1.0)));
        assert_eq!(Element::Double.read("inf"), Some(Value::Real(f64::INFINITY)));
        assert_eq!(Element::Double.read("abc"), None);
        assert_eq!(Element::Bool.read("True"), Some(Value::Int(1)));
        assert_eq!(Element::Bool.read("2"), None);
    }

    #[test]
    fn a_loop_refuses_a_fixed_queue_of_the_wrong_type_and_an_unknown_empty_status() {
        let call = LeafCall::new("LoopInt", &[]).with_port("queue", "1;x");
        assert_eq!(loop_spec(&call).unwrap_err(), "`queue` element \"x\" is not an integer");
        let call = LeafCall::new("LoopBool", &[]).with_port("queue", "true").with_port("if_empty", "IDLE");
        assert!(loop_spec(&call).unwrap_err().contains("`if_empty` is \"IDLE\""));
    }
}
