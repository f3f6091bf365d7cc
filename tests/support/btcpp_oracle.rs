//! The differential harness against BehaviorTree.CPP: random trees over the built-in nodes both
//! runtimes have, ticked with the same scripted leaves in Umbra's executor and in BT.CPP itself
//! (`scripts/btcpp_oracle.py`, all cases of a batch in one Python process), compared per tick:
//! the root status, every leaf return and halt, in order, and the root blackboard's entries.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::io::Write as _;
use std::process::{Command, Stdio};
use std::rc::Rc;

use rand::{RngExt as _, SeedableRng as _};
use rand_chacha::ChaCha8Rng;
use serde_json::json;
use umbra_engine::blackboard::Blackboard;
use umbra_engine::exec::{ActionBehavior, BehaviorRegistry, Executor, LeafContext};
use umbra_engine::format::{TreeFormat, write_document};
use umbra_engine::tree::{FallbackMode, LeafCall, Position, SequenceMode};
use umbra_engine::{KnowledgeBase, Limits, Node, NodeKind, Status, Tree, TreeDocument};

/// The node kinds a generated tree may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// Sequences (all three), fallbacks (both), Inverter, ForceSuccess, ForceFailure, Repeat,
    /// RetryUntilSuccessful.
    ControlsAndDecorators,
    /// The above and Parallel.
    WithParallel,
    /// The first family and BT.CPP's IfThenElse, WhileDoElse and KeepRunningUntilFailure.
    Builtins,
    /// The first family with BT.CPP's scripting: Script, ScriptCondition, SetBlackboard and
    /// Precondition, Switch2, Switch3 and RunOnce nodes, and `_failureIf`, `_successIf`, `_skipIf`, `_while`, `_onSuccess`,
    /// `_onFailure`, `_post` and `_onHalted` on any node (so the SKIPPED status), over an integer `n`, a real `r` and a string `s` that the
    /// root's first child sets. The scripts are well typed: none fails at run time.
    Scripts,
    /// The Scripts family and BT.CPP's nodes about entries and its other controls:
    /// AsyncSequence, AsyncFallback, ParallelAll, LoopInt, LoopDouble, LoopString, LoopBool
    /// (each writing its own entry), SkipUnlessUpdated and WaitValueUpdate, and the
    /// WasEntryUpdated and UnsetBlackboard leaves.
    Entries,
}

impl Family {
    /// Whether the family's trees start with [`SCRIPT_SETUP`] and use BT.CPP's scripting.
    pub fn scripted(self) -> bool {
        matches!(self, Self::Scripts | Self::Entries)
    }
}

/// What the Scripts family's root runs first.
const SCRIPT_SETUP: &str = "n := 0; r := 0.5; s := 'a'";

/// Assignments that cannot fail on `n` (integer), `r` (real) and `s` (string).
const SCRIPT_ASSIGNMENTS: [&str; 14] = [
    "n += 1",
    "n -= 1",
    "n = n + 2",
    "n := n * -1",
    "n = n & 3",
    "n = n | 4",
    "n = ~n",
    "r = r / 2",
    "r += 0.25; n += 1",
    "r = n * 0.5",
    "s = n > 2 ? 'big' : 'small'",
    "s = s .. n",
    "m := n > 1 && r < 2",
    "t := s == 'small' ? 1 : 2",
];

/// Entries the Entries family's `WasEntryUpdated`, `SkipUnlessUpdated` and `WaitValueUpdate`
/// watch: the setup's, a `SetBlackboard`'s and the loops' (the loops' also through a `{key}` port,
/// an entry BT.CPP creates when it builds the tree — without a type, so BT.CPP's scripts could no
/// longer assign a script's entry watched that way).
const WATCHED_ENTRIES: [&str; 7] = ["n", "s", "r", "text", "{vi}", "vs", "{vb}"];

/// Conditions that cannot fail.
const SCRIPT_CONDITIONS: [&str; 11] = [
    "n > 2",
    "n == 1",
    "n != 0",
    "r < 1",
    "r >= 0.5",
    "s == 'a'",
    "s != 'small'",
    "n > 1 && r < 1",
    "n < 3 || s == 'big'",
    "(n & 1) == 1",
    "n >= 2 ? 1 : 0",
];

