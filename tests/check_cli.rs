//! `umbra check` output pinned by snapshot files in `snapshots/check/` (text, JSON and
//! SARIF). `UPDATE_SNAPSHOTS=1 cargo test -p umbra_tests --test check_cli` rewrites them; review the
//! diff before committing.

#![allow(clippy::unwrap_used)]

use std::path::Path;

use umbra_tests::{stderr, stdout, umbra};

fn check(args: &[&str]) -> (i32, String, String) {
    let mut all = vec!["check"];
    all.extend_from_slice(args);
    let output = umbra(&all);
    (output.status.code().unwrap_or(-1), stdout(&output), stderr(&output))
}

fn assert_snapshot(name: &str, actual: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("snapshots/check").join(name);
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(&path, actual).unwrap();
        return;
    }
    let expected =
        std::fs::read_to_string(&path).unwrap_or_else(|_| panic!("missing snapshot {}; run with UPDATE_SNAPSHOTS=1", path.display()));
    assert_eq!(actual, expected, "snapshot {} differs; run with UPDATE_SNAPSHOTS=1 and review", path.display());
}

#[test]
fn lamp_mistakes_in_every_format() {
    for (format, extension) in [("text", "txt"), ("json", "json"), ("sarif", "sarif")] {
        let (code, stdout, stderr) = check(&["assets/trees/lamp_mistakes.json", "--format", format]);
        assert_eq!(code, 1, "errors give exit code 1: {stderr}");
        assert_snapshot(&format!("lamp_mistakes.{extension}"), &stdout);
    }
}

#[test]
fn screwing_mistakes_in_every_format() {
    for (format, extension) in [("text", "txt"), ("json", "json"), ("sarif", "sarif")] {
        let (code, stdout, stderr) = check(&["assets/trees/screwing_mistakes.json", "--format", format]);
        assert_eq!(code, 1, "{stderr}");
        assert_snapshot(&format!("screwing_mistakes.{extension}"), &stdout);
    }
}

#[test]
fn clean_trees_exit_zero() {
    let cases: [&[&str]; 3] = [
        &["assets/trees/lamp_assembly.json"],
        &["assets/trees/screwing_han.json"],
        &["assets/trees/pick_and_place_reactive.xml", "--problem", "assets/kb/conveyor_missing_green.json"],
    ];
    for args in cases {
        let tree = args[0];
        let (code, stdout, stderr) = check(args);
        assert_eq!(code, 0, "{tree}: {stdout}{stderr}");
        assert_eq!(stdout, "0 error(s), 0 warning(s), 0 info\n");
    }
}

#[test]
fn fig_2_4_warns_about_the_missing_cube_and_points_into_the_xml() {
    let (code, stdout, _) = check(&["assets/trees/pick_and_place_simple.xml", "--problem", "assets/kb/conveyor_missing_green.json"]);
    assert_eq!(code, 0, "warnings only");
    assert_snapshot("pick_and_place_simple_missing_green.txt", &stdout);
    assert!(stdout.starts_with("assets/trees/pick_and_place_simple.xml:7:7: warning[precondition-unestablished]"), "{stdout}");
}

#[test]
fn sarif_is_valid_sarif_2_1_0() {
    let (_, stdout, _) = check(&["assets/trees/lamp_mistakes.json", "--format", "sarif"]);
    let sarif: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(sarif["version"], "2.1.0");
    let run = &sarif["runs"][0];
    assert_eq!(run["tool"]["driver"]["name"], "umbra");
    let rules: Vec<&str> = run["tool"]["driver"]["rules"].as_array().unwrap().iter().map(|r| r["id"].as_str().unwrap()).collect();
    for result in run["results"].as_array().unwrap() {
        assert!(rules.contains(&result["ruleId"].as_str().unwrap()));
        assert!(["error", "warning", "note"].contains(&result["level"].as_str().unwrap()));
        let region = &result["locations"][0]["physicalLocation"]["region"];
        assert!(region["startLine"].as_u64().unwrap() > 0, "every node of a JSON tree has a position");
        assert_eq!(result["locations"][0]["physicalLocation"]["artifactLocation"]["uri"], "assets/trees/lamp_mistakes.json");
    }
}

#[test]
fn bad_domain_files_are_reported_with_positions() {
    let dir = tempfile::tempdir().unwrap();
    let domain = dir.path().join("broken.pddl");
    std::fs::write(&domain, "(define (domain d)\n  (:action a :parameters (?x) :precondition (and (p ?x)\n").unwrap();
    let (code, _, stderr) = check(&["assets/trees/lamp_assembly.json", "--domain", domain.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(stderr.contains("broken.pddl:"), "{stderr}");
}
