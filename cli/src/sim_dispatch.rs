//! `umbra sim CELL --tree A --tree B …` (or one document naming its trees in `umbra:dispatch`):
//! several trees on the cell's robot through the engine's
//! HRC dispatcher (thesis §6.3, Fig 6.7), streamed to rerun by `umbra_rerun::dispatch`.

use std::fmt::Write as _;
use std::io::Write as _;
use std::process::ExitCode;

use std::path::Path;

use anyhow::{Context as _, Result, bail};
use umbra_cells::CellEntry;
use umbra_cells::hrc::{DispatchedTree, dispatched_trees};
use umbra_engine::{Limits, TreeDocument};
use umbra_rerun::dispatch::DispatchStreamer;
use umbra_rerun::{Sink, open};

use crate::sim_cmd::{ReportFormat, SimArgs};

/// Runs the dispatched trees of `documents` (read from `args.tree`) in `entry`'s cell and prints
/// the report. A document whose `umbra:dispatch` metadata names trees gives those (named as its
/// trees), any other its main tree (named after its file); the first given has the highest
/// priority.
pub fn run(
    args: &SimArgs,
    entry: &CellEntry,
    config: Option<&str>,
    limits: &Limits,
    sinks: &[Sink],
    documents: Vec<(&Path, TreeDocument)>,
) -> Result<ExitCode> {
    let mut trees: Vec<DispatchedTree> = Vec::new();
    for (position, (path, document)) in documents.into_iter().enumerate() {
        let named = dispatched_trees(&document).with_context(|| path.display().to_string())?;
        let given = if named.is_empty() {
            let name = path.file_stem().map_or_else(|| format!("tree {}", position + 1), |stem| stem.to_string_lossy().into_owned());
            vec![DispatchedTree { name, document, priority: 0 }]
        } else {
            named
        };
        for tree in given {
            if trees.iter().any(|other| other.name == tree.name) {
                bail!(
                    "{}: two dispatched trees would both be named `{}`; give files (or trees) with different names",
                    path.display(),
                    tree.name
                );
            }
            trees.push(tree);
        }
    }
    let count = trees.len();
    for (position, tree) in trees.iter_mut().enumerate() {
        // The first given has the highest priority.
        tree.priority = i32::try_from(count - position).unwrap_or(i32::MAX);
    }
    let name = entry.info().name;
    let mut streamers = sinks.iter().map(|sink| open(sink, name, args.seed).map(DispatchStreamer::new)).collect::<Result<Vec<_>, _>>()?;
    let run = entry.dispatch(config, args.seed, &trees, args.ticks, limits, &mut |view| {
        streamers.iter_mut().try_for_each(|streamer| streamer.observe(view))
    })?;
    let mut out = std::io::stdout().lock();
    match args.format {
        ReportFormat::Json => {
            let metrics: serde_json::Map<String, serde_json::Value> =
                run.metrics.iter().map(|metric| (metric.name.to_owned(), serde_json::json!(metric.value))).collect();
            let report = serde_json::json!({
                "cell": name,
                "trees": trees.iter().map(|tree| tree.name.clone()).collect::<Vec<_>>(),
                "seed": args.seed,
                "done": run.done,
                "makespan_secs": run.makespan_secs,
                "waiting_ticks": run.waiting_ticks,
                "resumes": run.resumes,
                "takeovers": run.takeovers,
                "metrics": metrics,
            });
            writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
        }
        ReportFormat::Text => {
            let names: Vec<&str> = trees.iter().map(|tree| tree.name.as_str()).collect();
            let mut text = format!("cell {name} · {count} dispatched trees ({}) · seed {}\n", names.join(", "), args.seed);
            let outcome = if run.done { "the cell's task is done" } else { "the task is not done (tick limit, or every tree finished)" };
            let _ = writeln!(
                text,
                "{outcome} after {:.1} s simulated; the robot waited for the human on {} ticks; rules resumed trees {} time(s); the robot took over {} time(s)",
                run.makespan_secs, run.waiting_ticks, run.resumes, run.takeovers
            );
            for metric in &run.metrics {
                let _ = writeln!(text, "  {:<28} {}", metric.name, metric.display_value());
            }
            write!(out, "{text}")?;
        }
    }
    if let Some(path) = &args.save {
        writeln!(out, "recording: {}", path.display())?;
    }
    Ok(if run.done { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