/// One generated case: the document, its BT.CPP XML and the leaves' scripts.
pub struct Case {
    /// The seed it was generated from.
    pub seed: u64,
    /// The tree.
    pub document: TreeDocument,
    /// The same tree as BT.CPP XML (Umbra's export).
    pub xml: String,
    /// Each action's patterns, one per activation.
    pub actions: BTreeMap<String, Vec<String>>,
    /// Each condition's pattern, one letter per call.
    pub conditions: BTreeMap<String, String>,
    /// Ticks to run.
    pub ticks: usize,
    /// The tree to run when the document names no main tree (BT.CPP's `createTree(name)`).
    pub main: Option<String>,
}

impl Case {
    /// The case of a hand-written BT.CPP 4 document: its actions play `actions` (one pattern
    /// per activation), for `ticks` ticks.
    pub fn from_xml(xml: &str, actions: &[(&str, &[&str])], ticks: usize) -> Self {
        use umbra_engine::format::btcpp::NoIncludes;
        use umbra_engine::format::read_document;
        let read = read_document(xml, None, TreeFormat::BtCppXml, &mut NoIncludes, &Limits::default()).unwrap();
        let actions = actions
            .iter()
            .map(|(name, patterns)| ((*name).to_owned(), patterns.iter().map(|pattern| (*pattern).to_owned()).collect()))
            .collect();
        Self { seed: 0, document: read.document, xml: xml.to_owned(), actions, conditions: BTreeMap::new(), ticks, main: None }
    }
}

/// Per tick, the events in order (`A1:R`, `A1:halt`, …, then `root:S`).
pub type Trace = Vec<Vec<String>>;

struct Generator {
    rng: ChaCha8Rng,
    family: Family,
    actions: BTreeMap<String, Vec<String>>,
    conditions: BTreeMap<String, String>,
}

impl Generator {
    fn pattern(&mut self, letters: &[char], length: usize) -> String {
        (0..length).map(|_| letters[self.rng.random_range(0..letters.len())]).collect()
    }

    fn pick(&mut self, texts: &[&str]) -> String {
        texts[self.rng.random_range(0..texts.len())].to_owned()
    }

    /// A scripting leaf of the Scripts family (and the entry leaves of the Entries family).
    fn script_leaf(&mut self) -> Node {
        let kinds = if self.family == Family::Entries { 7 } else { 5 };
        let call = match self.rng.random_range(0..kinds) {
            5 => {
                let call = LeafCall::new("WasEntryUpdated", &[]).with_port("entry", self.pick(&WATCHED_ENTRIES));
                return self.with_attributes(Node::new(NodeKind::NamedCondition(call)));
            }
            6 => LeafCall::new("UnsetBlackboard", &[]).with_port("key", self.pick(&["text", "n_copy", "vs", "vi", "nothing"])),
            0 | 1 => LeafCall::new("Script", &[]).with_port("code", self.pick(&SCRIPT_ASSIGNMENTS)),
            2 | 3 => {
                let call = LeafCall::new("ScriptCondition", &[]).with_port("code", self.pick(&SCRIPT_CONDITIONS));
                return self.with_attributes(Node::new(NodeKind::NamedCondition(call)));
            }
            _ if self.rng.random_bool(0.5) => LeafCall::new("SetBlackboard", &[]).with_port("value", "7").with_port("output_key", "text"),
            _ => LeafCall::new("SetBlackboard", &[]).with_port("value", "{n}").with_port("output_key", "n_copy"),
        };
        self.with_attributes(Node::new(NodeKind::Action(call)))
    }

    /// In the Scripts family, a pre- or post-condition attribute on a quarter of the nodes.
    fn with_attributes(&mut self, mut node: Node) -> Node {
        if !self.family.scripted() || !self.rng.random_bool(0.25) {
            return node;
        }
        let (attribute, text) = match self.rng.random_range(0..8) {
            0 => ("_failureIf", self.pick(&SCRIPT_CONDITIONS)),
            1 => ("_successIf", self.pick(&SCRIPT_CONDITIONS)),
            2 => ("_skipIf", self.pick(&SCRIPT_CONDITIONS)),
            3 => ("_while", self.pick(&SCRIPT_CONDITIONS)),
            4 => ("_onSuccess", self.pick(&SCRIPT_ASSIGNMENTS)),
            5 => ("_onFailure", self.pick(&SCRIPT_ASSIGNMENTS)),
            6 => ("_post", self.pick(&SCRIPT_ASSIGNMENTS)),
            _ => ("_onHalted", self.pick(&SCRIPT_ASSIGNMENTS)),
        };
        match &mut node.kind {
            NodeKind::Action(call) | NodeKind::NamedCondition(call) | NodeKind::CustomDecorator(call) | NodeKind::CustomControl(call) => {
                call.ports.insert(attribute.to_owned(), text);
            }
            _ => {
                node.metadata.insert(format!("btcpp:{attribute}"), text);
            }
        }
        node
    }

