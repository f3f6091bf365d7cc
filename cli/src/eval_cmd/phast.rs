//! `umbra eval phast`: what shared-control assistance buys a teleoperator (thesis §6.4, which
//! reports no numbers). The drawer and pouring cells run, per seed and operator noise level
//! (`assets/eval/phast_operator.json`), with the PHAST tree (assisted) and with the identity
//! mapping alone (unassisted), the same seed giving both the same start and the same operator.

use std::collections::BTreeMap;

use anyhow::{Context as _, Result, bail};
use serde::Deserialize;
use umbra_cells::cells::drawer::{DrawerCell, DrawerConfig};
use umbra_cells::cells::pouring::{PouringCell, PouringConfig};
use umbra_cells::operator::OperatorModel;
use umbra_cells::{Cell, NoObserver, Outcome, RunOptions, Simulation, SimulationReport};
use umbra_engine::TreeDocument;
use umbra_engine::format::json::from_json;

/// The noise levels, in report order.
pub const LEVELS: [&str; 4] = ["zero", "low", "medium", "high"];
/// The cells, in report order.
pub const CELLS: [&str; 2] = ["drawer", "pouring"];

/// The committed operator models (one per level).
const OPERATORS: &str = include_str!("../../../assets/eval/phast_operator.json");

#[derive(Deserialize)]
struct OperatorFile {
    levels: BTreeMap<String, OperatorModel>,
}

/// One run's numbers.
#[derive(Clone, Copy, Debug)]
pub struct PhastRun {
    pub seed: u64,
    /// The task was done (drawer open; the target poured) before the time limit.
    pub success: bool,
    /// Seconds to success; NaN for a run that failed (compared over successful pairs only).
    pub time_secs: f64,
    /// Mean and largest distance from the ideal path (drawer: the TCP from start → handle →
    /// open; pouring: the neck from the cup's centre while water flows), mm.
    pub deviation_mean_mm: f64,
    pub deviation_max_mm: f64,
    /// Largest orientation error (degrees): the drawer's grip while pulling (NaN for a run that
    /// failed); pouring: the bottle's axis out of the ideal tilting plane while water flows.
    pub angle_max_deg: f64,
    /// Pouring: spilled / (spilled + poured); NaN for the drawer.
    pub spilled_fraction: f64,
    /// Drawer: handle misses (beside the handle at the front, or the grip slipping); NaN for
    /// pouring.
    pub misses: f64,
}

/// Every run of `umbra eval phast`.
pub struct PhastEvaluation {
    pub seeds: usize,
    /// The operator model of each level.
    pub operators: BTreeMap<String, OperatorModel>,
    /// `(cell, level, assisted, run)`.
    pub runs: Vec<(&'static str, &'static str, bool, PhastRun)>,
}

impl PhastEvaluation {
    /// The runs of one cell, level and mode, by seed.
    pub fn runs(&self, cell: &str, level: &str, assisted: bool) -> Vec<PhastRun> {
        self.runs.iter().filter(|(c, l, a, _)| *c == cell && *l == level && *a == assisted).map(|(_, _, _, run)| *run).collect()
    }

    /// Per seed, `value(assisted) − value(unassisted)`.
    pub fn paired_difference(&self, cell: &str, level: &str, value: fn(&PhastRun) -> f64) -> Vec<f64> {
        let unassisted = self.runs(cell, level, false);
        self.runs(cell, level, true)
            .iter()
            .filter_map(|run| unassisted.iter().find(|other| other.seed == run.seed).map(|other| value(run) - value(other)))
            .collect()
    }
}

fn tree(text: &str, name: &str) -> Result<TreeDocument> {
    from_json(text).with_context(|| format!("the shipped tree {name}"))
}

/// Runs both cells at every level, assisted and not, on `seeds`.
pub fn evaluate(seeds: &[u64], progress: &dyn Fn(u64)) -> Result<PhastEvaluation> {
    let operators = serde_json::from_str::<OperatorFile>(OPERATORS).context("assets/eval/phast_operator.json")?.levels;
    for level in LEVELS {
        if !operators.contains_key(level) {
            bail!("assets/eval/phast_operator.json has no level `{level}`");
        }
    }
    let drawer = [
        (true, tree(include_str!("../../../assets/trees/cells/drawer_phast.json"), "drawer_phast.json")?),
        (false, tree(include_str!("../../../assets/trees/cells/drawer_direct.json"), "drawer_direct.json")?),
    ];
    let pouring = [
        (true, tree(include_str!("../../../assets/trees/cells/pouring_phast.json"), "pouring_phast.json")?),
        (false, tree(include_str!("../../../assets/trees/cells/pouring_direct.json"), "pouring_direct.json")?),
    ];
    let mut runs = Vec::new();
    for &seed in seeds {
        for level in LEVELS {
            let operator = operators[level].clone();
            for (assisted, document) in &drawer {
                let config = DrawerConfig { operator: operator.clone(), ..DrawerConfig::default() };
                let report = simulate::<DrawerCell>(&config, document, seed)?;
                let metric = |name: &str| metric(&report, "drawer", name);
                let success = report.outcome == Outcome::TaskComplete;
                let if_success = |value: f64| if success { value } else { f64::NAN };
                let run = PhastRun {
                    seed,
                    success,
                    time_secs: if_success(metric("time_s")?),
                    deviation_mean_mm: metric("path_deviation_mean_mm")?,
                    deviation_max_mm: metric("path_deviation_max_mm")?,
                    angle_max_deg: if_success(metric("pull_misalignment_max_deg")?),
                    spilled_fraction: f64::NAN,
                    misses: metric("handle_misses")?,
                };
                runs.push(("drawer", level, *assisted, run));
            }
            for (assisted, document) in &pouring {
                let config = PouringConfig { operator: operator.clone(), ..PouringConfig::default() };
                let report = simulate::<PouringCell>(&config, document, seed)?;
                let metric = |name: &str| metric(&report, "pouring", name);
                let (poured, spilled) = (metric("poured_l")?, metric("spilled_l")?);
                let success = report.outcome == Outcome::TaskComplete && poured >= config.target_l - 1e-9;
                let run = PhastRun {
                    seed,
                    success,
                    time_secs: if success { metric("time_s")? } else { f64::NAN },
                    deviation_mean_mm: metric("neck_offset_mean_mm")?,
                    deviation_max_mm: metric("neck_offset_max_mm")?,
                    angle_max_deg: metric("tilt_off_plane_max_deg")?,
                    spilled_fraction: if poured + spilled > 0.0 { spilled / (poured + spilled) } else { 0.0 },
                    misses: f64::NAN,
                };
                runs.push(("pouring", level, *assisted, run));
            }
        }
        progress(seed);
    }
    Ok(PhastEvaluation { seeds: seeds.len(), operators, runs })
}

fn simulate<C: Cell>(config: &C::Config, document: &TreeDocument, seed: u64) -> Result<SimulationReport> {
    let options = RunOptions { seed, ..RunOptions::default() };
    Ok(Simulation::<C>::new(config, Some(document.clone()), options)?.run(&mut NoObserver)?)
}

fn metric(report: &SimulationReport, cell: &str, name: &str) -> Result<f64> {
    report.metric(name).with_context(|| format!("the {cell} cell reports no `{name}`"))
}
