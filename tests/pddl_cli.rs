//! End-to-end tests of `umbra pddl check`.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use umbra_tests::{shared_testdata, stderr, stdout, umbra};

/// Writes `text` to `name` in `dir` and returns the path as text.
fn scratch(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

fn depots() -> Option<PathBuf> {
    shared_testdata("pddl/KCL-Planning+VAL/samples/IPC/Depots/Strips")
}

fn path(dir: &Path, name: &str) -> String {
    dir.join(name).display().to_string()
}

#[test]
fn domain_only_prints_a_summary() {
    let output = umbra(&["pddl", "check", "assets/domains/lamp.pddl"]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert_eq!(
        stdout(&output),
        "domain lamp\n  requirements: :strips :typing\n  2 types, 0 constants, 3 predicates, 0 functions, 2 actions, 0 durative actions\n"
    );
}

#[test]
fn lamp_problem_and_plan() {
    let scratch_dir = tempfile::tempdir().unwrap();
    let plan = scratch(
        &scratch_dir,
        "lamp.plan",
        "; Table 6.1\n(pick p1 l1)\n(place p1 fixture)\n(pick p2 l2)\n(place p2 fixture)\n(pick p3 l3)\n(place p3 fixture)\n(pick p4 l4)\n(place p4 fixture)\n",
    );
    let output = umbra(&["pddl", "check", "assets/domains/lamp.pddl", "assets/domains/lamp_problem.pddl", &plan]);
    assert!(output.status.success(), "{}{}", stdout(&output), stderr(&output));
    let text = stdout(&output);
    assert!(text.contains("problem lamp-assembly (domain lamp)\n  9 objects, 5 initial facts, 0 initial fluent values\n"), "{text}");
    assert!(text.contains("grounding: 40 reachable ground actions from 2 schemas"), "{text}");
    assert!(text.contains(": VALID, 8 steps, goal satisfied\n"), "{text}");
}

#[test]
fn val_depots_triple_is_valid() {
    let Some(dir) = depots() else { return };
    let output = umbra(&["pddl", "check", &path(&dir, "Depots.pddl"), &path(&dir, "pfile1"), &path(&dir, "pfile1.plan")]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(text.starts_with("domain depot\n  requirements: :typing\n  9 types, 0 constants, 6 predicates"), "{text}");
    assert!(text.contains("13 objects, 18 initial facts"), "{text}");
    assert!(text.contains("  goal: (and (on crate0 pallet2) (on crate1 pallet1))\n"), "{text}");
    assert!(text.contains("grounding: 90 reachable ground actions from 5 schemas"), "{text}");
    assert!(text.contains("pfile1.plan: VALID, 11 steps, goal satisfied\n"), "{text}");
}

#[test]
fn invalid_plan_names_the_step_and_literal_and_exits_1() {
    let scratch_dir = tempfile::tempdir().unwrap();
    let Some(dir) = depots() else { return };
    let original = std::fs::read_to_string(dir.join("pfile1.plan")).unwrap();
    let dropped: Vec<&str> = original.lines().filter(|line| !line.contains("(load hoist0 crate1 truck1 depot0)")).collect();
    let plan = scratch(&scratch_dir, "dropped.plan", &dropped.join("\n"));
    let output = umbra(&["pddl", "check", &path(&dir, "Depots.pddl"), &path(&dir, "pfile1"), &plan]);
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(text.contains("INVALID after 7 of 10 steps"), "{text}");
    assert!(
        text.contains(
            "dropped.plan:8:10: step 8 (line 8) (unload hoist1 crate1 truck1 distributor0): precondition not satisfied: (in crate1 truck1)"
        ),
        "{text}"
    );
}

#[test]
fn unmet_goal_exits_1_and_shows_the_state() {
    let scratch_dir = tempfile::tempdir().unwrap();
    let Some(dir) = depots() else { return };
    let plan = scratch(&scratch_dir, "prefix.plan", "0: (drive truck0 distributor1 distributor0)\n");
    let output = umbra(&["pddl", "check", &path(&dir, "Depots.pddl"), &path(&dir, "pfile1"), &plan, "--show-state"]);
    assert_eq!(output.status.code(), Some(1));
    let text = stdout(&output);
    assert!(
        text.contains(
            "all 1 steps apply, but the goal is NOT satisfied\n  unsatisfied goal conditions: (on crate0 pallet2), (on crate1 pallet1)"
        ),
        "{text}"
    );
    assert!(text.contains("final state:\n") && text.contains("  (at truck0 distributor0)\n"), "{text}");
}

#[test]
fn pddl_plus_is_rejected_with_position_and_exit_2() {
    let Some(dir) = shared_testdata("pddl/KCL-Planning+VAL/samples/domainsWithEventsAndProcesses/Coffee") else { return };
    let coffee = dir.join("coffeemaking.pddl");
    let output = umbra(&["pddl", "check", &coffee.display().to_string()]);
    assert_eq!(output.status.code(), Some(2));
    let message = stderr(&output);
    assert!(message.starts_with("error: ") && message.contains("coffeemaking.pddl:2:75: expected"), "{message}");
    assert!(message.contains("unsupported: PDDL+ processes/events"), "{message}");
}

#[test]
fn errors_carry_file_line_and_column() {
    let scratch_dir = tempfile::tempdir().unwrap();
    let domain = scratch(&scratch_dir, "broken.pddl", "(define (domain d)\n  (:predicates (p))\n  (:action a :effect (q)))\n");
    let output = umbra(&["pddl", "check", &domain]);
    assert_eq!(output.status.code(), Some(2));
    let message = stderr(&output);
    assert!(message.contains("broken.pddl:3:22: expected a declared predicate (`q` is not in `:predicates`), found `(q)`"), "{message}");

    let problem =
        scratch(&scratch_dir, "bad_problem.pddl", "(define (problem p) (:domain lamp)\n  (:objects p1 - part)\n  (:init (at p1 l9)))\n");
    let output = umbra(&["pddl", "check", "assets/domains/lamp.pddl", &problem]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("bad_problem.pddl:3:17: expected a declared constant or object (`l9` is not declared)"),
        "{}",
        stderr(&output)
    );

    let plan = scratch(&scratch_dir, "bad.plan", "(pick p1 l1)\nsoon: (place p1 l2)\n");
    let output = umbra(&["pddl", "check", "assets/domains/lamp.pddl", "assets/domains/lamp_problem.pddl", &plan]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("bad.plan:2:1: expected a timestamp like `0.001:` before `(`"), "{}", stderr(&output));

    let output = umbra(&["pddl", "check", "assets/domains/no-such-domain.pddl"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("cannot read assets/domains/no-such-domain.pddl"), "{}", stderr(&output));
}

#[test]
fn grounding_cap_is_a_clear_error() {
    let output = umbra(&["pddl", "check", "assets/domains/lamp.pddl", "assets/domains/lamp_problem.pddl", "--max-ground-actions", "5"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("grounding failed: grounding produced more than 5 reachable actions"), "{}", stderr(&output));
}
