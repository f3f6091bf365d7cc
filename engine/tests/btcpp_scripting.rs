//! BehaviorTree.CPP's scripting in Umbra's executor, by hand (the differential harness checks
//! random trees against BT.CPP itself): the scripting nodes, the pre- and post-condition
//! attributes, SubTree scopes, what a run does where BT.CPP throws, and what the static analysis
//! says about scripts.

#![allow(clippy::unwrap_used)]

mod common;

use common::{Probe, run};
use umbra_engine::analysis::{Code, Severity};
use umbra_engine::blackboard::{Blackboard, Value};
use umbra_engine::exec::Executor;
use umbra_engine::format::btcpp::NoIncludes;
use umbra_engine::format::{TreeFormat, read_document};
use umbra_engine::{KnowledgeBase, Limits, TreeDocument};

fn document(body: &str) -> TreeDocument {
    let xml = format!(r#"<root BTCPP_format="4" main_tree_to_execute="Main">{body}</root>"#);
    read_document(&xml, None, TreeFormat::BtCppXml, &mut NoIncludes, &Limits::default()).unwrap().document
}

fn main_tree(tree: &str) -> TreeDocument {
    document(&format!(r#"<BehaviorTree ID="Main">{tree}</BehaviorTree>"#))
}

fn entry(executor: &Executor<()>, key: &str) -> Option<String> {
    executor.blackboard().get(Blackboard::ROOT, key).map(ToString::to_string)
}

#[test]
fn script_nodes_read_and_write_the_blackboard() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[]);
    let tree = main_tree(
        r#"<Sequence>
             <Script code="n := 1; s := 'start'"/>
             <SetBlackboard value="7" output_key="text"/>
             <SetBlackboard value="{n}" output_key="copy"/>
             <ScriptCondition code="copy == 1 &amp;&amp; text == '7'"/>
             <Script code="n += 1; s = s .. n"/>
           </Sequence>"#,
    );
    let mut executor = Executor::new(&tree, &probe.registry, &mut kb).unwrap();
    assert_eq!(run(&mut executor, &mut kb, 2), "SS");
    assert_eq!(entry(&executor, "n").as_deref(), Some("2"), "the second tick starts over with `n := 1`");
    assert_eq!(entry(&executor, "s").as_deref(), Some("start2"));
    assert_eq!(executor.blackboard().get(Blackboard::ROOT, "text"), Some(&Value::Str("7".into())));
    executor.reset(&mut kb, &mut ());
    assert_eq!(entry(&executor, "n"), None, "reset forgets the blackboard");
}

#[test]
fn pre_conditions_replace_the_tick_and_post_conditions_follow_it() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("work", "RS")]);
    let tree = main_tree(
        r#"<Sequence>
             <Script code="done := 0; ran := 0"/>
             <Action ID="work" _successIf="done == 1" _onSuccess="ran += 1" _post="done := 1"/>
           </Sequence>"#,
    );
    let mut executor = Executor::new(&tree, &probe.registry, &mut kb).unwrap();
    assert_eq!(run(&mut executor, &mut kb, 2), "RS");
    assert_eq!(probe.take_ticks(), "work work");
    assert_eq!((entry(&executor, "ran").as_deref(), entry(&executor, "done").as_deref()), (Some("1"), Some("1")));
    // `done := 0` again, so `work` runs; and with `done == 1` it is not ticked at all.
    let tree = main_tree(
        r#"<Sequence><Script code="done := 1; ran := 0"/><Action ID="work" _successIf="done == 1" _onSuccess="ran += 1"/></Sequence>"#,
    );
    let mut executor = Executor::new(&tree, &probe.registry, &mut kb).unwrap();
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
    assert_eq!(probe.take_ticks(), "", "`_successIf` held: the action is not ticked");
    assert_eq!(entry(&executor, "ran").as_deref(), Some("1"), "BT.CPP runs `_onSuccess` after a `_successIf` too");
}

