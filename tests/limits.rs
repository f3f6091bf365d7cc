//! The resource limits through the `umbra` command: inputs built to exceed each budget get a
//! clear error (exit code 2, nothing written) instead of a stack overflow, a hang or a file the
//! reader refuses; every limit can be raised with its flag.

#![allow(clippy::unwrap_used)]

use std::path::Path;

use umbra_engine::format::json::to_json;
use umbra_engine::tree::{Position, SequenceMode};
use umbra_engine::{NodeKind, Tree, TreeDocument};
use umbra_tests::hostile_inputs::{doubling_subtrees_xml, inverter_chain};
use umbra_tests::{both, stderr, stdout, umbra};

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn a_200000_deep_chain_is_refused_cleanly_by_check_run_and_show() {
    let dir = tempfile::tempdir().unwrap();
    // Compact JSON (12 MB), within the file-size limit, so the depth is what is refused.
    let pretty = to_json(&inverter_chain(200_000));
    let compact = serde_json::from_str::<serde_json::Value>(&pretty).unwrap().to_string();
    let file = write(dir.path(), "chain.json", &compact);
    for args in [vec!["check", &file], vec!["tree", "run", &file], vec!["tree", "show", &file]] {
        let output = umbra(&args);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {}", both(&output));
        let message = stderr(&output);
        assert!(
            message.contains("tree `Chain` has 200000 levels (with its SubTrees inlined), more than the limit of 1024 (max_tree_depth)"),
            "{message}"
        );
    }
}

#[test]
fn raising_the_depth_limit_lets_a_deeper_tree_through_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "chain.json", &to_json(&inverter_chain(3_000)));
    let output = umbra(&["check", &file]);
    assert_eq!(output.status.code(), Some(2), "{}", both(&output));
    for args in [vec!["check", &file, "--max-tree-depth", "4000"], vec!["tree", "run", &file, "--ticks", "1", "--max-tree-depth", "4000"]] {
        let output = umbra(&args);
        assert!(output.status.success(), "{args:?}: {}", both(&output));
    }
    let xml = dir.path().join("chain.xml");
    let output = umbra(&["tree", "convert", &file, xml.to_str().unwrap(), "--max-tree-depth", "4000"]);
    assert!(output.status.success(), "{}", both(&output));
    // Reading it back needs the same limit: what was written within the limits reads within them.
    let output = umbra(&["tree", "show", xml.to_str().unwrap(), "--max-tree-depth", "4000"]);
    assert!(output.status.success(), "{}", both(&output));
}

#[test]
fn subtree_billion_laughs_is_refused_without_expanding() {
    let dir = tempfile::tempdir().unwrap();
    let xml = doubling_subtrees_xml(40);
    assert!(xml.len() < 4500);
    let file = write(dir.path(), "laughs.xml", &xml);
    for args in [vec!["check", &file], vec!["tree", "run", &file]] {
        let started = std::time::Instant::now();
        let output = umbra(&args);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {}", both(&output));
        let message = stderr(&output);
        assert!(message.contains("laughs.xml: tree `Level0` has"), "{message}");
        assert!(message.contains("(max_subtree_instances); it expands through Level1 ×2 → Level2 ×2 → Level3 ×2"), "{message}");
        // Not a timing requirement: a hang would show up here as minutes, not milliseconds.
        assert!(started.elapsed().as_secs() < 60);
    }
}

#[test]
fn the_writer_refuses_what_the_reader_would_refuse_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    // A deep chain: the XML (one indented line per level) is several times the JSON.
    let file = write(dir.path(), "deep.json", &to_json(&inverter_chain(1_000)));
    let json_bytes = std::fs::metadata(&file).unwrap().len();
    let limit = (json_bytes + 1_000).to_string();
    let xml = dir.path().join("deep.xml");
    let output = umbra(&["tree", "convert", &file, xml.to_str().unwrap(), "--max-file-bytes", &limit]);
    assert_eq!(output.status.code(), Some(2), "{}", both(&output));
    let message = stderr(&output);
    assert!(
        message.contains("deep.xml: the BehaviorTree.CPP XML has")
            && message.contains(&format!("more than the limit of {limit} (max_file_bytes)")),
        "{message}"
    );
    assert!(!xml.exists(), "nothing is written");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|entry| entry.unwrap().file_name()).collect();
    assert_eq!(leftovers.len(), 1, "no temporary file is left: {leftovers:?}");
}

#[test]
fn files_over_the_byte_limit_are_refused_before_they_are_read() {
    let output = umbra(&["check", "assets/trees/lamp_mistakes.json", "--max-file-bytes", "100"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("assets/trees/lamp_mistakes.json: the file has"), "{}", both(&output));
    assert!(stderr(&output).contains("more than the limit of 100 (max_file_bytes)"), "{}", both(&output));
    let output = umbra(&["pddl", "check", "assets/domains/lamp.pddl", "assets/domains/lamp_problem.pddl", "--max-pddl-objects", "4"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("problem `lamp-assembly` has 9 objects, more than the limit of 4 (max_pddl_objects)"),
        "{}",
        both(&output)
    );
}

#[test]
fn the_help_lists_every_limit_with_its_default() {
    let output = umbra(&["check", "--help"]);
    let help = stdout(&output);
    for limit in umbra_engine::Limit::ALL {
        let flag = format!("--{}", limit.name().replace('_', "-"));
        assert!(help.contains(&flag), "{flag} missing from:\n{help}");
    }
    assert!(help.contains("[default: 1024]"), "{help}");
}

#[test]
fn grounding_and_csv_budgets_reach_the_learner_and_the_analysis() {
    let dir = tempfile::tempdir().unwrap();
    let csv = write(dir.path(), "wide.csv", "time_s,x_m,y_m,z_m,a,b\n0,0,0,0,1,2\n0.02,0,0,0,1,2\n");
    let output = umbra(&["learn", &csv, "--out", dir.path().join("l.json").to_str().unwrap(), "--max-csv-columns", "5"]);
    assert_eq!(output.status.code(), Some(2), "{}", both(&output));
    assert!(stderr(&output).contains("at most 5 columns (max_csv_columns)"), "{}", both(&output));
    let mut document = TreeDocument::default();
    let (mut tree, root) = Tree::with_root(NodeKind::Sequence { mode: SequenceMode::Memory });
    let formula = "(forall (?a ?b ?c) (linked ?a ?b ?c))".to_owned();
    tree.insert_kind(Position::append(root), NodeKind::Condition { formula }).unwrap();
    document.trees.insert("Wide".to_owned(), tree);
    let file = write(dir.path(), "wide.json", &to_json(&document));
    let output = umbra(&["check", &file, "--problem", "assets/kb/conveyor_all_cubes.json", "--max-ground-atoms", "5", "--format", "json"]);
    let report: serde_json::Value = serde_json::from_str(&stdout(&output)).unwrap();
    let codes: Vec<&str> = report["diagnostics"].as_array().unwrap().iter().map(|d| d["code"].as_str().unwrap()).collect();
    assert!(codes.contains(&"limit-exceeded"), "{codes:?}");
}
