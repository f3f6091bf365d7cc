//! BehaviorTree.CPP parity, checked by BehaviorTree.CPP itself: random trees over the built-in
//! controls and decorators both runtimes have, ticked with the same scripted leaves in Umbra and
//! in BT.CPP 4.8.2 (`behaviortreepy`), compared per tick (root status, every leaf return and
//! halt, in order). Needs `python3` with `behaviortreepy` (installed by `scripts/test.sh`);
//! without it the test says so and passes, except in CI, where it fails.

#![allow(clippy::unwrap_used, clippy::print_stderr)]

use umbra_tests::btcpp_oracle::{
    Case, Family, MAX_EVENTS_PER_TICK, generate, oracle_available, run_in_btcpp, run_in_umbra, umbra_tick_ends_at_budget,
};

/// Seeds per family in the ordinary test run; `UMBRA_BTCPP_SEEDS` asks for more
/// (`scripts/btcpp-parity.sh`).
fn seeds() -> u64 {
    std::env::var("UMBRA_BTCPP_SEEDS").ok().and_then(|seeds| seeds.parse().ok()).unwrap_or(300)
}

fn oracle_or_skip() -> bool {
    if oracle_available() {
        return true;
    }
    assert!(std::env::var_os("CI").is_none(), "CI must have behaviortreepy (pip install behaviortreepy==0.1.4)");
    eprintln!("SKIPPED: python3 with behaviortreepy is not installed (pip install behaviortreepy==0.1.4)");
    false
}

/// The first tick where the traces differ, shown with both traces and the XML.
fn divergence(case: &Case, umbra: &[Vec<String>], btcpp: &[Vec<String>]) -> Option<String> {
    let tick = umbra.iter().zip(btcpp).position(|(a, b)| a != b)?;
    Some(format!(
        "seed {}: tick {}\n  umbra: {:?}\n  btcpp: {:?}\n  actions {:?} conditions {:?}\n{}",
        case.seed,
        tick + 1,
        umbra[tick],
        btcpp[tick],
        case.actions,
        case.conditions,
        case.xml
    ))
}

/// What a family's comparison found.
struct Compared {
    cases: usize,
    divergences: Vec<String>,
    /// Trees where a BT.CPP tick never ended and Umbra's ended at its re-tick budget, RUNNING
    /// (the intended difference "a tick always ends").
    endless: usize,
    /// Scripts family: trees with a tick Umbra ended at its re-tick budget, not sent to BT.CPP
    /// (a tick that loops through scripts alone would never end, and the oracle can stop only
    /// ticks that pass its scripted leaves).
    not_sent: usize,
    /// Wall-clock seconds BT.CPP (the oracle process, start-up included) and Umbra took.
    btcpp_secs: f64,
    umbra_secs: f64,
}

fn compare(family: Family) -> Compared {
    let mut cases: Vec<Case> = (0..seeds()).map(|seed| generate(seed, family)).collect();
    let generated = cases.len();
    if family.scripted() {
        cases.retain(|case| umbra_tick_ends_at_budget(case).is_none());
    }
    let started = std::time::Instant::now();
    let btcpp = run_in_btcpp(&cases);
    let btcpp_secs = started.elapsed().as_secs_f64();
    let started = std::time::Instant::now();
    let umbra: Vec<_> = cases.iter().map(run_in_umbra).collect();
    let umbra_secs = started.elapsed().as_secs_f64();
    let not_sent = generated - cases.len();
    let mut compared = Compared { cases: cases.len(), divergences: Vec::new(), endless: 0, not_sent, btcpp_secs, umbra_secs };
    for ((case, theirs), ours) in cases.iter().zip(btcpp).zip(umbra) {
        let theirs = theirs.unwrap_or_else(|error| panic!("BT.CPP refuses seed {}: {error}\n{}", case.seed, case.xml));
        let ours = ours.unwrap_or_else(|error| panic!("Umbra refuses seed {}: {error}", case.seed));
        let ended = theirs.ticks.len();
        if let Some(error) = &theirs.tick_error {
            compared.divergences.push(format!("seed {}: BT.CPP threw at {error}\n{}", case.seed, case.xml));
        } else if let Some(divergence) = divergence(case, &ours[..ended], &theirs.ticks) {
            compared.divergences.push(divergence);
        } else if let Some(tick) = theirs.endless_tick {
            let umbra_tick = &ours[tick - 1];
            if umbra_tick.len() > MAX_EVENTS_PER_TICK && umbra_tick.last().is_some_and(|root| root == "root:R") {
                compared.endless += 1;
            } else {
                compared
                    .divergences
                    .push(format!("seed {}: tick {tick} never ends in BT.CPP, but in Umbra: {:?}\n{}", case.seed, umbra_tick, case.xml));
            }
        }
    }
    compared
}

