//! `umbra eval dsn`: the Dynamic Sequence Node against fixed assembly orders in the lamp cell
//! (thesis §6.2.5), and the ordering solver against its references.
//!
//! Per seed the lamp cell lays l1–l4 out at random over the tray area, and in the second
//! scenario moves parts twice at random times (seeded, the same for every design). Each design runs the same seed: the DSN
//! tree (Fig 6.6), all 24 fixed-order trees (Fig 6.3) and the condition-guarded tree (Fig 6.4).
//! Travel and cycle time are divided by those of the best fixed order *for that seed* — the
//! order a designer would have had to guess, known only afterwards.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context as _, Result, bail};
use umbra_cells::cells::lamp::{LampCell, LampConfig};
use umbra_cells::cells::lamp_designs::{all_orders, dynamic, fixed_order, guarded};
use umbra_cells::random::SimRng;
use umbra_cells::{NoObserver, Outcome, RunOptions, Simulation};
use umbra_engine::TreeDocument;
use umbra_engine::analysis::{CheckWorld, analyze};
use umbra_engine::order::{CostMatrix, HeldKarp, MAX_EXACT_CHILDREN, brute_force, heuristic};
use umbra_engine::pddl::{parse_domain, parse_problem};

use super::stats::Summary;

/// Travel and cycle time of one run.
#[derive(Clone, Copy, Debug)]
pub struct Run {
    pub travel_m: f64,
    pub cycle_secs: f64,
}

/// One seed's runs.
#[derive(Clone, Debug)]
pub struct LampSeed {
    pub seed: u64,
    /// Index into [`SCENARIOS`].
    pub scenario: usize,
    pub dsn: Run,
    pub guarded: Run,
    pub fixed: Vec<Run>,
    /// How often the DSN chose an order, and how often the STRIPS check overruled the cheapest.
    pub dsn_choices: u64,
    pub dsn_rejections: u64,
}

/// A design's size and static-check time.
#[derive(Clone, Debug)]
pub struct DesignSize {
    pub name: &'static str,
    pub nodes: usize,
    pub check_msec: f64,
    pub diagnostics: usize,
}

/// The ordering solver against brute force and Held–Karp.
#[derive(Clone, Debug, Default)]
pub struct SolverEval {
    /// `(n, problems, problems where Held–Karp's cost equals brute force's)`.
    pub exact: Vec<(usize, usize, usize)>,
    /// `(n, heuristic gaps to the optimum in %)`.
    pub gaps: Vec<(usize, Vec<f64>)>,
}

/// Everything `umbra eval dsn` measured.
pub struct DsnEvaluation {
    pub seeds: Vec<LampSeed>,
    pub sizes: Vec<DesignSize>,
    pub solver: SolverEval,
}

/// The scenarios: a name and how many parts are moved at run time.
pub const SCENARIOS: [(&str, u32); 2] = [("static layout", 0), ("two run-time moves", 2)];

/// The configuration of a scenario: random layout, `moves` random moves between 2 s and 25 s.
pub fn lamp_config(moves: u32) -> LampConfig {
    LampConfig {
        random_layout: true,
        random_moves: moves,
        random_move_window_secs: [2.0, 25.0],
        moves: Vec::new(),
        ..LampConfig::default()
    }
}

fn run(document: &TreeDocument, seed: u64, moves: u32) -> Result<(Run, u64, u64)> {
    let options = RunOptions { seed, max_ticks: Some(30_000), restart_on_finish: false, ..RunOptions::default() };
    let mut simulation = Simulation::<LampCell>::new(&lamp_config(moves), Some(document.clone()), options)?;
    let report = simulation.run(&mut NoObserver)?;
    if report.outcome != Outcome::TaskComplete {
        bail!("seed {seed}, tree `{}`: the lamp was not assembled ({:?} after {} ticks)", report.tree, report.outcome, report.ticks);
    }
    let metric = |name: &str| report.metric(name).with_context(|| format!("the lamp cell reports no `{name}`"));
    let (choices, rejections) = simulation
        .executor()
        .dsn_states()
        .fold((0, 0), |(choices, rejections), dsn| (choices + dsn.choices, rejections + dsn.strips_rejections));
    Ok((Run { travel_m: metric("travel_m")?, cycle_secs: metric("assembly_time_s")? }, choices, rejections))
}

