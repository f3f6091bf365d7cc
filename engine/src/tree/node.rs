//! Nodes of a behavior tree: their kinds (thesis Definition 2.3.1 plus the extensions of ch. 4
//! and 6) and the data every node carries.

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::model::ActionModel;

/// Stable identifier of a node inside one [`crate::Tree`]; never reused after removal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct NodeId(pub u32);

impl NodeId {
    /// The arena slot of this id.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for NodeId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}", self.0)
    }
}

/// How a sequence remembers progress between ticks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SequenceMode {
    /// Resume at the RUNNING/PAUSED child; restart from the first child after the sequence
    /// finished (thesis Alg 8; BehaviorTree.CPP `Sequence`).
    #[default]
    Memory,
    /// Tick from the first child on every tick and halt a later running child when an earlier
    /// child changes its result (BehaviorTree.CPP `ReactiveSequence`).
    Reactive,
    /// Like [`SequenceMode::Memory`] but a failed child is also resumed, not restarted from the
    /// first child (BehaviorTree.CPP `SequenceWithMemory`).
    MemoryAcrossFailure,
}

/// How a fallback remembers progress between ticks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FallbackMode {
    /// Resume at the RUNNING/PAUSED child (thesis Alg 9; BehaviorTree.CPP `Fallback`).
    #[default]
    Memory,
    /// Tick from the first child on every tick (BehaviorTree.CPP `ReactiveFallback`).
    Reactive,
}

/// A call of named leaf behaviour: `pick(red)` or BehaviorTree.CPP's
/// `<SaySomething message="hi"/>`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct LeafCall {
    /// Behaviour name (a PDDL action name, a registered executor or a BT.CPP node ID).
    pub name: String,
    /// Positional arguments, usually objects of the knowledge base (`pick(red)`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub args: Vec<String>,
    /// Named ports (BehaviorTree.CPP attributes), kept verbatim.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub ports: BTreeMap<String, String>,
}

impl LeafCall {
    /// A call with positional arguments and no ports.
    pub fn new(name: impl Into<String>, args: &[&str]) -> Self {
        Self { name: name.into(), args: args.iter().map(|a| (*a).to_owned()).collect(), ports: BTreeMap::new() }
    }

    /// Adds a named port (builder style).
    #[must_use]
    pub fn with_port(mut self, name: impl Into<String>, value: impl Into<String>) -> Self {
        self.ports.insert(name.into(), value.into());
        self
    }
}

impl fmt::Display for LeafCall {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name)?;
        if !self.args.is_empty() {
            write!(f, "({})", self.args.join(", "))?;
        }
        if !self.ports.is_empty() {
            let ports: Vec<String> = self.ports.iter().map(|(k, v)| format!("{k}={v:?}")).collect();
            write!(f, " [{}]", ports.join(" "))?;
        }
        Ok(())
    }
}

/// The three structural classes of Definition 2.3.1, which decide how many children a node takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NodeClass {
    /// Sequence, fallback, parallel, DSN and opaque imported controls: one or more children.
    Control,
    /// Exactly one child.
    Decorator,
    /// No children: actions and conditions.
    Leaf,
}