/// Compares `family` and requires every tree to tick as in BT.CPP (`what` names the trees),
/// except trees with one of the `intended` elements (`<SkipUnlessUpdated`), an intended
/// difference (`why`).
fn assert_family_ticks_as_in_btcpp(family: Family, what: &str, intended: &[&str], why: &str) {
    if !oracle_or_skip() {
        return;
    }
    let Compared { cases, divergences, endless, not_sent, btcpp_secs, umbra_secs } = compare(family);
    let unexplained: Vec<&String> =
        divergences.iter().filter(|divergence| !intended.iter().any(|element| divergence.contains(element))).collect();
    eprintln!(
        "{} of {cases} {what} diverge{}; {endless} have a tick that never ends in BT.CPP and ends RUNNING in Umbra; {not_sent} more end a tick at Umbra's re-tick budget and were not sent to BT.CPP; {:.0} trees/s through BT.CPP (one Python process), {:.0} trees/s through Umbra",
        unexplained.len(),
        if intended.is_empty() {
            String::new()
        } else {
            format!(" ({} more, each with {}: {why})", divergences.len() - unexplained.len(), intended.join(" or "))
        },
        cases as f64 / btcpp_secs,
        cases as f64 / umbra_secs,
    );
    for divergence in unexplained.iter().take(5) {
        eprintln!("{divergence}\n");
    }
    assert!(unexplained.is_empty(), "{} of {cases} {what} tick differently from BT.CPP", unexplained.len());
}

#[test]
fn controls_and_decorators_tick_as_in_btcpp() {
    assert_family_ticks_as_in_btcpp(Family::ControlsAndDecorators, "trees", &[], "");
}

/// BT.CPP's IfThenElse, WhileDoElse and KeepRunningUntilFailure among the controls and
/// decorators above: Umbra executes them as BT.CPP does.
#[test]
fn bt_cpp_built_ins_tick_as_in_btcpp() {
    assert_family_ticks_as_in_btcpp(Family::Builtins, "trees with BT.CPP built-ins", &[], "");
}

/// BT.CPP's scripting nodes and pre- and post-condition attributes: the same ticks and the same
/// root blackboard after every tick.
#[test]
fn bt_cpp_scripts_run_as_in_btcpp() {
    assert_family_ticks_as_in_btcpp(Family::Scripts, "trees with BT.CPP scripts", &[], "");
}

/// BT.CPP's AsyncSequence, AsyncFallback, ParallelAll, loops and nodes about entries among the
/// scripting nodes: the same ticks and the same root blackboard after every tick — except where
/// a `SkipUnlessUpdated` or `WaitValueUpdate` is halted while its child runs (ARCHITECTURE.md,
/// "BehaviorTree.CPP: intended differences"; pinned by
/// `a_halted_entry_updated_decorator_halts_its_child_in_umbra`): every tree that ticks
/// differently has one.
#[test]
fn bt_cpp_entry_nodes_tick_as_in_btcpp() {
    assert_family_ticks_as_in_btcpp(
        Family::Entries,
        "trees with BT.CPP's loops, entry nodes, async controls and ParallelAll",
        &["<SkipUnlessUpdated", "<WaitValueUpdate"],
        "BT.CPP halts it without halting its child",
    );
}

