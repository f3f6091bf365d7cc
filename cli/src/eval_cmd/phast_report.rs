//! `report.md` and the PNG plots of `umbra eval phast`.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;

use super::phast::{CELLS, LEVELS, PhastEvaluation, PhastRun};
use super::stats::Summary;
use crate::plots::{grouped_bars, plot_error, register_plot_font, rows_height};

/// `mean ± sd (p5–p95)`-style cell of a sample; `–` when empty or all NaN.
fn spread(values: &[f64], digits: usize) -> String {
    Summary::of(values).map_or_else(|| "–".to_owned(), |s| format!("{:.digits$} ± {:.digits$} (p95 {:.digits$})", s.mean, s.std_dev, s.p95))
}

/// Paired differences this small are numerical noise, not an effect.
const EQUAL: f64 = 1e-6;

/// A paired difference: mean, its 95 % confidence interval (normal approximation) and on how
/// many seeds assistance gave the lower and the higher value.
fn effect(differences: &[f64], digits: usize) -> String {
    let Some(summary) = Summary::of(differences) else { return "–".to_owned() };
    #[allow(clippy::cast_precision_loss)] // seed counts
    let half_width = 1.96 * summary.std_dev / (summary.count as f64).sqrt();
    let lower = differences.iter().filter(|d| **d < -EQUAL).count();
    let higher = differences.iter().filter(|d| **d > EQUAL).count();
    format!(
        "{:+.digits$} [{:+.digits$}, {:+.digits$}]; lower in {lower}, higher in {higher} of {}",
        summary.mean,
        summary.mean - half_width,
        summary.mean + half_width,
        summary.count
    )
}

/// Picks one number of a run.
type Value = fn(&PhastRun) -> f64;

fn values(runs: &[PhastRun], value: Value) -> Vec<f64> {
    runs.iter().map(value).collect()
}

/// The teleoperation report (Markdown).
pub fn phast_markdown(evaluation: &PhastEvaluation, command: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# Shared-control assistance: PHAST trees vs direct teleoperation (thesis §6.4)\n");
    let _ = writeln!(
        out,
        "Produced by `{command}`. {} seeds per cell and operator noise level; each seed gives the assisted run (the PHAST tree) and the unassisted run (the identity mapping 𝓘 alone) the same start and the same simulated operator. The operator (`umbra_cells::operator`) intends the task's next motion and sends it through a hand with reaction delay, a second-order response (overshoot), Ornstein–Uhlenbeck drift, tremor and white noise, with the parameters of `assets/eval/phast_operator.json`, fixed before the first run:\n",
        evaluation.seeds
    );
    let _ = writeln!(out, "| level | delay (s) | damping ζ | response (Hz) | drift (m/s, °/s) | tremor (m/s, °/s) | noise (m/s, °/s) |");
    let _ = writeln!(out, "|---|---|---|---|---|---|---|");
    for level in LEVELS {
        if let Some(model) = evaluation.operators.get(level) {
            let _ = writeln!(
                out,
                "| {level} | {} | {} | {} | {}, {} | {}, {} | {}, {} |",
                model.reaction_delay_secs,
                model.damping_ratio,
                model.response_hz,
                model.drift_m_per_s,
                model.drift_deg_per_s,
                model.tremor_m_per_s,
                model.tremor_deg_per_s,
                model.noise_m_per_s,
                model.noise_deg_per_s
            );
        }
    }
    let _ = writeln!(
        out,
        "\n**Drawer** (§6.4.1): approach the handle along a line (`project_to(handle)`), align the grasp (`restrict_axes(rx ry rz)`), pull along the rail (`restrict_axes(x)`); 6-D input. Deviation: the TCP's distance from the ideal path start → handle → open drawer; angle: the grip's largest misalignment while pulling; misses: reaching the drawer front beside the handle, or the grip slipping. Success: 0.25 m open within 40 s.\n\n**Pouring** (§6.4.7, Fig 6.13): translate on the line to the cup, rotate about the bottle's base, then about its neck; the operator's joystick has three axes and a 0.5 s mode switch between translating and rotating (with assistance the phases make the switch, without it the operator must). Deviation: the neck's horizontal distance from the cup's centre while water flows; angle: how far the bottle's axis leans out of the ideal tilting plane (normal to eq 6.18's axis) while water flows. Success: 0.2 l in the cup within 60 s.\n"
    );
    for cell in CELLS {
        let _ = writeln!(out, "## {cell}\n");
        let _ = writeln!(
            out,
            "| level | mode | success | time to success (s) | deviation mean (mm) | deviation max (mm) | {} |",
            extra_header(cell)
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|");
        for level in LEVELS {
            for (assisted, mode) in [(true, "assisted"), (false, "unassisted")] {
                let runs = evaluation.runs(cell, level, assisted);
                let successes = runs.iter().filter(|run| run.success).count();
                let _ = writeln!(
                    out,
                    "| {level} | {mode} | {successes}/{} | {} | {} | {} | {} |",
                    runs.len(),
                    spread(&values(&runs, |r| r.time_secs), 2),
                    spread(&values(&runs, |r| r.deviation_mean_mm), 1),
                    spread(&values(&runs, |r| r.deviation_max_mm), 1),
                    extra(cell, &runs)
                );
            }
        }
        let _ = writeln!(
            out,
            "\nEffect of assistance (assisted − unassisted, paired by seed: mean [95 % CI]; on how many seeds assisted is lower and higher, differences within 10⁻⁶ counting as equal):\n"
        );
        let _ = writeln!(
            out,
            "| level | time to success (s; seeds where both succeeded) | deviation mean (mm) | deviation max (mm) | {} |",
            extra_header(cell)
        );
        let _ = writeln!(out, "|---|---|---|---|---|");
        for level in LEVELS {
            let extra_effect = if cell == "drawer" {
                effect(&evaluation.paired_difference(cell, level, |r| r.misses), 2)
            } else {
                effect(&evaluation.paired_difference(cell, level, |r| r.spilled_fraction), 3)
            };
            let _ = writeln!(
                out,
                "| {level} | {} | {} | {} | {extra_effect} |",
                effect(&evaluation.paired_difference(cell, level, |r| r.time_secs), 2),
                effect(&evaluation.paired_difference(cell, level, |r| r.deviation_mean_mm), 1),
                effect(&evaluation.paired_difference(cell, level, |r| r.deviation_max_mm), 1)
            );
        }
        let _ = writeln!(out);
    }
    sanity(evaluation, &mut out);
    let _ = writeln!(out, "![time to success](phast_time.png)\n\n![path deviation](phast_deviation.png)");
    out
}

/// The zero-noise check: assistance must neither help nor hurt a perfect operator.
fn sanity(evaluation: &PhastEvaluation, out: &mut String) {
    let largest = |cell: &str, value: Value| evaluation.paired_difference(cell, "zero", value).iter().map(|d| d.abs()).fold(0.0, f64::max);
    let _ = writeln!(out, "## Sanity check: a perfect operator (zero noise)\n");
    let _ = writeln!(
        out,
        "Drawer: the largest difference assisted − unassisted over the seeds is {:.3} s in completion time, {:.3} mm in mean and {:.3} mm in largest path deviation, {:.0} handle misses. The perfect operator intends motion the constraints pass unchanged, so the runs agree but for the tick in which the tree enters the align phase before the gripper closes (0.02 s).\n",
        largest("drawer", |r| r.time_secs),
        largest("drawer", |r| r.deviation_mean_mm),
        largest("drawer", |r| r.deviation_max_mm),
        largest("drawer", |r| r.misses)
    );
    let unassisted = evaluation.runs("pouring", "zero", false);
    let _ = writeln!(
        out,
        "Pouring is not a neutral check, and is not meant to be: the operator's joystick has three axes and a mode switch, so without assistance even a perfect operator turns the bottle about its base (the frame the identity mapping moves) instead of its neck, and the neck leaves the cup while it corrects by translating — {} of {} unassisted zero-noise runs reach the target. Assistance here adds what the device lacks (rotation about the neck, no mode switches); the difference measures that, not noise rejection.\n",
        unassisted.iter().filter(|run| run.success).count(),
        unassisted.len()
    );
}

fn extra_header(cell: &str) -> &'static str {
    if cell == "drawer" { "handle misses (grip max °, successful runs)" } else { "spilled fraction (axis off the tilting plane, max °)" }
}