/// What a node is and its kind-specific parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum NodeKind {
    /// Ticks children in order; succeeds iff all succeed (Table 2.1, Alg 8).
    Sequence {
        /// Memory or reactive behaviour.
        #[serde(default)]
        mode: SequenceMode,
    },
    /// Ticks children in order until one does not fail (Table 2.1, Alg 9).
    Fallback {
        /// Memory or reactive behaviour.
        #[serde(default)]
        mode: FallbackMode,
    },
    /// Ticks all children; SUCCESS iff ≥ m succeed, FAILURE iff > N − m fail (Table 2.1, Alg 10).
    Parallel {
        /// The success threshold m, 1 ≤ m ≤ N.
        success_threshold: u32,
    },
    /// Dynamic Sequence Node (DSN, thesis §6.2): a sequence whose children may be reordered at
    /// run time from their action models. Until reordered it ticks like a memory sequence.
    DynamicSequence,
    /// A control node of another tool, kept verbatim so imports are lossless; not executable.
    CustomControl(LeafCall),
    /// Swaps SUCCESS and FAILURE of its child.
    Inverter,
    /// Ticks its child until it succeeded `times` times (forever if `None`); fails on a failure.
    Repeat {
        /// Number of successes required; `None` repeats forever.
        times: Option<u32>,
    },
    /// Re-ticks its failing child up to `attempts` times (forever if `None`).
    RetryUntilSuccess {
        /// Number of attempts; `None` retries forever.
        attempts: Option<u32>,
    },
    /// Turns the child's FAILURE into SUCCESS.
    ForceSuccess,
    /// Turns the child's SUCCESS into FAILURE.
    ForceFailure,
    /// Fails and halts the child when it is still RUNNING `ticks` milliseconds after it started
    /// (BehaviorTree.CPP's `Timeout msec`): at the first tick that late, without ticking it.
    /// The executor's clock moves one millisecond per tick unless the caller gives the time, so
    /// by default the child may run for `ticks` ticks; 0 never times out.
    Timeout {
        /// Milliseconds on the executor's clock: ticks, unless the caller gives the time.
        ticks: u32,
    },
    /// The δ decorator of PHAST trees, δ_p(λ) (thesis §6.4.4): SUCCESS iff the current phase is
    /// `phase` and the child condition λ succeeds.
    Delta {
        /// The phase p (the label of a second-level sequence, or [`crate::INITIAL_PHASE`]).
        phase: String,
    },
    /// A decorator of another tool, kept verbatim so imports are lossless; not executable.
    CustomDecorator(LeafCall),
    /// A first-order-logic condition over the knowledge base (thesis ch. 2.3), in the
    /// s-expression language of [`crate::logic`]. Kept as text so an unparsable edit is not lost.
    Condition {
        /// The formula text, e.g. `(and (free) (exists (?c - cube) (on-belt ?c)))`.
        formula: String,
    },
    /// A condition computed by a registered behaviour (BehaviorTree.CPP condition nodes).
    NamedCondition(LeafCall),
    /// A robot action: a registered behaviour, optionally bound to a PDDL action.
    Action(LeafCall),
    /// Human Action Node (HAN, thesis §6.3.3): returns PAUSED while the human co-worker works.
    HumanAction(LeafCall),
    /// Shared Control Action Node (SCAN, thesis §6.4.3): applies an auxiliary function to the
    /// operator's input; `name` is the function, args/ports its parameters.
    SharedControl(LeafCall),
    /// Control-barrier-function condition (thesis §4.3.2): SUCCESS iff h(x) ≥ 0; `name` is the
    /// barrier function, args/ports its parameters.
    Cbf(LeafCall),
    /// Reference to another named tree of the document or of a library.
    SubTree {
        /// Name of the referenced tree.
        tree: String,
        /// Port remapping (BehaviorTree.CPP), kept verbatim.
        #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
        ports: BTreeMap<String, String>,
    },
}

impl NodeKind {
    /// The structural class (how many children the node takes).
    pub fn class(&self) -> NodeClass {
        match self {
            Self::Sequence { .. } | Self::Fallback { .. } | Self::Parallel { .. } | Self::DynamicSequence | Self::CustomControl(_) => {
                NodeClass::Control
            }
            Self::Inverter
            | Self::Repeat { .. }
            | Self::RetryUntilSuccess { .. }
            | Self::ForceSuccess
            | Self::ForceFailure
            | Self::Timeout { .. }
            | Self::Delta { .. }
            | Self::CustomDecorator(_) => NodeClass::Decorator,
            Self::Condition { .. }
            | Self::NamedCondition(_)
            | Self::Action(_)
            | Self::HumanAction(_)
            | Self::SharedControl(_)
            | Self::Cbf(_)
            | Self::SubTree { .. } => NodeClass::Leaf,
        }
    }

    /// The largest number of children this kind accepts.
    pub fn max_children(&self) -> usize {
        match self.class() {
            NodeClass::Control => usize::MAX,
            NodeClass::Decorator => 1,
            NodeClass::Leaf => 0,
        }
    }