/// The entry-updated decorators' difference, pinned on both sides: when a reactive fallback
/// halts a `SkipUnlessUpdated` whose child runs, BT.CPP 4.8.2 forgets that the child runs but
/// does not halt it (the action is never told to stop); Umbra halts it, as every other
/// decorator does.
#[test]
fn a_halted_entry_updated_decorator_halts_its_child_in_umbra() {
    if !oracle_or_skip() {
        return;
    }
    let xml = r#"<root BTCPP_format="4" main_tree_to_execute="M"><BehaviorTree ID="M"><Sequence>
        <Script code="n := 0"/>
        <ReactiveFallback><A1/><SkipUnlessUpdated entry="n"><A2/></SkipUnlessUpdated></ReactiveFallback>
      </Sequence></BehaviorTree></root>"#;
    let case = Case::from_xml(xml, &[("A1", &["F", "R"]), ("A2", &["RRR"])], 2);
    let theirs = run_in_btcpp(std::slice::from_ref(&case)).remove(0).unwrap().ticks;
    let ours = run_in_umbra(&case).unwrap();
    assert_eq!(theirs[0], ours[0], "the first tick starts A2 in both");
    assert_eq!(theirs[1], ["A1:R", "root:R", "bb:n=0"], "BT.CPP leaves A2 running, unhalted");
    assert_eq!(ours[1], ["A1:R", "A2:halt", "root:R", "bb:n=0"], "Umbra halts it");
}

/// With Parallel the runtimes differ by design (ARCHITECTURE.md, "BehaviorTree.CPP: intended
/// differences"): every tree that ticks differently has a Parallel, and the trees without one
/// tick alike.
#[test]
fn trees_with_parallel_differ_only_where_a_parallel_is() {
    if !oracle_or_skip() {
        return;
    }
    let Compared { cases, divergences, endless, .. } = compare(Family::WithParallel);
    eprintln!(
        "{} of {cases} trees with parallels diverge (the intended Alg 10 difference); {endless} have a tick that never ends in BT.CPP",
        divergences.len()
    );
    let without_parallel: Vec<&String> = divergences.iter().filter(|divergence| !divergence.contains("<Parallel")).collect();
    assert!(without_parallel.is_empty(), "trees without a Parallel tick differently: {}", without_parallel[0]);
}

