//! BehaviorTree.CPP's scripting nodes and attributes, run against the executor's
//! [`Blackboard`] with BT.CPP 4.8's semantics (checked by the differential harness).
//!
//! | Node or attribute | What it does |
//! |---|---|
//! | `Script code="…"` | runs the script; SUCCESS |
//! | `ScriptCondition code="…"` | SUCCESS iff the script's value is true |
//! | `SetBlackboard value="…" output_key="k"` | sets `k` to the text (a string), or to a copy of entry `e` for `value="{e}"`; FAILURE if `e` has no value |
//! | `Precondition if="…" else="FAILURE"` | until the child finished: ticks it iff `if` held when it started, else returns `else` (SUCCESS, FAILURE, RUNNING or SKIPPED) |
//! | `_failureIf`, `_successIf`, `_skipIf`, `_while` | checked in that order when the node is not running: if one of the first three holds, or `_while` does not, the node returns FAILURE, SUCCESS or SKIPPED without being ticked; while it runs, a `_while` that no longer holds halts it, and it is SKIPPED |
//! | `_onSuccess`, `_onFailure`, `_post` | run after the node finished with SUCCESS, with FAILURE, and either |
//! | `_onHalted` | runs when the running node is halted |
//!
//! A SubTree node has its own blackboard scope ([`Blackboard::add_scope`]): its `port="{key}"`
//! attributes remap, `port="{=}"` remaps to the same name, other values are set as strings, and
//! `_autoremap="true"` lets it see every non-private key outside.
//!
//! Where BT.CPP throws out of the tick (a script's run-time error), Umbra's node fails and the
//! executor keeps the error ([`super::Executor::take_script_errors`]). Where a pre-condition
//! script fails, the node fails without being ticked.

use super::plan::{PlanIndex, PlanNode};
use super::tick::{NodeState, Ticker};
use crate::blackboard::{Blackboard, PortText, Program, ScopeId, Value, parse_flag, port_entry};
use crate::status::Status;
use crate::tree::{LeafCall, Node, NodeKind};

/// The scripting leaves Umbra executes itself (a registered behaviour of the name is not used).
pub(crate) const SCRIPT_ACTIONS: [&str; 2] = ["Script", "SetBlackboard"];
/// The scripting condition Umbra executes itself.
pub(crate) const SCRIPT_CONDITION: &str = "ScriptCondition";
/// The scripting decorator Umbra executes itself.
pub(crate) const PRECONDITION: &str = "Precondition";

/// The pre- and post-condition attributes, with the metadata key the importer keeps each under
/// on modelled nodes.
const FAILURE_IF: (&str, &str) = ("_failureIf", "btcpp:_failureIf");
const SUCCESS_IF: (&str, &str) = ("_successIf", "btcpp:_successIf");
const ON_SUCCESS: (&str, &str) = ("_onSuccess", "btcpp:_onSuccess");
const ON_FAILURE: (&str, &str) = ("_onFailure", "btcpp:_onFailure");
const POST: (&str, &str) = ("_post", "btcpp:_post");
const ON_HALTED: (&str, &str) = ("_onHalted", "btcpp:_onHalted");
const SKIP_IF: (&str, &str) = ("_skipIf", "btcpp:_skipIf");
const WHILE: (&str, &str) = ("_while", "btcpp:_while");

/// A node's pre- and post-condition scripts (indices into the plan's programs).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct NodeScripts {
    pub failure_if: Option<u32>,
    pub success_if: Option<u32>,
    pub skip_if: Option<u32>,
    pub while_true: Option<u32>,
    pub on_success: Option<u32>,
    pub on_failure: Option<u32>,
    pub post: Option<u32>,
    pub on_halted: Option<u32>,
}

/// What a `SetBlackboard` writes: its text, or (`value="{key}"`) a copy of that entry.
#[derive(Clone, Debug)]
pub(crate) struct SetBlackboard {
    pub output_key: String,
    pub value: PortText,
}

