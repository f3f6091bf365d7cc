//! `umbra pddl check DOMAIN [PROBLEM] [PLAN]`: parse a PDDL domain, ground a problem and
//! validate a plan in VAL's format.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context as _, Result};
use clap::Subcommand;
use umbra_engine::pddl::{self, Domain, GroundTask, InitElement, PlanReport, Problem};
use umbra_engine::{Limits, LineCol};

use crate::files::read_text;

/// `umbra pddl` subcommands.
#[derive(Subcommand)]
pub enum PddlCommand {
    /// Parse a domain; with a problem, check and ground it; with a plan (VAL format:
    /// `[t:] (action args…) [[d]]` per line), validate it. Exit 1 if the plan is invalid or
    /// misses the goal, 2 on errors in the files.
    Check {
        /// The domain file.
        domain: PathBuf,
        /// A problem file for the domain.
        problem: Option<PathBuf>,
        /// A plan file for the problem.
        plan: Option<PathBuf>,
        /// Print the state the plan reaches.
        #[arg(long)]
        show_state: bool,
    },
}

/// Runs a `umbra pddl` subcommand.
pub fn run(command: PddlCommand, limits: &Limits) -> Result<ExitCode> {
    let PddlCommand::Check { domain, problem, plan, show_state } = command;
    let mut out = String::new();
    let code = check(&domain, problem.as_deref(), plan.as_deref(), show_state, limits, &mut out)?;
    let mut stdout = std::io::stdout().lock();
    stdout.write_all(out.as_bytes()).context("cannot write to stdout")?;
    Ok(code)
}

fn check(
    domain_path: &Path,
    problem_path: Option<&Path>,
    plan_path: Option<&Path>,
    show_state: bool,
    limits: &Limits,
    out: &mut String,
) -> Result<ExitCode> {
    let domain_name = domain_path.display().to_string();
    let domain_text = read_text(domain_path, limits)?;
    let domain = pddl::parse_domain(&domain_text).map_err(|error| error.in_file(&domain_name))?;
    describe_domain(&domain, out);
    let Some(problem_path) = problem_path else {
        return Ok(ExitCode::SUCCESS);
    };
    let problem_name = problem_path.display().to_string();
    let problem_text = read_text(problem_path, limits)?;
    let problem = pddl::parse_problem(&problem_text).map_err(|error| error.in_file(&problem_name))?;
    pddl::check_problem(&domain, &problem).map_err(|error| error.at(&problem_text).in_file(&problem_name))?;
    describe_problem(&problem, out);
    let task = GroundTask::with_limits(&domain, &problem, limits).with_context(|| format!("{problem_name}: grounding failed"))?;
    describe_grounding(&domain, &task, out);
    let Some(plan_path) = plan_path else {
        return Ok(ExitCode::SUCCESS);
    };
    let plan_name = plan_path.display().to_string();
    let plan_text = read_text(plan_path, limits)?;
    let plan = pddl::parse_plan(&plan_text).map_err(|error| error.in_file(&plan_name))?;
    let report = pddl::validate_plan(&domain, &problem, &plan).with_context(|| format!("{problem_name}: cannot validate"))?;
    describe_report(&report, &plan_name, &plan_text, out);
    if show_state {
        let _ = writeln!(out, "final state:");
        for line in report.final_state.to_string().lines() {
            let _ = writeln!(out, "  {line}");
        }
    }
    Ok(if report.is_valid() { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

fn describe_domain(domain: &Domain, out: &mut String) {
    let requirements: Vec<&str> = domain.requirements.iter().map(|r| r.keyword()).collect();
    let requirements = if requirements.is_empty() { "none".to_owned() } else { requirements.join(" ") };
    let _ = writeln!(out, "domain {}", domain.name);
    let _ = writeln!(out, "  requirements: {requirements}");
    let _ = writeln!(
        out,
        "  {} types, {} constants, {} predicates, {} functions, {} actions, {} durative actions",
        domain.types.len(),
        domain.constants.len(),
        domain.predicates.len(),
        domain.functions.len(),
        domain.actions.len(),
        domain.durative_actions.len()
    );
}

fn describe_problem(problem: &Problem, out: &mut String) {
    let atoms = problem.init.iter().filter(|e| matches!(e, InitElement::Atom(_))).count();
    let fluents = problem.init.iter().filter(|e| matches!(e, InitElement::Fluent { .. })).count();
    let timed = problem.init.len() - atoms - fluents;
    let _ = writeln!(out, "problem {} (domain {})", problem.name, problem.domain);
    let _ = write!(out, "  {} objects, {atoms} initial facts, {fluents} initial fluent values", problem.objects.len());
    if timed > 0 {
        let _ = write!(out, ", {timed} timed initial literals");
    }
    out.push('\n');
    match &problem.goal {
        Some(goal) => {
            let _ = writeln!(out, "  goal: {goal}");
        }
        None => out.push_str("  goal: none\n"),
    }
    if let Some((optimization, metric)) = &problem.metric {
        let _ = writeln!(out, "  metric: {} {metric}", optimization.keyword());
    }
}

fn describe_grounding(domain: &Domain, task: &GroundTask, out: &mut String) {
    let statics: Vec<&str> = task.static_predicates.iter().map(String::as_str).collect();
    let statics = if statics.is_empty() { "none".to_owned() } else { statics.join(" ") };
    let _ = writeln!(
        out,
        "grounding: {} reachable ground actions from {} schemas, {} atoms reachable in the delete relaxation",
        task.actions.len(),
        domain.action_count(),
        task.relaxed_reachable.len()
    );
    let _ = writeln!(out, "  static predicates: {statics}");
}

fn describe_report(report: &PlanReport, plan_name: &str, plan_text: &str, out: &mut String) {
    if let Some(failure) = &report.failure {
        let at = LineCol::of_offset(plan_text, failure.span.start);
        let _ = writeln!(out, "plan {plan_name}: INVALID after {} of {} steps", report.executed, report.steps);
        let _ = writeln!(out, "  {plan_name}:{at}: {failure}");
        return;
    }
    if report.goal_satisfied {
        let _ = writeln!(out, "plan {plan_name}: VALID, {} steps, goal satisfied", report.steps);
    } else {
        let goals: Vec<String> = report.unsatisfied_goals.iter().map(ToString::to_string).collect();
        let _ = writeln!(out, "plan {plan_name}: all {} steps apply, but the goal is NOT satisfied", report.steps);
        let _ = writeln!(out, "  unsatisfied goal conditions: {}", goals.join(", "));
    }
    if let Some(value) = report.metric_value {
        let _ = writeln!(out, "  metric value: {value}");
    }
}
