//! Fitting the PDDL models of actions, patterns and the idle pattern of a domain, and
//! assembling the library entries.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};
use umbra_engine::logic::{CompiledFormula, parse_formula};
use umbra_engine::model::{Literal, ModelAtom};
use umbra_engine::tree::build::action;
use umbra_engine::tree::build::sequence;
use umbra_engine::{ActionModel, KnowledgeBase, NodeKind, TreeDocument};

use super::{Domain, LearnParams, Progress};
use crate::learn::effects::{EffectSample, fit_effects};
use crate::learn::{DecisionTree, EffectModel, LogisticRegression};
use crate::library::{ActionEntry, EntryKind, LibraryEntry, NumericEffect, PddlModel, Reliability};
use crate::metrics::{BalancedAccuracy, balanced_accuracy};
use crate::patterns::mst::{MstItem, build_mst, with_references};
use crate::patterns::{Pattern, Token, mine_patterns, tokenize};

/// Everything learned for one behaviour (an action, a pattern or the idle pattern).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BehaviourFit {
    /// Name.
    pub name: String,
    /// The model.
    pub model: PddlModel,
    /// Sample sizes and scores.
    pub reliability: Reliability,
    /// Test balanced accuracy of the decision tree.
    pub tree_accuracy: Option<BalancedAccuracy>,
    /// Test balanced accuracy of the logistic regression.
    pub logistic_accuracy: Option<BalancedAccuracy>,
    /// Test R² per (attribute, step).
    pub r_squared: Vec<(String, usize, f64)>,
    /// Test rows where the FOL precondition and the decision tree disagreed (must be 0).
    pub fol_disagreements: usize,
}

/// What a domain yields.
#[derive(Clone, Debug, Default)]
pub struct LearnedDomain {
    /// Atomic action models.
    pub actions: Vec<ActionEntry>,
    /// Library entries (patterns, then idle).
    pub entries: Vec<LibraryEntry>,
    /// The mined patterns, in entry order.
    pub patterns: Vec<Pattern>,
    /// Token sequences per episode.
    pub tokens: Vec<Vec<Token>>,
    /// Fits of the actions, in alphabet order.
    pub action_fits: Vec<BehaviourFit>,
    /// Fits of the patterns.
    pub pattern_fits: Vec<BehaviourFit>,
    /// The idle pattern's fit.
    pub idle_fit: Option<BehaviourFit>,
    /// Mean change of every feature over idle windows of 1..t_max steps (`[t − 1][f]`).
    pub idle_drift: Vec<Vec<f64>>,
}