/// A run-time error of a script: where BT.CPP throws, the node failed.
#[derive(Clone, Debug, PartialEq)]
pub struct ScriptFailure {
    /// The tick it happened in.
    pub tick: u64,
    /// The node instance whose script failed.
    pub instance: PlanIndex,
    /// Which script: `code`, `if`, `_onSuccess`, …
    pub script: &'static str,
    /// What went wrong (with the column).
    pub message: String,
}

/// A BT.CPP attribute's text on `node`: a modelled node keeps it in its metadata, a call in its
/// ports.
fn attribute<'a>(node: &'a Node, (attribute, key): (&str, &str)) -> Option<&'a str> {
    if let Some(text) = node.metadata.get(key) {
        return Some(text);
    }
    let ports = match &node.kind {
        NodeKind::SubTree { ports, .. } => Some(ports),
        kind => kind.call().map(|call| &call.ports),
    };
    ports.and_then(|ports| ports.get(attribute)).map(String::as_str)
}

/// Whether `kind` is one of the scripting nodes this module executes.
pub(crate) fn is_scripting_node(kind: &NodeKind) -> bool {
    match kind {
        NodeKind::Action(call) => SCRIPT_ACTIONS.contains(&call.name.as_str()),
        NodeKind::NamedCondition(call) => call.name == SCRIPT_CONDITION,
        NodeKind::CustomDecorator(call) => call.name == PRECONDITION,
        _ => false,
    }
}

/// What the static analysis learns from a node's scripts ([`check_scripts`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ScriptCheck {
    /// Why the node's scripts cannot run (a syntax error with its column, a missing port, an
    /// attribute whose value is not one BT.CPP accepts).
    pub problems: Vec<String>,
    /// The blackboard keys its scripts assign, in order.
    pub writes: Vec<String>,
    /// The keys its scripts read.
    pub reads: Vec<String>,
    /// Its condition scripts that read and write no entry, so always give the same answer.
    pub constant_conditions: Vec<ConstantCondition>,
}

/// A condition script whose answer does not depend on the blackboard ([`ScriptCheck`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConstantCondition {
    /// Which script: `_skipIf`, `_failureIf`, `_successIf`, `_while`, `if` (a `Precondition`'s)
    /// or `code` (a `ScriptCondition`'s).
    pub script: &'static str,
    /// Whether it always holds (else it never does).
    pub holds: bool,
}

