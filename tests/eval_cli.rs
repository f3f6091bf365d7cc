//! `umbra eval dsn|han` as CI runs it: the 2-seed smoke versions of the thesis ch. 6
//! evaluations write a report with every table and their plots.

#![allow(clippy::unwrap_used)]

use umbra_tests::{both, umbra};

fn scratch(name: &str) -> std::path::PathBuf {
    let directory = std::env::temp_dir().join(format!("umbra-eval-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&directory);
    directory
}

#[test]
fn the_dsn_evaluation_reports_every_design_and_the_solver() {
    let out = scratch("dsn");
    let output = umbra(&["eval", "dsn", "--seeds", "2", "--out", out.to_str().unwrap()]);
    assert!(output.status.success(), "{}", both(&output));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "## static layout",
        "## two run-time moves",
        "| DSN (Fig 6.6) |",
        "| 24 guarded orders (Fig 6.4) | 337 |",
        "| 10 | 2 | 2 |",
        "heuristic's gap",
    ] {
        assert!(report.contains(needle), "`{needle}` missing from\n{report}");
    }
    // With a static layout the DSN's model of the cell is exact: it matches the best fixed order.
    let static_row = report.lines().find(|line| line.starts_with("| DSN (Fig 6.6) | 1.000 | 1.000 | 1.000 |"));
    assert!(static_row.is_some(), "{report}");
    for plot in ["dsn_travel.png", "dsn_cycle.png", "dsn_heuristic_gap.png"] {
        assert!(std::fs::read(out.join(plot)).unwrap().starts_with(b"\x89PNG"), "{plot}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_han_evaluation_reports_every_pace_and_design() {
    let out = scratch("han");
    let output = umbra(&["eval", "han", "--seeds", "2", "--out", out.to_str().unwrap()]);
    assert!(output.status.success(), "{}", both(&output));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "## slow human",
        "## nominal human",
        "## fast human",
        "| HAN trees, dispatched (Fig 6.10a) |",
        "| DSN waiting for the human (Fig 6.14) |",
        "Runs that did not finish: 0.",
    ] {
        assert!(report.contains(needle), "`{needle}` missing from\n{report}");
    }
    assert!(std::fs::read(out.join("han_makespan.png")).unwrap().starts_with(b"\x89PNG"));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_phast_evaluation_reports_both_cells_at_every_noise_level() {
    let out = scratch("phast");
    let output = umbra(&["eval", "phast", "--seeds", "2", "--out", out.to_str().unwrap()]);
    assert!(output.status.success(), "{}", both(&output));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "## drawer",
        "## pouring",
        "| zero | assisted | 2/2 |",
        "| high | unassisted |",
        "Effect of assistance",
        "assets/eval/phast_operator.json",
    ] {
        assert!(report.contains(needle), "`{needle}` missing from\n{report}");
    }
    for plot in ["phast_time.png", "phast_deviation.png"] {
        assert!(std::fs::read(out.join(plot)).unwrap().starts_with(b"\x89PNG"));
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_bad_evaluation_name_is_refused() {
    let output = umbra(&["eval", "welding", "--out", "/nonexistent"]);
    assert!(!output.status.success());
    assert!(both(&output).contains("invalid value 'welding'"), "{}", both(&output));
}