pub(super) fn learn_domain(domain: &Domain, params: &LearnParams, progress: &mut dyn FnMut(Progress)) -> LearnedDomain {
    let mut learned = LearnedDomain { idle_drift: idle_drift(domain, params.effects.t_max), ..LearnedDomain::default() };
    let total = domain.alphabet.len();
    for (id, name) in domain.alphabet.iter().enumerate() {
        progress(Progress { stage: format!("{}: action models", domain.name), done: id, total });
        let starts: Vec<Vec<usize>> =
            domain.episodes.iter().map(|e| e.sequence.iter().filter(|(a, _)| *a as usize == id).map(|(_, step)| *step).collect()).collect();
        learned.action_fits.push(fit_behaviour(domain, name, &starts, params, &learned.idle_drift));
    }
    progress(Progress { stage: format!("{}: action models", domain.name), done: total, total });
    for fit in &learned.action_fits {
        learned.actions.push(ActionEntry {
            name: fit.name.clone(),
            domain: domain.name.clone(),
            model: fit.model.clone(),
            reliability: fit.reliability.clone(),
        });
    }
    progress(Progress { stage: format!("{}: aligning demonstrations", domain.name), done: 0, total: 1 });
    learned.tokens = domain
        .episodes
        .iter()
        .map(|e| tokenize(&e.sequence.iter().map(|(a, _)| *a).collect::<Vec<_>>(), params.patterns.max_unit_len))
        .collect();
    learned.patterns = mine_patterns(&learned.tokens, &params.patterns);
    progress(Progress { stage: format!("{}: aligning demonstrations", domain.name), done: 1, total: 1 });
    let names: Vec<String> = (1..=learned.patterns.len()).map(|k| format!("{}_p{k:02}", domain.name)).collect();
    let items = with_references(&learned.patterns);
    let trees: Vec<umbra_engine::Tree> = items.iter().map(|pattern_items| build_mst(pattern_items, &domain.alphabet, &names)).collect();
    for (k, pattern) in learned.patterns.iter().enumerate() {
        progress(Progress { stage: format!("{}: pattern models", domain.name), done: k, total: learned.patterns.len() });
        let starts: Vec<Vec<usize>> = (0..domain.episodes.len())
            .map(|e| {
                pattern
                    .occurrences
                    .iter()
                    .filter(|o| o.demo == e)
                    .filter_map(|o| {
                        learned.tokens[e].get(o.token).and_then(|t| domain.episodes[e].sequence.get(t.first_action)).map(|(_, step)| *step)
                    })
                    .collect()
            })
            .collect();
        let mut fit = fit_behaviour(domain, &names[k], &starts, params, &learned.idle_drift);
        fit.reliability.occurrences = pattern.occurrences.len();
        fit.reliability.demonstrations = pattern.demonstrations();
        fit.reliability.pair_support = pattern.pair_support;
        let document = pattern_document(k, &names, &trees, &items, &learned.actions);
        let sources: BTreeSet<String> = pattern.occurrences.iter().map(|o| domain.episodes[o.demo].name.clone()).collect();
        learned.entries.push(LibraryEntry {
            name: names[k].clone(),
            title: title(&items[k], &domain.alphabet, &names),
            domain: domain.name.clone(),
            kind: EntryKind::Pattern,
            tree: document,
            model: fit.model.clone(),
            reliability: fit.reliability.clone(),
            sources: sources.into_iter().collect(),
        });
        learned.pattern_fits.push(fit);
    }
    // The idle pattern: no preconditions, lingering effects only.
    if !domain.lingering.is_empty() {
        let idle = fit_idle(domain, params);
        let name = format!("{}_idle", domain.name);
        let mut document = TreeDocument::single(name.clone(), sequence([action("idle", &[])]).build());
        document.metadata.insert("umbra:library".to_owned(), "lingering".to_owned());
        learned.entries.push(LibraryEntry {
            name: name.clone(),
            title: format!(
                "idle: lingering effects on {}",
                domain.lingering.iter().map(|&f| domain.features[f].name.as_str()).collect::<Vec<_>>().join(", ")
            ),
            domain: domain.name.clone(),
            kind: EntryKind::Lingering,
            tree: document,
            model: idle.model.clone(),
            reliability: idle.reliability.clone(),
            sources: domain.episodes.iter().map(|e| e.name.clone()).collect(),
        });
        learned.idle_fit = Some(idle);
    }
    learned
}

fn title(items: &[MstItem], alphabet: &[String], names: &[String]) -> String {
    items
        .iter()
        .map(|item| match item {
            MstItem::Action(a) => alphabet[*a as usize].clone(),
            MstItem::Repeat { unit, times } => {
                let unit: Vec<&str> = unit.iter().map(|a| alphabet[*a as usize].as_str()).collect();
                if unit.len() == 1 { format!("{} ×{times}", unit[0]) } else { format!("({}) ×{times}", unit.join(" → ")) }
            }
            MstItem::Reference(k) => format!("[{}]", names[*k]),
        })
        .collect::<Vec<_>>()
        .join(" → ")
}

/// The entry's tree document: its MST (main tree) and, transitively, the MSTs it references;
/// leaves carry their action's STRIPS model where it has one.
fn pattern_document(
    k: usize,
    names: &[String],
    trees: &[umbra_engine::Tree],
    items: &[Vec<MstItem>],
    actions: &[ActionEntry],
) -> TreeDocument {
    let mut document = TreeDocument::single(names[k].clone(), trees[k].clone());
    let mut stack = vec![k];
    let mut seen = BTreeSet::from([k]);
    while let Some(current) = stack.pop() {
        for item in &items[current] {
            if let MstItem::Reference(other) = item
                && seen.insert(*other)
            {
                document.trees.insert(names[*other].clone(), trees[*other].clone());
                stack.push(*other);
            }
        }
    }
    for tree in document.trees.values_mut() {
        let ids: Vec<_> = tree.iter().map(|(id, _)| id).collect();
        for id in ids {
            let Some(node) = tree.get_mut(id) else { continue };
            if let NodeKind::Action(call) = &node.kind
                && let Some(entry) = actions.iter().find(|a| a.name == call.name)
                && !entry.model.strips.is_empty()
            {
                node.model = Some(entry.model.strips.clone());
            }
        }
    }
    document.metadata.insert("umbra:library".to_owned(), "pattern".to_owned());
    document
}