/// Checks a node's BehaviorTree.CPP scripts (the scripting node's own and its pre- and
/// post-condition attributes) exactly as the executor compiles them: the one place where the
/// studio, the CLI and a run learn that a script does not parse.
pub fn check_scripts(node: &Node) -> ScriptCheck {
    let mut programs = Vec::new();
    let mut compiler = ScriptCompiler { programs: &mut programs };
    let mut check = ScriptCheck::default();
    // The condition scripts, by name, as indices into `programs`.
    let mut conditions: Vec<(&'static str, u32)> = Vec::new();
    match compiler.node_scripts(node) {
        Ok(Some(scripts)) => {
            let named = [
                ("_failureIf", scripts.failure_if),
                ("_successIf", scripts.success_if),
                ("_skipIf", scripts.skip_if),
                ("_while", scripts.while_true),
            ];
            conditions.extend(named.into_iter().filter_map(|(name, program)| program.map(|program| (name, program))));
        }
        Ok(None) => {}
        Err(problems) => check.problems.extend(problems),
    }
    let own = match &node.kind {
        NodeKind::Action(call) if call.name == "SetBlackboard" => set_blackboard(call).map(|spec| {
            check.writes.push(spec.output_key.clone());
            if let PortText::Entry(key) = spec.value {
                check.reads.push(key);
            }
        }),
        NodeKind::NamedCondition(call) if is_scripting_node(&node.kind) => {
            compiler.code(call).map(|program| conditions.push(("code", program)))
        }
        NodeKind::Action(call) if is_scripting_node(&node.kind) => compiler.code(call).map(|_| ()),
        NodeKind::CustomDecorator(call) if is_scripting_node(&node.kind) => {
            compiler.precondition(call).map(|(program, _)| conditions.push(("if", program)))
        }
        _ => Ok(()),
    };
    if let Err(problem) = own {
        check.problems.push(problem);
    }
    for (script, program) in conditions {
        let program = &programs[program as usize];
        if program.read_keys().is_empty() && program.assigned_keys().is_empty() {
            // Nothing to read: the answer on an empty blackboard is the answer everywhere.
            match program.holds(&mut Blackboard::new(), Blackboard::ROOT) {
                Ok(holds) => check.constant_conditions.push(ConstantCondition { script, holds }),
                Err(error) => check.problems.push(format!("`{script}` always fails when it runs: {error}")),
            }
        }
    }
    for program in &programs {
        for key in program.assigned_keys() {
            if !check.writes.iter().any(|known| known == key) {
                check.writes.push(key.to_owned());
            }
        }
        for key in program.read_keys() {
            if !check.reads.iter().any(|known| known == key) {
                check.reads.push(key.to_owned());
            }
        }
    }
    check
}

/// Compiles scripts into the plan's program table; problems are reported as messages.
pub(crate) struct ScriptCompiler<'a> {
    pub programs: &'a mut Vec<Program>,
}

impl ScriptCompiler<'_> {
    /// Parses `text` (the script of `what`) into the table.
    pub fn program(&mut self, what: &str, text: &str) -> Result<u32, String> {
        let program = Program::parse(text).map_err(|error| format!("{what} {text:?}: {error}"))?;
        self.programs.push(program);
        Ok((self.programs.len() - 1) as u32)
    }

    /// The node's pre- and post-condition scripts; `Ok(None)` if it has none.
    pub fn node_scripts(&mut self, node: &Node) -> Result<Option<NodeScripts>, Vec<String>> {
        let mut problems = Vec::new();
        let mut scripts = NodeScripts::default();
        let mut any = false;
        for (slot, which) in [
            (&mut scripts.failure_if, FAILURE_IF),
            (&mut scripts.success_if, SUCCESS_IF),
            (&mut scripts.skip_if, SKIP_IF),
            (&mut scripts.while_true, WHILE),
            (&mut scripts.on_success, ON_SUCCESS),
            (&mut scripts.on_failure, ON_FAILURE),
            (&mut scripts.post, POST),
            (&mut scripts.on_halted, ON_HALTED),
        ] {
            if let Some(text) = attribute(node, which) {
                any = true;
                match self.program(&format!("`{}`", which.0), text) {
                    Ok(program) => *slot = Some(program),
                    Err(problem) => problems.push(problem),
                }
            }
        }
        if !problems.is_empty() {
            return Err(problems);
        }
        Ok(any.then_some(scripts))
    }

    /// A `Script` or `ScriptCondition`: its `code`.
    pub fn code(&mut self, call: &LeafCall) -> Result<u32, String> {
        let code = call.ports.get("code").ok_or_else(|| format!("`{}` needs its script in a `code` port", call.name))?;
        self.program("`code`", code)
    }

    /// A `Precondition`: its `if` script and the status `else` returns (default FAILURE).
    pub fn precondition(&mut self, call: &LeafCall) -> Result<(u32, Status), String> {
        let condition = call.ports.get("if").ok_or_else(|| "`Precondition` needs its condition in an `if` port".to_owned())?;
        let otherwise = match call.ports.get("else") {
            None => Status::Failure,
            Some(text) => super::builtins::parse_status_name(text)
                .ok_or_else(|| format!("`else` is {text:?}; expected SUCCESS, FAILURE, RUNNING or SKIPPED"))?,
        };
        Ok((self.program("`if`", condition)?, otherwise))
    }
}

