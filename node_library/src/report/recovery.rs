//! Recovery of the true models of the synthetic macro domain
//! ([`crate::synthetic::macro_domain`]): how much of each true precondition the decision tree
//! found, how well it predicts true feasibility, and whether costs and delays were learned —
//! plus the Cybernetics Core experiment of Fig 5.16.

use serde::{Deserialize, Serialize};

use crate::demo::AnyDemonstration;
use crate::learn::DecisionTree;
use crate::metrics::{BalancedAccuracy, balanced_accuracy};
use crate::pipeline::domain::build_domains;
use crate::pipeline::models::idle_drift;
use crate::pipeline::{BehaviourFit, Domain, LearnParams, LearnedDomain, fit_behaviour};
use crate::synthetic::macro_domain::{MacroParams, MacroVariant, TrueAction, feature_names, generate_macro_games, true_action};

/// Actions with fewer training occurrences are listed but not scored.
pub const MIN_OCCURRENCES: usize = 8;

/// The seed of the extra games of the Cybernetics Core experiment.
pub const CAVEAT_SEED: u64 = 7001;

/// Recovery of one true lower bound `feature ≥ value`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoundRecovery {
    /// The feature.
    pub feature: String,
    /// The true bound.
    pub true_value: f64,
    /// The learned bound common to every positive path (as printed), if any.
    pub learned_value: Option<f64>,
    /// Within 10 % (resources) or exact (counts, flags).
    pub recovered: bool,
    /// Training states that violate this bound while every other true bound holds: the
    /// negative examples that can teach it. Without them a bound cannot be learned (the
    /// Cybernetics Core caveat, generalised).
    pub informative_negatives: usize,
}

/// Recovery for one action.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActionRecovery {
    /// Action name.
    pub name: String,
    /// Training occurrences.
    pub occurrences: usize,
    /// The true precondition.
    pub true_precondition: String,
    /// The learned one.
    pub learned_precondition: String,
    /// Balanced accuracy of the learned tree against *true* feasibility on the test states.
    pub feasibility_accuracy: Option<f64>,
    /// The true lower bounds.
    pub bounds: Vec<BoundRecovery>,
    /// True and learned immediate mineral and gas change (the cost, net of the idle drift).
    pub cost: [(f64, Option<f64>); 2],
    /// True build time and the learned onset of the product's increase.
    pub delay: (usize, Option<usize>),
}

/// Totals over the scored actions.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RecoverySummary {
    /// Actions scored (≥ [`MIN_OCCURRENCES`]).
    pub actions_scored: usize,
    /// Mean feasibility balanced accuracy.
    pub mean_feasibility_accuracy: f64,
    /// True bounds of the scored actions.
    pub bounds: usize,
    /// Recovered bounds.
    pub bounds_recovered: usize,
    /// Actions with every bound recovered.
    pub actions_fully_recovered: usize,
    /// Mean absolute error of the learned mineral / gas cost.
    pub cost_mae: [f64; 2],
    /// Actions whose delay was learned within ±1 step.
    pub delays_within_one_step: usize,
    /// Actions whose product change was detected at all.
    pub delays_detected: usize,
    /// Bounds of the scored actions with informative negatives in the training data.
    pub bounds_learnable: usize,
    /// Of those, recovered.
    pub learnable_bounds_recovered: usize,
}

/// The Cybernetics Core experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaveatExperiment {
    /// `build_stargate`.
    pub action: String,
    /// The true precondition.
    pub true_precondition: String,
    /// Learned from the given games.
    pub default_precondition: String,
    /// Training states with minerals ≥ 150, gas ≥ 150 and no cybernetics core, given games.
    pub default_negatives: usize,
    /// Feasibility accuracy of that tree on the evaluation states, with its TPR and TNR.
    pub default_feasibility_accuracy: f64,
    /// TPR and TNR of the given-games tree against true feasibility.
    pub default_rates: [f64; 2],
    /// Late-core games added.
    pub extra_games: usize,
    /// Their seed.
    pub extra_seed: u64,
    /// Learned from the given plus the extra games.
    pub fixed_precondition: String,
    /// Such states with the extra games.
    pub fixed_negatives: usize,
    /// Feasibility accuracy of the new tree on the evaluation states.
    pub fixed_feasibility_accuracy: f64,
    /// TPR and TNR of the new tree against true feasibility.
    pub fixed_rates: [f64; 2],
    /// Evaluation states (test games of both kinds).
    pub evaluation_states: usize,
}

/// The recovery section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecoveryReport {
    /// Per action.
    pub actions: Vec<ActionRecovery>,
    /// Totals.
    pub summary: RecoverySummary,
    /// Mean test R² of the idle pattern (lingering income).
    pub idle_r2: Option<f64>,
    /// Fig 5.16's caveat.
    pub caveat: Option<CaveatExperiment>,
}