/// Mean change of each feature over idle windows of t = 1..t_max steps (train episodes).
pub(crate) fn idle_drift(domain: &Domain, t_max: usize) -> Vec<Vec<f64>> {
    let samples = idle_samples(domain, t_max, false);
    let d = domain.features.len();
    (1..=t_max)
        .map(|t| {
            let used: Vec<&EffectSample> = samples.iter().filter(|s| s.future.len() >= t).collect();
            (0..d)
                .map(|f| {
                    if used.is_empty() {
                        0.0
                    } else {
                        used.iter().map(|s| s.future[t - 1][f] - s.state[f]).sum::<f64>() / used.len() as f64
                    }
                })
                .collect()
        })
        .collect()
}

/// Windows starting at idle steps, as long as the following steps stay idle (≤ t_max).
fn idle_samples(domain: &Domain, t_max: usize, test: bool) -> Vec<EffectSample> {
    let mut samples = Vec::new();
    for episode in domain.episodes.iter().filter(|e| e.test == test) {
        for start in 0..episode.states.len() {
            if !episode.idle[start] {
                continue;
            }
            let mut length = 0;
            while length < t_max && start + length + 1 < episode.states.len() && episode.idle[start + length] {
                length += 1;
            }
            if length > 0 {
                samples.push(EffectSample {
                    state: episode.states[start].clone(),
                    future: episode.states[start + 1..=start + length].to_vec(),
                });
            }
        }
    }
    samples
}

fn effect_samples(domain: &Domain, starts: &[Vec<usize>], t_max: usize, test: bool) -> Vec<EffectSample> {
    let mut samples = Vec::new();
    for (episode, starts) in domain.episodes.iter().zip(starts) {
        if episode.test != test {
            continue;
        }
        for &start in starts {
            if start + 1 < episode.states.len() {
                let end = (start + t_max).min(episode.states.len() - 1);
                samples.push(EffectSample { state: episode.states[start].clone(), future: episode.states[start + 1..=end].to_vec() });
            }
        }
    }
    samples
}

fn fit_idle(domain: &Domain, params: &LearnParams) -> BehaviourFit {
    let t_max = params.effects.t_max;
    let train = idle_samples(domain, t_max, false);
    let test = idle_samples(domain, t_max, true);
    let models = fit_effects(&train, &domain.lingering, &domain.feature_names(), &params.effects);
    let r_squared = test_r_squared(domain, &models, &test);
    let (mean, median) = summary(&r_squared);
    let zero_drift = vec![vec![0.0; domain.features.len()]; t_max];
    BehaviourFit {
        name: format!("{}_idle", domain.name),
        model: PddlModel {
            precondition: "(and)".to_owned(),
            strips: ActionModel::default(),
            numeric_effects: numeric_effects(models, domain, &zero_drift),
            decision_tree: None,
            logistic: None,
        },
        reliability: Reliability { effect_samples: train.len(), effect_r2_mean: mean, effect_r2_median: median, ..Reliability::default() },
        tree_accuracy: None,
        logistic_accuracy: None,
        r_squared,
        fol_disagreements: 0,
    }
}