/// A `SetBlackboard` from its ports.
pub(crate) fn set_blackboard(call: &LeafCall) -> Result<SetBlackboard, String> {
    let output_key = call.ports.get("output_key").ok_or_else(|| "`SetBlackboard` needs an `output_key` port".to_owned())?;
    if output_key.starts_with('{') {
        return Err(format!("`output_key` names the entry to write: `{}`, without braces", output_key.trim_matches(['{', '}'])));
    }
    let text = call.ports.get("value").ok_or_else(|| "`SetBlackboard` needs a `value` port".to_owned())?;
    Ok(SetBlackboard { output_key: output_key.clone(), value: PortText::of(text) })
}

/// The scope of a SubTree instance: its remapped ports and `_autoremap`, and literal ports set
/// as strings. Attributes starting with `_` (scripts, `_autoremap`) are not ports.
pub(crate) fn subtree_scope(board: &mut Blackboard, parent: ScopeId, node: &Node) -> Result<ScopeId, String> {
    let NodeKind::SubTree { ports, .. } = &node.kind else { return Ok(parent) };
    let autoremap = match ports.get("_autoremap") {
        None => false,
        Some(text) => parse_flag(text).ok_or_else(|| format!("`_autoremap` is {text:?}; expected true or false"))?,
    };
    let scope = board.add_scope(parent, autoremap);
    for (port, value) in ports.iter().filter(|(port, _)| !port.starts_with('_')) {
        match port_entry(port, value) {
            Some(key) => board.remap(scope, port, key),
            None => board.set(scope, port, Value::Str(value.clone())),
        }
    }
    Ok(scope)
}

