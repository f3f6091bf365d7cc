//! `report.md` and the PNG plots of `umbra eval dsn` and `umbra eval han`.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;

use super::dsn::{DsnEvaluation, LampSeed, Run};
use super::han::{ANY_ORDER_DESIGNS, DESIGNS, HanEvaluation, PACES, SHORT_NAMES};
use super::stats::Summary;
use crate::plots::{grouped_bars, plot_error, register_plot_font, rows_height};

/// Picks a design's value of a seed (travel or cycle time, by `value`).
type Pick<'a> = &'a dyn Fn(&LampSeed, fn(&Run) -> f64) -> f64;

/// A design's per-seed ratio to the best fixed order, for travel and for cycle time.
struct Ratios {
    name: String,
    travel: Vec<f64>,
    cycle: Vec<f64>,
}

fn ratios(evaluation: &DsnEvaluation, scenario: usize) -> Vec<Ratios> {
    let seeds: Vec<&LampSeed> = evaluation.seeds.iter().filter(|seed| seed.scenario == scenario).collect();
    let ratio = |seed: &LampSeed, value: fn(&Run) -> f64, run: f64| run / seed.fixed.iter().map(value).fold(f64::INFINITY, f64::min);
    let travel = |run: &Run| run.travel_m;
    let cycle = |run: &Run| run.cycle_secs;
    let design = |name: &str, pick: Pick<'_>| Ratios {
        name: name.to_owned(),
        travel: seeds.iter().map(|seed| ratio(seed, travel, pick(seed, travel))).collect(),
        cycle: seeds.iter().map(|seed| ratio(seed, cycle, pick(seed, cycle))).collect(),
    };
    let mean = |seed: &LampSeed, value: fn(&Run) -> f64| seed.fixed.iter().map(value).sum::<f64>() / seed.fixed.len() as f64;
    let worst = |seed: &LampSeed, value: fn(&Run) -> f64| seed.fixed.iter().map(value).fold(f64::NEG_INFINITY, f64::max);
    vec![
        design("DSN (Fig 6.6)", &|seed, value| value(&seed.dsn)),
        design("24 guarded orders (Fig 6.4)", &|seed, value| value(&seed.guarded)),
        design("p1-p2-p3-p4 (Fig 6.3)", &|seed, value| value(&seed.fixed[0])),
        design("a fixed order, mean of 24", &mean),
        design("the worst fixed order", &worst),
    ]
}

fn cell(summary: Option<Summary>, digits: usize) -> String {
    summary.map_or_else(|| "–".to_owned(), |s| format!("{:.digits$} | {:.digits$} | {:.digits$}", s.mean, s.median, s.p95))
}

/// The DSN report (Markdown).
pub fn dsn_markdown(evaluation: &DsnEvaluation, command: &str) -> String {
    let mut out = String::new();
    let all = &evaluation.seeds;
    let (first, last) = (all.first().map_or(0, |s| s.seed), all.last().map_or(0, |s| s.seed));
    let _ = writeln!(out, "# Dynamic Sequence Node: lamp assembly (thesis §6.2.5)\n");
    let _ = writeln!(
        out,
        "Produced by `{command}`. Seeds {first}–{last}; per seed l1–l4 lie at random over the tray area; in the second scenario two parts are moved at random times between 2 s and 25 s (the same layout and moves for every design). Ratios divide each run by the best of the 24 fixed orders on the same seed and scenario — the best order, known only afterwards.\n"
    );
    for (scenario, (name, _)) in super::dsn::SCENARIOS.iter().enumerate() {
        dsn_scenario(&mut out, evaluation, scenario, name);
    }
    dsn_sizes_and_solver(&mut out, evaluation);
    let _ =
        writeln!(out, "![travel ratios](dsn_travel.png)\n\n![cycle-time ratios](dsn_cycle.png)\n\n![heuristic gap](dsn_heuristic_gap.png)");
    out
}

