//! `umbra`: the command line of the Umbra behavior-tree studio. Thin subcommands over the
//! libraries; see `umbra --help`.

mod files;
mod tree_cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Umbra: behavior trees as Digital Shadows of industrial robot tasks.
#[derive(Parser)]
#[command(name = "umbra", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Work with tree documents (Umbra JSON or BehaviorTree.CPP XML).
    #[command(subcommand)]
    Tree(tree_cmd::TreeCommand),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Tree(command) => tree_cmd::run(command),
    };
    match result {
        Ok(code) => code,
        Err(error) => {
            // The one place errors are reported: the chain, outermost first.
            #[allow(clippy::print_stderr)]
            {
                eprintln!("error: {error:#}");
            }
            ExitCode::from(2)
        }
    }
}
