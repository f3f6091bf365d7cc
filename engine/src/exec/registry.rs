//! Leaf behaviour: the traits cells and tests implement, and the registry that maps leaf names
//! to them.
//!
//! Every leaf node instance gets its own behaviour object from a factory, so durative actions
//! can keep per-node progress. `W` is the caller's world type (a simulated cell, or `()`).

use std::collections::BTreeMap;
use std::rc::Rc;

use super::catalogue::BehaviourKind;
use crate::blackboard::{Blackboard, ScopeId, Value, port_entry};
use crate::dsn::weigh::MotionModel;
use crate::kb::KnowledgeBase;
use crate::model::ActionModel;
use crate::status::Status;
use crate::tree::{LeafCall, NodeId};

/// What a leaf behaviour sees when it is ticked or halted.
pub struct LeafContext<'a, W> {
    /// The knowledge base (actions may change it).
    pub kb: &'a mut KnowledgeBase,
    /// The caller's world.
    pub world: &'a mut W,
    /// The leaf's name, arguments and ports.
    pub call: &'a LeafCall,
    /// The node's designer-given action model, if any.
    pub model: Option<&'a ActionModel>,
    /// Which node is ticked: tree name and id.
    pub node: (&'a str, NodeId),
    /// The executor's tick counter (1 for the first tick).
    pub tick: u64,
    /// BehaviorTree.CPP's blackboard, which [`LeafContext::input`] and
    /// [`LeafContext::set_output`] read and write through the node's ports.
    pub blackboard: &'a mut Blackboard,
    /// The blackboard scope of the node's tree instance.
    pub scope: ScopeId,
}

impl<W> LeafContext<'_, W> {
    /// The value of input port `port`, as BT.CPP's `getInput` gives it: the text written in
    /// the port, or the value of the entry it names (`goal="{target}"`; `{=}` names the entry
    /// of the port's own name). `None`: no such port, or its entry has no value.
    pub fn input(&self, port: &str) -> Option<Value> {
        port_input(self.call, self.blackboard, self.scope, port)
    }

    /// Writes `value` to the entry output port `port` names (`path="{path}"`), converted to the
    /// type of the entry's value as a script's `=` converts (BT.CPP's `setOutput`). An error
    /// says why not: no such port, a port that names no entry, or a value the entry does not
    /// take.
    pub fn set_output(&mut self, port: &str, value: Value) -> Result<(), String> {
        let text = self.call.ports.get(port).ok_or_else(|| format!("`{}` has no port `{port}`", self.call.name))?;
        let Some(key) = port_entry(port, text) else {
            return Err(format!("the output port `{port}` is {text:?}; it must name a blackboard entry (`{{{port}}}`)"));
        };
        let location = self.blackboard.create(self.scope, key);
        self.blackboard.store_output(&location, value).map_err(|error| format!("the output port `{port}`: {error}"))
    }
}

/// Input port `port` of `call` in `scope` ([`LeafContext::input`]).
fn port_input(call: &LeafCall, board: &Blackboard, scope: ScopeId, port: &str) -> Option<Value> {
    let text = call.ports.get(port)?;
    match port_entry(port, text) {
        Some(key) => board.get(scope, key).cloned(),
        None => Some(Value::Str(text.clone())),
    }
}

/// What a condition or barrier function sees: read-only access.
pub struct ConditionContext<'a, W> {
    /// The knowledge base.
    pub kb: &'a KnowledgeBase,
    /// The caller's world.
    pub world: &'a W,
    /// The leaf's name, arguments and ports.
    pub call: &'a LeafCall,
    /// Which node is ticked: tree name and id.
    pub node: (&'a str, NodeId),
    /// The executor's tick counter.
    pub tick: u64,
    /// BehaviorTree.CPP's blackboard, which [`ConditionContext::input`] reads.
    pub blackboard: &'a Blackboard,
    /// The blackboard scope of the node's tree instance.
    pub scope: ScopeId,
}

impl<W> ConditionContext<'_, W> {
    /// The value of input port `port` (see [`LeafContext::input`]).
    pub fn input(&self, port: &str) -> Option<Value> {
        port_input(self.call, self.blackboard, self.scope, port)
    }
}

