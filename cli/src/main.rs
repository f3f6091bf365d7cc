//! `umbra`: the command line of the Umbra behavior-tree studio. Thin subcommands over the
//! libraries; see `umbra --help`.

mod check_cmd;
mod files;
mod learn_cmd;
mod pddl_cmd;
mod sim_cmd;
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
    /// Static analysis: dead branches, unsatisfiable guards, precondition conflicts; exit 1 on errors.
    Check(check_cmd::CheckArgs),
    /// Check PDDL domains, problems and plans (VAL plan format).
    #[command(subcommand)]
    Pddl(pddl_cmd::PddlCommand),
    /// Learn a node library (MSTs with PDDL models) from demonstrations, or generate synthetic ones.
    Learn(learn_cmd::LearnArgs),
    /// Run a tree in a simulated work cell; stream it to the rerun viewer (--save/--connect/--spawn).
    Sim(sim_cmd::SimArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Tree(command) => tree_cmd::run(command),
        Command::Pddl(command) => pddl_cmd::run(command),
        Command::Check(args) => check_cmd::run(&args),
        Command::Learn(args) => learn_cmd::run(&args),
        Command::Sim(args) => sim_cmd::run(&args),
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