/// Fits the precondition classifiers and effect models of a behaviour that starts at
/// `starts[e]` (steps) in episode `e`.
pub fn fit_behaviour(domain: &Domain, name: &str, starts: &[Vec<usize>], params: &LearnParams, idle_drift: &[Vec<f64>]) -> BehaviourFit {
    let rows_of = |test: bool| -> (Vec<Vec<f64>>, Vec<bool>) {
        let mut rows = Vec::new();
        let mut labels = Vec::new();
        for (episode, starts) in domain.episodes.iter().zip(starts) {
            if episode.test != test {
                continue;
            }
            let set: BTreeSet<usize> = starts.iter().copied().collect();
            for (step, state) in episode.states.iter().enumerate() {
                rows.push(state.clone());
                labels.push(set.contains(&step));
            }
        }
        (rows, labels)
    };
    let (train_rows, train_labels) = rows_of(false);
    let (test_rows, test_labels) = rows_of(true);
    let tree = DecisionTree::fit(&train_rows, &train_labels, &params.tree);
    let logistic = LogisticRegression::fit(&train_rows, &train_labels, &params.logistic);
    let precondition = tree.to_fol(&domain.features);
    let (tree_accuracy, logistic_accuracy, fol_disagreements) = if test_rows.is_empty() {
        (None, None, 0)
    } else {
        let tree_predictions: Vec<bool> = test_rows.iter().map(|r| tree.predict(r)).collect();
        let logistic_predictions: Vec<bool> = test_rows.iter().map(|r| logistic.predict(r)).collect();
        let disagreements = fol_disagreements(&precondition, domain, &test_rows, &tree_predictions);
        (
            Some(balanced_accuracy(&test_labels, &tree_predictions)),
            Some(balanced_accuracy(&test_labels, &logistic_predictions)),
            disagreements,
        )
    };
    let t_max = params.effects.t_max;
    let train = effect_samples(domain, starts, t_max, false);
    let test = effect_samples(domain, starts, t_max, true);
    let attributes = affected_attributes(domain, &train, idle_drift);
    let models = fit_effects(&train, &attributes, &domain.feature_names(), &params.effects);
    let r_squared = test_r_squared(domain, &models, &test);
    let (mean, median) = summary(&r_squared);
    let numeric = numeric_effects(models, domain, idle_drift);
    let strips = strips_model(&tree, &numeric, domain);
    let positives = train_labels.iter().filter(|&&l| l).count();
    BehaviourFit {
        name: name.to_owned(),
        model: PddlModel { precondition, strips, numeric_effects: numeric, decision_tree: Some(tree), logistic: Some(logistic) },
        reliability: Reliability {
            occurrences: starts.iter().map(Vec::len).sum(),
            demonstrations: starts.iter().filter(|s| !s.is_empty()).count(),
            pair_support: 0,
            precondition_samples: [positives, train_labels.len() - positives],
            effect_samples: train.len(),
            precondition_balanced_accuracy: tree_accuracy.map(|a| a.value),
            logistic_balanced_accuracy: logistic_accuracy.map(|a| a.value),
            effect_r2_mean: mean,
            effect_r2_median: median,
        },
        tree_accuracy,
        logistic_accuracy,
        r_squared,
        fol_disagreements,
    }
}

/// Rows where evaluating the FOL text on a KB holding the row disagrees with the tree.
fn fol_disagreements(precondition: &str, domain: &Domain, rows: &[Vec<f64>], predictions: &[bool]) -> usize {
    let Ok(formula) = parse_formula(precondition) else { return rows.len() };
    let mut kb = KnowledgeBase::new();
    for feature in &domain.features {
        let _ = kb.set_fluent(&feature.name, &[], 0.0);
    }
    let Ok(mut compiled) = CompiledFormula::compile(&formula, precondition, &mut kb) else { return rows.len() };
    rows.iter()
        .zip(predictions)
        .filter(|(row, predicted)| {
            for (feature, value) in domain.features.iter().zip(row.iter()) {
                let _ = kb.set_fluent(&feature.name, &[], *value);
            }
            compiled.evaluate(&kb) != **predicted
        })
        .count()
}

/// The resolution of a feature: 0.5 for integers, else 1 % of its observed range.
pub(crate) fn resolution(domain: &Domain, feature: usize) -> f64 {
    if domain.features[feature].integer {
        return 0.5;
    }
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for state in domain.episodes.iter().flat_map(|e| e.states.iter()) {
        low = low.min(state[feature]);
        high = high.max(state[feature]);
    }
    if high > low { 0.01 * (high - low) } else { f64::INFINITY }
}

