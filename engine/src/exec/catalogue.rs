//! What a runtime can run, as data: the names, kinds and parameters of the behaviours it
//! registers. A simulated cell (or a robot's driver) publishes its [`BehaviourCatalogue`], and
//! the static analysis checks a tree's leaves against it without building the runtime, so the
//! CLI, the studio and the store report a leaf the runtime does not know the same way, before
//! anything runs.

use std::collections::BTreeMap;
use std::fmt;

use serde::Serialize;

use super::registry::BehaviorRegistry;
use crate::tree::{LeafCall, NodeKind};

/// The kind of leaf a behaviour implements.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BehaviourKind {
    /// An action leaf.
    Action,
    /// A Human Action Node (thesis §6.3).
    HumanAction,
    /// A named condition.
    Condition,
    /// A control barrier function of a CBF node (thesis §4.3.2).
    Barrier,
    /// The auxiliary function of a Shared Control Action Node (thesis §6.4.3).
    SharedControl,
}

impl BehaviourKind {
    /// The behaviour kind a node needs and its call, for leaves that run a behaviour.
    pub fn of(kind: &NodeKind) -> Option<(Self, &LeafCall)> {
        match kind {
            NodeKind::Action(call) => Some((Self::Action, call)),
            NodeKind::HumanAction(call) => Some((Self::HumanAction, call)),
            NodeKind::NamedCondition(call) => Some((Self::Condition, call)),
            NodeKind::Cbf(call) => Some((Self::Barrier, call)),
            NodeKind::SharedControl(call) => Some((Self::SharedControl, call)),
            _ => None,
        }
    }

    /// The noun in messages: `action`, `human action`, `condition`, `barrier function`,
    /// `shared-control function`.
    pub fn noun(self) -> &'static str {
        match self {
            Self::Action => "action",
            Self::HumanAction => "human action",
            Self::Condition => "condition",
            Self::Barrier => "barrier function",
            Self::SharedControl => "shared-control function",
        }
    }
}

/// One behaviour of a catalogue.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct BehaviourSpec {
    /// What kind of leaf runs it.
    pub kind: BehaviourKind,
    /// The leaf name.
    pub name: String,
    /// The positional parameters, by name.
    pub parameters: Vec<String>,
    /// How many of them a call must give (the rest have defaults).
    pub required: usize,
    /// One line for palettes and messages.
    pub description: String,
}

impl BehaviourSpec {
    /// `pick(colour)`; optional parameters in brackets: `separation_distance(robot, [human])`.
    pub fn signature(&self) -> String {
        let parameters: Vec<String> = self
            .parameters
            .iter()
            .enumerate()
            .map(|(index, parameter)| if index < self.required { parameter.clone() } else { format!("[{parameter}]") })
            .collect();
        format!("{}({})", self.name, parameters.join(", "))
    }

    /// `true` if a call with `count` arguments fits.
    pub fn accepts(&self, count: usize) -> bool {
        (self.required..=self.parameters.len()).contains(&count)
    }
}

/// The behaviours one runtime provides (plus BehaviorTree.CPP's `AlwaysSuccess` and
/// `AlwaysFailure`, which every [`BehaviorRegistry`] has).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct BehaviourCatalogue {
    /// Who provides them, for messages: `the conveyor cell`.
    pub provider: String,
    behaviours: BTreeMap<(BehaviourKind, String), BehaviourSpec>,
}

/// Why a leaf does not fit a catalogue.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CatalogueMismatch {
    /// No behaviour of that kind and name; the catalogue's behaviours of the kind follow.
    Unknown(Vec<String>),
    /// The behaviour takes a different number of arguments.
    Arity(BehaviourSpec),
}

impl BehaviourCatalogue {
    /// An empty catalogue of `provider`.
    pub fn new(provider: impl Into<String>) -> Self {
        Self { provider: provider.into(), behaviours: BTreeMap::new() }
    }

