//! `umbra learn …`: learn a node library from demonstrations (thesis ch. 5), or generate the
//! synthetic demonstrations to learn from.
//!
//! ```text
//! umbra learn --generate-forging 5 --seed 1 --out-demos demos/forging
//! umbra learn --generate-macro 40 --seed 1 --out-demos demos/macro
//! umbra learn demos/forging demos/macro --out library.json --report report/
//! ```
//! DEMOS are CSV files or directories of them (see `umbra_library::demo` for both formats).
//! The forging demonstrations come from the simulated forging cell of `umbra_cells` (the same
//! generator as `umbra sim forging --demos N --out DIR`; `--forging-config` takes that cell's
//! JSON configuration), the macro games from `umbra_library::synthetic::macro_domain`.
//! All file I/O of the learning pipeline happens here; the library crate takes text and
//! returns data.

mod plots;

use std::fmt::Write as _;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context as _, Result, bail};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use umbra_cells::cells::forging::{ForgingCell, ForgingConfig};
use umbra_cells::parse_config;
use umbra_engine::Limits;
use umbra_library::demo::{parse_any, write_state_action_csv};
use umbra_library::library::check::check_library;
use umbra_library::pipeline::{LearnParams, learn_library};
use umbra_library::report::markdown::{PlotFile, render};
use umbra_library::synthetic::macro_domain::{MacroParams, MacroVariant, generate_macro_games};

use crate::demos::write_forging_demonstrations;
use crate::files::{read_text, write_atomically};

/// Arguments of `umbra learn`.
#[derive(Args)]
pub struct LearnArgs {
    /// Demonstration CSV files, or directories whose `*.csv` files are read (sorted by name).
    pub demos: Vec<PathBuf>,
    /// Write the learned library (JSON) here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write `report.md`, `report.json` and PNG plots into this directory.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Learning parameters as JSON (`umbra_library::pipeline::LearnParams`; missing fields keep
    /// their defaults).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Generate N forging teleoperation demonstrations (thesis Fig 5.2, Table 5.1) by running
    /// the simulated forging cell (as `umbra sim forging --demos N`).
    #[arg(long, value_name = "N")]
    pub generate_forging: Option<usize>,
    /// The forging cell's configuration (JSON, `umbra sim forging --print-config`; missing
    /// fields keep their defaults) for --generate-forging.
    #[arg(long, value_name = "FILE")]
    pub forging_config: Option<PathBuf>,
    /// Generate N games of the synthetic macro-management domain.
    #[arg(long, value_name = "N")]
    pub generate_macro: Option<usize>,
    /// The players of the generated macro games.
    #[arg(long, value_enum, default_value_t = VariantArg::Default)]
    pub macro_variant: VariantArg,
    /// Seed of the generators (same seed, same demonstrations).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where generated demonstrations are written (required with --generate-*); they are also
    /// learned from when --out is given.
    #[arg(long)]
    pub out_demos: Option<PathBuf>,
}

/// Macro-domain players.
#[derive(Clone, Copy, ValueEnum)]
pub enum VariantArg {
    /// The common opening (cybernetics core early).
    Default,
    /// Players who build the cybernetics core late.
    LateCore,
}

