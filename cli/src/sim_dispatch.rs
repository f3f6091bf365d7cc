//! `umbra sim CELL --tree A --tree B …`: several trees on the cell's robot through the engine's
//! HRC dispatcher (thesis §6.3, Fig 6.7), streamed to rerun by `umbra_rerun::dispatch`.

use std::fmt::Write as _;
use std::io::Write as _;
use std::process::ExitCode;

use anyhow::{Result, bail};
use umbra_cells::CellEntry;
use umbra_cells::hrc::DispatchedTree;
use umbra_engine::Limits;
use umbra_rerun::dispatch::DispatchStreamer;
use umbra_rerun::{Sink, open};

use crate::files::read_tree;
use crate::sim_cmd::{ReportFormat, SimArgs};

/// Runs the dispatched trees of `args` in `entry`'s cell and prints the report.
pub fn run(args: &SimArgs, entry: &CellEntry, config: Option<&str>, limits: &Limits, sinks: &[Sink]) -> Result<ExitCode> {
    let count = args.tree.len();
    let mut trees = Vec::with_capacity(count);
    for (position, path) in args.tree.iter().enumerate() {
        let document = read_tree(path, limits)?.document;
        let name = path.file_stem().map_or_else(|| format!("tree {}", position + 1), |stem| stem.to_string_lossy().into_owned());
        if trees.iter().any(|tree: &DispatchedTree| tree.name == name) {
            bail!("{}: two trees would both be named `{name}` (after their files); give files with different names", path.display());
        }
        // The first given has the highest priority.
        let priority = i32::try_from(count - position).unwrap_or(i32::MAX);
        trees.push(DispatchedTree { name, document, priority });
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
                let _ = writeln!(text, "  {:<28} {}", metric.name, crate::sim_cmd::format_value(metric.value));
            }
            write!(out, "{text}")?;
        }
    }
    if let Some(path) = &args.save {
        writeln!(out, "recording: {}", path.display())?;
    }
    Ok(if run.done { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
