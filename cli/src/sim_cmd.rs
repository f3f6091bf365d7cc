//! `umbra sim …`: run a tree in a simulated work cell and stream it to the rerun viewer.
//!
//! ```text
//! umbra sim --list
//! umbra sim conveyor --ticks 500 --save conveyor.rrd
//! umbra sim nut_bolt --tree assets/trees/cells/nut_bolt_naive.json --spawn
//! umbra sim pouring --connect                     # a viewer started with `rerun`
//! umbra sim forging --demos 5 --out demos/forging # demonstration CSVs for `umbra learn`
//! umbra sim screwing --tree lamp.json --tree gearbox.json --spawn   # two trees, one robot
//! ```
//! Without `--tree` a cell runs its reference tree (`assets/trees/cells/`). The report (ticks,
//! outcome, metrics, trace digest) goes to stdout; a progress bar to stderr when it is a terminal.

use std::fmt::Write as _;
use std::io::{IsTerminal as _, Write as _};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context as _, Result, bail};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use umbra_cells::cells::forging::{ForgingCell, ForgingConfig};
use umbra_cells::{CellError, Observer, RunOptions, SimulationReport, SimulationView, cell_entries, find_cell, parse_config};
use umbra_engine::Limits;
use umbra_engine::dispatch::dispatch_list;
use umbra_rerun::{RerunStreamer, Sink, open};

use crate::demos::write_forging_demonstrations;
use crate::files::{read_text, read_tree};

/// Arguments of `umbra sim`.
// Command-line flags are independent switches, not a state machine.
#[allow(clippy::struct_excessive_bools)]
#[derive(Args)]
pub struct SimArgs {
    /// The cell to simulate (see `--list`).
    #[arg(required_unless_present = "list")]
    pub cell: Option<String>,
    /// Print the cell names, one per line, and exit.
    #[arg(long)]
    pub list: bool,
    /// The tree to run (Umbra JSON or BehaviorTree.CPP XML); default: the cell's reference tree.
    /// Given more than once, or a document whose `umbra:dispatch` metadata names several of its
    /// trees, the trees share the cell's robot through the HRC dispatcher (thesis §6.3): a tree
    /// paused at a human action waits while the robot works on the next (the first given goes
    /// first when several are ready).
    #[arg(long)]
    pub tree: Vec<PathBuf>,
    /// The cell's configuration as JSON (missing fields keep their defaults; see `--print-config`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Print the cell's default configuration as JSON and exit.
    #[arg(long)]
    pub print_config: bool,
    /// Seed of every random stream of the cell (same seed, same run).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Stop after N ticks (default: the cell's limit).
    #[arg(long, value_name = "N")]
    pub ticks: Option<u64>,
    /// Stop when the tree finishes instead of ticking it again.
    #[arg(long)]
    pub no_restart: bool,
    /// Write the recording to this .rrd file.
    #[arg(long, value_name = "FILE.rrd")]
    pub save: Option<PathBuf>,
    /// Stream to a running viewer (default rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = "")]
    pub connect: Option<String>,
    /// Spawn the `rerun` viewer (must be on PATH) and stream to it.
    #[arg(long)]
    pub spawn: bool,
    /// forging only: write N demonstration CSVs (seeds SEED, SEED+1, …) instead of one run.
    #[arg(long, value_name = "N", requires = "out")]
    pub demos: Option<usize>,
    /// Where `--demos` writes `forging_SEED_III.csv`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Report format.
    #[arg(long, value_enum, default_value_t = ReportFormat::Text)]
    pub format: ReportFormat,
}

/// How the report is printed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ReportFormat {
    /// Human-readable lines.
    Text,
    /// One JSON object.
    Json,
}