/// The Parallel difference, pinned on both sides: BT.CPP 4.8.2 remembers which children
/// finished and never ticks them again, and decides as soon as a child reaches the threshold;
/// Umbra's Parallel (thesis Alg 10, corrected) ticks every child that is not paused on every
/// tick and decides after all of them.
#[test]
fn parallel_follows_alg_10_where_btcpp_remembers_finished_children() {
    use umbra_tests::btcpp_oracle::Case;
    if !oracle_or_skip() {
        return;
    }
    let case = |threshold: u32, second: &str| {
        let mut tree = umbra_engine::Tree::with_root(umbra_engine::NodeKind::Parallel { success_threshold: threshold });
        for name in ["A1", "A2"] {
            let leaf = umbra_engine::Node::new(umbra_engine::NodeKind::Action(umbra_engine::tree::LeafCall::new(name, &[])));
            tree.0.insert(umbra_engine::tree::Position::append(tree.1), leaf).unwrap();
        }
        let document = umbra_engine::TreeDocument::single("Main", tree.0);
        let xml =
            umbra_engine::format::write_document(&document, umbra_engine::format::TreeFormat::BtCppXml, &umbra_engine::Limits::default())
                .unwrap();
        let actions = [("A1".to_owned(), vec!["S".to_owned()]), ("A2".to_owned(), vec![second.to_owned()])].into();
        Case { seed: 0, document, xml, actions, conditions: std::collections::BTreeMap::new(), ticks: 3, main: None }
    };
    // Both must succeed; A1 succeeds at once, A2 after three ticks.
    let both = case(2, "RRS");
    // One suffices; A1 succeeds at once.
    let first = case(1, "RRS");
    let btcpp = run_in_btcpp(&[both, first]);
    let (both, first) = (case(2, "RRS"), case(1, "RRS"));
    let strings =
        |ticks: &[&[&str]]| -> Vec<Vec<String>> { ticks.iter().map(|tick| tick.iter().map(|e| (*e).to_owned()).collect()).collect() };
    assert_eq!(&btcpp[0].as_ref().unwrap().ticks, &strings(&[&["A1:S", "A2:R", "root:R"], &["A2:R", "root:R"], &["A2:S", "root:S"]]));
    assert_eq!(
        run_in_umbra(&both).unwrap(),
        strings(&[&["A1:S", "A2:R", "root:R"], &["A1:S", "A2:R", "root:R"], &["A1:S", "A2:S", "root:S"]])
    );
    assert_eq!(&btcpp[1].as_ref().unwrap().ticks, &strings(&[&["A1:S", "root:S"], &["A1:S", "root:S"], &["A1:S", "root:S"]]));
    assert_eq!(
        run_in_umbra(&first).unwrap(),
        strings(&[&["A1:S", "A2:R", "A2:halt", "root:S"], &["A1:S", "A2:R", "A2:halt", "root:S"], &["A1:S", "A2:R", "A2:halt", "root:S"]])
    );
}

/// Every file of the shared BehaviorTree.CPP test data that both runtimes can tick (no
/// `<include>`, leaves only Umbra can execute), with each action running one tick and then
/// succeeding and each condition alternating: the same traces — and BT.CPP loads the file as
/// `umbra tree upgrade` writes it and ticks it as the original. The files Umbra cannot execute
/// yet (scripts, BT.CPP built-ins it keeps as custom nodes) are counted and named.
#[test]
fn shared_btcpp_files_tick_as_in_btcpp() {
    if !oracle_or_skip() {
        return;
    }
    let Some(dir) = umbra_tests::shared_testdata("btcpp") else { return };
    let mut files: Vec<std::path::PathBuf> = Vec::new();
    let mut pending = vec![dir];
    while let Some(dir) = pending.pop() {
        for entry in std::fs::read_dir(&dir).unwrap().map(Result::unwrap) {
            let path = entry.path();
            if path.is_dir() {
                pending.push(path);
            } else if path.extension().is_some_and(|extension| extension == "xml") {
                files.push(path);
            }
        }
    }
    files.sort();
    let mut cases = Vec::new();
    let mut not_compared = Vec::new();
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let case = match shared_file_case(path, &name) {
            Ok(case) => case,
            Err(reason) => {
                not_compared.push(format!("{name}: {reason}"));
                continue;
            }
        };
        cases.push((name, case));
    }
    // Each file as it is, then as `umbra tree upgrade` writes it (BT.CPP 4 in Umbra's layout).
    let limits = umbra_engine::Limits::default();
    let as_is = cases.iter().map(|(_, case)| case.xml.clone());
    let upgraded = cases.iter().map(|(_, case)| {
        umbra_engine::format::btcpp::export_xml(&umbra_engine::format::btcpp::upgrade(&case.document).0, &limits).unwrap()
    });
    let both: Vec<Case> = cases
        .iter()
        .cycle()
        .zip(as_is.chain(upgraded))
        .map(|((_, case), xml)| Case {
            document: case.document.clone(),
            xml,
            actions: case.actions.clone(),
            conditions: case.conditions.clone(),
            main: case.main.clone(),
            ..*case
        })
        .collect();
    let mut btcpp = run_in_btcpp(&both);
    let btcpp_upgraded = btcpp.split_off(cases.len());
    let mut compared = 0;
    let mut refused = Vec::new();
    let mut throwing = Vec::new();
    for (((name, case), theirs), upgraded) in cases.iter().zip(btcpp).zip(btcpp_upgraded) {
        let theirs = match theirs {
            Ok(theirs) => theirs,
            Err(error) => {
                refused.push(format!("{name}: {error}"));
                continue;
            }
        };
        let ours = run_in_umbra(case).unwrap();
        assert!(divergence(case, &ours, &theirs.ticks).is_none(), "{name}: {}", divergence(case, &ours, &theirs.ticks).unwrap());
        // Where BT.CPP throws out of a tick (a script's run-time error), Umbra's node fails and
        // the tick reports the script error.
        if let Some(error) = &theirs.tick_error {
            let tick = &ours[theirs.ticks.len()];
            assert!(tick.iter().any(|event| event.starts_with("error:")), "{name}: BT.CPP threw at {error}; Umbra's tick: {tick:?}");
            throwing.push(format!("{name}: {error}"));
        }
        let upgraded = upgraded.unwrap_or_else(|error| panic!("{name}: BT.CPP refuses `umbra tree upgrade`'s output: {error}"));
        assert_eq!(
            (&upgraded.ticks, &upgraded.tick_error),
            (&theirs.ticks, &theirs.tick_error),
            "{name}: BT.CPP ticks the upgraded file differently"
        );
        compared += 1;
    }
    eprintln!(
        "{compared} of {} shared BT.CPP files tick identically (of them, BT.CPP throws out of a tick where Umbra's script fails: {throwing:#?}); not compared tick by tick: {not_compared:#?}; BT.CPP refuses: {refused:#?}",
        files.len()
    );
    assert!(compared > 0, "no shared file could be compared");
}

