//! End-to-end tests of the `umbra` binary.

#![allow(clippy::unwrap_used)]

use umbra_tests::{both, stderr, stdout, umbra, workspace};

#[test]
fn tree_run_prints_per_tick_statuses() {
    let output = umbra(&[
        "tree",
        "run",
        "assets/trees/pick_and_place_reactive.json",
        "--kb",
        "assets/kb/conveyor_missing_green.json",
        "--script",
        "assets/scripts/conveyor.json",
        "--ticks",
        "5",
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 5);
    assert!(lines[0].starts_with("tick    1  RUNNING "), "{text}");
    assert!(lines[0].contains("has(red)#3:S") && lines[0].contains("pick(red)#5:R"), "{text}");
    assert!(lines[2].contains("has(green)#9:F") && lines[2].contains("handle green#7:S"), "{text}");
    assert!(lines[4].starts_with("tick    5  SUCCESS "), "{text}");
}

#[test]
fn tree_run_json_lines_and_final_kb() {
    let output = umbra(&[
        "tree",
        "run",
        "assets/trees/pick_and_place_simple.xml",
        "--kb",
        "assets/kb/conveyor_all_cubes.json",
        "--script",
        "assets/scripts/conveyor.json",
        "--ticks",
        "7",
        "--format",
        "json",
        "--show-kb",
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    let last_tick: serde_json::Value = serde_json::from_str(text.lines().nth(6).unwrap()).unwrap();
    assert_eq!(last_tick["tick"], 7);
    assert_eq!(last_tick["status"], "success");
    assert!(text.contains("(placed blue)\n(placed green)\n(placed red)\n"), "{text}");
}

#[test]
fn tree_run_json_lists_every_tick_event_so_a_repeated_leaf_shows_each_time() {
    let dir = tempfile::tempdir().unwrap();
    let tree = dir.path().join("repeat.json");
    std::fs::write(
        &tree,
        r#"{"format": "umbra-tree", "format_version": 1, "main_tree": "Main", "trees": {"Main": {"root": 0, "nodes": [
            {"id": 0, "kind": {"type": "repeat", "times": 3}, "children": [1]},
            {"id": 1, "kind": {"type": "action", "name": "a"}}]}}}"#,
    )
    .unwrap();
    let output = umbra(&["tree", "run", tree.to_str().unwrap(), "--ticks", "1", "--format", "json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let tick: serde_json::Value = serde_json::from_str(stdout(&output).lines().next().unwrap()).unwrap();
    let leaf_events = tick["events"].as_array().unwrap().iter().filter(|event| event["id"] == 1).count();
    assert_eq!(leaf_events, 3, "{tick}");
    assert_eq!(tick["nodes"].as_array().unwrap().len(), 2, "`nodes` lists each node once: {tick}");
}

#[test]
fn tree_run_measures_a_sleep_in_milliseconds_of_its_tick_period() {
    let dir = tempfile::tempdir().unwrap();
    let tree = dir.path().join("sleep.xml");
    std::fs::write(
        &tree,
        r#"<root BTCPP_format="4" main_tree_to_execute="M"><BehaviorTree ID="M"><Sequence><Sleep msec="50"/><AlwaysSuccess/></Sequence></BehaviorTree></root>"#,
    )
    .unwrap();
    let output = umbra(&["tree", "run", tree.to_str().unwrap(), "--ticks", "4", "--tick-msec", "20", "--format", "json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let ticks: Vec<serde_json::Value> = stdout(&output).lines().map(|line| serde_json::from_str(line).unwrap()).collect();
    let statuses: Vec<&str> = ticks.iter().map(|tick| tick["status"].as_str().unwrap()).collect();
    assert_eq!(statuses, ["running", "running", "running", "success"]);
    let clock: Vec<u64> = ticks.iter().map(|tick| tick["clock_msec"].as_u64().unwrap()).collect();
    assert_eq!(clock, [0, 20, 40, 60]);
}

#[test]
fn tree_convert_round_trips_and_show_renders() {
    let dir = tempfile::tempdir().unwrap();
    let xml = dir.path().join("reactive.xml");
    let json = dir.path().join("reactive.json");
    let output = umbra(&["tree", "convert", "assets/trees/pick_and_place_reactive.json", xml.to_str().unwrap()]);
    assert!(output.status.success(), "{}", stderr(&output));
    let output = umbra(&["tree", "convert", xml.to_str().unwrap(), json.to_str().unwrap()]);
    assert!(output.status.success(), "{}", stderr(&output));
    let original = std::fs::read_to_string(workspace().join("assets/trees/pick_and_place_reactive.json")).unwrap();
    assert_eq!(std::fs::read_to_string(&json).unwrap(), original, "JSON → XML → JSON is byte-identical");

    let output = umbra(&["tree", "show", json.to_str().unwrap()]);
    let text = stdout(&output);
    assert!(text.starts_with("PickAndPlace (main)\n└─ pick and place: Sequence  #0\n   ├─ handle red: Fallback  #1\n"), "{text}");
    assert!(text.contains("│  │  └─ has(red): ? (has red)  #3\n"), "{text}");
}

/// A BT.CPP 3 file: no format version, a v3 tag, the generic form, a comment.
const V3_FILE: &str = r#"<root main_tree_to_execute="Main">
    <!-- a BT.CPP 3 tree -->
    <BehaviorTree ID="Main">
        <SequenceStar name="steps">
            <Action ID="Approach" speed="0.2"/>
            <RetryUntilSuccesful num_attempts="3">
                <Action ID="Grasp"/>
            </RetryUntilSuccesful>
        </SequenceStar>
    </BehaviorTree>
</root>
"#;

#[test]
fn convert_keeps_a_bt_cpp_3_file_as_it_is_and_upgrade_makes_it_bt_cpp_4() {
    let dir = tempfile::tempdir().unwrap();
    let v3 = dir.path().join("v3.xml");
    std::fs::write(&v3, V3_FILE).unwrap();
    let copy = dir.path().join("copy.xml");
    let output = umbra(&["tree", "convert", v3.to_str().unwrap(), copy.to_str().unwrap()]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert_eq!(std::fs::read_to_string(&copy).unwrap(), V3_FILE, "no conversion as a side effect");

    let output = umbra(&["tree", "upgrade", v3.to_str().unwrap()]);
    assert!(output.status.success(), "{}", stderr(&output));
    let upgraded = stdout(&output);
    assert!(upgraded.contains(r#"<root BTCPP_format="4" main_tree_to_execute="Main">"#), "{upgraded}");
    assert!(upgraded.contains(r#"<SequenceWithMemory name="steps">"#) && upgraded.contains(r#"<Approach speed="0.2"/>"#), "{upgraded}");
    assert!(upgraded.contains(r#"<RetryUntilSuccessful num_attempts="3">"#), "{upgraded}");
    let notes = stderr(&output);
    assert!(notes.contains("`BTCPP_format=\"4\"` added"), "{notes}");
    assert!(notes.contains("1 × `SequenceStar` → `SequenceWithMemory`") && notes.contains("2 × `<Action ID=\"X\">`"), "{notes}");

    let v4 = dir.path().join("v4.xml");
    let output = umbra(&["tree", "upgrade", v3.to_str().unwrap(), "-o", v4.to_str().unwrap()]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert_eq!(std::fs::read_to_string(&v4).unwrap(), upgraded);
    let output = umbra(&["tree", "upgrade", v4.to_str().unwrap()]);
    assert_eq!(stdout(&output), upgraded, "upgrading a BT.CPP 4 file in Umbra's layout changes nothing");
    assert_eq!(stderr(&output), "", "nothing to say");

    let output = umbra(&["tree", "upgrade", v3.to_str().unwrap(), "-o", v3.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("same file"), "{}", stderr(&output));
    assert_eq!(std::fs::read_to_string(&v3).unwrap(), V3_FILE);
    let output = umbra(&["tree", "upgrade", "assets/trees/pick_and_place_simple.json"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("reads and writes BehaviorTree.CPP XML"), "{}", stderr(&output));
}

#[test]
fn bad_input_gives_a_clear_error_and_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.xml");
    std::fs::write(&broken, "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"T\">\n    <Sequence>\n  </BehaviorTree>\n</root>\n").unwrap();
    let output = umbra(&["tree", "show", broken.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2));
    let message = stderr(&output);
    assert!(message.starts_with("error: "), "{message}");
    assert!(message.contains("broken.xml:4:"), "file and line of the mismatched end tag: {message}");

    let output = umbra(&["tree", "show", "assets/trees/missing.json"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("cannot read assets/trees/missing.json"), "{}", stderr(&output));

    let output = umbra(&["tree", "convert", "assets/trees/pick_and_place_simple.json", "out.yaml"]);
    assert!(stderr(&output).contains("unknown tree format; expected a `.json` (Umbra) or `.xml` (BehaviorTree.CPP) file"));

    let bad_kb = dir.path().join("bad_kb.json");
    std::fs::write(&bad_kb, "{\"facts\": [\"(free\"]}").unwrap();
    let output = umbra(&["tree", "run", "assets/trees/pick_and_place_simple.json", "--kb", bad_kb.to_str().unwrap()]);
    assert!(stderr(&output).contains("facts[0]:1:1: expected `)` to close this `(`"), "{}", stderr(&output));

    let output = umbra(&["tree", "convert", "assets/trees/pick_and_place_simple.json", "assets/trees/pick_and_place_simple.json"]);
    assert!(stderr(&output).contains("refusing to overwrite"), "{}", stderr(&output));
}

/// Without `--script` every action succeeds (applying its model): the default script.
#[test]
fn tree_run_without_a_script_succeeds_every_action() {
    let output = umbra(&["tree", "run", "assets/trees/pick_and_place_simple.json", "--ticks", "2"]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(stdout(&output).lines().count() == 2, "{}", stdout(&output));
}

/// A run log written by BehaviorTree.CPP 4.8.2 itself (`behaviortreepy`'s FileLogger, BT.CPP's
/// FileLogger2): `umbra tree log` reads its tree and every transition.
#[test]
fn tree_log_reads_a_btlog_written_by_btcpp() {
    if !umbra_tests::have_behaviortreepy("the .btlog test") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.btlog");
    let script = r#"
import sys, time, behaviortreepy as bt
factory = bt.BehaviorTreeFactory()
factory.register_behavior_tree_from_text('''<root BTCPP_format="4">
  <BehaviorTree ID="Main"><Sequence name="main"><SubTree ID="Step"/><AlwaysFailure/></Sequence></BehaviorTree>
  <BehaviorTree ID="Step"><AlwaysSuccess name="step"/></BehaviorTree></root>''')
tree = factory.create_tree("Main")
logger = bt.FileLogger(tree, sys.argv[1])
tree.tick_once()
time.sleep(0.1)  # BT.CPP 4.8.2's FileLogger2 drops what its writer thread (every 10 ms) has not written when it is destroyed
del logger
"#;
    let status = std::process::Command::new("python3").args(["-c", script, log.to_str().unwrap()]).status().unwrap();
    assert!(status.success());
    let output = umbra(&["tree", "log", log.to_str().unwrap(), "--format", "json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let transitions: Vec<serde_json::Value> = stdout(&output).lines().map(|line| serde_json::from_str(line).unwrap()).collect();
    let changes: Vec<String> = transitions
        .iter()
        .filter(|t| t["status"] != "IDLE")
        .map(|t| format!("{}:{}:{}", t["node"].as_str().unwrap(), t["tree"].as_str().unwrap(), t["status"].as_str().unwrap()))
        .collect();
    assert_eq!(
        changes,
        [
            "Sequence::RUNNING",
            "SubTree::RUNNING",
            "AlwaysSuccess:Step::2:SUCCESS",
            "SubTree::SUCCESS",
            "AlwaysFailure::FAILURE",
            "Sequence::FAILURE",
        ],
        "{transitions:#?}"
    );
    assert!(transitions.windows(2).all(|pair| pair[0]["offset_usec"].as_u64() <= pair[1]["offset_usec"].as_u64()));
    let text = stdout(&umbra(&["tree", "log", log.to_str().unwrap()]));
    assert!(text.contains("AlwaysSuccess \"step\" (in Step::2) → SUCCESS"), "{text}");

    std::fs::write(&log, b"not a log").unwrap();
    let output = umbra(&["tree", "log", log.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2), "a bad file is a usage error");
    assert!(stderr(&output).contains("byte 0: expected `BTCPP4-FileLogger2`"), "{}", stderr(&output));
}

#[test]
fn sim_with_two_trees_dispatches_them_on_one_robot() {
    // One document naming its two trees in `umbra:dispatch` (Fig 6.10a) …
    let output = umbra(&["sim", "screwing", "--tree", "assets/trees/cells/screwing_dispatched.json", "--format", "json"]);
    assert!(output.status.success(), "{}", both(&output));
    let report: serde_json::Value = serde_json::from_str(&stdout(&output)).unwrap();
    assert_eq!(report["done"], true);
    assert_eq!(report["trees"], serde_json::json!(["Lamp", "Gearbox"]));
    assert!(report["resumes"].as_u64().unwrap() >= 3, "{report}");
    assert_eq!(report["metrics"]["screws_fastened"], 6.0);

    // … or the same trees as two files, named after the files, in the order given.
    let dir = tempfile::tempdir().unwrap();
    let document = umbra_engine::format::json::from_json(include_str!("../assets/trees/cells/screwing_dispatched.json")).unwrap();
    let mut paths = Vec::new();
    for name in ["Gearbox", "Lamp"] {
        let mut single = document.clone();
        single.main_tree = Some(name.to_owned());
        single.metadata.remove(umbra_engine::dispatch::DISPATCH_KEY);
        let path = dir.path().join(format!("{}.json", name.to_lowercase()));
        std::fs::write(&path, umbra_engine::format::json::to_json(&single)).unwrap();
        paths.push(path.to_str().unwrap().to_owned());
    }
    let output = umbra(&["sim", "screwing", "--tree", &paths[0], "--tree", &paths[1], "--format", "json"]);
    assert!(output.status.success(), "{}", both(&output));
    let report: serde_json::Value = serde_json::from_str(&stdout(&output)).unwrap();
    assert_eq!(report["trees"], serde_json::json!(["gearbox", "lamp"]));
    assert_eq!(report["metrics"]["screws_fastened"], 6.0);

    let text = umbra(&["sim", "screwing", "--tree", &paths[0], "--tree", "missing.json"]);
    assert!(!text.status.success());
    assert!(both(&text).contains("missing.json"), "{}", both(&text));

    // A dispatch list naming a tree the document lacks is refused, naming the file and the tree.
    let mut broken = document;
    broken.metadata.insert(umbra_engine::dispatch::DISPATCH_KEY.to_owned(), "Lamp Drawer".to_owned());
    let path = dir.path().join("broken.json");
    std::fs::write(&path, umbra_engine::format::json::to_json(&broken)).unwrap();
    let output = umbra(&["sim", "screwing", "--tree", path.to_str().unwrap()]);
    assert!(!output.status.success());
    assert!(both(&output).contains("broken.json") && both(&output).contains("`Drawer`"), "{}", both(&output));
}

#[test]
fn sct_translates_both_ways_and_checks_bisimulation() {
    // Alg 11 on the shipped pouring tree gives the shipped SCT, byte for byte.
    let output = umbra(&["sct", "from-tree", "assets/trees/cells/pouring_phast.json"]);
    assert!(output.status.success(), "{}", both(&output));
    assert_eq!(stdout(&output), include_str!("../assets/sct/pouring.json"));
    // Alg 12 back to a tree, which is bisimilar to the SCT; so is the shipped tree.
    let dir = tempfile::tempdir().unwrap();
    let tree = dir.path().join("pouring_from_sct.json");
    let output = umbra(&["sct", "to-tree", "assets/sct/pouring.json", "-o", tree.to_str().unwrap()]);
    assert!(output.status.success(), "{}", both(&output));
    assert!(stdout(&output).contains("5 phases"), "{}", stdout(&output));
    for tree in [tree.to_str().unwrap(), "assets/trees/cells/pouring_phast.json"] {
        let output = umbra(&["sct", "check", tree, "assets/sct/pouring.json"]);
        assert!(output.status.success(), "{}", both(&output));
        assert!(stdout(&output).starts_with("bisimilar"), "{}", stdout(&output));
    }
    // An SCT whose first transition waits for another condition is told apart, with the trace.
    let changed = include_str!("../assets/sct/pouring.json").replace("(>= (distance bottle cup) 0)", "(>= (distance bottle cup) 1)");
    let path = dir.path().join("changed.json");
    std::fs::write(&path, changed).unwrap();
    let output = umbra(&["sct", "check", "assets/trees/cells/pouring_phast.json", path.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(1), "{}", both(&output));
    assert!(stdout(&output).contains("not bisimilar") && stdout(&output).contains("step 1:"), "{}", stdout(&output));
    // Bad input is an error naming the file; nothing is overwritten.
    std::fs::write(&path, "{\"format\": \"umbra-sct\", \"format_version\": 1, \"phases\": [{\"name\": \"t\"}]}").unwrap();
    let output = umbra(&["sct", "to-tree", path.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2));
    assert!(both(&output).contains("changed.json") && both(&output).contains("initial phase `p0` is missing"), "{}", both(&output));
    let output = umbra(&["sct", "from-tree", "assets/trees/cells/screwing_sequential.json"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(both(&output).contains("root must be a fallback"), "{}", both(&output));
    let output = umbra(&["sct", "to-tree", "assets/sct/pouring.json", "-o", "assets/sct/pouring.json"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(both(&output).contains("refusing to overwrite"), "{}", both(&output));
}