fn dsn_scenario(out: &mut String, evaluation: &DsnEvaluation, scenario: usize, name: &str) {
    let seeds: Vec<&LampSeed> = evaluation.seeds.iter().filter(|seed| seed.scenario == scenario).collect();
    let _ = writeln!(out, "## {name}: ratio to the best fixed order of each seed ({} seeds)\n", seeds.len());
    let _ = writeln!(out, "| design | travel: mean | median | p95 | cycle time: mean | median | p95 |");
    let _ = writeln!(out, "|---|---|---|---|---|---|---|");
    for design in ratios(evaluation, scenario) {
        let _ = writeln!(out, "| {} | {} | {} |", design.name, cell(Summary::of(&design.travel), 3), cell(Summary::of(&design.cycle), 3));
    }
    let dsn_travel: Vec<f64> = seeds.iter().map(|s| s.dsn.travel_m).collect();
    let dsn_cycle: Vec<f64> = seeds.iter().map(|s| s.dsn.cycle_secs).collect();
    let best_travel: Vec<f64> = seeds.iter().map(|s| s.fixed.iter().map(|r| r.travel_m).fold(f64::INFINITY, f64::min)).collect();
    let wins = seeds.iter().zip(&best_travel).filter(|(s, best)| s.dsn.travel_m <= **best * 1.0005).count();
    let choices: u64 = seeds.iter().map(|s| s.dsn_choices).sum();
    let rejections: u64 = seeds.iter().map(|s| s.dsn_rejections).sum();
    let _ = writeln!(out);
    if let (Some(travel), Some(cycle)) = (Summary::of(&dsn_travel), Summary::of(&dsn_cycle)) {
        let _ = writeln!(out, "DSN absolute: travel {} m, cycle time {} s.", travel.brief(3), cycle.brief(2));
    }
    let _ = writeln!(
        out,
        "The DSN travelled no more than the best fixed order (within 0.05 %) on {wins} of {} seeds. It chose an order {choices} times ({:.1} per run); the STRIPS simulation overruled the cheapest pairwise-feasible order {rejections} times.\n",
        seeds.len(),
        choices as f64 / seeds.len().max(1) as f64
    );
}

fn dsn_sizes_and_solver(out: &mut String, evaluation: &DsnEvaluation) {
    let _ = writeln!(out, "## Tree size and static check\n");
    let _ = writeln!(out, "| design | nodes | `umbra check` time (median of 5) | diagnostics |");
    let _ = writeln!(out, "|---|---|---|---|");
    for size in &evaluation.sizes {
        let _ = writeln!(out, "| {} | {} | {:.2} ms | {} |", size.name, size.nodes, size.check_msec, size.diagnostics);
    }
    if evaluation.sizes.iter().any(|size| size.diagnostics > 0) {
        let _ = writeln!(
            out,
            "\nThe guarded tree's diagnostics are warnings that `nearer`, which the cell's perception keeps, is not a predicate of the lamp's PDDL domain. Check times are of the binary that produced this report (a debug build runs several times slower than a release build)."
        );
    }
    let _ = writeln!(out, "\n## Ordering solver\n");
    let _ = writeln!(
        out,
        "Seeded problems: distances between random points minus a random quality bonus (negative costs occur), every seventh edge infeasible.\n"
    );
    let _ = writeln!(out, "| children | problems | Held–Karp's optimum = brute force's |");
    let _ = writeln!(out, "|---|---|---|");
    for (n, problems, equal) in &evaluation.solver.exact {
        let _ = writeln!(out, "| {n} | {problems} | {equal} |");
    }
    let _ = writeln!(out, "\n| children | heuristic's gap to the optimum: mean | median | p95 | max |");
    let _ = writeln!(out, "|---|---|---|---|---|");
    for (n, gaps) in &evaluation.solver.gaps {
        if let Some(s) = Summary::of(gaps) {
            let _ = writeln!(out, "| {n} | {:.2} % | {:.2} % | {:.2} % | {:.2} % |", s.mean, s.median, s.p95, s.max);
        }
    }
    let _ = writeln!(out, "\nTimes of the solver itself are measured by `cargo bench --bench order` (criterion), not here.\n");
}

/// The DSN plots; returns the file names.
pub fn dsn_plots(evaluation: &DsnEvaluation, directory: &Path) -> Result<Vec<String>> {
    register_plot_font()?;
    // The plots show the run-time-moves scenario, where the designs differ most.
    let designs = ratios(evaluation, super::dsn::SCENARIOS.len() - 1);
    let names: Vec<String> = designs.iter().map(|d| d.name.clone()).collect();
    let mut files = Vec::new();
    for (file, title, pick) in [
        (
            "dsn_travel.png",
            "Travel / best fixed order of the seed (two run-time moves)",
            (|d: &Ratios| &d.travel) as fn(&Ratios) -> &Vec<f64>,
        ),
        ("dsn_cycle.png", "Cycle time / best fixed order of the seed (two run-time moves)", |d: &Ratios| &d.cycle),
    ] {
        let values: Vec<(Option<f64>, Option<f64>)> =
            designs.iter().map(|d| Summary::of(pick(d)).map_or((None, None), |s| (Some(s.mean), Some(s.p95)))).collect();
        let top = values.iter().filter_map(|v| v.1).fold(1.0, f64::max) * 1.05;
        let path = directory.join(file);
        let root = BitMapBackend::new(&path, (1100, rows_height(names.len()))).into_drawing_area();
        grouped_bars(&root, title, "ratio (1 = the best fixed order)", &names, &values, ["mean", "p95"], (0.0, top))?;
        root.present().map_err(plot_error)?;
        files.push(file.to_owned());
    }
    let gap_names: Vec<String> = evaluation.solver.gaps.iter().map(|(n, _)| format!("{n} children")).collect();
    let gap_values: Vec<(Option<f64>, Option<f64>)> =
        evaluation.solver.gaps.iter().map(|(_, gaps)| Summary::of(gaps).map_or((None, None), |s| (Some(s.mean), Some(s.max)))).collect();
    let top = gap_values.iter().filter_map(|v| v.1).fold(1.0, f64::max) * 1.1;
    let file = "dsn_heuristic_gap.png";
    let path = directory.join(file);
    let root = BitMapBackend::new(&path, (1100, rows_height(gap_names.len()))).into_drawing_area();
    grouped_bars(&root, "Heuristic's cost above the Held–Karp optimum", "gap (%)", &gap_names, &gap_values, ["mean", "max"], (0.0, top))?;
    root.present().map_err(plot_error)?;
    files.push(file.to_owned());
    Ok(files)
}

