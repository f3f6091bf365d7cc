//! `umbra sct …`: Shared Control Templates and PHAST trees (thesis §6.4.5–6.4.6) — translate
//! either way (Alg 12, Alg 11) and check that a tree and an SCT are bisimilar.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context as _, Result, bail};
use clap::Subcommand;
use umbra_engine::phast::bisim::check;
use umbra_engine::phast::scan::ScanLibrary;
use umbra_engine::phast::sct::Sct;
use umbra_engine::phast::translate::{sct_to_tree, tree_to_sct};
use umbra_engine::{Limits, TreeDocument};

use crate::files::{read_text, read_tree, write_atomically, write_tree};

/// `umbra sct` subcommands.
#[derive(Subcommand)]
pub enum SctCommand {
    /// Alg 12: the PHAST tree of an SCT file (`umbra-sct` JSON), as Umbra JSON on stdout or
    /// into `-o FILE` (`.json`, or `.xml` for BehaviorTree.CPP).
    ToTree {
        /// The SCT file.
        sct: PathBuf,
        /// Where to write the tree.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Alg 11: the SCT of a PHAST tree (the document's main tree, or `--name`), as JSON on
    /// stdout or into `-o FILE`.
    FromTree {
        /// The tree document (Umbra JSON or BehaviorTree.CPP XML).
        tree: PathBuf,
        /// Which tree of the document.
        #[arg(long)]
        name: Option<String>,
        /// Where to write the SCT.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Decide whether a PHAST tree and an SCT are bisimilar (Def 6.4.3–6.4.4): exit 0 if they
    /// are, 1 with a shortest distinguishing trace if not.
    Check {
        /// The tree document.
        tree: PathBuf,
        /// The SCT file.
        sct: PathBuf,
        /// Which tree of the document (default: its main tree).
        #[arg(long)]
        name: Option<String>,
    },
}

/// Runs a `umbra sct` subcommand.
pub fn run(command: SctCommand, limits: &Limits) -> Result<ExitCode> {
    let mut out = std::io::stdout().lock();
    match command {
        SctCommand::ToTree { sct, output } => {
            let template = read_sct(&sct, limits)?;
            let document = sct_to_tree(&template);
            match output {
                Some(path) => {
                    refuse_overwriting_input(&path, &sct)?;
                    write_tree(&document, &path, limits)?;
                    writeln!(out, "wrote {} ({} phases, {} nodes)", path.display(), template.phases.len(), document.node_count())?;
                }
                None => out.write_all(umbra_engine::format::json::to_json(&document).as_bytes())?,
            }
        }
        SctCommand::FromTree { tree, name, output } => {
            let document = read_tree(&tree, limits)?.document;
            let name = tree_name(&document, name.as_deref(), &tree)?;
            let sct = tree_to_sct(&document, &name).with_context(|| tree.display().to_string())?;
            sct.check_functions(&ScanLibrary::new()).with_context(|| tree.display().to_string())?;
            let text = sct.to_json();
            limits.check_bytes(|| "the SCT file".to_owned(), text.len())?;
            match output {
                Some(path) => {
                    refuse_overwriting_input(&path, &tree)?;
                    write_atomically(&path, text.as_bytes())?;
                    writeln!(out, "wrote {} ({} phases, {} edges)", path.display(), sct.phases.len(), sct.edges.len())?;
                }
                None => out.write_all(text.as_bytes())?,
            }
        }
        SctCommand::Check { tree, sct, name } => {
            let document = read_tree(&tree, limits)?.document;
            let name = tree_name(&document, name.as_deref(), &tree)?;
            let template = read_sct(&sct, limits)?;
            let verdict = check(&document, &name, &template, &ScanLibrary::new()).with_context(|| tree.display().to_string())?;
            let (pairs, steps) = (verdict.pairs, verdict.steps);
            if verdict.is_bisimilar() {
                writeln!(out, "bisimilar: tree `{name}` and {} ({pairs} phase pairs, {steps} steps compared)", sct.display())?;
                return Ok(ExitCode::SUCCESS);
            }
            writeln!(out, "not bisimilar: tree `{name}` and {} differ after this trace from p0:", sct.display())?;
            out.write_all(verdict.describe().as_bytes())?;
            return Ok(ExitCode::from(1));
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Reads and validates an SCT file, its functions checked against the built-ins.
fn read_sct(path: &Path, limits: &Limits) -> Result<Sct> {
    let text = read_text(path, limits)?;
    let sct = Sct::from_json(&text, limits).with_context(|| path.display().to_string())?;
    sct.check_functions(&ScanLibrary::new()).with_context(|| path.display().to_string())?;
    Ok(sct)
}

/// `name`, or the document's main tree.
fn tree_name(document: &TreeDocument, name: Option<&str>, path: &Path) -> Result<String> {
    match name {
        Some(name) if document.trees.contains_key(name) => Ok(name.to_owned()),
        Some(name) => bail!(
            "{}: no tree `{name}` (the document has {})",
            path.display(),
            document.trees.keys().cloned().collect::<Vec<_>>().join(", ")
        ),
        None => document
            .main_tree_name()
            .map(str::to_owned)
            .with_context(|| format!("{}: the document has several trees and no main tree; name one with --name", path.display())),
    }
}

fn refuse_overwriting_input(output: &Path, input: &Path) -> Result<()> {
    if output == input {
        bail!("the output is the input file ({}); refusing to overwrite it", input.display());
    }
    Ok(())
}