fn test_states(domain: &Domain) -> Vec<Vec<f64>> {
    domain.episodes.iter().filter(|e| e.test).flat_map(|e| e.states.iter().cloned()).collect()
}

fn feasibility(tree: &DecisionTree, truth: &TrueAction, states: &[Vec<f64>]) -> Option<BalancedAccuracy> {
    if states.is_empty() {
        return None;
    }
    let expected: Vec<bool> = states.iter().map(|s| truth.is_feasible(s)).collect();
    let predicted: Vec<bool> = states.iter().map(|s| tree.predict(s)).collect();
    Some(balanced_accuracy(&expected, &predicted))
}

fn feasibility_accuracy(tree: &DecisionTree, truth: &TrueAction, states: &[Vec<f64>]) -> Option<f64> {
    feasibility(tree, truth, states).map(|a| a.value)
}

fn rates(accuracy: Option<BalancedAccuracy>) -> [f64; 2] {
    accuracy.map_or([0.0; 2], |a| [a.true_positive_rate.unwrap_or(0.0), a.true_negative_rate.unwrap_or(0.0)])
}

/// Training states violating bound `k` of `truth` while all its other bounds hold.
fn informative_negatives(domain: &Domain, truth: &TrueAction, k: usize) -> usize {
    let bounds: Vec<(usize, f64)> =
        truth.lower_bounds().into_iter().filter_map(|(f, v)| domain.features.iter().position(|x| x.name == f).map(|i| (i, v))).collect();
    domain
        .episodes
        .iter()
        .filter(|e| !e.test)
        .flat_map(|e| e.states.iter())
        .filter(|s| bounds.iter().enumerate().all(|(j, &(f, v))| if j == k { s[f] < v } else { s[f] >= v }))
        .count()
}

/// The learned lower bound on `feature` shared by all positive paths (the loosest of them).
fn learned_lower_bound(tree: &DecisionTree, feature: usize, integer: bool) -> Option<f64> {
    let paths = tree.positive_paths();
    if paths.is_empty() {
        return None;
    }
    let mut loosest: Option<f64> = None;
    for path in paths {
        let bound = path.iter().filter(|(f, at_or_above, _)| *f == feature && *at_or_above).map(|t| t.2).reduce(f64::max)?;
        let bound = if integer { bound.ceil() } else { bound };
        loosest = Some(loosest.map_or(bound, |b| b.min(bound)));
    }
    loosest
}

pub(crate) fn evaluate(
    domain: &Domain,
    demos: &[AnyDemonstration],
    learned: &LearnedDomain,
    params: &LearnParams,
) -> Option<RecoveryReport> {
    if domain.feature_names() != feature_names() {
        return None;
    }
    let states = test_states(domain);
    let index = |name: &str| domain.features.iter().position(|f| f.name == name);
    let (minerals, gas) = (index("minerals")?, index("gas")?);
    let mut actions = Vec::new();
    let mut summary = RecoverySummary::default();
    let (mut feasibility_sum, mut cost_errors) = (0.0, [0.0f64; 2]);
    for fit in &learned.action_fits {
        let Some(truth) = true_action(&fit.name) else { continue };
        let Some(tree) = &fit.model.decision_tree else { continue };
        let occurrences = fit.reliability.precondition_samples[0];
        let bounds: Vec<BoundRecovery> = truth
            .lower_bounds()
            .into_iter()
            .enumerate()
            .filter_map(|(k, (feature, value))| {
                let f = index(feature)?;
                let learned_value = learned_lower_bound(tree, f, domain.features[f].integer);
                let tolerance = if value > 1.0 { 0.1 * value } else { 0.0 };
                let recovered = learned_value.is_some_and(|b| (b - value).abs() <= tolerance);
                let informative_negatives = informative_negatives(domain, truth, k);
                Some(BoundRecovery { feature: feature.to_owned(), true_value: value, learned_value, recovered, informative_negatives })
            })
            .collect();
        let cost_of = |feature: usize| {
            let effect = fit.model.numeric_effects.iter().find(|e| e.attribute == domain.features[feature].name)?;
            Some(effect.mean_change.first()? - learned.idle_drift.first()?[feature])
        };
        let cost = [(-f64::from(truth.minerals), cost_of(minerals)), (-f64::from(truth.gas), cost_of(gas))];
        let onset = fit.model.numeric_effects.iter().find(|e| e.attribute == truth.product_feature).and_then(|e| e.onset_step);
        let feasibility = feasibility_accuracy(tree, truth, &states);
        if occurrences >= MIN_OCCURRENCES {
            summary.actions_scored += 1;
            feasibility_sum += feasibility.unwrap_or(0.0);
            summary.bounds += bounds.len();
            summary.bounds_recovered += bounds.iter().filter(|b| b.recovered).count();
            summary.bounds_learnable += bounds.iter().filter(|b| b.informative_negatives > 0).count();
            summary.learnable_bounds_recovered += bounds.iter().filter(|b| b.informative_negatives > 0 && b.recovered).count();
            summary.actions_fully_recovered += usize::from(bounds.iter().all(|b| b.recovered));
            for (slot, (expected, found)) in cost.iter().enumerate() {
                cost_errors[slot] += (found.unwrap_or(0.0) - expected).abs();
            }
            if let Some(onset) = onset {
                summary.delays_detected += 1;
                summary.delays_within_one_step += usize::from(onset.abs_diff(truth.build_steps) <= 1);
            }
        }
        actions.push(ActionRecovery {
            name: fit.name.clone(),
            occurrences,
            true_precondition: truth.precondition_fol(),
            learned_precondition: fit.model.precondition.clone(),
            feasibility_accuracy: feasibility,
            bounds,
            cost,
            delay: (truth.build_steps, onset),
        });
    }
    if summary.actions_scored > 0 {
        let n = summary.actions_scored as f64;
        summary.mean_feasibility_accuracy = feasibility_sum / n;
        summary.cost_mae = [cost_errors[0] / n, cost_errors[1] / n];
    }
    let caveat = if params.evaluate { caveat_experiment(domain, demos, learned, params) } else { None };
    Some(RecoveryReport { actions, summary, idle_r2: learned.idle_fit.as_ref().and_then(|f| f.reliability.effect_r2_mean), caveat })
}