/// The HRC report (Markdown).
pub fn han_markdown(evaluation: &HanEvaluation, command: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# Human Action Nodes and the dispatcher: HRC screwing (thesis §6.3.5)\n");
    let _ = writeln!(
        out,
        "Produced by `{command}`. {} seeds per human pace. The human's task times are seeded uniform draws (placing three screws 6–12 s, removing the lamp 3–6 s, 0–2 s before starting, all scaled by the pace); perception shows their work 0.3 s later. The first three designs run through the engine's dispatcher, the human working on the robot's requests: the sequential tree (Fig 6.9 with HANs, one tree), the lamp and gearbox HAN trees (Fig 6.10a, two trees) and the parallel tree (Fig 6.10b, one tree); ratios are to the sequential tree. The last two have a human who places the six screws one at a time (a third of the three-screw time each) in their own seeded order, unasked (Fig 6.14): a DSN that waits for the human and keeps clear of their hand, against fastening in a fixed order; ratios are to the fixed order. Idle = makespan − busy time.\n",
        evaluation.seeds
    );
    for (pace, factor) in PACES {
        let _ = writeln!(out, "## {pace} human (task times × {factor})\n");
        let _ = writeln!(
            out,
            "| design | makespan (s): mean | median | p95 | robot idle (s): mean | median | p95 | human idle (s): mean | median | p95 | makespan / baseline: mean | p95 |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|");
        let groups: [(&[&str], &str); 2] = [(&DESIGNS, DESIGNS[0]), (&ANY_ORDER_DESIGNS, ANY_ORDER_DESIGNS[1])];
        for (designs, baseline) in groups {
            for &design in designs {
                let runs = evaluation.runs(pace, design);
                let makespan: Vec<f64> = runs.iter().map(|r| r.makespan_secs).collect();
                let robot: Vec<f64> = runs.iter().map(|r| r.robot_idle_secs).collect();
                let human: Vec<f64> = runs.iter().map(|r| r.human_idle_secs).collect();
                let ratio = evaluation.ratio_to(pace, design, baseline);
                let ratio_cell = Summary::of(&ratio).map_or_else(|| "–".to_owned(), |s| format!("{:.3} | {:.3}", s.mean, s.p95));
                let _ = writeln!(
                    out,
                    "| {design} | {} | {} | {} | {ratio_cell} |",
                    cell(Summary::of(&makespan), 1),
                    cell(Summary::of(&robot), 1),
                    cell(Summary::of(&human), 1)
                );
            }
        }
        let _ = writeln!(out);
    }
    // `han::evaluate` fails on a run that leaves the task unfinished.
    let _ = writeln!(out, "Runs that did not finish: 0.\n");
    let _ = writeln!(out, "![makespan and robot idle time](han_makespan.png)");
    out
}

/// The HRC plot; returns the file name.
pub fn han_plots(evaluation: &HanEvaluation, directory: &Path) -> Result<Vec<String>> {
    register_plot_font()?;
    let mut names = Vec::new();
    let mut values = Vec::new();
    for (pace, _) in PACES {
        let any_order = ANY_ORDER_DESIGNS.into_iter().zip(["any order: DSN", "any order: fixed"]);
        for (design, short) in DESIGNS.into_iter().zip(SHORT_NAMES).chain(any_order) {
            let runs = evaluation.runs(pace, design);
            let mean = |value: fn(&super::han::HanRun) -> f64| Summary::of(&runs.iter().map(value).collect::<Vec<_>>()).map(|s| s.mean);
            names.push(format!("{pace} human: {short}"));
            values.push((mean(|r| r.makespan_secs), mean(|r| r.robot_idle_secs)));
        }
    }
    let top = values.iter().filter_map(|v| v.0).fold(1.0, f64::max) * 1.05;
    let file = "han_makespan.png";
    let path = directory.join(file);
    let root = BitMapBackend::new(&path, (1100, rows_height(names.len()))).into_drawing_area();
    grouped_bars(
        &root,
        "HRC screwing: mean makespan and robot idle time",
        "seconds",
        &names,
        &values,
        ["makespan", "robot idle"],
        (0.0, top),
    )?;
    root.present().map_err(plot_error)?;
    Ok(vec![file.to_owned()])
}