/// Behaviour of an action leaf (also used for Human Action Nodes).
pub trait ActionBehavior<W> {
    /// Advances the action by one tick. Durative actions return [`Status::Running`] until done.
    fn tick(&mut self, ctx: &mut LeafContext<'_, W>) -> Status;

    /// Stops a running (or paused) action; the next tick starts it afresh.
    fn halt(&mut self, ctx: &mut LeafContext<'_, W>) {
        let _ = ctx;
    }
}

/// Behaviour of a named condition leaf: true → SUCCESS, false → FAILURE (never RUNNING).
pub trait ConditionBehavior<W> {
    /// Checks the condition.
    fn check(&mut self, ctx: &ConditionContext<'_, W>) -> bool;
}

/// A control barrier function h(x) (thesis §4.3.2): the node succeeds iff h(x) ≥ 0.
pub trait BarrierFunction<W> {
    /// Evaluates h(x) for the current state (may keep state, e.g. an online anomaly detector).
    fn value(&mut self, ctx: &ConditionContext<'_, W>) -> f64;
}

/// The auxiliary function of a Shared Control Action Node (thesis §6.4.3, eq 6.10):
/// s_{t+1} = f(I, s_t). The node always returns SUCCESS (errata: "always TRUE" means SUCCESS).
pub trait SharedControlFunction<W> {
    /// Applies f to the world/KB for one tick.
    fn apply(&mut self, ctx: &mut LeafContext<'_, W>);
}

/// Builds a behaviour for one node from its call; an `Err` (e.g. a bad parameter) becomes a
/// compile diagnostic on that node.
pub type Factory<T> = Rc<dyn Fn(&LeafCall) -> Result<T, String>>;

/// Maps leaf names to behaviour factories, per leaf kind.
pub struct BehaviorRegistry<W> {
    pub(crate) actions: BTreeMap<String, Factory<Box<dyn ActionBehavior<W>>>>,
    pub(crate) human_actions: BTreeMap<String, Factory<Box<dyn ActionBehavior<W>>>>,
    pub(crate) conditions: BTreeMap<String, Factory<Box<dyn ConditionBehavior<W>>>>,
    pub(crate) barriers: BTreeMap<String, Factory<Box<dyn BarrierFunction<W>>>>,
    pub(crate) shared_control: BTreeMap<String, Factory<Box<dyn SharedControlFunction<W>>>>,
    pub(crate) default_action: Option<Factory<Box<dyn ActionBehavior<W>>>>,
    pub(crate) default_condition: Option<Factory<Box<dyn ConditionBehavior<W>>>>,
    /// Where the robot's end-effector is and how far it travels, for ordering DSNs.
    pub(crate) motion: Option<Rc<dyn MotionModel<W>>>,
}

impl<W> Default for BehaviorRegistry<W> {
    fn default() -> Self {
        Self {
            actions: BTreeMap::new(),
            human_actions: BTreeMap::new(),
            conditions: BTreeMap::new(),
            barriers: BTreeMap::new(),
            shared_control: BTreeMap::new(),
            default_action: None,
            default_condition: None,
            motion: None,
        }
    }
}

impl<W: 'static> BehaviorRegistry<W> {
    /// An empty registry, except for BehaviorTree.CPP's `AlwaysSuccess` and `AlwaysFailure`.
    pub fn new() -> Self {
        let mut registry = Self::default();
        registry.register_action_fn("AlwaysSuccess", |_| Status::Success);
        registry.register_action_fn("AlwaysFailure", |_| Status::Failure);
        registry
    }

    /// Registers an action factory.
    pub fn register_action(&mut self, name: &str, factory: impl Fn(&LeafCall) -> Result<Box<dyn ActionBehavior<W>>, String> + 'static) {
        self.actions.insert(name.to_owned(), Rc::new(factory));
    }