/// The harness case of a shared BT.CPP file: each action runs one tick and then succeeds, each
/// condition alternates; or why the file cannot be compared.
fn shared_file_case(path: &std::path::Path, name: &str) -> Result<Case, String> {
    use std::collections::BTreeMap;
    use umbra_engine::format::btcpp::NoIncludes;
    use umbra_engine::format::{TreeFormat, read_document};
    let xml = std::fs::read_to_string(path).unwrap();
    let Ok(read) = read_document(&xml, Some(name), TreeFormat::BtCppXml, &mut NoIncludes, &umbra_engine::Limits::default()) else {
        return Err("does not read without its includes".to_owned());
    };
    let (mut actions, mut conditions) = (BTreeMap::new(), BTreeMap::new());
    for (_, node) in read.document.trees.values().flat_map(umbra_engine::Tree::iter) {
        let reads_clock = match &node.kind {
            umbra_engine::NodeKind::Timeout { .. } => true,
            umbra_engine::NodeKind::Action(call) | umbra_engine::NodeKind::CustomDecorator(call) => {
                ["Sleep", "Delay", "Timeout"].contains(&call.name.as_str())
            }
            _ => false,
        };
        if reads_clock {
            return Err("measures time (Sleep, Delay and Timeout are compared on the wall clock, below)".to_owned());
        }
        if umbra_engine::exec::executes_builtin(&node.kind) {
            continue;
        }
        match &node.kind {
            umbra_engine::NodeKind::Action(call) if ["AlwaysSuccess", "AlwaysFailure"].contains(&call.name.as_str()) => {}
            // A BT.CPP built-in leaf Umbra does not execute as BT.CPP does: BT.CPP would run its
            // own, not a scripted leaf.
            umbra_engine::NodeKind::Action(call) | umbra_engine::NodeKind::NamedCondition(call)
                if umbra_engine::format::btcpp::is_builtin_node_type(&call.name) =>
            {
                return Err(format!("uses BT.CPP's `{}`, which Umbra does not execute as BT.CPP does yet", call.name));
            }
            umbra_engine::NodeKind::Action(call) => {
                actions.insert(call.name.clone(), vec!["RS".to_owned()]);
            }
            umbra_engine::NodeKind::NamedCondition(call) => {
                conditions.insert(call.name.clone(), "SF".to_owned());
            }
            _ => {}
        }
    }
    // Files of several trees without `main_tree_to_execute` run as BT.CPP's examples run them:
    // `createTree("MainTree")` (else the first tree).
    let main = read.document.main_tree_name().is_none().then(|| {
        if read.document.trees.contains_key("MainTree") {
            "MainTree".to_owned()
        } else {
            read.document.trees.keys().next().cloned().unwrap_or_default()
        }
    });
    let case = Case { seed: 0, document: read.document, xml, actions, conditions, ticks: 6, main };
    run_in_umbra(&case).map_err(|error| error.lines().skip(1).map(str::trim).collect::<Vec<_>>().join("; "))?;
    Ok(case)
}