fn extra(cell: &str, runs: &[PhastRun]) -> String {
    if cell == "drawer" {
        format!("{} ({})", spread(&values(runs, |r| r.misses), 2), spread(&values(runs, |r| r.angle_max_deg), 1))
    } else {
        format!("{} ({})", spread(&values(runs, |r| r.spilled_fraction), 3), spread(&values(runs, |r| r.angle_max_deg), 1))
    }
}

/// The plots: mean completion time and mean path deviation per cell and level, assisted and
/// not; returns the file names.
pub fn phast_plots(evaluation: &PhastEvaluation, directory: &Path) -> Result<Vec<String>> {
    register_plot_font()?;
    let mut files = Vec::new();
    let plots: [(&str, &str, &str, Value); 2] = [
        ("phast_time.png", "Teleoperation: mean time to success (successful runs)", "seconds", |r| r.time_secs),
        ("phast_deviation.png", "Teleoperation: mean deviation from the ideal path", "mm", |r| r.deviation_mean_mm),
    ];
    for (file, title, unit, value) in plots {
        let mut names = Vec::new();
        let mut bars = Vec::new();
        for cell in CELLS {
            for level in LEVELS {
                let mean = |assisted| Summary::of(&values(&evaluation.runs(cell, level, assisted), value)).map(|s| s.mean);
                names.push(format!("{cell}, {level} noise"));
                bars.push((mean(true), mean(false)));
            }
        }
        let top = bars.iter().flat_map(|(a, b)| [*a, *b]).flatten().fold(1.0, f64::max) * 1.05;
        let path = directory.join(file);
        let root = BitMapBackend::new(&path, (1100, rows_height(names.len()))).into_drawing_area();
        grouped_bars(&root, title, unit, &names, &bars, ["assisted (PHAST tree)", "unassisted (identity)"], (0.0, top))?;
        root.present().map_err(plot_error)?;
        files.push(file.to_owned());
    }
    Ok(files)
}