    fn leaf(&mut self) -> Node {
        if self.family.scripted() && self.rng.random_bool(0.4) {
            return self.script_leaf();
        }
        let node = self.plain_leaf();
        self.with_attributes(node)
    }

    fn plain_leaf(&mut self) -> Node {
        if self.rng.random_bool(0.6) {
            let name = format!("A{}", self.actions.len() + 1);
            let activations = self.rng.random_range(1..=3);
            let patterns = (0..activations)
                .map(|_| {
                    let length = self.rng.random_range(1..=3);
                    self.pattern(&['R', 'R', 'S', 'F'], length)
                })
                .collect();
            self.actions.insert(name.clone(), patterns);
            Node::new(NodeKind::Action(LeafCall::new(&name, &[])))
        } else {
            let name = format!("C{}", self.conditions.len() + 1);
            let length = self.rng.random_range(1..=4);
            let pattern = self.pattern(&['S', 'F'], length);
            self.conditions.insert(name.clone(), pattern);
            Node::new(NodeKind::NamedCondition(LeafCall::new(&name, &[])))
        }
    }

    /// A random inner node kind and, for controls, its child count.
    fn inner(&mut self) -> (NodeKind, usize) {
        let children = self.rng.random_range(1..=3);
        let kinds = match self.family {
            Family::ControlsAndDecorators => 10,
            Family::WithParallel => 11,
            Family::Builtins | Family::Scripts => 13,
            Family::Entries => 19,
        };
        let builtin = |name: &str| LeafCall::new(name, &[]);
        let scripted = self.family.scripted();
        match self.rng.random_range(0..kinds) {
            0 => (NodeKind::Sequence { mode: SequenceMode::Memory }, children),
            1 => (NodeKind::Sequence { mode: SequenceMode::Reactive }, children),
            2 => (NodeKind::Sequence { mode: SequenceMode::MemoryAcrossFailure }, children),
            3 => (NodeKind::Fallback { mode: FallbackMode::Memory }, children),
            4 => (NodeKind::Fallback { mode: FallbackMode::Reactive }, children),
            5 => (NodeKind::Inverter, 1),
            6 => (NodeKind::ForceSuccess, 1),
            7 => (NodeKind::ForceFailure, 1),
            8 => (NodeKind::Repeat { times: Some(self.rng.random_range(1..=3)) }, 1),
            9 => (NodeKind::RetryUntilSuccess { attempts: Some(self.rng.random_range(1..=3)) }, 1),
            10 if scripted => {
                let otherwise = self.pick(&["SUCCESS", "FAILURE", "RUNNING", "SKIPPED"]);
                let call = builtin("Precondition").with_port("if", self.pick(&SCRIPT_CONDITIONS)).with_port("else", otherwise);
                (NodeKind::CustomDecorator(call), 1)
            }
            11 if scripted => {
                // Not `{n}`: BT.CPP would declare `n` a string for the port, and `SetBlackboard`
                // copying it then throws (the intended difference pinned in tests/btcpp_parity.rs).
                let (variable, values) = if self.rng.random_bool(0.5) {
                    ("{s}", ["a", "small", "big", "a1", "small2"])
                } else {
                    ("{r}", ["0.5", "0.25", "1", "0.500000", "0.125"])
                };
                let cases = self.rng.random_range(2..=3_usize);
                let mut call = builtin(&format!("Switch{cases}")).with_port("variable", variable);
                for case in 1..=cases {
                    call = call.with_port(format!("case_{case}"), self.pick(&values));
                }
                (NodeKind::CustomControl(call), cases + 1)
            }
            12 if scripted => {
                let then_skip = self.pick(&["true", "false"]);
                (NodeKind::CustomDecorator(builtin("RunOnce").with_port("then_skip", then_skip)), 1)
            }
            13 => (NodeKind::CustomControl(builtin("AsyncSequence")), children),
            14 => (NodeKind::CustomControl(builtin("AsyncFallback")), children),
            15 => {
                let max_failures = self.pick(&["1", "2", "-1", "0"]).parse::<i64>().unwrap();
                let max_failures = if max_failures > i64::try_from(children).unwrap() { 1 } else { max_failures };
                (NodeKind::CustomControl(builtin("ParallelAll").with_port("max_failures", max_failures.to_string())), children)
            }
            16 => (NodeKind::CustomDecorator(self.loop_call()), 1),
            17 | 18 => {
                let name = if self.rng.random_bool(0.5) { "SkipUnlessUpdated" } else { "WaitValueUpdate" };
                (NodeKind::CustomDecorator(builtin(name).with_port("entry", self.pick(&WATCHED_ENTRIES))), 1)
            }
            10 if self.family == Family::Builtins => (NodeKind::CustomControl(builtin("IfThenElse")), self.rng.random_range(2..=3)),
            11 => (NodeKind::CustomControl(builtin("WhileDoElse")), self.rng.random_range(2..=3)),
            12 => (NodeKind::CustomDecorator(builtin("KeepRunningUntilFailure")), 1),
            _ => {
                let threshold = self.rng.random_range(1..=u32::try_from(children).unwrap_or(1));
                (NodeKind::Parallel { success_threshold: threshold }, children)
            }
        }
    }

