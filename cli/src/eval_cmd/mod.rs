//! `umbra eval dsn|han|phast`: the first quantitative evaluations of thesis ch. 6 (which
//! reports no numbers), seeded and reproducible, written as `DIR/report.md` with PNG plots.
//!
//! ```text
//! umbra eval dsn --seeds 100 --out docs/eval/dsn
//! umbra eval han --seeds 100 --out docs/eval/han
//! umbra eval phast --seeds 100 --out docs/eval/phast
//! ```

mod dsn;
mod han;
mod phast;
mod phast_report;
mod report;
mod stats;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context as _, Result};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use crate::files::write_atomically;

/// Which evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Evaluation {
    /// The Dynamic Sequence Node against 24 fixed orders and the guarded tree (lamp cell), and
    /// the ordering solver against brute force.
    Dsn,
    /// Human Action Nodes and the dispatcher against the sequential tree (screwing cell).
    Han,
    /// Shared-control assistance (PHAST trees) against direct teleoperation (drawer and
    /// pouring cells), at four operator noise levels.
    Phast,
}

/// Arguments of `umbra eval`.
#[derive(Args)]
pub struct EvalArgs {
    /// The evaluation to run.
    pub evaluation: Evaluation,
    /// How many seeds (1, 2, …, N; at most 100,000).
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub seeds: u64,
    /// Write `report.md` and the plots into this directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `umbra eval`.
pub fn run(args: &EvalArgs) -> Result<ExitCode> {
    let seeds: Vec<u64> = (1..=args.seeds).collect();
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let bar = ProgressBar::new(seeds.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} {bar:30} {pos}/{len} seeds, {elapsed}").unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let progress = |_seed: u64| bar.inc(1);
    let name = match args.evaluation {
        Evaluation::Dsn => "dsn",
        Evaluation::Han => "han",
        Evaluation::Phast => "phast",
    };
    bar.set_message(format!("eval {name}"));
    let command = format!("umbra eval {name} --seeds {} --out {}", args.seeds, args.out.display());
    let (markdown, plots) = match args.evaluation {
        Evaluation::Dsn => {
            let evaluation = dsn::evaluate(&seeds, &progress)?;
            (report::dsn_markdown(&evaluation, &command), report::dsn_plots(&evaluation, &args.out)?)
        }
        Evaluation::Han => {
            let evaluation = han::evaluate(&seeds, &progress)?;
            (report::han_markdown(&evaluation, &command), report::han_plots(&evaluation, &args.out)?)
        }
        Evaluation::Phast => {
            let evaluation = phast::evaluate(&seeds, &progress)?;
            (phast_report::phast_markdown(&evaluation, &command), phast_report::phast_plots(&evaluation, &args.out)?)
        }
    };
    bar.finish_and_clear();
    let path = args.out.join("report.md");
    write_atomically(&path, markdown.as_bytes()).with_context(|| format!("cannot write {}", path.display()))?;
    #[allow(clippy::print_stdout)] // the command's output
    {
        print!("{markdown}");
        println!("\nwrote {} and {}", path.display(), plots.join(", "));
    }
    Ok(ExitCode::SUCCESS)
}