    /// The snake_case type name used in the JSON file format.
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Sequence { .. } => "sequence",
            Self::Fallback { .. } => "fallback",
            Self::Parallel { .. } => "parallel",
            Self::DynamicSequence => "dynamic_sequence",
            Self::CustomControl(_) => "custom_control",
            Self::Inverter => "inverter",
            Self::Repeat { .. } => "repeat",
            Self::RetryUntilSuccess { .. } => "retry_until_success",
            Self::ForceSuccess => "force_success",
            Self::ForceFailure => "force_failure",
            Self::Timeout { .. } => "timeout",
            Self::Delta { .. } => "delta",
            Self::CustomDecorator(_) => "custom_decorator",
            Self::Condition { .. } => "condition",
            Self::NamedCondition(_) => "named_condition",
            Self::Action(_) => "action",
            Self::HumanAction(_) => "human_action",
            Self::SharedControl(_) => "shared_control",
            Self::Cbf(_) => "cbf",
            Self::SubTree { .. } => "sub_tree",
        }
    }

    /// The leaf call of call-like kinds (actions, named conditions, HAN, SCAN, CBF, customs).
    pub fn call(&self) -> Option<&LeafCall> {
        match self {
            Self::CustomControl(call)
            | Self::CustomDecorator(call)
            | Self::NamedCondition(call)
            | Self::Action(call)
            | Self::HumanAction(call)
            | Self::SharedControl(call)
            | Self::Cbf(call) => Some(call),
            _ => None,
        }
    }

    /// A one-line human-readable summary: `Sequence`, `pick(red)`, `? (free)`, `Repeat ×3`.
    pub fn summary(&self) -> String {
        match self {
            Self::Sequence { mode } => match mode {
                SequenceMode::Memory => "Sequence".to_owned(),
                SequenceMode::Reactive => "ReactiveSequence".to_owned(),
                SequenceMode::MemoryAcrossFailure => "SequenceWithMemory".to_owned(),
            },
            Self::Fallback { mode } => match mode {
                FallbackMode::Memory => "Fallback".to_owned(),
                FallbackMode::Reactive => "ReactiveFallback".to_owned(),
            },
            Self::Parallel { success_threshold } => format!("Parallel (m = {success_threshold})"),
            Self::DynamicSequence => "DynamicSequence".to_owned(),
            Self::Inverter => "Inverter".to_owned(),
            Self::Repeat { times } => match times {
                Some(n) => format!("Repeat ×{n}"),
                None => "Repeat ×∞".to_owned(),
            },
            Self::RetryUntilSuccess { attempts } => match attempts {
                Some(n) => format!("RetryUntilSuccess ×{n}"),
                None => "RetryUntilSuccess ×∞".to_owned(),
            },
            Self::ForceSuccess => "ForceSuccess".to_owned(),
            Self::ForceFailure => "ForceFailure".to_owned(),
            Self::Timeout { ticks } => format!("Timeout {ticks} ticks"),
            Self::Delta { phase } => format!("δ[{phase}]"),
            Self::Condition { formula } => format!("? {formula}"),
            Self::NamedCondition(call) => format!("? {call}"),
            Self::Action(call) | Self::CustomControl(call) | Self::CustomDecorator(call) => call.to_string(),
            Self::HumanAction(call) => format!("human: {call}"),
            Self::SharedControl(call) => format!("shared control: {call}"),
            Self::Cbf(call) => format!("CBF {call} ≥ 0"),
            Self::SubTree { tree, .. } => format!("SubTree {tree}"),
        }
    }
}

/// One node of a tree: its kind plus the data every node carries.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// What the node is.
    pub kind: NodeKind,
    /// Optional display name (BehaviorTree.CPP `name`).
    pub label: Option<String>,
    /// Optional free-text description for the designer.
    pub description: Option<String>,
    /// Free key/value metadata; keys starting with `btcpp:` preserve BT.CPP attributes.
    pub metadata: BTreeMap<String, String>,
    /// A designer-given action model; overrides inference (thesis §6.2.3).
    pub model: Option<ActionModel>,
    pub(crate) children: Vec<NodeId>,
    pub(crate) parent: Option<NodeId>,
}

impl Node {
    /// A detached node of the given kind with no label, description, metadata or model.
    pub fn new(kind: NodeKind) -> Self {
        Self { kind, label: None, description: None, metadata: BTreeMap::new(), model: None, children: Vec::new(), parent: None }
    }

    /// Sets the label (builder style).
    #[must_use]
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }

    /// Sets the designer-given model (builder style).
    #[must_use]
    pub fn with_model(mut self, model: ActionModel) -> Self {
        self.model = Some(model);
        self
    }

    /// The children in tick order.
    pub fn children(&self) -> &[NodeId] {
        &self.children
    }

    /// The parent, `None` for the root.
    pub fn parent(&self) -> Option<NodeId> {
        self.parent
    }

    /// The label if set, else the kind summary.
    pub fn display_name(&self) -> String {
        self.label.clone().unwrap_or_else(|| self.kind.summary())
    }
}