fn starts_of(domain: &Domain, name: &str) -> Vec<Vec<usize>> {
    let id = domain.alphabet.iter().position(|a| a == name);
    domain.episodes.iter().map(|e| e.sequence.iter().filter(|(a, _)| Some(*a as usize) == id).map(|(_, s)| *s).collect()).collect()
}

fn banked_without_core(domain: &Domain) -> usize {
    let index = |name: &str| domain.features.iter().position(|f| f.name == name).unwrap_or(0);
    let (m, g, c) = (index("minerals"), index("gas"), index("cybernetics_core"));
    domain
        .episodes
        .iter()
        .filter(|e| !e.test)
        .flat_map(|e| e.states.iter())
        .filter(|s| s[m] >= 150.0 && s[g] >= 150.0 && s[c] < 1.0)
        .count()
}

/// Refits `build_stargate` with added late-core games and compares both trees on the test
/// states of both kinds of games.
fn caveat_experiment(
    domain: &Domain,
    demos: &[AnyDemonstration],
    learned: &LearnedDomain,
    params: &LearnParams,
) -> Option<CaveatExperiment> {
    let action = "build_stargate";
    let truth = true_action(action)?;
    let default_fit: &BehaviourFit = learned.action_fits.iter().find(|f| f.name == action)?;
    let default_tree = default_fit.model.decision_tree.as_ref()?;
    let originals: Vec<AnyDemonstration> = domain.episodes.iter().map(|e| demos[e.source].clone()).collect();
    let steps = domain.episodes.first().map_or(600, |e| e.states.len());
    let extra_games = (originals.len() / 2).max(8);
    let mut late =
        generate_macro_games(extra_games, CAVEAT_SEED, &MacroParams { steps, variant: MacroVariant::LateCore, ..MacroParams::default() });
    for game in &mut late {
        if let Some(name) = originals.first().and_then(|d| d.metadata().get("domain")) {
            game.metadata.insert("domain".to_owned(), name.clone());
        }
    }
    let combined_demos: Vec<AnyDemonstration> =
        originals.iter().cloned().chain(late.into_iter().map(AnyDemonstration::StateAction)).collect();
    let combined = build_domains(&combined_demos, params).ok()?.into_iter().next()?;
    let drift = idle_drift(&combined, params.effects.t_max);
    let fixed = fit_behaviour(&combined, action, &starts_of(&combined, action), params, &drift);
    let fixed_tree = fixed.model.decision_tree.as_ref()?;
    let states = test_states(&combined);
    Some(CaveatExperiment {
        action: action.to_owned(),
        true_precondition: truth.precondition_fol(),
        default_precondition: default_fit.model.precondition.clone(),
        default_negatives: banked_without_core(domain),
        default_feasibility_accuracy: feasibility_accuracy(default_tree, truth, &states).unwrap_or(0.0),
        default_rates: rates(feasibility(default_tree, truth, &states)),
        extra_games,
        extra_seed: CAVEAT_SEED,
        fixed_precondition: fixed.model.precondition.clone(),
        fixed_negatives: banked_without_core(&combined),
        fixed_feasibility_accuracy: feasibility_accuracy(fixed_tree, truth, &states).unwrap_or(0.0),
        fixed_rates: rates(feasibility(fixed_tree, truth, &states)),
        evaluation_states: states.len(),
    })
}