    /// A loop over a fixed queue of its type, writing its own entry (BT.CPP types an entry by
    /// the first port naming it: two loop types sharing one would be refused).
    fn loop_call(&mut self) -> LeafCall {
        let (name, value, queues): (&str, &str, [&str; 4]) = match self.rng.random_range(0..4) {
            0 => ("LoopInt", "{vi}", ["1;2;3", "", "4", "-1;0"]),
            1 => ("LoopDouble", "{vd}", ["0.5;1.5", "2", "", "0.25;1e2;3"]),
            2 => ("LoopString", "{vs}", ["a;;b", "x", "", "small;big"]),
            _ => ("LoopBool", "{vb}", ["true;0", "false", "", "1;True;FALSE"]),
        };
        let queue = self.pick(&queues);
        let if_empty = self.pick(&["SUCCESS", "FAILURE", "SKIPPED", "SUCCESS", "RUNNING"]);
        LeafCall::new(name, &[]).with_port("queue", queue).with_port("value", value).with_port("if_empty", if_empty)
    }

    fn grow(&mut self, tree: &mut Tree, parent: umbra_engine::NodeId, depth: usize) {
        let (kind, children) = self.inner();
        let inner = self.with_attributes(Node::new(kind));
        let node = tree.insert(Position::append(parent), inner).unwrap_or(parent);
        for _ in 0..children {
            if depth >= 3 || self.rng.random_bool(0.45) {
                let leaf = self.leaf();
                let _ = tree.insert(Position::append(node), leaf);
            } else {
                self.grow(tree, node, depth + 1);
            }
        }
    }
}

/// The case of `seed` in `family`.
pub fn generate(seed: u64, family: Family) -> Case {
    let mut generator = Generator { rng: ChaCha8Rng::seed_from_u64(seed), family, actions: BTreeMap::new(), conditions: BTreeMap::new() };
    let (mut tree, root) = Tree::with_root(NodeKind::Sequence { mode: SequenceMode::Memory });
    if family.scripted() {
        let setup = Node::new(NodeKind::Action(LeafCall::new("Script", &[]).with_port("code", SCRIPT_SETUP)));
        let _ = tree.insert(Position::append(root), setup);
    }
    generator.grow(&mut tree, root, 1);
    // The root wrapper has one child: the generated subtree (its kind is random too).
    let document = TreeDocument::single("Main", tree);
    let xml = write_document(&document, TreeFormat::BtCppXml, &Limits::default()).unwrap_or_default();
    let ticks = generator.rng.random_range(4..=10);
    Case { seed, document, xml, actions: generator.actions, conditions: generator.conditions, ticks, main: None }
}

