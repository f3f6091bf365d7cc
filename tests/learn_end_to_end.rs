//! Demonstrations → learning → library file → its MSTs load as valid engine trees whose models
//! pass the engine's checks (thesis ch. 5). The forging demonstrations come from the simulated
//! forging cell (`umbra_cells`), the learning from `umbra_library`. The second half runs the
//! `umbra learn` binary itself.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use umbra_cells::CellError;
use umbra_cells::cells::forging::{ForgingConfig, generate_demonstrations};
use umbra_engine::logic::parse_formula;
use umbra_engine::{Limits, NodeKind};
use umbra_library::demo::{AnyDemonstration, parse_any, write_demonstration_csv};
use umbra_library::library::check::check_library;
use umbra_library::library::{EntryKind, LibraryFile};
use umbra_library::pipeline::{LearnParams, learn_library};
use umbra_library::report::markdown::render;
use umbra_tests::{both as text, umbra};

/// Short executions (the default schedule has 93–302 strokes; this keeps a debug test fast).
fn short_forging() -> ForgingConfig {
    ForgingConfig { strokes: [30, 45], passes: [3, 4], ..ForgingConfig::default() }
}

fn forging_demonstrations(count: usize) -> Vec<AnyDemonstration> {
    let mut demos = Vec::new();
    generate_demonstrations(count, 11, &short_forging(), |_, demo| -> Result<(), CellError> {
        // Through the file format, as `umbra learn` reads what `umbra sim forging` writes.
        demos.push(parse_any(&demo.name, &write_demonstration_csv(&demo), &Limits::default()).unwrap());
        Ok(())
    })
    .unwrap();
    demos
}

fn fast_params() -> LearnParams {
    let mut params = LearnParams::default();
    params.logistic.max_rows = 400;
    params.logistic.max_iterations = 10;
    params
}

fn node_kinds(library: &LibraryFile) -> Vec<NodeKind> {
    library.entries.iter().flat_map(|e| e.tree.trees.values()).flat_map(|t| t.iter().map(|(_, n)| n.kind.clone())).collect()
}

#[test]
fn forging_cell_demonstrations_to_a_checked_library_with_table_5_2() {
    let demos = forging_demonstrations(3);
    let mut stages = Vec::new();
    let outcome = learn_library(&demos, &fast_params(), &mut |p| stages.push(p.stage)).unwrap();
    assert!(stages.iter().any(|s| s.contains("aligning")), "progress was reported: {stages:?}");

    // The library file survives a JSON round trip and names its sources.
    let library = LibraryFile::from_json(&outcome.library.to_json(), &Limits::default()).unwrap();
    assert_eq!(library, outcome.library);
    assert_eq!(library.provenance.sources.len(), demos.len());
    assert!(library.provenance.sources.iter().all(|s| s.source.as_deref().is_some_and(|s| s.starts_with("umbra-cells forging"))));
    // Engine checks: every MST compiles with a registry of its leaves, has no structure
    // problems, succeeds when its leaves succeed, has no error in umbra_engine::analysis, and
    // every precondition parses and compiles over the domain's fluents.
    let problems = check_library(&library);
    assert!(problems.is_empty(), "{problems:#?}");
    for entry in &library.entries {
        assert!(entry.tree.main().unwrap().structure_problems().is_empty(), "{}", entry.name);
        parse_formula(&entry.model.precondition).unwrap();
    }
    for model in outcome.report.domains[0].action_models.iter().chain(&outcome.report.domains[0].pattern_models) {
        assert_eq!(model.fol_disagreements, 0, "{}: FOL text and decision tree disagree", model.name);
    }

    // Fig 5.10: the strokes of a pass become a repeat decorator.
    assert!(node_kinds(&library).iter().any(|k| matches!(k, NodeKind::Repeat { times: Some(n) } if *n >= 2)));
    // The idle pattern models the billet cooling (lingering effect).
    let idle = library.entry("forging_idle").unwrap();
    assert_eq!(idle.kind, EntryKind::Lingering);
    assert_eq!(idle.model.numeric_effects.iter().map(|e| e.attribute.as_str()).collect::<Vec<_>>(), ["billet_temp_c"]);

    // Table 5.2: hysteresis against the baselines on the cell's ground-truth labels.
    let table = outcome.report.domains[0].discretization.as_ref().unwrap();
    let hysteresis = &table.rows[0].metrics;
    let gmm = &table.rows.iter().find(|r| r.method.starts_with("GMM")).unwrap().metrics;
    assert!(hysteresis.any_match > 0.9 && hysteresis.exact_match > gmm.exact_match, "{hysteresis:?} vs {gmm:?}");
    assert!(["k", "h", "l"].iter().all(|p| table.sensitivity.iter().any(|r| r.parameter == *p)));
    let markdown = render(&outcome.report, &outcome.library, &[]);
    for needle in ["Table 5.2", "TSLSTM (thesis)", "Sensitivity", "Patterns and MSTs"] {
        assert!(markdown.contains(needle), "report lacks {needle}");
    }
}