    /// Registers a stateless action from a closure (cloned per node).
    pub fn register_action_fn(&mut self, name: &str, function: impl FnMut(&mut LeafContext<'_, W>) -> Status + Clone + 'static) {
        self.register_action(name, move |_| Ok(Box::new(FnAction(function.clone()))));
    }

    /// Registers a Human Action Node behaviour. An unregistered HAN with a designer-given model
    /// is PAUSED until the model's effects are observed (thesis eq 6.8), then SUCCESS.
    pub fn register_human_action(
        &mut self,
        name: &str,
        factory: impl Fn(&LeafCall) -> Result<Box<dyn ActionBehavior<W>>, String> + 'static,
    ) {
        self.human_actions.insert(name.to_owned(), Rc::new(factory));
    }

    /// Registers a named-condition factory.
    pub fn register_condition(
        &mut self,
        name: &str,
        factory: impl Fn(&LeafCall) -> Result<Box<dyn ConditionBehavior<W>>, String> + 'static,
    ) {
        self.conditions.insert(name.to_owned(), Rc::new(factory));
    }

    /// Registers a named condition from a closure (cloned per node).
    pub fn register_condition_fn(&mut self, name: &str, function: impl FnMut(&ConditionContext<'_, W>) -> bool + Clone + 'static) {
        self.register_condition(name, move |_| Ok(Box::new(FnCondition(function.clone()))));
    }

    /// Registers a control barrier function factory for `Cbf` nodes.
    pub fn register_barrier(&mut self, name: &str, factory: impl Fn(&LeafCall) -> Result<Box<dyn BarrierFunction<W>>, String> + 'static) {
        self.barriers.insert(name.to_owned(), Rc::new(factory));
    }

    /// Registers an auxiliary function factory for Shared Control Action Nodes.
    pub fn register_shared_control(
        &mut self,
        name: &str,
        factory: impl Fn(&LeafCall) -> Result<Box<dyn SharedControlFunction<W>>, String> + 'static,
    ) {
        self.shared_control.insert(name.to_owned(), Rc::new(factory));
    }

    /// The factory used for actions with no registered behaviour (e.g. scripted leaves).
    pub fn set_default_action(&mut self, factory: impl Fn(&LeafCall) -> Result<Box<dyn ActionBehavior<W>>, String> + 'static) {
        self.default_action = Some(Rc::new(factory));
    }

    /// The factory used for named conditions with no registered behaviour.
    pub fn set_default_condition(&mut self, factory: impl Fn(&LeafCall) -> Result<Box<dyn ConditionBehavior<W>>, String> + 'static) {
        self.default_condition = Some(Rc::new(factory));
    }

    /// Tells Dynamic Sequence Nodes where the end-effector is and how long its paths are
    /// (detours included) when they weigh their children (thesis eq 6.2); without one the
    /// end-effector is the KB pose `(pose ee)` and paths are straight.
    pub fn set_motion_model(&mut self, motion: impl MotionModel<W> + 'static) {
        self.motion = Some(Rc::new(motion));
    }

    /// Names of registered actions (for palettes and error messages).
    pub fn action_names(&self) -> impl Iterator<Item = &str> {
        self.actions.keys().map(String::as_str)
    }

    /// Names of registered named conditions.
    pub fn condition_names(&self) -> impl Iterator<Item = &str> {
        self.conditions.keys().map(String::as_str)
    }

    /// Names of registered barrier functions.
    pub fn barrier_names(&self) -> impl Iterator<Item = &str> {
        self.barriers.keys().map(String::as_str)
    }

    /// Every registered behaviour by kind and name (defaults not included), for comparing a
    /// registry with the catalogue that describes it.
    pub fn behaviour_names(&self) -> impl Iterator<Item = (BehaviourKind, &str)> {
        tagged(BehaviourKind::Action, &self.actions)
            .chain(tagged(BehaviourKind::HumanAction, &self.human_actions))
            .chain(tagged(BehaviourKind::Condition, &self.conditions))
            .chain(tagged(BehaviourKind::Barrier, &self.barriers))
            .chain(tagged(BehaviourKind::SharedControl, &self.shared_control))
    }
}

/// The names of a factory map, each with `kind`.
fn tagged<V>(kind: BehaviourKind, factories: &BTreeMap<String, V>) -> impl Iterator<Item = (BehaviourKind, &str)> {
    factories.keys().map(move |name| (kind, name.as_str()))
}

struct FnAction<F>(F);

impl<W, F: FnMut(&mut LeafContext<'_, W>) -> Status> ActionBehavior<W> for FnAction<F> {
    fn tick(&mut self, ctx: &mut LeafContext<'_, W>) -> Status {
        (self.0)(ctx)
    }
}

struct FnCondition<F>(F);

impl<W, F: FnMut(&ConditionContext<'_, W>) -> bool> ConditionBehavior<W> for FnCondition<F> {
    fn check(&mut self, ctx: &ConditionContext<'_, W>) -> bool {
        (self.0)(ctx)
    }
}
