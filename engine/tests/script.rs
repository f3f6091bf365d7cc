//! Scripted leaves: patterns per activation, models, named conditions, events, errors.

#![allow(clippy::unwrap_used)]

use umbra_engine::exec::script::{Script, ScriptError};
use umbra_engine::exec::{BehaviorRegistry, Executor};
use umbra_engine::model::ActionModel;
use umbra_engine::tree::build::{action, named_condition, reactive_sequence, sequence};
use umbra_engine::{KnowledgeBase, TreeDocument};

fn run(script: &str, spec: umbra_engine::tree::build::NodeSpec, kb: &mut KnowledgeBase, ticks: u64) -> String {
    let script = Script::from_json(script).unwrap();
    let mut registry = BehaviorRegistry::new();
    script.install(&mut registry);
    let document = TreeDocument::single("Main", spec.build());
    let mut executor = Executor::new(&document, &registry, kb).unwrap();
    (1..=ticks)
        .map(|tick| {
            script.apply_events(tick, kb).unwrap();
            executor.tick_kb(kb).letter()
        })
        .collect()
}

#[test]
fn activations_repeat_last_or_cycle() {
    let mut kb = KnowledgeBase::new();
    let statuses = run(r#"{"leaves": {"a": {"activations": ["RS", "F"]}}}"#, action("a", &[]), &mut kb, 5);
    assert_eq!(statuses, "RSFFF");
    let statuses = run(r#"{"leaves": {"a": {"activations": ["RS", "F"], "then": "cycle"}}}"#, action("a", &[]), &mut kb, 5);
    assert_eq!(statuses, "RSFRS");
}

#[test]
fn argument_specific_entries_win_over_name_entries_and_default_applies_otherwise() {
    let mut kb = KnowledgeBase::new();
    let tree = sequence([action("pick", &["red"]), action("pick", &["blue"]), action("other", &[])]);
    let statuses = run(r#"{"leaves": {"pick(red)": "S", "pick": "F"}, "default": "R"}"#, tree.clone(), &mut kb, 1);
    assert_eq!(statuses, "F", "pick(blue) uses the `pick` entry");
    let statuses = run(r#"{"leaves": {"pick (red)": "S", "pick": "S"}, "default": "R"}"#, tree, &mut kb, 1);
    assert_eq!(statuses, "R", "`other` uses the default; spaces in keys are ignored");
}

#[test]
fn models_gate_actions_and_apply_effects_on_success() {
    let mut kb = KnowledgeBase::new();
    kb.assert_atom("free", &[]);
    let model = ActionModel::parse(&["(free)"], &["(busy)"], &["(free)"]).unwrap();
    let statuses = run(r#"{"leaves": {"work": "RS"}}"#, action("work", &[]).model(model), &mut kb, 4);
    assert_eq!(statuses, "RSFF", "the second activation finds (free) false");
    assert!(kb.holds("busy", &[]) && !kb.holds("free", &[]));
}

#[test]
fn named_conditions_play_one_letter_per_tick_and_events_change_the_kb() {
    let mut kb = KnowledgeBase::new();
    let tree = reactive_sequence([named_condition("BatteryOK", &[]), action("move", &[])]);
    let statuses = run(r#"{"leaves": {"BatteryOK": "SSF", "move": "R"}}"#, tree, &mut kb, 4);
    assert_eq!(statuses, "RRFF");
    let script = Script::from_json(r#"{"events": [{"tick": 2, "facts": ["(door-open)", "(= (battery) 0.5)"]}]}"#).unwrap();
    script.apply_events(1, &mut kb).unwrap();
    assert!(!kb.holds("door-open", &[]));
    script.apply_events(2, &mut kb).unwrap();
    assert!(kb.holds("door-open", &[]));
    assert_eq!(kb.fluent("battery", &[]), Some(0.5));
}

#[test]
fn script_errors_name_the_entry() {
    let error = Script::from_json(r#"{"leaves": {"a": "RXS"}}"#).err().unwrap();
    assert!(matches!(error, ScriptError::BadPattern { position: 2, found: 'X', .. }), "{error}");
    let error = Script::from_json(r#"{"leaves": {"a": ""}}"#).err().unwrap();
    assert_eq!(error.to_string(), "script: leaves.a: the pattern is empty; expected letters S, F, R or P");
    let error = Script::from_json(r#"{"events": [{"tick": 1, "facts": ["(open"]}]}"#).err().unwrap();
    assert!(error.to_string().starts_with("script: events[0]: 1:1: expected `)`"), "{error}");
    let error = Script::from_json(r#"{"leafs": {}}"#).err().unwrap();
    assert!(std::error::Error::source(&error).unwrap().to_string().contains("unknown field `leafs`"), "{error}");
    let registry_error = {
        let script = Script::from_json("{}").unwrap();
        let mut registry = BehaviorRegistry::<()>::new();
        script.install(&mut registry);
        let document = TreeDocument::single("Main", named_condition("Unscripted", &[]).build());
        Executor::new(&document, &registry, &mut KnowledgeBase::new()).err().unwrap().to_string()
    };
    assert!(registry_error.contains("the script gives no pattern for condition `Unscripted`"), "{registry_error}");
}

/// Found by the fuzz targets' replay: the default script (no `--script` given to `umbra tree
/// run`) had no pattern, and ticking any action panicked.
#[test]
fn the_default_script_is_the_empty_script() {
    assert_eq!(Script::default(), Script::from_json("{}").unwrap());
    let mut registry = BehaviorRegistry::new();
    Script::default().install(&mut registry);
    let mut kb = KnowledgeBase::new();
    let document = TreeDocument::single("Main", sequence([action("a", &[]), action("b", &["x"])]).build());
    let mut executor = Executor::new(&document, &registry, &mut kb).unwrap();
    assert_eq!(executor.tick_kb(&mut kb), umbra_engine::Status::Success);
}
