//! `umbra eval han`: robot idle time, human idle time and makespan of the screwing task
//! (thesis §6.3.5) for the sequential tree, the dispatched HAN trees and the parallel tree, over
//! seeds and three human paces.

use anyhow::{Context as _, Result, bail};
use umbra_cells::cells::screwing::{ScrewingCell, ScrewingConfig};
use umbra_cells::cells::screwing_designs::{any_order_dsn, any_order_fixed, han_trees, parallel, sequential};
use umbra_cells::hrc::{DispatchedTree, run_dispatched};
use umbra_cells::{NoObserver, Outcome, RunOptions, Simulation};
use umbra_engine::Limits;

/// The human paces: name and the factor on the human's task times.
pub const PACES: [(&str, f64); 3] = [("slow", 1.5), ("nominal", 1.0), ("fast", 0.6)];
/// The designs, in report order.
pub const DESIGNS: [&str; 3] = ["sequential (Fig 6.9)", "HAN trees, dispatched (Fig 6.10a)", "parallel (Fig 6.10b)"];
/// The designs' short names, for plot labels.
pub const SHORT_NAMES: [&str; 3] = ["sequential", "dispatched", "parallel"];
/// The designs with a human who works in any order, unasked (Fig 6.14); the second is the
/// baseline.
pub const ANY_ORDER_DESIGNS: [&str; 2] = ["DSN waiting for the human (Fig 6.14)", "fixed order s1 … g3"];

/// One run's numbers.
#[derive(Clone, Copy, Debug)]
pub struct HanRun {
    pub seed: u64,
    pub makespan_secs: f64,
    pub robot_idle_secs: f64,
    pub human_idle_secs: f64,
}

/// Every run of `umbra eval han`.
pub struct HanEvaluation {
    pub seeds: usize,
    /// `(pace, design, run)`.
    pub runs: Vec<(&'static str, &'static str, HanRun)>,
}

impl HanEvaluation {
    /// The runs of one pace and design, by seed.
    pub fn runs(&self, pace: &str, design: &str) -> Vec<HanRun> {
        self.runs.iter().filter(|(p, d, _)| *p == pace && *d == design).map(|(_, _, run)| *run).collect()
    }

    /// Per seed, the design's makespan over the `baseline` design's.
    pub fn ratio_to(&self, pace: &str, design: &str, baseline: &str) -> Vec<f64> {
        let baseline = self.runs(pace, baseline);
        self.runs(pace, design)
            .iter()
            .filter_map(|run| baseline.iter().find(|b| b.seed == run.seed).map(|b| run.makespan_secs / b.makespan_secs))
            .collect()
    }
}

/// One run's numbers from its makespan and the cell's metrics (idle = makespan − busy).
fn han_run(seed: u64, makespan_secs: f64, metric: impl Fn(&str) -> Option<f64>) -> Result<HanRun> {
    let get = |name: &str| metric(name).with_context(|| format!("the screwing cell reports no `{name}`"));
    Ok(HanRun {
        seed,
        makespan_secs,
        robot_idle_secs: get("robot_idle_s")?,
        human_idle_secs: (makespan_secs - get("human_busy_s")?).max(0.0),
    })
}

/// Runs every design at every pace on `seeds`; fails if any run leaves the task unfinished.
pub fn evaluate(seeds: &[u64], progress: &dyn Fn(u64)) -> Result<HanEvaluation> {
    let designs: [Vec<DispatchedTree>; 3] = [
        vec![DispatchedTree { name: "sequential".to_owned(), document: sequential()?, priority: 0 }],
        han_trees()?,
        vec![DispatchedTree { name: "parallel".to_owned(), document: parallel()?, priority: 0 }],
    ];
    let any_order_trees = [any_order_dsn(), any_order_fixed()];
    let mut runs = Vec::new();
    for &seed in seeds {
        for (pace, factor) in PACES {
            let config = ScrewingConfig::default().with_human_pace(factor);
            for (design, trees) in DESIGNS.into_iter().zip(&designs) {
                let run = run_dispatched::<ScrewingCell>(&config, seed, trees, 40_000, &Limits::default())?;
                if !run.done {
                    bail!("seed {seed}, {pace} human, {design}: the task was not finished in {:.0} s", run.makespan_secs);
                }
                runs.push((pace, design, han_run(seed, run.makespan_secs, |name| run.metric(name))?));
            }
            let any_order = ScrewingConfig { human_in_any_order: true, ..config.clone() };
            for (design, tree) in ANY_ORDER_DESIGNS.into_iter().zip(&any_order_trees) {
                let options = RunOptions { seed, max_ticks: Some(40_000), ..RunOptions::default() };
                let report = Simulation::<ScrewingCell>::new(&any_order, Some(tree.clone()), options)?.run(&mut NoObserver)?;
                if report.outcome != Outcome::TaskComplete {
                    bail!("seed {seed}, {pace} human, {design}: the task was not finished ({:?})", report.outcome);
                }
                let makespan = report.metric("makespan_s").context("the screwing cell reports no `makespan_s`")?;
                runs.push((pace, design, han_run(seed, makespan, |name| report.metric(name))?));
            }
        }
        progress(seed);
    }
    Ok(HanEvaluation { seeds: seeds.len(), runs })
}
