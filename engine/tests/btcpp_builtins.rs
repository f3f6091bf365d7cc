//! BehaviorTree.CPP's built-in controls and decorators, its nodes about entries and its timers,
//! executed with BT.CPP 4's semantics (the differential harness checks them against BT.CPP
//! itself; these pin the cases by hand, and what the harness cannot compare), and the BT.CPP
//! features a run still refuses.

#![allow(clippy::unwrap_used)]

mod common;

use common::{Probe, run};
use umbra_engine::blackboard::{Blackboard, Value};
use umbra_engine::exec::Executor;
use umbra_engine::format::btcpp::NoIncludes;
use umbra_engine::format::{TreeFormat, read_document};
use umbra_engine::tree::LeafCall;
use umbra_engine::tree::build::{NodeSpec, action, named_condition, reactive_fallback, sequence};
use umbra_engine::{KnowledgeBase, Limits, NodeKind, Status, TreeDocument};

/// The executor of a BT.CPP 4 tree `body`, its leaves played by `probe`.
fn btcpp_executor(body: &str, probe: &Probe, kb: &mut KnowledgeBase) -> Executor<()> {
    let xml = format!(r#"<root BTCPP_format="4" main_tree_to_execute="M"><BehaviorTree ID="M">{body}</BehaviorTree></root>"#);
    let read = read_document(&xml, None, TreeFormat::BtCppXml, &mut NoIncludes, &Limits::default()).unwrap();
    Executor::new(&read.document, &probe.registry, kb).unwrap()
}

fn root_value(executor: &Executor<()>, key: &str) -> Option<Value> {
    executor.blackboard().get(Blackboard::ROOT, key).cloned()
}

fn control(name: &str, children: impl IntoIterator<Item = NodeSpec>) -> NodeSpec {
    NodeSpec::new(NodeKind::CustomControl(LeafCall::new(name, &[]))).with_children(children)
}

fn decorator(name: &str, child: NodeSpec) -> NodeSpec {
    NodeSpec::new(NodeKind::CustomDecorator(LeafCall::new(name, &[]))).with_children([child])
}

#[test]
fn if_then_else_asks_its_condition_once_and_runs_the_branch_it_picked() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("cond", "SF"), ("then", "RRS"), ("else", "S")]);
    let mut executor = probe.executor(control("IfThenElse", [action("cond", &[]), action("then", &[]), action("else", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 3), "RRS");
    assert_eq!(probe.take_ticks(), "cond then then then", "not reactive: the condition is not asked again while `then` runs");
    assert_eq!(run(&mut executor, &mut kb, 1), "S");
    assert_eq!(probe.take_ticks(), "cond else");
}

#[test]
fn if_then_else_without_an_else_keeps_a_failed_action_condition_failed_as_bt_cpp_does() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("cond", "FS"), ("then", "S")]);
    let mut executor = probe.executor(control("IfThenElse", [action("cond", &[]), action("then", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 3), "FFF");
    assert_eq!(probe.take_ticks(), "cond", "BT.CPP does not reset the failed condition: it answers FAILURE without running");
    // A condition node is asked every time.
    let mut probe = Probe::new(&[("then", "S")]);
    let asked = std::rc::Rc::new(std::cell::Cell::new(0));
    let count = asked.clone();
    probe.registry.register_condition_fn("never", move |_| {
        count.set(count.get() + 1);
        false
    });
    let mut executor = probe.executor(control("IfThenElse", [named_condition("never", &[]), action("then", &[])]), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "FF");
    assert_eq!(asked.get(), 2);
}

#[test]
fn while_do_else_is_reactive_and_halts_the_branch_it_leaves() {
    let mut kb = KnowledgeBase::new();
    let mut probe = Probe::new(&[("then", "R"), ("else", "R")]);
    let open = std::rc::Rc::new(std::cell::Cell::new(true));
    let flag = open.clone();
    probe.registry.register_condition_fn("door_open", move |_| flag.get());
    let tree = control("WhileDoElse", [named_condition("door_open", &[]), action("then", &[]), action("else", &[])]);
    let mut executor = probe.executor(tree, &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "RR");
    assert_eq!(probe.take_ticks(), "then then");
    open.set(false);
    assert_eq!(run(&mut executor, &mut kb, 1), "R");
    assert_eq!((probe.take_ticks().as_str(), probe.take_halts().as_str()), ("else", "then"));
}

#[test]
fn keep_running_until_failure_runs_until_its_child_fails() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("a", "SRSF")]);
    let mut executor = probe.executor(decorator("KeepRunningUntilFailure", action("a", &[])), &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 4), "RRRF");
}

