//! `umbra`: the command line of the Umbra behavior-tree studio. Thin subcommands over the
//! libraries; see `umbra --help`.

mod check_cmd;
mod demos;
mod eval_cmd;
mod files;
mod learn_cmd;
mod limits_args;
mod pddl_cmd;
mod plots;
mod publish;
mod sct_cmd;
mod serve_cmd;
mod sim_cmd;
mod sim_dispatch;
mod store_client;
mod store_cmd;
mod store_push;
mod tree_cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use umbra_engine::Limits;

/// Umbra: behavior trees as Digital Shadows of industrial robot tasks.
#[derive(Parser)]
#[command(name = "umbra", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    #[command(flatten)]
    limits: limits_args::LimitArgs,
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
    /// Evaluate thesis ch. 6 seeded: `dsn` (Dynamic Sequence Node vs fixed orders, lamp cell),
    /// `han` (Human Action Nodes and the dispatcher, screwing cell) or `phast` (shared-control
    /// assistance, drawer and pouring cells); writes report.md and plots.
    Eval(eval_cmd::EvalArgs),
    /// Shared Control Templates ⇄ PHAST trees (thesis Alg 11/12) and their bisimulation check.
    #[command(subcommand)]
    Sct(sct_cmd::SctCommand),
    /// Run a tree in a simulated work cell; stream it to the rerun viewer (--save/--connect/--spawn).
    Sim(sim_cmd::SimArgs),
    /// The studio, the World Wide Lab store and simulation runs in rerun's web viewer, at one URL.
    Serve(serve_cmd::ServeArgs),
    /// The World Wide Lab store: serve one, publish to it, search it, pull from it (exit 1 when
    /// the store refuses or finds nothing).
    #[command(subcommand)]
    Store(store_cmd::StoreCommand),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let limits = cli.limits.limits();
    // Reading, running and analysing recurse on tree depth: the work runs on a thread whose
    // stack fits the depth limit (which may be raised on the command line).
    let worker =
        std::thread::Builder::new().name("umbra".to_owned()).stack_size(limits.stack_bytes()).spawn(move || run(cli.command, &limits));
    let result = match worker {
        Ok(handle) => match handle.join() {
            Ok(result) => result,
            // The panic message was printed by the panic hook.
            Err(_) => return ExitCode::from(101),
        },
        Err(error) => Err(anyhow::anyhow!("cannot start a thread with a {} byte stack: {error}", limits.stack_bytes())),
    };
    match result {
        Ok(code) => code,
        Err(error) => {
            // The one place errors are reported: the chain, outermost first.
            #[allow(clippy::print_stderr)]
            {
                eprintln!("error: {error:#}");
            }
            // Refused or not found (the store said no) is 1, like a check with errors; bad
            // input and failures are 2.
            if error.downcast_ref::<store_client::Refused>().is_some() { ExitCode::from(1) } else { ExitCode::from(2) }
        }
    }
}

fn run(command: Command, limits: &Limits) -> anyhow::Result<ExitCode> {
    match command {
        Command::Tree(command) => tree_cmd::run(command, limits),
        Command::Pddl(command) => pddl_cmd::run(command, limits),
        Command::Check(args) => check_cmd::run(&args, limits),
        Command::Learn(args) => learn_cmd::run(&args, limits),
        Command::Sim(args) => sim_cmd::run(&args, limits),
        Command::Sct(command) => sct_cmd::run(command, limits),
        Command::Eval(args) => eval_cmd::run(&args),
        Command::Serve(args) => serve_cmd::run(&args, limits),
        Command::Store(command) => store_cmd::run(command, limits),
    }
}