    /// Adds a behaviour whose parameters are all required (builder style).
    #[must_use]
    pub fn with(self, kind: BehaviourKind, name: &str, parameters: &[&str], description: &str) -> Self {
        self.with_optional(kind, name, parameters, parameters.len(), description)
    }

    /// Adds a behaviour whose first `required` parameters are required (builder style).
    #[must_use]
    pub fn with_optional(mut self, kind: BehaviourKind, name: &str, parameters: &[&str], required: usize, description: &str) -> Self {
        let spec = BehaviourSpec {
            kind,
            name: name.to_owned(),
            parameters: parameters.iter().map(|&parameter| parameter.to_owned()).collect(),
            required: required.min(parameters.len()),
            description: description.to_owned(),
        };
        self.behaviours.insert((kind, name.to_owned()), spec);
        self
    }

    /// The behaviour of `kind` named `name`.
    pub fn get(&self, kind: BehaviourKind, name: &str) -> Option<&BehaviourSpec> {
        self.behaviours.get(&(kind, name.to_owned()))
    }

    /// Every behaviour, by kind then name.
    pub fn iter(&self) -> impl Iterator<Item = &BehaviourSpec> {
        self.behaviours.values()
    }

    /// The names of the behaviours of `kind`, sorted.
    pub fn names(&self, kind: BehaviourKind) -> impl Iterator<Item = &str> {
        self.behaviours.values().filter(move |spec| spec.kind == kind).map(|spec| spec.name.as_str())
    }

    /// Checks a leaf's call against the catalogue (`AlwaysSuccess`/`AlwaysFailure` actions
    /// always fit).
    pub fn check(&self, kind: BehaviourKind, call: &LeafCall) -> Result<(), CatalogueMismatch> {
        if kind == BehaviourKind::Action && BUILT_IN_ACTIONS.contains(&call.name.as_str()) {
            return Ok(());
        }
        match self.get(kind, &call.name) {
            Some(spec) if spec.accepts(call.args.len()) => Ok(()),
            Some(spec) => Err(CatalogueMismatch::Arity(spec.clone())),
            None => Err(CatalogueMismatch::Unknown(
                self.behaviours.values().filter(|spec| spec.kind == kind).map(BehaviourSpec::signature).collect(),
            )),
        }
    }

    /// The behaviours registered in `registry` but missing here, and those here but missing
    /// there: both empty when the catalogue describes the registry.
    pub fn differences<W: 'static>(&self, registry: &BehaviorRegistry<W>) -> (Vec<BehaviourKey>, Vec<BehaviourKey>) {
        let registered: std::collections::BTreeSet<(BehaviourKind, String)> = registry
            .behaviour_names()
            .filter(|(kind, name)| !(*kind == BehaviourKind::Action && BUILT_IN_ACTIONS.contains(name)))
            .map(|(kind, name)| (kind, name.to_owned()))
            .collect();
        let described: std::collections::BTreeSet<(BehaviourKind, String)> = self.behaviours.keys().cloned().collect();
        (registered.difference(&described).cloned().collect(), described.difference(&registered).cloned().collect())
    }
}

/// A behaviour's kind and name.
pub type BehaviourKey = (BehaviourKind, String);

/// The actions [`BehaviorRegistry::new`] registers.
const BUILT_IN_ACTIONS: [&str; 2] = ["AlwaysSuccess", "AlwaysFailure"];

impl fmt::Display for CatalogueMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Unknown(known) if known.is_empty() => f.write_str("it has none of this kind"),
            Self::Unknown(known) => write!(f, "it has {}", known.join(", ")),
            Self::Arity(spec) if spec.required == spec.parameters.len() => {
                write!(f, "it takes {} argument(s): {}", spec.parameters.len(), spec.signature())
            }
            Self::Arity(spec) => write!(f, "it takes {} to {} arguments: {}", spec.required, spec.parameters.len(), spec.signature()),
        }
    }
}