/// SubTree blackboards as BT.CPP 4 makes them: remapped ports (`{key}`, `{=}`), literal ports,
/// `_autoremap`, private `_keys`, `@root` keys and an isolated scope — the same root blackboard
/// after every tick in both runtimes.
#[test]
fn subtree_blackboards_remap_as_in_btcpp() {
    use umbra_engine::format::btcpp::NoIncludes;
    use umbra_engine::format::{TreeFormat, read_document};
    if !oracle_or_skip() {
        return;
    }
    let documents = [
        r#"<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main"><Sequence><Script code="target := 3"/><SubTree ID="Inner" goal="{target}" label="hello" out="{result}"/><Script code="seen := result"/></Sequence></BehaviorTree>
  <BehaviorTree ID="Inner"><Script code="goal += 1; local := goal * 2; out := label .. goal"/></BehaviorTree>
</root>"#,
        r#"<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main"><Sequence><Script code="n := 2"/><SubTree ID="Auto" _autoremap="true"/><Script code="n += 1"/></Sequence></BehaviorTree>
  <BehaviorTree ID="Auto"><Sequence><Script code="made := 5; _private := 1; x := made + n"/><ScriptCondition code="_private == 1"/></Sequence></BehaviorTree>
</root>"#,
        r#"<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main"><Sequence><Script code="n := 1"/><SubTree ID="Same" n="{=}"/><SubTree ID="Isolated"/></Sequence></BehaviorTree>
  <BehaviorTree ID="Same"><Script code="n += 10; @g := n"/></BehaviorTree>
  <BehaviorTree ID="Isolated"><Sequence><Script code="iso := 1"/><Script code="@g += iso"/></Sequence></BehaviorTree>
</root>"#,
    ];
    let cases: Vec<Case> = documents
        .iter()
        .enumerate()
        .map(|(seed, xml)| {
            let read = read_document(xml, None, TreeFormat::BtCppXml, &mut NoIncludes, &umbra_engine::Limits::default()).unwrap();
            let (actions, conditions) = (std::collections::BTreeMap::new(), std::collections::BTreeMap::new());
            Case { seed: seed as u64, document: read.document, xml: (*xml).to_owned(), actions, conditions, ticks: 3, main: None }
        })
        .collect();
    for (case, theirs) in cases.iter().zip(run_in_btcpp(&cases)) {
        let theirs = theirs.unwrap_or_else(|error| panic!("BT.CPP refuses case {}: {error}", case.seed));
        assert_eq!(theirs.tick_error, None, "case {}", case.seed);
        let ours = run_in_umbra(case).unwrap();
        assert!(theirs.ticks[0].iter().any(|event| event.starts_with("bb:")), "case {}: no blackboard seen", case.seed);
        assert_eq!(ours, theirs.ticks, "case {}", case.seed);
    }
}

