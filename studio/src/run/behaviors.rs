//! The behaviours the studio runs leaves with when no simulated cell is attached: scripted
//! actions and conditions ([`Script`]) plus permissive defaults, so that only real problems of a
//! tree (bad formulas, missing children, unknown SubTrees…) keep it from running.
//!
//! - actions not named by the script: the script's default pattern (SUCCESS), failing when a
//!   designer-given model's preconditions do not hold and applying its effects on success;
//! - named conditions not named by the script: true iff the KB atom `(name args…)` holds;
//! - control barrier functions: h(x) is the KB fluent `(name args…)`, +1 (safe) while undefined;
//! - shared-control functions: leave the world unchanged.

use std::collections::BTreeSet;

use umbra_engine::exec::script::Script;
use umbra_engine::exec::{BarrierFunction, BehaviorRegistry, ConditionBehavior, ConditionContext, LeafContext, SharedControlFunction};
use umbra_engine::{NodeKind, TreeDocument};

/// A script and the leaf names it gives patterns for.
#[derive(Clone, Debug, Default)]
pub struct LeafScript {
    /// The parsed script.
    pub script: Script,
    /// Names (without arguments) of the leaves the script names.
    pub named: BTreeSet<String>,
}

impl LeafScript {
    /// Parses a script file's text.
    pub fn from_json(text: &str) -> Result<Self, umbra_engine::exec::script::ScriptError> {
        let script = Script::from_json(text)?;
        let mut named = BTreeSet::new();
        if let Ok(serde_json::Value::Object(file)) = serde_json::from_str::<serde_json::Value>(text)
            && let Some(serde_json::Value::Object(leaves)) = file.get("leaves")
        {
            for key in leaves.keys() {
                named.insert(key.split('(').next().unwrap_or(key).trim().to_owned());
            }
        }
        Ok(Self { script, named })
    }
}

/// The registry for running `document` in the studio (see the module docs).
pub fn studio_registry(document: &TreeDocument, leaves: &LeafScript) -> BehaviorRegistry<()> {
    let mut registry = BehaviorRegistry::new();
    let mut conditions = BTreeSet::new();
    let mut barriers = BTreeSet::new();
    let mut shared = BTreeSet::new();
    for tree in document.trees.values() {
        for (_, node) in tree.iter() {
            match &node.kind {
                NodeKind::NamedCondition(call) if !leaves.named.contains(&call.name) => {
                    conditions.insert(call.name.clone());
                }
                NodeKind::Cbf(call) => {
                    barriers.insert(call.name.clone());
                }
                NodeKind::SharedControl(call) => {
                    shared.insert(call.name.clone());
                }
                _ => {}
            }
        }
    }
    for name in conditions {
        registry.register_condition(&name, |_| Ok(Box::new(AtomCondition)));
    }
    for name in barriers {
        registry.register_barrier(&name, |_| Ok(Box::new(FluentBarrier)));
    }
    for name in shared {
        registry.register_shared_control(&name, |_| Ok(Box::new(NoOpSharedControl)));
    }
    leaves.script.install(&mut registry);
    registry
}

/// A named condition that checks the KB atom of the same name and arguments.
struct AtomCondition;

impl ConditionBehavior<()> for AtomCondition {
    fn check(&mut self, ctx: &ConditionContext<'_, ()>) -> bool {
        let args: Vec<&str> = ctx.call.args.iter().map(String::as_str).collect();
        ctx.kb.holds(&ctx.call.name, &args)
    }
}

/// h(x) read from the KB fluent `(name args…)`; +1 while undefined.
struct FluentBarrier;

impl BarrierFunction<()> for FluentBarrier {
    fn value(&mut self, ctx: &ConditionContext<'_, ()>) -> f64 {
        let args: Vec<&str> = ctx.call.args.iter().map(String::as_str).collect();
        ctx.kb.fluent(&ctx.call.name, &args).unwrap_or(1.0)
    }
}

/// A shared-control function that changes nothing (the operator's input is not simulated).
struct NoOpSharedControl;

impl SharedControlFunction<()> for NoOpSharedControl {
    fn apply(&mut self, _ctx: &mut LeafContext<'_, ()>) {}
}
