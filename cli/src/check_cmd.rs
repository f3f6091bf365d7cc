//! `umbra check TREE [--domain D] [--problem P]`: static analysis of a tree document.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context as _, Result};
use clap::{Args, ValueEnum};
use umbra_engine::SourceLocation;
use umbra_engine::analysis::domain::DomainContext;
use umbra_engine::analysis::{AnalysisInput, NodeLocations, NodeRef, analyze};
use umbra_engine::format::json::node_locations;
use umbra_engine::pddl::{parse_domain, parse_problem};

use crate::files::{TreeFormat, load_kb, load_tree, read_text};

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
pub fn run(args: &CheckArgs) -> Result<ExitCode> {
    let loaded = load_tree(&args.tree)?;
    let document = &loaded.document;
    let tree_file = args.tree.display().to_string();
    let locations = locations_of(&args.tree, &tree_file, &loaded.locations)?;
    let base = args.tree.parent().unwrap_or_else(|| Path::new("."));
    let domain_path = args.domain.clone().or_else(|| document.domain.as_ref().map(|d| base.join(d)));
    let problem_path = args.problem.clone().or_else(|| document.problem.as_ref().map(|p| base.join(p)));

    let domain = match &domain_path {
        Some(path) => {
            let text = read_text(path)?;
            Some(parse_domain(&text).map_err(|error| error.in_file(path.display().to_string()))?)
        }
        None => None,
    };
    let problem_is_kb = problem_path.as_ref().is_some_and(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")));
    let kb = match &problem_path {
        Some(path) if problem_is_kb => Some(load_kb(path)?),
        _ => None,
    };
    let context = match (&domain, &problem_path) {
        (Some(domain), Some(path)) if !problem_is_kb => {
            let text = read_text(path)?;
            let problem = parse_problem(&text).map_err(|error| error.in_file(path.display().to_string()))?;
            Some(DomainContext::with_problem(domain, &problem).with_context(|| format!("{}: cannot ground the problem", path.display()))?)
        }
        (Some(domain), _) => Some(DomainContext::with_kb(domain, kb.clone())),
        (None, _) => None,
    };
    let report = if let Some(context) = &context {
        analyze(&context.input(document))
    } else {
        let mut input = AnalysisInput::new(document);
        input.initial_state = kb.as_ref();
        analyze(&input)
    };

    let output = match args.format {
        CheckFormat::Text => report.to_text(document, Some(&tree_file), &locations),
        CheckFormat::Json => report.to_json() + "\n",
        CheckFormat::Sarif => report.to_sarif(document, Some(&tree_file), &locations, env!("CARGO_PKG_VERSION")) + "\n",
    };
    std::io::stdout().lock().write_all(output.as_bytes())?;
    Ok(if report.has_errors() { ExitCode::from(1) } else { ExitCode::SUCCESS })
}

/// Node positions in the tree file: from the XML importer, or scanned from the JSON text.
fn locations_of(path: &Path, file: &str, imported: &NodeLocations) -> Result<NodeLocations> {
    match TreeFormat::of(path)? {
        TreeFormat::Xml => Ok(imported.clone()),
        TreeFormat::Json => {
            let text = read_text(path)?;
            Ok(node_locations(&text)
                .into_iter()
                .map(|((tree, node), at)| (NodeRef { tree, node }, SourceLocation { file: Some(file.to_owned()), at }))
                .collect())
        }
    }
}