/// Runs `umbra sim`.
pub fn run(args: &SimArgs, limits: &Limits) -> Result<ExitCode> {
    let mut out = std::io::stdout().lock();
    if args.list {
        for entry in cell_entries() {
            writeln!(out, "{}", entry.info().name)?;
        }
        return Ok(ExitCode::SUCCESS);
    }
    let Some(name) = args.cell.as_deref() else { bail!("name a cell (see `umbra sim --list`)") };
    let entry = find_cell(name)?;
    if args.print_config {
        writeln!(out, "{}", entry.default_config_json())?;
        return Ok(ExitCode::SUCCESS);
    }
    let config_text = args.config.as_deref().map(|path| read_text(path, limits)).transpose()?;
    if let Some(count) = args.demos {
        if name != "forging" {
            bail!("--demos is only for the forging cell");
        }
        let dir = args.out.as_deref().context("--demos needs --out DIR")?;
        let config = match &config_text {
            Some(text) => parse_config::<ForgingCell>(text)?,
            None => ForgingConfig::default(),
        };
        for (path, samples) in write_forging_demonstrations(count, args.seed, &config, dir)? {
            writeln!(out, "{} ({samples} samples)", path.display())?;
        }
        return Ok(ExitCode::SUCCESS);
    }
    let mut documents = Vec::with_capacity(args.tree.len());
    for path in &args.tree {
        documents.push((path.as_path(), read_tree(path, limits)?.document));
    }
    let mut names_trees = false;
    for (path, document) in &documents {
        names_trees |= !dispatch_list(document).with_context(|| path.display().to_string())?.is_empty();
    }
    if documents.len() > 1 || names_trees {
        return crate::sim_dispatch::run(args, entry, config_text.as_deref(), limits, &sinks(args)?, documents);
    }
    let tree = documents.pop().map(|(_, document)| document);
    let options = RunOptions { seed: args.seed, max_ticks: args.ticks, restart_on_finish: !args.no_restart, limits: *limits };
    let mut simulation = entry.build(config_text.as_deref(), tree, options)?;
    let sinks = sinks(args)?;
    let mut observers = Observers { streamers: Vec::new(), progress: progress_bar(simulation.view()) };
    for sink in &sinks {
        observers.streamers.push(RerunStreamer::new(open(sink, name, args.seed)?));
    }
    let started = Instant::now();
    let report = simulation.run(&mut observers)?;
    let wall_secs = started.elapsed().as_secs_f64();
    if let Some(progress) = &observers.progress {
        progress.finish_and_clear();
    }
    match args.format {
        ReportFormat::Json => writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?,
        ReportFormat::Text => write!(out, "{}", render_report(&report, wall_secs))?,
    }
    if let Some(path) = &args.save {
        writeln!(out, "recording: {}", path.display())?;
    }
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn sinks(args: &SimArgs) -> Result<Vec<Sink>> {
    let mut sinks = Vec::new();
    if let Some(path) = &args.save {
        if path.extension().and_then(|e| e.to_str()) != Some("rrd") {
            bail!("{}: a rerun recording must end in .rrd", path.display());
        }
        sinks.push(Sink::Save(path.clone()));
    }
    if let Some(url) = &args.connect {
        sinks.push(Sink::Connect(if url.is_empty() { None } else { Some(url.clone()) }));
    }
    if args.spawn {
        sinks.push(Sink::Spawn);
    }
    if sinks.len() > 1 {
        bail!("choose one of --save, --connect and --spawn");
    }
    Ok(sinks)
}

fn progress_bar(view: &dyn SimulationView) -> Option<ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = ProgressBar::new(view.max_ticks());
    let style = ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {pos}/{len} ticks ({per_sec})").ok()?;
    bar.set_style(style.progress_chars("=> "));
    bar.set_message(view.info().name);
    Some(bar)
}

/// The rerun streamers and the progress bar, as one observer.
struct Observers {
    streamers: Vec<RerunStreamer>,
    progress: Option<ProgressBar>,
}

impl Observer for Observers {
    fn start(&mut self, view: &dyn SimulationView) -> Result<(), CellError> {
        self.streamers.iter_mut().try_for_each(|streamer| streamer.start(view))
    }

    fn tick(&mut self, view: &dyn SimulationView) -> Result<(), CellError> {
        if let Some(progress) = &self.progress
            && view.tick().is_multiple_of(64)
        {
            progress.set_position(view.tick());
        }
        self.streamers.iter_mut().try_for_each(|streamer| streamer.tick(view))
    }

    fn finish(&mut self, view: &dyn SimulationView, report: &SimulationReport) -> Result<(), CellError> {
        self.streamers.iter_mut().try_for_each(|streamer| streamer.finish(view, report))
    }
}

fn render_report(report: &SimulationReport, wall_secs: f64) -> String {
    let mut text = String::new();
    let _ = writeln!(text, "cell {} · tree {} · seed {}", report.cell, report.tree, report.seed);
    let status = report.final_status.map_or_else(|| "—".to_owned(), |s| s.to_string());
    let _ = writeln!(
        text,
        "{:?} after {} ticks ({:.1} s simulated, {:.2} s wall, {:.0} ticks/s); last root status {status}; tree ran {} time(s), resumed {} time(s)",
        report.outcome,
        report.ticks,
        report.sim_time_secs,
        wall_secs,
        report.ticks as f64 / wall_secs.max(1e-9),
        report.tree_runs,
        report.resumes
    );
    let _ = writeln!(text, "trace digest {:016x} ({} events)", report.trace_digest, report.trace_events);
    for metric in &report.metrics {
        let _ = writeln!(text, "  {:<28} {}", metric.name, metric.display_value());
    }
    for warning in &report.warnings {
        let _ = writeln!(text, "  ! {:>8.2} s  {}", warning.sim_time_secs, warning.message);
    }
    text
}