/// Runs every design on `seeds` and the solver comparison (`problems` per size, at most 20).
pub fn evaluate(seeds: &[u64], progress: &dyn Fn(u64)) -> Result<DsnEvaluation> {
    let (dsn_tree, guarded_tree) = (dynamic()?, guarded());
    let fixed_trees: Vec<TreeDocument> = all_orders().into_iter().map(fixed_order).collect();
    let mut results = Vec::with_capacity(seeds.len());
    for &seed in seeds {
        for (scenario, &(_, moves)) in SCENARIOS.iter().enumerate() {
            let (dsn, dsn_choices, dsn_rejections) = run(&dsn_tree, seed, moves)?;
            let (guarded, _, _) = run(&guarded_tree, seed, moves)?;
            let fixed = fixed_trees.iter().map(|tree| run(tree, seed, moves).map(|(run, _, _)| run)).collect::<Result<Vec<_>>>()?;
            results.push(LampSeed { seed, scenario, dsn, guarded, fixed, dsn_choices, dsn_rejections });
        }
        progress(seed);
    }
    let domain = Arc::new(parse_domain(include_str!("../../../assets/domains/lamp.pddl"))?);
    let problem = parse_problem(include_str!("../../../assets/domains/lamp_problem.pddl"))?;
    let world = CheckWorld::new(umbra_engine::Limits::default()).with_problem(domain, &problem).context("grounding the lamp problem")?;
    let sizes = vec![
        design_size("DSN (Fig 6.6)", &dsn_tree, &world),
        design_size("one fixed order (Fig 6.3)", &fixed_trees[0], &world),
        design_size("24 guarded orders (Fig 6.4)", &guarded_tree, &world),
    ];
    Ok(DsnEvaluation { seeds: results, sizes, solver: solver(seeds.len().clamp(1, 20)) })
}

/// Nodes, and the median of five static checks (`umbra check` with the lamp domain).
fn design_size(name: &'static str, document: &TreeDocument, world: &CheckWorld) -> DesignSize {
    let mut times = Vec::new();
    let mut diagnostics = 0;
    for _ in 0..5 {
        let started = Instant::now();
        let report = analyze(&world.input(document, &[]));
        times.push(started.elapsed().as_secs_f64() * 1000.0);
        diagnostics = report.diagnostics.len();
    }
    let nodes = document.trees.values().map(umbra_engine::Tree::len).sum();
    let check_msec = Summary::of(&times).map_or(f64::NAN, |summary| summary.median);
    DesignSize { name, nodes, check_msec, diagnostics }
}

/// A seeded ordering problem: distances between random points minus a random quality bonus
/// (so some costs are negative, as eq 6.2's can be), every seventh edge infeasible.
fn problem(children: usize, seed: u64) -> CostMatrix {
    let mut rng = SimRng::new(seed, &format!("eval/dsn/solver/{children}"));
    let points: Vec<(f64, f64)> = (0..=children).map(|_| (rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0))).collect();
    let bonus: Vec<f64> = (0..=children).map(|_| rng.uniform(0.0, 0.3)).collect();
    CostMatrix::from_fn(children, |from, to| {
        let ((ax, ay), (bx, by)) = (points[from], points[to]);
        ((from * 5 + to * 3) % 7 != 0).then(|| (ax - bx).hypot(ay - by) - bonus[to])
    })
}

fn solver(problems: usize) -> SolverEval {
    let mut held_karp = HeldKarp::with_capacity(MAX_EXACT_CHILDREN);
    let mut order = Vec::new();
    let mut result = SolverEval::default();
    for n in 4..=10 {
        let count = if n <= 8 { problems } else { problems.min(3) };
        let equal = (0..count as u64)
            .filter(|&seed| {
                let matrix = problem(n, seed);
                let exact = held_karp.solve(&matrix, &mut order);
                let reference = brute_force(&matrix).map(|(cost, _)| cost);
                match (exact, reference) {
                    (Some(a), Some(b)) => (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                    (None, None) => true,
                    _ => false,
                }
            })
            .count();
        result.exact.push((n, count, equal));
    }
    for n in 10..=MAX_EXACT_CHILDREN {
        let gaps = (0..problems as u64)
            .filter_map(|seed| {
                let matrix = problem(n, seed);
                let optimum = held_karp.solve(&matrix, &mut order)?;
                let (found, _) = heuristic(&matrix)?;
                // Costs may be negative: the gap is measured against the optimum's magnitude.
                Some(100.0 * (found - optimum) / optimum.abs().max(1e-9))
            })
            .collect();
        result.gaps.push((n, gaps));
    }
    result
}