#[test]
fn built_ins_inside_reactive_parents_are_halted_like_any_control() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("a", "R"), ("guard", "FS")]);
    let tree = reactive_fallback([action("guard", &[]), decorator("KeepRunningUntilFailure", action("a", &[]))]);
    let mut executor = probe.executor(tree, &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "RS");
    assert_eq!(probe.take_halts(), "a");
}

#[test]
fn a_run_refuses_broken_scripts_and_built_ins_it_does_not_execute_naming_them() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[]);
    let mut guarded = sequence([action("a", &[])]).build();
    let root = guarded.root().unwrap();
    guarded.get_mut(root).unwrap().metadata.insert("btcpp:_skipIf".to_owned(), "battery <".to_owned());
    let error = Executor::<()>::new(&TreeDocument::single("Main", guarded), &probe.registry, &mut kb).err().unwrap().to_string();
    assert!(error.contains("`_skipIf` \"battery <\": column 10: expected an operand"), "{error}");
    // Groot's interactive `ManualSelector` (BT.CPP 4.8 does not register it either).
    let manual = control("ManualSelector", [action("a", &[]), action("b", &[]), action("c", &[])]).build();
    let error = Executor::<()>::new(&TreeDocument::single("Main", manual), &probe.registry, &mut kb).err().unwrap().to_string();
    assert!(error.contains("`ManualSelector` is a node type of another tool that Umbra keeps but cannot execute"), "{error}");
    let misplaced = decorator("IfThenElse", action("a", &[])).build();
    let error = Executor::<()>::new(&TreeDocument::single("Main", misplaced), &probe.registry, &mut kb).err().unwrap().to_string();
    assert!(error.contains("`IfThenElse` is a node type of another tool"), "a control's name on a decorator is not the built-in: {error}");
    let lonely = control("IfThenElse", [action("a", &[])]).build();
    let error = Executor::<()>::new(&TreeDocument::single("Main", lonely), &probe.registry, &mut kb).err().unwrap().to_string();
    assert!(error.contains("`IfThenElse` needs 2 or 3 children, not 1"), "{error}");
}

#[test]
fn a_loop_takes_its_elements_out_of_the_text_in_its_queue_entry() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("a", "S")]);
    let body = r#"<Sequence>
        <LoopInt queue="{q}" value="{v}"><a/></LoopInt>
        <LoopInt queue="{q}" value="{w}" if_empty="FAILURE"><a/></LoopInt>
      </Sequence>"#;
    let mut executor = btcpp_executor(body, &probe, &mut kb);
    executor.blackboard_mut().set(Blackboard::ROOT, "q", Value::Str("1;2".to_owned()));
    assert_eq!(executor.tick_kb(&mut kb), Status::Running);
    assert_eq!((root_value(&executor, "v"), root_value(&executor, "q")), (Some(Value::Int(1)), Some(Value::Str("2".to_owned()))));
    assert_eq!(run(&mut executor, &mut kb, 2), "RF", "the second loop finds the queue the first one emptied, as in BT.CPP");
    assert_eq!(root_value(&executor, "v"), Some(Value::Int(2)));
    assert_eq!(root_value(&executor, "w"), None, "declared by its port, never written");

    executor.blackboard_mut().set(Blackboard::ROOT, "q", Value::Int(5));
    assert_eq!(executor.tick_kb(&mut kb), Status::Failure);
    let errors = executor.take_script_errors();
    assert_eq!(errors[0].message, "the queue entry `q` holds the integer 5, not a text of elements separated by `;`");
}