fn is_png(path: &Path) -> bool {
    std::fs::read(path).unwrap().starts_with(b"\x89PNG\r\n\x1a\n")
}

#[test]
fn umbra_learn_generates_learns_and_writes_library_and_report() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    let config = dir.join("forging.json");
    std::fs::write(&config, serde_json::to_string(&short_forging()).unwrap()).unwrap();
    let params = dir.join("params.json");
    std::fs::write(&params, r#"{"logistic": {"max_rows": 400, "max_iterations": 10}}"#).unwrap();
    let demos = dir.join("demos");
    let s = |p: &Path| p.to_str().unwrap().to_owned();
    let output = umbra(&["learn", "--generate-forging", "3", "--forging-config", &s(&config), "--seed", "4", "--out-demos", &s(&demos)]);
    assert!(output.status.success(), "{}", text(&output));
    assert!(String::from_utf8_lossy(&output.stdout).contains("wrote 3 demonstrations"), "{}", text(&output));
    let output = umbra(&["learn", "--generate-macro", "8", "--seed", "4", "--out-demos", &s(&demos.join("macro"))]);
    assert!(output.status.success(), "{}", text(&output));

    // Same seed, same demonstrations (the cell is deterministic).
    let again = dir.join("again");
    let output = umbra(&["learn", "--generate-forging", "1", "--forging-config", &s(&config), "--seed", "4", "--out-demos", &s(&again)]);
    assert!(output.status.success(), "{}", text(&output));
    assert_eq!(std::fs::read(again.join("forging_4_000.csv")).unwrap(), std::fs::read(demos.join("forging_4_000.csv")).unwrap());

    let library = dir.join("library.json");
    let report = dir.join("report");
    let output =
        umbra(&["learn", &s(&demos), &s(&demos.join("macro")), "--params", &s(&params), "--out", &s(&library), "--report", &s(&report)]);
    assert!(output.status.success(), "{}", text(&output));
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("forging_idle") && stdout.contains("macro_idle"), "summary table: {stdout}");
    let loaded = LibraryFile::from_json(&std::fs::read_to_string(&library).unwrap(), &Limits::default()).unwrap();
    assert!(check_library(&loaded).is_empty());
    assert_eq!(loaded.domains.iter().map(|d| d.name.as_str()).collect::<Vec<_>>(), ["forging", "macro"]);

    let markdown = std::fs::read_to_string(report.join("report.md")).unwrap();
    for needle in ["Table 5.2", "Sensitivity", "Recovery of the true models", "Cybernetics Core caveat"] {
        assert!(markdown.contains(needle), "report.md lacks {needle}");
    }
    let pngs: Vec<PathBuf> =
        std::fs::read_dir(&report).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "png")).collect();
    assert!(pngs.len() >= 3, "{pngs:?}");
    for png in &pngs {
        assert!(is_png(png), "{}", png.display());
        let name = png.file_name().unwrap().to_str().unwrap();
        assert!(markdown.contains(name), "report.md does not link {name}");
    }
}

#[test]
fn umbra_learn_reports_bad_input_with_file_and_line() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "# format: umbra-demonstration 1\ntime_s,x_m,y_m,z_m\n0.0,0.0,0.0,0.0\n0.02,0.1,oops,0.0\n").unwrap();
    let output = umbra(&["learn", bad.to_str().unwrap(), "--out", dir.join("library.json").to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2), "{}", text(&output));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("bad.csv: 4:10: expected"), "file, line:column and what was expected: {stderr}");
    assert!(!dir.join("library.json").exists(), "nothing is written on error");

    let output = umbra(&["learn", "--generate-forging", "1"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("--out-demos"), "{}", text(&output));
    let output = umbra(&["learn", dir.join("missing").to_str().unwrap(), "--out", dir.join("l.json").to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("missing"), "{}", text(&output));
}