/// Lingering features, plus those whose mean change differs from the idle drift by at least
/// their resolution at some step.
fn affected_attributes(domain: &Domain, samples: &[EffectSample], idle_drift: &[Vec<f64>]) -> Vec<usize> {
    (0..domain.features.len())
        .filter(|&f| {
            domain.lingering.contains(&f) || {
                let threshold = resolution(domain, f);
                (1..=idle_drift.len()).any(|t| {
                    let used: Vec<&EffectSample> = samples.iter().filter(|s| s.future.len() >= t).collect();
                    !used.is_empty() && {
                        let mean = used.iter().map(|s| s.future[t - 1][f] - s.state[f]).sum::<f64>() / used.len() as f64;
                        (mean - idle_drift[t - 1][f]).abs() >= threshold
                    }
                })
            }
        })
        .collect()
}

/// Test R² per (attribute, step); steps whose observed change has a standard deviation below the
/// attribute's resolution are skipped (a change that is nearly the same every time — a unit's
/// +1 supply — is its mean, and R² of it only measures noise).
fn test_r_squared(domain: &Domain, models: &[EffectModel], test: &[EffectSample]) -> Vec<(String, usize, f64)> {
    models
        .iter()
        .flat_map(|m| {
            let floor = resolution(domain, m.index);
            m.r_squared_per_step(test, if floor.is_finite() { floor } else { 0.0 }).into_iter().map(|(t, r2)| (m.attribute.clone(), t, r2))
        })
        .collect()
}

/// Mean and median of the R² values.
pub(crate) fn summary(values: &[(String, usize, f64)]) -> (Option<f64>, Option<f64>) {
    if values.is_empty() {
        return (None, None);
    }
    let mut sorted: Vec<f64> = values.iter().map(|v| v.2).collect();
    sorted.sort_by(f64::total_cmp);
    let mean = sorted.iter().sum::<f64>() / sorted.len() as f64;
    let middle = sorted.len() / 2;
    let median = if sorted.len().is_multiple_of(2) { f64::midpoint(sorted[middle - 1], sorted[middle]) } else { sorted[middle] };
    (Some(mean), Some(median))
}

fn numeric_effects(models: Vec<EffectModel>, domain: &Domain, idle_drift: &[Vec<f64>]) -> Vec<NumericEffect> {
    models
        .into_iter()
        .map(|model| {
            let threshold = resolution(domain, model.index);
            let mean_change: Vec<f64> = model.steps.iter().map(|s| s.mean_change).collect();
            let onset_step = model
                .steps
                .iter()
                .find(|s| idle_drift.get(s.step - 1).is_some_and(|drift| (s.mean_change - drift[model.index]).abs() >= threshold))
                .map(|s| s.step);
            NumericEffect { attribute: model.attribute, mean_change, onset_step, regressions: model.steps, input_range: model.input_range }
        })
        .collect()
}

/// The STRIPS part: tests on 0/1 features of a single positive path become literals; 0/1
/// features that end up set (cleared) by t_max become add (del) atoms.
fn strips_model(tree: &DecisionTree, effects: &[NumericEffect], domain: &Domain) -> ActionModel {
    let boolean: Vec<bool> = (0..domain.features.len())
        .map(|f| {
            domain.features[f].integer
                && domain
                    .episodes
                    .iter()
                    .flat_map(|e| e.states.iter())
                    .all(|s| s[f].total_cmp(&0.0).is_eq() || s[f].total_cmp(&1.0).is_eq())
        })
        .collect();
    let mut model = ActionModel::default();
    if let [path] = tree.positive_paths().as_slice() {
        for &(feature, at_or_above, threshold) in path {
            if boolean[feature] && threshold > 0.0 && threshold < 1.0 {
                let atom = ModelAtom::new(&domain.features[feature].name, &[]);
                model.pre.insert(if at_or_above { Literal::pos(atom) } else { Literal::neg(atom) });
            }
        }
    }
    for effect in effects {
        let Some(index) = domain.features.iter().position(|f| f.name == effect.attribute) else { continue };
        if !boolean[index] {
            continue;
        }
        match effect.mean_change.last() {
            Some(&change) if change >= 0.5 => {
                model.add.insert(ModelAtom::new(&effect.attribute, &[]));
            }
            Some(&change) if change <= -0.5 => {
                model.del.insert(ModelAtom::new(&effect.attribute, &[]));
            }
            _ => {}
        }
    }
    model
}