#[test]
fn on_halted_runs_when_a_running_node_is_halted() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("guard", "SF"), ("long", "R")]);
    let tree = main_tree(
        r#"<Sequence><Script code="halted := 0"/>
             <ReactiveSequence><Action ID="guard"/><Action ID="long" _onHalted="halted += 1"/></ReactiveSequence>
           </Sequence>"#,
    );
    let mut executor = Executor::new(&tree, &probe.registry, &mut kb).unwrap();
    assert_eq!(run(&mut executor, &mut kb, 2), "RF");
    assert_eq!(probe.take_halts(), "long");
    assert_eq!(entry(&executor, "halted").as_deref(), Some("1"));
}

#[test]
fn precondition_asks_its_condition_only_while_its_child_is_not_running() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("long", "RRS")]);
    let tree = main_tree(
        r#"<Sequence><Script code="go := 1"/>
             <Precondition if="go == 1" else="RUNNING"><Sequence><Script code="go := 0"/><Action ID="long"/></Sequence></Precondition>
           </Sequence>"#,
    );
    let mut executor = Executor::new(&tree, &probe.registry, &mut kb).unwrap();
    // `go` is 0 after the first tick, but the child runs on until it finishes.
    assert_eq!(run(&mut executor, &mut kb, 3), "RRS");
    assert_eq!(probe.take_ticks(), "long long long");
}

#[test]
fn subtrees_see_the_outer_blackboard_through_their_ports() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[]);
    let tree = document(
        r#"<BehaviorTree ID="Main"><Sequence><Script code="target := 3"/><SubTree ID="Inner" goal="{target}" label="hi"/></Sequence></BehaviorTree>
           <BehaviorTree ID="Inner"><Script code="goal += 1; mine := label .. goal"/></BehaviorTree>"#,
    );
    let mut executor = Executor::new(&tree, &probe.registry, &mut kb).unwrap();
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
    assert_eq!(entry(&executor, "target").as_deref(), Some("4"));
    assert_eq!(entry(&executor, "mine"), None, "the SubTree's own entries stay in its scope");
    let inner = (0..executor.blackboard().scope_count() as u32).find(|&scope| executor.blackboard().get(scope, "mine").is_some());
    assert_eq!(executor.blackboard().get(inner.unwrap(), "mine"), Some(&Value::Str("hi4".into())));
}

#[test]
fn a_script_that_fails_at_run_time_fails_its_node_and_is_reported() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[]);
    let tree = main_tree(r#"<Fallback><Script code="x := missing + 1"/><Script code="recovered := 1"/></Fallback>"#);
    let mut executor = Executor::new(&tree, &probe.registry, &mut kb).unwrap();
    assert_eq!(run(&mut executor, &mut kb, 1), "S", "BT.CPP throws out of the tick; Umbra's node fails");
    let errors = executor.take_script_errors();
    assert_eq!(errors.len(), 1);
    assert_eq!((errors[0].tick, errors[0].script), (1, "code"));
    assert!(errors[0].message.contains("no blackboard entry `missing`"), "{}", errors[0].message);
    assert_eq!(entry(&executor, "x").as_deref(), None, "`x` exists but has no value");
    assert!(executor.take_script_errors().is_empty());
}