/// Runs `umbra learn`.
pub fn run(args: &LearnArgs, limits: &Limits) -> Result<ExitCode> {
    let mut out = std::io::stdout().lock();
    let mut inputs = expand_inputs(&args.demos)?;
    if args.generate_forging.is_some() || args.generate_macro.is_some() {
        let Some(directory) = &args.out_demos else { bail!("--generate-forging/--generate-macro need --out-demos DIR") };
        let written = generate(args, directory, limits)?;
        writeln!(out, "wrote {} demonstrations to {}", written.len(), directory.display())?;
        inputs.extend(written);
    }
    let Some(library_path) = &args.out else {
        if inputs.is_empty() || args.generate_forging.is_some() || args.generate_macro.is_some() {
            return Ok(ExitCode::SUCCESS);
        }
        bail!("nothing to do: give --out library.json to learn (and DEMOS or --generate-*)");
    };
    if inputs.is_empty() {
        bail!("no demonstrations: give CSV files or directories, or --generate-forging/--generate-macro");
    }
    let params: LearnParams = match &args.params {
        Some(path) => {
            serde_json::from_str(&read_text(path, limits)?).with_context(|| format!("{}: not valid learning parameters", path.display()))?
        }
        None => LearnParams::default(),
    };
    let mut demos = Vec::with_capacity(inputs.len());
    for path in &inputs {
        let text = read_text(path, limits)?;
        let name = path.file_stem().map_or_else(|| path.display().to_string(), |s| s.to_string_lossy().into_owned());
        demos.push(parse_any(&name, &text, limits).with_context(|| format!("{}", path.display()))?);
    }
    let bar = ProgressBar::new(1);
    bar.set_style(bar_style());
    let outcome = learn_library(&demos, &params, &mut |progress| {
        bar.set_message(progress.stage.clone());
        bar.set_length(progress.total.max(1) as u64);
        bar.set_position(progress.done as u64);
    })?;
    bar.finish_and_clear();
    write_atomically(library_path, outcome.library.to_json().as_bytes())?;
    writeln!(
        out,
        "wrote {} ({} entries, {} action models)",
        library_path.display(),
        outcome.library.entries.len(),
        outcome.library.actions.len()
    )?;
    writeln!(out, "{}", summary_table(&outcome.library))?;
    if let Some(directory) = &args.report {
        fs::create_dir_all(directory).with_context(|| format!("cannot create {}", directory.display()))?;
        let plots = plots::write_all(&outcome.report, directory)?;
        write_atomically(&directory.join("report.json"), serde_json::to_string_pretty(&outcome.report)?.as_bytes())?;
        let files: Vec<PlotFile> = plots.into_iter().map(|(domain, kind, file)| PlotFile { domain, kind, file }).collect();
        write_atomically(&directory.join("report.md"), render(&outcome.report, &outcome.library, &files).as_bytes())?;
        writeln!(out, "wrote {} (report.md, report.json, {} plots)", directory.display(), files.len())?;
    }
    let problems = check_library(&outcome.library);
    if !problems.is_empty() {
        let list: Vec<String> = problems.iter().map(ToString::to_string).collect();
        bail!("{} entries of the written library fail the engine checks:\n  {}", problems.len(), list.join("\n  "));
    }
    Ok(ExitCode::SUCCESS)
}

fn bar_style() -> ProgressStyle {
    ProgressStyle::with_template("{spinner} {msg:40} [{bar:30}] {pos}/{len}").unwrap_or_else(|_| ProgressStyle::default_bar())
}

fn expand_inputs(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for path in paths {
        if path.is_dir() {
            let mut found: Vec<PathBuf> = fs::read_dir(path)
                .with_context(|| format!("cannot read directory {}", path.display()))?
                .filter_map(|entry| entry.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")))
                .collect();
            found.sort();
            if found.is_empty() {
                bail!("{}: no .csv demonstrations in this directory", path.display());
            }
            files.extend(found);
        } else {
            files.push(path.clone());
        }
    }
    Ok(files)
}

fn generate(args: &LearnArgs, directory: &Path, limits: &Limits) -> Result<Vec<PathBuf>> {
    fs::create_dir_all(directory).with_context(|| format!("cannot create {}", directory.display()))?;
    let mut written = Vec::new();
    if let Some(count) = args.generate_forging {
        let config = match &args.forging_config {
            Some(path) => parse_config::<ForgingCell>(&read_text(path, limits)?).with_context(|| format!("{}", path.display()))?,
            None => ForgingConfig::default(),
        };
        written.extend(write_forging_demonstrations(count, args.seed, &config, directory)?.into_iter().map(|(path, _)| path));
    }
    if let Some(count) = args.generate_macro {
        let variant = match args.macro_variant {
            VariantArg::Default => MacroVariant::Default,
            VariantArg::LateCore => MacroVariant::LateCore,
        };
        for mut game in generate_macro_games(count, args.seed, &MacroParams { variant, ..MacroParams::default() }) {
            game.metadata.insert("domain".to_owned(), "macro".to_owned());
            let path = directory.join(format!("{}.csv", game.name));
            write_atomically(&path, write_state_action_csv(&game).as_bytes())?;
            written.push(path);
        }
    }
    Ok(written)
}

fn summary_table(library: &umbra_library::library::LibraryFile) -> String {
    let mut text = String::new();
    let _ = writeln!(text, "{:<14} {:>5} {:>5} {:>7} {:>7}  pattern", "entry", "occ", "demos", "pre Ā", "R²");
    for entry in &library.entries {
        let score = |v: Option<f64>| v.map_or_else(|| "—".to_owned(), |v| format!("{v:.3}"));
        let mut title = entry.title.clone();
        if title.chars().count() > 70 {
            title = title.chars().take(69).collect::<String>() + "…";
        }
        let _ = writeln!(
            text,
            "{:<14} {:>5} {:>5} {:>7} {:>7}  {title}",
            entry.name,
            entry.reliability.occurrences,
            entry.reliability.demonstrations,
            score(entry.reliability.precondition_balanced_accuracy),
            score(entry.reliability.effect_r2_mean)
        );
    }
    text
}