/// A scripted stateful action with the oracle's semantics (see `scripts/btcpp_oracle.py`).
struct ScriptedAction {
    name: String,
    patterns: Vec<Vec<char>>,
    activation: usize,
    step: usize,
    running: bool,
    log: Rc<RefCell<Vec<String>>>,
}

impl ActionBehavior<()> for ScriptedAction {
    fn tick(&mut self, _ctx: &mut LeafContext<'_, ()>) -> Status {
        if !self.running {
            self.step = 0;
        }
        let pattern = &self.patterns[self.activation.min(self.patterns.len() - 1)];
        let letter = pattern[self.step.min(pattern.len() - 1)];
        self.step += 1;
        self.running = letter == 'R';
        if !self.running {
            self.activation += 1;
            self.step = 0;
        }
        self.log.borrow_mut().push(format!("{}:{letter}", self.name));
        match letter {
            'S' => Status::Success,
            'F' => Status::Failure,
            _ => Status::Running,
        }
    }

    fn halt(&mut self, _ctx: &mut LeafContext<'_, ()>) {
        if self.running {
            self.running = false;
            self.activation += 1;
            self.step = 0;
            self.log.borrow_mut().push(format!("{}:halt", self.name));
        }
    }
}

/// Runs `case` in Umbra's executor.
pub fn run_in_umbra(case: &Case) -> Result<Trace, String> {
    run_counting_budget(case, None).map(|(trace, _)| trace)
}

/// Runs `case` in Umbra's executor with tick `k` at `times_msec[k]` on its clock (the times
/// BT.CPP's ticks began on the wall clock, [`run_in_btcpp_on_wall_clock`]).
pub fn run_in_umbra_at(case: &Case, times_msec: &[u64]) -> Result<Trace, String> {
    run_counting_budget(case, Some(times_msec)).map(|(trace, _)| trace)
}

/// The first tick (1-based) that Umbra ended at its re-tick budget
/// ([`Limits::max_repeats_per_tick`]), where BT.CPP's tick never ends. A tree whose endless
/// tick passes no scripted leaf (only scripts, which the oracle cannot stop) would hang the
/// oracle: such cases are not sent to BT.CPP.
pub fn umbra_tick_ends_at_budget(case: &Case) -> Option<usize> {
    run_counting_budget(case, None).ok().and_then(|(_, tick)| tick)
}

fn run_counting_budget(case: &Case, times_msec: Option<&[u64]>) -> Result<(Trace, Option<usize>), String> {
    let log = Rc::new(RefCell::new(Vec::new()));
    let mut registry: BehaviorRegistry<()> = BehaviorRegistry::new();
    for (name, patterns) in &case.actions {
        let (name, patterns, log) = (name.clone(), patterns.clone(), Rc::clone(&log));
        registry.register_action(&name.clone(), move |_| {
            Ok(Box::new(ScriptedAction {
                name: name.clone(),
                patterns: patterns.iter().map(|pattern| pattern.chars().collect()).collect(),
                activation: 0,
                step: 0,
                running: false,
                log: Rc::clone(&log),
            }))
        });
    }
    for (name, pattern) in &case.conditions {
        let (name, pattern, log) = (name.clone(), pattern.chars().collect::<Vec<char>>(), Rc::clone(&log));
        let calls = Rc::new(RefCell::new(0_usize));
        registry.register_condition_fn(&name.clone(), move |_| {
            let mut count = calls.borrow_mut();
            let letter = pattern[(*count).min(pattern.len() - 1)];
            *count += 1;
            log.borrow_mut().push(format!("{name}:{letter}"));
            letter == 'S'
        });
    }
    let mut kb = KnowledgeBase::new();
    let limits = Limits::default();
    let mut executor = match &case.main {
        Some(main) => Executor::for_tree(&case.document, main, &[], &registry, &mut kb, &limits),
        None => Executor::new(&case.document, &registry, &mut kb),
    }
    .map_err(|error| error.to_string())?;
    let mut trace = Vec::with_capacity(case.ticks);
    let mut budget_tick = None;
    for tick in 1..=case.ticks {
        log.borrow_mut().clear();
        let status = match times_msec.and_then(|times| times.get(tick - 1)) {
            Some(&now_msec) => executor.tick_at_msec(&mut kb, &mut (), now_msec),
            None => executor.tick(&mut kb, &mut ()),
        };
        if executor.visited_last_tick() >= limits.max_repeats_per_tick {
            budget_tick.get_or_insert(tick);
        }
        let mut events = std::mem::take(&mut *log.borrow_mut());
        events.push(format!("root:{}", status.letter()));
        events.extend(blackboard_events(executor.blackboard()));
        // BT.CPP throws out of the tick where a script fails: the traces differ there.
        events.extend(executor.take_script_errors().into_iter().map(|error| format!("error:{}: {}", error.script, error.message)));
        trace.push(events);
    }
    Ok((trace, budget_tick))
}