#[test]
fn a_run_refuses_scripts_that_do_not_parse_or_ports_it_cannot_use() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[]);
    let refusal = |tree: &str| Executor::<()>::new(&main_tree(tree), &probe.registry, &mut KnowledgeBase::new()).err().unwrap().to_string();
    let error = refusal(r#"<Script code="x := 1;"/>"#);
    assert!(error.contains("`code` \"x := 1;\": column 7: unexpected `;` at the end"), "{error}");
    let error = refusal(r#"<Precondition if="1" else="MAYBE"><AlwaysSuccess/></Precondition>"#);
    assert!(error.contains("expected SUCCESS, FAILURE, RUNNING or SKIPPED"), "{error}");
    let error = refusal(r#"<AlwaysSuccess _while="x >"/>"#);
    assert!(error.contains("`_while` \"x >\": column 4"), "{error}");
    let error = refusal(r#"<SetBlackboard value="1" output_key="{k}"/>"#);
    assert!(error.contains("without braces"), "{error}");
    let error = refusal("<Script/>");
    assert!(error.contains("`Script` needs its script in a `code` port"), "{error}");
    let _ = &mut kb;
}

#[test]
fn the_analysis_reports_script_syntax_and_the_blackboard_it_does_not_follow() {
    let tree = main_tree(r#"<Sequence><Script code="n := 1; m := n +"/><ScriptCondition code="n &gt; 0" _onSuccess="k := n"/></Sequence>"#);
    let catalogue = umbra_engine::exec::BehaviourCatalogue::new("a runtime without scripts of its own");
    let mut input = umbra_engine::analysis::AnalysisInput::new(&tree);
    input.behaviours = Some(&catalogue);
    let report = umbra_engine::analysis::analyze(&input);
    let syntax: Vec<_> = report.diagnostics.iter().filter(|d| d.code == Code::ScriptSyntax).collect();
    assert_eq!(syntax.len(), 1, "{:?}", report.diagnostics);
    assert_eq!(syntax[0].severity, Severity::Error);
    assert!(syntax[0].message.contains("column 17"), "{}", syntax[0].message);
    let blackboard: Vec<_> = report.diagnostics.iter().filter(|d| d.code == Code::BlackboardScript).collect();
    assert_eq!(blackboard.len(), 1, "the unparsable script says nothing of the blackboard");
    assert_eq!(blackboard[0].severity, Severity::Info);
    assert!(blackboard[0].message.starts_with("its scripts write `k` and read `n`"), "{}", blackboard[0].message);
    assert!(report.diagnostics.iter().all(|d| d.code != Code::OpaqueNode && d.code != Code::UnknownBehaviour), "{:?}", report.diagnostics);
}

#[test]
fn the_analysis_finds_fixed_conditions_and_entries_nothing_writes() {
    let tree = main_tree(
        r#"<Sequence>
          <Script code="battery := 50"/>
          <AlwaysSuccess name="skipped" _skipIf="true"/>
          <AlwaysSuccess name="never skipped" _skipIf="1 > 2"/>
          <ScriptCondition name="impossible" code="1 > 2"/>
          <Precondition name="closed" if="false" else="SKIPPED"><AlwaysSuccess/></Precondition>
          <AlwaysSuccess name="typo" _skipIf="batery &lt; 20 || battery &lt; 10"/>
          <AlwaysSuccess name="broken" _failureIf="'low'"/>
        </Sequence>"#,
    );
    let report = umbra_engine::analysis::analyze(&umbra_engine::analysis::AnalysisInput::new(&tree));
    let tree = tree.tree("Main").unwrap();
    let about = |label: &str| -> Vec<(Severity, Code, String)> {
        let id = tree.iter().find(|(_, node)| node.label.as_deref() == Some(label)).unwrap().0;
        report
            .diagnostics
            .iter()
            .filter(|d| d.node.as_ref().is_some_and(|node| node.node == id) && d.code != Code::BlackboardScript)
            .map(|d| (d.severity, d.code, d.message.clone()))
            .collect()
    };
    assert_eq!(
        about("skipped"),
        [(
            Severity::Warning,
            Code::DeadBranch,
            "`_skipIf` reads no blackboard entry and always holds: the node is always skipped and never ticked".to_owned()
        )]
    );
    assert!(about("never skipped").is_empty(), "a pre-condition that never holds changes nothing: {:?}", about("never skipped"));
    assert_eq!(about("impossible")[0].1, Code::UnsatisfiableGuard);
    assert!(
        about("closed")[0].2.ends_with("its child is never ticked: the node always returns its `else` status"),
        "{:?}",
        about("closed")
    );
    let typo = about("typo");
    assert_eq!(typo.len(), 1, "{typo:?}");
    assert_eq!(typo[0].1, Code::UnwrittenEntry);
    assert!(typo[0].2.starts_with("its scripts read `batery`, which no script or port"), "`battery` is written: {}", typo[0].2);
    let broken = about("broken");
    assert_eq!((broken[0].0, broken[0].1), (Severity::Error, Code::ScriptSyntax));
    assert!(broken[0].2.starts_with("`_failureIf` always fails when it runs: "), "{}", broken[0].2);
}

#[test]
fn skipped_nodes_are_passed_over_and_a_composite_of_skipped_children_is_skipped() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("a", "S"), ("b", "S")]);
    let tree = main_tree(
        r#"<Sequence><Script code="low := 1"/>
             <Fallback><Action ID="a" _skipIf="low == 1"/><Action ID="b" _skipIf="low == 1"/></Fallback>
             <Action ID="b" _skipIf="low == 0"/>
           </Sequence>"#,
    );
    let mut executor = Executor::new(&tree, &probe.registry, &mut kb).unwrap();
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
    assert_eq!(probe.take_ticks(), "b", "the fallback's children were skipped, so the fallback was");
    let skipped_fallback = executor.instances().find(|instance| instance.status == Some(umbra_engine::Status::Skipped));
    assert!(skipped_fallback.is_some());
    // Every child skipped: the root is skipped too.
    let tree = main_tree(r#"<Sequence><Action ID="a" _skipIf="1"/><Action ID="b" _while="0"/></Sequence>"#);
    let mut executor = Executor::new(&tree, &probe.registry, &mut kb).unwrap();
    assert_eq!(run(&mut executor, &mut kb, 1), "K");
}

#[test]
fn a_while_that_stops_holding_halts_the_running_node_and_skips_it() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("long", "R")]);
    let tree = main_tree(
        r#"<Sequence><Script code="go := 1; halted := 0"/>
             <ReactiveSequence>
               <Script code="go := go - 1"/>
               <Action ID="long" _while="go &gt;= 0" _onHalted="halted += 1"/>
             </ReactiveSequence>
           </Sequence>"#,
    );
    let mut executor = Executor::new(&tree, &probe.registry, &mut kb).unwrap();
    // Tick 1: go = 0, `long` runs. Tick 2: go = -1, `long` is halted and skipped; the reactive
    // sequence's other child succeeded, so it succeeds.
    assert_eq!(run(&mut executor, &mut kb, 2), "RS");
    assert_eq!(probe.take_halts(), "long");
    assert_eq!(entry(&executor, "halted").as_deref(), Some("1"));
}