/// The scripted benchmark tree (`assets/bench/btcpp_scripted_controller.xml`) leaves the same
/// root blackboard after 5 ticks in both runtimes, seeded alike (`scripts/btcpp_bench.py`, the
/// BT.CPP side of `scripts/bench-btcpp.sh`).
#[test]
fn the_benchmark_tree_runs_as_in_btcpp() {
    use umbra_engine::blackboard::{Blackboard, Value};
    if !oracle_or_skip() {
        return;
    }
    let path = umbra_tests::workspace().join("assets/bench/btcpp_scripted_controller.xml");
    let output = std::process::Command::new("python3")
        .arg(umbra_tests::workspace().join("scripts/btcpp_bench.py"))
        .arg(&path)
        .arg("10")
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let theirs: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let xml = std::fs::read_to_string(&path).unwrap();
    let document =
        umbra_engine::format::btcpp::import_xml(&xml, None, &mut umbra_engine::format::btcpp::NoIncludes, &umbra_engine::Limits::default())
            .unwrap()
            .document;
    let mut kb = umbra_engine::KnowledgeBase::new();
    let registry = umbra_engine::exec::BehaviorRegistry::<()>::new();
    let mut executor = umbra_engine::exec::Executor::new(&document, &registry, &mut kb).unwrap();
    let board = executor.blackboard_mut();
    board.set(Blackboard::ROOT, "ticks", Value::Int(0));
    board.set(Blackboard::ROOT, "level", Value::Real(0.0));
    board.set(Blackboard::ROOT, "mode", Value::Str("idle".to_owned()));
    for _ in 0..5 {
        assert_eq!(executor.tick_kb(&mut kb), umbra_engine::Status::Success);
    }
    assert!(executor.take_script_errors().is_empty());
    let ours: serde_json::Map<String, serde_json::Value> = executor
        .blackboard()
        .entries(Blackboard::ROOT)
        .map(|(key, value)| (key.to_owned(), value.map(ToString::to_string).unwrap_or_default().into()))
        .collect();
    assert_eq!(serde_json::Value::Object(ours), theirs["blackboard_after_5_ticks"]);
}

/// An intended difference, pinned on both sides: a `Switch`'s `variable="{n}"` port declares `n`
/// a string in BT.CPP 4.8.2, and a `SetBlackboard` copying `n` (a number, from a script) into a
/// new entry gives that entry the declared type, so setting it throws. Umbra's entries take the
/// type of their first value; the copy is a number.
#[test]
fn a_copy_of_an_entry_a_switch_port_declared_is_the_value_in_umbra() {
    if !oracle_or_skip() {
        return;
    }
    let xml = r#"<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main"><Sequence>
      <Script code="n := 0"/>
      <Switch2 variable="{n}" case_1="1" case_2="2"><AlwaysFailure/><AlwaysFailure/><SetBlackboard output_key="n_copy" value="{n}"/></Switch2>
    </Sequence></BehaviorTree></root>"#;
    let case = Case::from_xml(xml, &[], 1);
    let theirs = run_in_btcpp(std::slice::from_ref(&case)).pop().unwrap().unwrap();
    assert!(
        theirs.tick_error.as_deref().is_some_and(|error| error.contains("the type of a port shall not change")),
        "{:?}",
        theirs.tick_error
    );
    assert_eq!(run_in_umbra(&case).unwrap(), [["root:S", "bb:n=0", "bb:n_copy=0"]]);
}

/// Milliseconds between the ticks of the wall-clock comparison; its durations end half way
/// between two ticks, so a timer thread woken up to 15 ms late changes nothing.
const WALL_CLOCK_PERIOD_MSEC: u64 = 30;