impl<W> Ticker<'_, W> {
    /// Keeps the run-time error of node `index` in its script or port `script` (where BT.CPP
    /// throws from the tick, the node fails and the executor keeps the error).
    pub(super) fn keep_error(&mut self, index: PlanIndex, script: &'static str, message: String) {
        self.script_errors.push(ScriptFailure { tick: self.tick, instance: index, script, message });
    }

    /// Runs program `program` of the plan for node `index`; an error is kept and gives `None`.
    fn run_program(&mut self, index: PlanIndex, program: u32, script: &'static str, condition: bool) -> Option<Value> {
        let scope = self.plan.nodes[index as usize].scope;
        let program = &self.plan.programs[program as usize];
        let result = if condition {
            program.holds(self.blackboard, scope).map(|holds| Value::Int(i64::from(holds)))
        } else {
            program.run(self.blackboard, scope).map(|value| value.unwrap_or(Value::Int(1)))
        };
        match result {
            Ok(value) => Some(value),
            Err(error) => {
                self.keep_error(index, script, error.to_string());
                None
            }
        }
    }

    fn condition_holds(&mut self, index: PlanIndex, program: u32, script: &'static str) -> Option<bool> {
        self.run_program(index, program, script, true).map(|value| value == Value::Int(1))
    }

    /// `Script`: SUCCESS, or FAILURE when the script fails.
    pub(super) fn script(&mut self, index: PlanIndex, program: u32) -> Status {
        if self.run_program(index, program, "code", false).is_some() { Status::Success } else { Status::Failure }
    }

    /// `ScriptCondition`.
    pub(super) fn script_condition(&mut self, index: PlanIndex, program: u32) -> Status {
        if self.condition_holds(index, program, "code") == Some(true) { Status::Success } else { Status::Failure }
    }

    /// `SetBlackboard`: a copy of an entry without a value fails (creating both entries empty,
    /// as BT.CPP does).
    pub(super) fn set_blackboard(&mut self, index: PlanIndex, spec: u32) -> Status {
        let scope = self.plan.nodes[index as usize].scope;
        let spec = &self.plan.set_blackboards[spec as usize];
        let value = match &spec.value {
            PortText::Text(text) => Value::Str(text.clone()),
            PortText::Entry(key) => {
                let source = self.blackboard.create(scope, key);
                let copied = self.blackboard.value_at(&source).cloned();
                let target = self.blackboard.create(scope, &spec.output_key);
                let Some(value) = copied else { return Status::Failure };
                self.blackboard.store(&target, value);
                return Status::Success;
            }
        };
        let target = self.blackboard.create(scope, &spec.output_key);
        // A number entry takes the text as a real (the script language's conversion).
        let stored = match (self.blackboard.value_at(&target), &value) {
            (Some(current), Value::Str(_)) if current.is_number() => match value.to_real() {
                Ok(real) => Value::Real(real),
                Err(error) => {
                    let message = format!("`{}` holds a number: {}", spec.output_key, error.message);
                    self.keep_error(index, "value", message);
                    return Status::Failure;
                }
            },
            _ => value,
        };
        self.blackboard.store(&target, stored);
        Status::Success
    }

    /// `Precondition`: `if` is asked only when the child is not under way (`counter` = 1 from the
    /// tick `if` held until the child finishes or the node is halted, as BT.CPP's
    /// `_children_running`; a skipped child stays under way).
    pub(super) fn precondition(
        &mut self,
        index: PlanIndex,
        node: PlanNode,
        program: u32,
        otherwise: Status,
        previous: NodeState,
    ) -> Status {
        if previous.counter == 0 {
            match self.condition_holds(index, program, "if") {
                Some(true) => {}
                Some(false) => return otherwise,
                None => return Status::Failure,
            }
        }
        let status = self.tick_only_child(node);
        self.state[index as usize].counter = u32::from(!status.is_finished());
        status
    }

    /// BT.CPP's pre-conditions: when the node is not running, `_failureIf`, `_successIf` and
    /// `_skipIf` (the first that holds gives FAILURE, SUCCESS or SKIPPED) and `_while` (SKIPPED
    /// if it does not hold); while it runs, only `_while`, which halts it when it no longer
    /// holds. `None`: tick the node.
    pub(super) fn pre_conditions(&mut self, index: PlanIndex, scripts: NodeScripts, previous: NodeState) -> Option<Status> {
        if previous.is_active() {
            let program = scripts.while_true?;
            return match self.condition_holds(index, program, "_while") {
                Some(true) => None,
                Some(false) => {
                    self.halt(index);
                    Some(Status::Skipped)
                }
                None => Some(Status::Failure),
            };
        }
        let checks = [
            (scripts.failure_if, true, Status::Failure, "_failureIf"),
            (scripts.success_if, true, Status::Success, "_successIf"),
            (scripts.skip_if, true, Status::Skipped, "_skipIf"),
            (scripts.while_true, false, Status::Skipped, "_while"),
        ];
        for (program, when, status, name) in checks {
            let Some(program) = program else { continue };
            match self.condition_holds(index, program, name) {
                Some(holds) if holds == when => return Some(status),
                Some(_) => {}
                None => return Some(Status::Failure),
            }
        }
        None
    }

    /// `_onSuccess` or `_onFailure`, then `_post`, after the node finished.
    pub(super) fn post_conditions(&mut self, index: PlanIndex, scripts: NodeScripts, status: Status) {
        let specific = match status {
            Status::Success => scripts.on_success.map(|program| (program, "_onSuccess")),
            Status::Failure => scripts.on_failure.map(|program| (program, "_onFailure")),
            Status::Running | Status::Paused | Status::Skipped => return,
        };
        for (program, name) in specific.into_iter().chain(scripts.post.map(|program| (program, "_post"))) {
            self.run_program(index, program, name, false);
        }
    }

    /// `_onHalted`, after the running node was halted.
    pub(super) fn on_halted(&mut self, index: PlanIndex, scripts: NodeScripts) {
        if let Some(program) = scripts.on_halted {
            self.run_program(index, program, "_onHalted", false);
        }
    }
}