/// The root blackboard's entries as the oracle prints them (`bb:n=3`), sorted by key.
pub fn blackboard_events(board: &Blackboard) -> impl Iterator<Item = String> + '_ {
    board
        .entries(Blackboard::ROOT)
        .map(|(key, value)| format!("bb:{key}={}", value.map_or_else(|| "<empty>".to_owned(), ToString::to_string)))
}

/// Whether BT.CPP can be asked here: `python3` with `behaviortreepy`.
pub fn oracle_available() -> bool {
    Command::new("python3").args(["-c", "import behaviortreepy"]).status().is_ok_and(|status| status.success())
}

/// What BT.CPP did with a case.
pub struct BtcppRun {
    /// The ticks that ended, in order.
    pub ticks: Trace,
    /// The tick that did not end: `tickOnce` kept waking itself up (the oracle abandoned it).
    pub endless_tick: Option<usize>,
    /// What a tick threw (a script's run-time error); the ticks before it are in `ticks`.
    pub tick_error: Option<String>,
    /// On the wall clock: when each tick began, in milliseconds since the first.
    pub times_msec: Vec<u64>,
}

/// More leaf events than this in one tick: the oracle's sign of an endless tick.
pub const MAX_EVENTS_PER_TICK: usize = 10_000;

/// Runs every case in BT.CPP, in one Python process, ticking as fast as it can.
pub fn run_in_btcpp(cases: &[Case]) -> Vec<Result<BtcppRun, String>> {
    run_batch(cases, None)
}

/// Runs every case in BT.CPP, in one Python process, one tick every `period_msec` on the
/// wall clock ([`BtcppRun::times_msec`]).
pub fn run_in_btcpp_on_wall_clock(cases: &[Case], period_msec: u64) -> Vec<Result<BtcppRun, String>> {
    run_batch(cases, Some(period_msec))
}

fn run_batch(cases: &[Case], period_msec: Option<u64>) -> Vec<Result<BtcppRun, String>> {
    let input: Vec<serde_json::Value> = cases
        .iter()
        .map(|case| {
            json!({"xml": case.xml, "main": case.main, "ticks": case.ticks, "actions": case.actions, "conditions": case.conditions, "period_msec": period_msec})
        })
        .collect();
    if let Some(path) = std::env::var_os("UMBRA_BTCPP_DUMP") {
        std::fs::write(path, serde_json::to_vec(&input).unwrap()).unwrap();
    }
    let script = crate::workspace().join("scripts/btcpp_oracle.py");
    let mut child =
        Command::new("python3").arg(script).stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::inherit()).spawn().unwrap();
    let body = serde_json::to_vec(&input).unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(&body));
    let output = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    assert!(output.status.success(), "the BT.CPP oracle failed");
    let answers: Vec<serde_json::Value> = serde_json::from_slice(&output.stdout).unwrap();
    answers
        .into_iter()
        .map(|answer| match answer.get("error").and_then(serde_json::Value::as_str) {
            Some(error) => Err(error.to_owned()),
            None => Ok(BtcppRun {
                ticks: serde_json::from_value(answer["ticks"].clone()).unwrap(),
                endless_tick: answer.get("endless_tick").and_then(serde_json::Value::as_u64).map(|tick| tick as usize),
                tick_error: answer.get("tick_error").and_then(serde_json::Value::as_str).map(str::to_owned),
                times_msec: answer.get("times_msec").map(|times| serde_json::from_value(times.clone()).unwrap()).unwrap_or_default(),
            }),
        })
        .collect()
}