/// Trees with BT.CPP's `Sleep` and `Delay` and the `Timeout` decorator, and their scripted
/// actions.
const WALL_CLOCK_TREES: [(&str, &[(&str, &str)]); 10] = [
    (r#"<Sequence><Sleep msec="75"/><A1/></Sequence>"#, &[("A1", "R")]),
    (r#"<Sequence><Sleep msec="75"/><A1/></Sequence>"#, &[("A1", "S")]),
    (r#"<Delay delay_msec="75"><A1/></Delay>"#, &[("A1", "R")]),
    (r#"<Timeout msec="75"><A1/></Timeout>"#, &[("A1", "R")]),
    (r#"<Sequence><Timeout msec="75"><A1/></Timeout><A2/></Sequence>"#, &[("A1", "RRS"), ("A2", "R")]),
    (r#"<Sequence><Script code="wait := 45"/><Delay delay_msec="{wait}"><A1/></Delay></Sequence>"#, &[("A1", "S")]),
    (r#"<Sequence><Sleep msec="0"/><A1/></Sequence>"#, &[("A1", "S")]),
    // Not `Delay delay_msec="0"`: BT.CPP's timer thread races its tick there (the child runs in
    // the first tick or in the second); Umbra ticks it at once.
    (r#"<Sequence><Delay delay_msec="45"><A1/></Delay><A2/></Sequence>"#, &[("A1", "S"), ("A2", "R")]),
    (r#"<Timeout msec="0"><A1/></Timeout>"#, &[("A1", "R")]),
    (r#"<Fallback><Timeout msec="45"><A1/></Timeout><A2/></Fallback>"#, &[("A1", "R"), ("A2", "S")]),
];

/// A tick's events without repeats in a row: after a timer fired, BT.CPP's next tick ticks the
/// root twice (its timer thread's wake-up signal), so a running action answers twice where
/// Umbra asks once (ARCHITECTURE.md, "BehaviorTree.CPP: intended differences").
fn without_repeats(events: &[String]) -> Vec<&String> {
    let mut kept: Vec<&String> = Vec::new();
    for event in events {
        if kept.last() != Some(&event) {
            kept.push(event);
        }
    }
    kept
}

/// `Sleep`, `Delay` and `Timeout` measure time: BT.CPP ticks each tree every 30 ms on the wall
/// clock with its timer threads, and Umbra ticks it at the same times on its own clock. Each
/// tick gives the same root status and the same events (up to BT.CPP's repeated wake-up tick).
/// One retry: a machine loaded enough to wake a timer thread 15 ms late is not a divergence.
#[test]
fn timers_tick_as_in_btcpp_on_the_wall_clock() {
    use umbra_tests::btcpp_oracle::{run_in_btcpp_on_wall_clock, run_in_umbra_at};
    if !oracle_or_skip() {
        return;
    }
    let cases: Vec<Case> = WALL_CLOCK_TREES
        .iter()
        .map(|(body, actions)| {
            let xml = format!(r#"<root BTCPP_format="4" main_tree_to_execute="M"><BehaviorTree ID="M">{body}</BehaviorTree></root>"#);
            let actions: Vec<(&str, &[&str])> = actions.iter().map(|(name, pattern)| (*name, std::slice::from_ref(pattern))).collect();
            Case::from_xml(&xml, &actions, 8)
        })
        .collect();
    let mut last_mismatches = Vec::new();
    for _attempt in 0..2 {
        let runs = run_in_btcpp_on_wall_clock(&cases, WALL_CLOCK_PERIOD_MSEC);
        last_mismatches.clear();
        for (case, run) in cases.iter().zip(runs) {
            let run = run.unwrap_or_else(|error| panic!("BT.CPP refuses {}: {error}", case.xml));
            assert!(run.tick_error.is_none(), "BT.CPP threw: {:?}", run.tick_error);
            let ours = run_in_umbra_at(case, &run.times_msec).unwrap();
            for (tick, (theirs, ours)) in run.ticks.iter().zip(&ours).enumerate() {
                if without_repeats(theirs) != without_repeats(ours) {
                    last_mismatches.push(format!(
                        "{}\n  tick {} at {} ms: umbra {ours:?}, btcpp {theirs:?}",
                        case.xml,
                        tick + 1,
                        run.times_msec[tick]
                    ));
                }
            }
        }
        if last_mismatches.is_empty() {
            return;
        }
        eprintln!("the wall-clock comparison differs; once more in case a timer thread was late:\n{}", last_mismatches.join("\n"));
    }
    panic!("timers tick differently from BT.CPP:\n{}", last_mismatches.join("\n"));
}
