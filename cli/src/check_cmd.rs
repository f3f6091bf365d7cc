//! `umbra check TREE [--domain D] [--problem P] [--cell C]`: the document check (structure,
//! domain binding, model inference, guard satisfiability, the cell's behaviours) of a tree file.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{Context as _, Result};
use clap::{Args, ValueEnum};
use umbra_cells::find_cell;
use umbra_engine::Limits;
use umbra_engine::analysis::{CheckWorld, analyze};
use umbra_engine::pddl::{parse_domain, parse_problem};

use crate::files::{load_kb, node_locations, read_text, read_tree};

/// Arguments of `umbra check`.
#[derive(Args)]
pub struct CheckArgs {
    /// The tree document (`.json` or `.xml`).
    tree: PathBuf,
    /// PDDL domain the action leaves bind to (default: the document's `domain`, relative to it).
    #[arg(long)]
    domain: Option<PathBuf>,
    /// Initial state: a PDDL problem, or a knowledge-base `.json` (default: the document's
    /// `problem`).
    #[arg(long)]
    problem: Option<PathBuf>,
    /// Check the tree against a simulated cell (see `umbra sim --list`): its behaviours (leaves
    /// it does not provide are errors) and, unless a problem is given, its initial knowledge.
    #[arg(long, value_name = "CELL")]
    cell: Option<String>,
    /// The seed of the cell's initial knowledge.
    #[arg(long, default_value_t = 1, requires = "cell")]
    seed: u64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = CheckFormat::Text)]
    format: CheckFormat,
}

/// Output formats of `umbra check`.
#[derive(Clone, Copy, ValueEnum)]
pub enum CheckFormat {
    /// Readable diagnostics with node paths and explanations.
    Text,
    /// The report as JSON.
    Json,
    /// SARIF 2.1.0 for CI systems.
    Sarif,
}

/// Runs `umbra check`; exit code 1 if there are errors.
pub fn run(args: &CheckArgs, limits: &Limits) -> Result<ExitCode> {
    let loaded = read_tree(&args.tree, limits)?;
    let document = &loaded.document;
    let tree_file = args.tree.display().to_string();
    let locations = node_locations(&loaded);
    let base = args.tree.parent().unwrap_or_else(|| Path::new("."));
    let domain_path = args.domain.clone().or_else(|| document.domain.as_ref().map(|d| base.join(d)));
    let problem_path = args.problem.clone().or_else(|| document.problem.as_ref().map(|p| base.join(p)));

    let domain = match &domain_path {
        Some(path) => {
            let text = read_text(path, limits)?;
            Some(Arc::new(parse_domain(&text).map_err(|error| error.in_file(path.display().to_string()))?))
        }
        None => None,
    };
    let problem_is_kb = problem_path.as_ref().is_some_and(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")));
    let mut kb = match &problem_path {
        Some(path) if problem_is_kb => Some(load_kb(path, limits)?),
        _ => None,
    };
    let mut world = CheckWorld::new(*limits);
    if let Some(name) = &args.cell {
        let cell = find_cell(name)?;
        world = world.with_behaviours(cell.behaviours());
        if problem_path.is_none() {
            kb = Some(cell.initial_kb(args.seed).with_context(|| format!("cell `{name}`"))?);
        }
    }
    world = match (&domain, &problem_path) {
        (Some(domain), Some(path)) if !problem_is_kb => {
            let text = read_text(path, limits)?;
            let problem = parse_problem(&text).map_err(|error| error.in_file(path.display().to_string()))?;
            world.with_problem(Arc::clone(domain), &problem).with_context(|| format!("{}: cannot ground the problem", path.display()))?
        }
        (Some(domain), _) => world.with_domain(Arc::clone(domain), kb),
        (None, _) => match kb {
            Some(kb) => world.with_kb(kb),
            None => world,
        },
    };
    let report = analyze(&world.input(document, &loaded.warnings));

    let output = match args.format {
        CheckFormat::Text => report.to_text(document, Some(&tree_file), &locations),
        CheckFormat::Json => report.to_json() + "\n",
        CheckFormat::Sarif => report.to_sarif(document, Some(&tree_file), &locations, env!("CARGO_PKG_VERSION")) + "\n",
    };
    std::io::stdout().lock().write_all(output.as_bytes())?;
    Ok(if report.has_errors() { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