#[test]
fn a_loop_value_of_another_type_than_its_entry_fails_the_loop() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("a", "S")]);
    let body = r#"<Sequence><Script code="v := 1"/><LoopDouble queue="2.5" value="{v}"><a/></LoopDouble></Sequence>"#;
    let mut executor = btcpp_executor(body, &probe, &mut kb);
    assert_eq!(executor.tick_kb(&mut kb), Status::Failure, "BT.CPP throws: a real that is no integer into an integer entry");
    assert_eq!(executor.take_script_errors()[0].script, "value");
    assert_eq!(probe.take_ticks(), "");
}

#[test]
fn unset_blackboard_removes_only_an_entry_of_its_own_scope() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[]);
    let xml = r#"<root BTCPP_format="4" main_tree_to_execute="M">
      <BehaviorTree ID="M"><Sequence>
        <Script code="kept := 1; gone := 2"/>
        <SubTree ID="Inner" alias="{kept}"/>
        <UnsetBlackboard key="gone"/>
      </Sequence></BehaviorTree>
      <BehaviorTree ID="Inner"><Sequence><Script code="own := 3"/><UnsetBlackboard key="alias"/><UnsetBlackboard key="own"/></Sequence></BehaviorTree>
    </root>"#;
    let read = read_document(xml, None, TreeFormat::BtCppXml, &mut NoIncludes, &Limits::default()).unwrap();
    let mut executor = Executor::new(&read.document, &probe.registry, &mut kb).unwrap();
    assert_eq!(executor.tick_kb(&mut kb), Status::Success);
    let root: Vec<&str> = executor.blackboard().entries(Blackboard::ROOT).map(|(key, _)| key).collect();
    assert_eq!(root, ["kept"], "a remapped key is the parent's: the SubTree's UnsetBlackboard leaves it");
    assert_eq!(executor.blackboard().entries(1).count(), 0, "the SubTree's own entry is gone");
}

#[test]
fn entry_updated_nodes_see_every_value_stored_since_they_last_looked() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("a", "R")]);
    let body = r#"<ReactiveSequence><WasEntryUpdated entry="n"/><a/></ReactiveSequence>"#;
    let mut executor = btcpp_executor(body, &probe, &mut kb);
    assert_eq!(executor.tick_kb(&mut kb), Status::Failure, "no such entry");
    executor.blackboard_mut().set(Blackboard::ROOT, "n", Value::Int(0));
    assert_eq!(run(&mut executor, &mut kb, 2), "RF", "updated once, then not again");
    executor.blackboard_mut().set(Blackboard::ROOT, "n", Value::Int(0));
    assert_eq!(run(&mut executor, &mut kb, 1), "R", "the same value stored again is an update");
    assert_eq!(probe.take_halts(), "a");
}

