//! The resource limits of `umbra_engine::limits` as global flags: `--max-tree-depth 2048`
//! after any subcommand overrides that limit for everything the command reads, runs and checks.

use clap::Args;
use umbra_engine::{Limit, Limits};

/// One flag per limit (defaults from [`Limits::default`]; the table is in `umbra_engine::limits`).
#[derive(Args, Clone, Debug)]
#[command(next_help_heading = "Limits (see umbra_engine::limits)")]
#[allow(clippy::struct_field_names)] // each field is a flag named after its limit: `--max-…`
pub struct LimitArgs {
    /// Largest file read or written, in bytes.
    #[arg(long, global = true, value_name = "BYTES", default_value_t = Limits::default().max_file_bytes as u64)]
    max_file_bytes: u64,
    /// Deepest tree, in levels, with SubTrees inlined.
    #[arg(long, global = true, value_name = "LEVELS", default_value_t = Limits::default().max_tree_depth as u64)]
    max_tree_depth: u64,
    /// Most nodes of one document.
    #[arg(long, global = true, value_name = "N", default_value_t = Limits::default().max_nodes as u64)]
    max_nodes: u64,
    /// Most node instances of one tree with its SubTrees inlined.
    #[arg(long, global = true, value_name = "N", default_value_t = Limits::default().max_subtree_instances)]
    max_subtree_instances: u64,
    /// Longest chain of BT.CPP `<include>`s.
    #[arg(long, global = true, value_name = "LEVELS", default_value_t = Limits::default().max_include_depth as u64)]
    max_include_depth: u64,
    /// Most atom occurrences of one formula after quantifier expansion (analysis).
    #[arg(long, global = true, value_name = "N", default_value_t = Limits::default().max_ground_atoms as u64)]
    max_ground_atoms: u64,
    /// Most clauses of one SAT query of the analysis (a query over it is skipped and reported).
    #[arg(long, global = true, value_name = "N", default_value_t = Limits::default().max_sat_clauses as u64)]
    max_sat_clauses: u64,
    /// Most objects of a PDDL problem or knowledge base.
    #[arg(long, global = true, value_name = "N", default_value_t = Limits::default().max_pddl_objects as u64)]
    max_pddl_objects: u64,
    /// Most reachable ground actions of a PDDL problem.
    #[arg(long, global = true, value_name = "N", default_value_t = Limits::default().max_ground_actions as u64)]
    max_ground_actions: u64,
    /// Most candidate bindings grounding examines per PDDL action schema.
    #[arg(long, global = true, value_name = "N", default_value_t = Limits::default().max_ground_candidates)]
    max_ground_candidates: u64,
    /// Most nodes of one ground PDDL precondition or effect.
    #[arg(long, global = true, value_name = "N", default_value_t = Limits::default().max_ground_formula_nodes as u64)]
    max_ground_formula_nodes: u64,
    /// Most rows of one demonstration CSV.
    #[arg(long, global = true, value_name = "N", default_value_t = Limits::default().max_csv_rows as u64)]
    max_csv_rows: u64,
    /// Most columns of one demonstration CSV.
    #[arg(long, global = true, value_name = "N", default_value_t = Limits::default().max_csv_columns as u64)]
    max_csv_columns: u64,
    /// Most re-ticks of finished children by Repeat / RetryUntilSuccessful loops within one tick.
    #[arg(long, global = true, value_name = "N", default_value_t = Limits::default().max_repeats_per_tick)]
    max_repeats_per_tick: u64,
}

impl LimitArgs {
    /// The limits the flags give.
    pub fn limits(&self) -> Limits {
        let mut limits = Limits::default();
        let values = [
            (Limit::FileBytes, self.max_file_bytes),
            (Limit::TreeDepth, self.max_tree_depth),
            (Limit::Nodes, self.max_nodes),
            (Limit::SubtreeInstances, self.max_subtree_instances),
            (Limit::IncludeDepth, self.max_include_depth),
            (Limit::GroundAtoms, self.max_ground_atoms),
            (Limit::SatClauses, self.max_sat_clauses),
            (Limit::PddlObjects, self.max_pddl_objects),
            (Limit::GroundActions, self.max_ground_actions),
            (Limit::GroundCandidates, self.max_ground_candidates),
            (Limit::GroundFormulaNodes, self.max_ground_formula_nodes),
            (Limit::CsvRows, self.max_csv_rows),
            (Limit::CsvColumns, self.max_csv_columns),
            (Limit::RepeatsPerTick, self.max_repeats_per_tick),
        ];
        for (limit, value) in values {
            limits.set(limit, value);
        }
        limits
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use clap::Parser;

    use super::*;

    #[derive(Parser)]
    struct Probe {
        #[command(flatten)]
        limits: LimitArgs,
    }

    /// Every limit of the engine's table has a flag named after it, with the table's default.
    #[test]
    fn every_limit_has_a_flag_with_its_default() {
        let defaults = Probe::parse_from(["umbra"]).limits.limits();
        assert_eq!(defaults, Limits::default());
        for (index, limit) in Limit::ALL.into_iter().enumerate() {
            let flag = format!("--{}", limit.name().replace('_', "-"));
            let value = (100 + index).to_string();
            let parsed = Probe::try_parse_from(["umbra", flag.as_str(), value.as_str()]).unwrap_or_else(|error| panic!("{flag}: {error}"));
            assert_eq!(parsed.limits.limits().get(limit), 100 + index as u64, "{flag}");
        }
    }
}