#[test]
fn switch_ticks_the_matching_case_else_the_default_and_halts_the_case_it_leaves() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("one", "R"), ("two", "S"), ("other", "S")]);
    let tree = main_tree(
        r#"<Switch3 variable="{mode}" case_1="1" case_2="two" case_3="{third}">
             <Action ID="one"/><Action ID="two"/><Action ID="never"/><Action ID="other"/>
           </Switch3>"#,
    );
    let mut executor = Executor::new(&tree, &probe.registry, &mut kb).unwrap();
    // A real 1.0 prints as "1.000000", which BT.CPP reads as the integer 1 from its start.
    executor.blackboard_mut().set(Blackboard::ROOT, "mode", Value::Real(1.0));
    assert_eq!(run(&mut executor, &mut kb, 1), "R");
    executor.blackboard_mut().set(Blackboard::ROOT, "mode", Value::Str("two".into()));
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
    assert_eq!((probe.take_ticks().as_str(), probe.take_halts().as_str()), ("one two", "one"));
    // `case_3` reads a missing entry: it matches nothing, and the default runs.
    executor.blackboard_mut().set(Blackboard::ROOT, "mode", Value::Str("three".into()));
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
    assert_eq!(probe.take_ticks(), "other");
    let error = Executor::<()>::new(&main_tree(r#"<Switch2 variable="x" case_1="1"><AlwaysSuccess/></Switch2>"#), &probe.registry, &mut kb)
        .err()
        .unwrap()
        .to_string();
    assert!(error.contains("`Switch2` needs 3 children (2 cases and the default), not 1"), "{error}");
}

#[test]
fn run_once_runs_its_child_to_the_end_once_then_skips_or_repeats_the_status() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("setup", "RF")]);
    let skipping = main_tree(r#"<Sequence><RunOnce><Action ID="setup"/></RunOnce><AlwaysSuccess/></Sequence>"#);
    let mut executor = Executor::new(&skipping, &probe.registry, &mut kb).unwrap();
    assert_eq!(run(&mut executor, &mut kb, 4), "RFSS", "SKIPPED once done: the sequence goes on");
    assert_eq!(probe.take_ticks(), "setup setup");
    let probe = Probe::new(&[("setup", "F")]);
    let repeating = main_tree(r#"<RunOnce then_skip="false"><Action ID="setup"/></RunOnce>"#);
    let mut executor = Executor::new(&repeating, &probe.registry, &mut kb).unwrap();
    assert_eq!(run(&mut executor, &mut kb, 3), "FFF");
    assert_eq!(probe.take_ticks(), "setup");
}