#[test]
fn sleep_delay_and_timeout_measure_the_executors_clock() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("a", "R"), ("b", "S")]);
    let mut executor = btcpp_executor(r#"<Sequence><Sleep msec="50"/><b/></Sequence>"#, &probe, &mut kb);
    executor.set_tick_period_msec(20);
    assert_eq!(run(&mut executor, &mut kb, 4), "RRRS", "ticks at 0, 20, 40 and 60 ms");
    assert_eq!(executor.clock_msec(), 60);

    let mut executor = btcpp_executor(r#"<Delay delay_msec="{wait}"><b/></Delay>"#, &probe, &mut kb);
    executor.blackboard_mut().set(Blackboard::ROOT, "wait", Value::Int(100));
    let at = |executor: &mut Executor<()>, kb: &mut KnowledgeBase, msec| executor.tick_at_msec(kb, &mut (), msec).letter();
    let statuses: String = [1000, 1099, 1100].into_iter().map(|msec| at(&mut executor, &mut kb, msec)).collect();
    assert_eq!(statuses, "RRS", "the caller's clock, from the tick the delay started at");
    assert_eq!(at(&mut executor, &mut kb, 5), 'R', "a clock that goes back counts as the last tick's time: the delay starts again");

    executor.blackboard_mut().set(Blackboard::ROOT, "wait", Value::Str("soon".to_owned()));
    executor.reset(&mut kb, &mut ());
    executor.blackboard_mut().set(Blackboard::ROOT, "wait", Value::Str("soon".to_owned()));
    assert_eq!(executor.tick_kb(&mut kb), Status::Failure);
    assert_eq!(executor.take_script_errors()[0].message, "the entry `wait` holds \"soon\", not a number of milliseconds");

    let mut executor = btcpp_executor(r#"<Timeout msec="30"><a/></Timeout>"#, &probe, &mut kb);
    executor.set_tick_period_msec(10);
    assert_eq!(run(&mut executor, &mut kb, 4), "RRRF", "the child runs at 0, 10 and 20 ms; at 30 it is halted");
    assert_eq!(probe.take_halts(), "a");
}

#[test]
fn parallel_all_waits_for_every_child_and_counts_failures() {
    let mut kb = KnowledgeBase::new();
    let probe = Probe::new(&[("a", "F"), ("b", "RS"), ("c", "S")]);
    let mut executor = btcpp_executor(r#"<ParallelAll max_failures="2"><a/><b/><c/></ParallelAll>"#, &probe, &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 2), "RS", "one failure of the two allowed");
    assert_eq!(probe.take_ticks(), "a b c b", "a finished child is not ticked again");
    let probe = Probe::new(&[("a", "F"), ("b", "F")]);
    let mut executor = btcpp_executor(r#"<ParallelAll max_failures="-1"><a/><b/></ParallelAll>"#, &probe, &mut kb);
    assert_eq!(run(&mut executor, &mut kb, 1), "F", "-1: as many failures as children");
    let document = read_document(
        r#"<root BTCPP_format="4" main_tree_to_execute="M"><BehaviorTree ID="M"><ParallelAll max_failures="3"><a/><b/></ParallelAll></BehaviorTree></root>"#,
        None,
        TreeFormat::BtCppXml,
        &mut NoIncludes,
        &Limits::default(),
    )
    .unwrap()
    .document;
    let error = Executor::<()>::new(&document, &probe.registry, &mut kb).err().unwrap().to_string();
    assert!(error.contains("`max_failures` is 3, more than the 2 children: `ParallelAll` could never fail"), "{error}");
}

#[test]
fn registered_leaves_read_and_write_the_blackboard_through_their_ports() {
    let mut kb = KnowledgeBase::new();
    let mut probe = Probe::new(&[]);
    probe.registry.register_action_fn("MoveTo", |ctx| {
        let Some(Value::Real(goal)) = ctx.input("goal") else { return Status::Failure };
        let speed = ctx.input("speed").map(|speed| speed.to_string());
        match ctx.set_output("reached", Value::Real(goal * 2.0)) {
            Ok(()) if speed.as_deref() == Some("fast") => Status::Success,
            _ => Status::Failure,
        }
    });
    probe
        .registry
        .register_condition_fn("Near", |ctx| ctx.input("distance").and_then(|distance| distance.to_real().ok()).is_some_and(|d| d < 1.0));
    let xml = r#"<root BTCPP_format="4" main_tree_to_execute="M">
      <BehaviorTree ID="M"><Sequence>
        <Script code="target := 1.5; d := 0.5"/>
        <SubTree ID="Go" goal="{target}" result="{arrived}"/>
        <Near distance="{d}"/>
        <MoveTo goal="{target}" speed="slow" reached="out"/>
      </Sequence></BehaviorTree>
      <BehaviorTree ID="Go"><MoveTo goal="{goal}" speed="fast" reached="{result}"/></BehaviorTree>
    </root>"#;
    let read = read_document(xml, None, TreeFormat::BtCppXml, &mut NoIncludes, &Limits::default()).unwrap();
    let mut executor = Executor::new(&read.document, &probe.registry, &mut kb).unwrap();
    assert_eq!(executor.tick_kb(&mut kb), Status::Failure, "the last MoveTo's `reached` names no entry");
    assert_eq!(root_value(&executor, "arrived"), Some(Value::Real(3.0)), "written through the SubTree's remapped port");
}
