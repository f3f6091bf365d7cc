//! The evaluation that `umbra learn --report` writes: per domain, the Table 5.2 comparison of
//! discretisations and their sensitivity to the parameters (trajectories with ground-truth
//! labels), the similarity matrix of two demonstrations (Fig 5.13), the patterns, the model
//! scores (Fig 5.17, 5.19) and, for the synthetic macro domain, the recovery of the true
//! preconditions and effects including the Cybernetics Core experiment.
//!
//! Everything here is data (serialisable); [`markdown`] renders it, the CLI draws the plots.

pub mod discretization;
pub mod markdown;
pub mod recovery;

use serde::{Deserialize, Serialize};

use crate::align::{AlignParams, ScoreMatrix, multi_align, simple_similarity};
use crate::demo::AnyDemonstration;
use crate::pipeline::{BehaviourFit, Domain, DomainKind, LearnParams, LearnedDomain, Progress};

pub use discretization::{DiscretizationReport, MethodRow, SensitivityRow, Timeline};
pub use recovery::RecoveryReport;

/// The whole evaluation.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LearnReport {
    /// One section per domain.
    pub domains: Vec<DomainReport>,
}

/// The evaluation of one domain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DomainReport {
    /// Domain name.
    pub name: String,
    /// `trajectory` or `state-action`.
    pub kind: String,
    /// Demonstrations (of which test).
    pub demonstrations: usize,
    /// Held-out demonstrations.
    pub test_demonstrations: usize,
    /// Model steps over all demonstrations.
    pub steps: usize,
    /// Distinct actions (symbols).
    pub actions: usize,
    /// Actions over all demonstrations (symbol runs for trajectories).
    pub action_count: usize,
    /// Table 5.2 and the sensitivity (trajectories with labels only).
    pub discretization: Option<DiscretizationReport>,
    /// The similarity matrix of the first two demonstrations (Fig 5.13).
    pub similarity: Option<SimilarityMatrix>,
    /// The patterns (library entries), in order.
    pub patterns: Vec<PatternSummary>,
    /// Model scores of the atomic actions.
    pub action_models: Vec<ModelSummary>,
    /// Model scores of the patterns.
    pub pattern_models: Vec<ModelSummary>,
    /// The idle pattern's model scores.
    pub idle: Option<ModelSummary>,
    /// Recovery of the true models (synthetic macro domain only).
    pub recovery: Option<RecoveryReport>,
}

/// One pattern.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PatternSummary {
    /// Entry name.
    pub name: String,
    /// Readable form.
    pub title: String,
    /// Tokens.
    pub items: usize,
    /// Occurrences.
    pub occurrences: usize,
    /// Demonstrations containing it.
    pub demonstrations: usize,
    /// Demonstration pairs whose alignments contained it.
    pub pair_support: usize,
}

/// Scores of one learned model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelSummary {
    /// Behaviour name.
    pub name: String,
    /// Training positives / negatives of the precondition.
    pub samples: [usize; 2],
    /// Decision-tree balanced accuracy (test).
    pub tree_accuracy: Option<f64>,
    /// Logistic-regression balanced accuracy (test).
    pub logistic_accuracy: Option<f64>,
    /// Mean test R² over attributes and steps.
    pub r2_mean: Option<f64>,
    /// Median test R².
    pub r2_median: Option<f64>,
    /// Effect training samples.
    pub effect_samples: usize,
    /// The precondition.
    pub precondition: String,
    /// Test rows where FOL and tree disagree (0 expected).
    pub fol_disagreements: usize,
    /// Mean test R² over the attributes at each step t: `(t, R²)`.
    pub r2_by_step: Vec<(usize, f64)>,
}

impl ModelSummary {
    fn of(fit: &BehaviourFit) -> Self {
        Self {
            name: fit.name.clone(),
            samples: fit.reliability.precondition_samples,
            tree_accuracy: fit.tree_accuracy.map(|a| a.value),
            logistic_accuracy: fit.logistic_accuracy.map(|a| a.value),
            r2_mean: fit.reliability.effect_r2_mean,
            r2_median: fit.reliability.effect_r2_median,
            effect_samples: fit.reliability.effect_samples,
            precondition: fit.model.precondition.clone(),
            fol_disagreements: fit.fol_disagreements,
            r2_by_step: {
                let mut steps: Vec<usize> = fit.r_squared.iter().map(|r| r.1).collect();
                steps.sort_unstable();
                steps.dedup();
                steps
                    .into_iter()
                    .map(|t| {
                        let values: Vec<f64> = fit.r_squared.iter().filter(|r| r.1 == t).map(|r| r.2).collect();
                        (t, values.iter().sum::<f64>() / values.len() as f64)
                    })
                    .collect()
            },
        }
    }
}

/// A (downsampled) scoring matrix H of two demonstrations and its alignments.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimilarityMatrix {
    /// First demonstration (rows).
    pub a: String,
    /// Second demonstration (columns).
    pub b: String,
    /// Actions of a and b.
    pub lengths: [usize; 2],
    /// Rows and columns of `cells` (each cell is the maximum over a block of H).
    pub shape: [usize; 2],
    /// Row-major cells.
    pub cells: Vec<i32>,
    /// The best alignments: score, start (i, j) and end (i, j) in actions.
    pub alignments: Vec<(i32, [usize; 2], [usize; 2])>,
}

/// The most cells per side of a [`SimilarityMatrix`].
pub const SIMILARITY_CELLS: usize = 300;

pub(crate) fn evaluate_domain(
    domain: &Domain,
    demos: &[AnyDemonstration],
    learned: &LearnedDomain,
    params: &LearnParams,
    progress: &mut dyn FnMut(Progress),
) -> DomainReport {
    progress(Progress { stage: format!("{}: evaluating", domain.name), done: 0, total: 1 });
    let discretization =
        (params.evaluate && domain.kind == DomainKind::Trajectory).then(|| discretization::evaluate(domain, demos, params)).flatten();
    let recovery = (domain.ground_truth.as_deref() == Some(crate::synthetic::macro_domain::GROUND_TRUTH_TAG))
        .then(|| recovery::evaluate(domain, demos, learned, params))
        .flatten();
    progress(Progress { stage: format!("{}: evaluating", domain.name), done: 1, total: 1 });
    DomainReport {
        name: domain.name.clone(),
        kind: if domain.kind == DomainKind::Trajectory { "trajectory" } else { "state-action" }.to_owned(),
        demonstrations: domain.episodes.len(),
        test_demonstrations: domain.episodes.iter().filter(|e| e.test).count(),
        steps: domain.episodes.iter().map(|e| e.states.len()).sum(),
        actions: domain.alphabet.len(),
        action_count: domain.episodes.iter().map(|e| e.sequence.len()).sum(),
        discretization,
        similarity: similarity(domain, params),
        patterns: learned
            .patterns
            .iter()
            .zip(&learned.entries)
            .map(|(pattern, entry)| PatternSummary {
                name: entry.name.clone(),
                title: entry.title.clone(),
                items: pattern.items.len(),
                occurrences: pattern.occurrences.len(),
                demonstrations: pattern.demonstrations(),
                pair_support: pattern.pair_support,
            })
            .collect(),
        action_models: learned.action_fits.iter().map(ModelSummary::of).collect(),
        pattern_models: learned.pattern_fits.iter().map(ModelSummary::of).collect(),
        idle: learned.idle_fit.as_ref().map(ModelSummary::of),
        recovery,
    }
}

fn similarity(domain: &Domain, params: &LearnParams) -> Option<SimilarityMatrix> {
    let [first, second, ..] = domain.episodes.as_slice() else { return None };
    let a: Vec<u32> = first.sequence.iter().map(|(action, _)| *action).collect();
    let b: Vec<u32> = second.sequence.iter().map(|(action, _)| *action).collect();
    let similarity = simple_similarity::<u32>(params.patterns.match_score, params.patterns.mismatch_score);
    let align = AlignParams { gap_penalty: params.patterns.align.gap_penalty, min_score: params.patterns.align.min_score.max(6) };
    let matrix = ScoreMatrix::fill(&a, &b, &similarity, align.gap_penalty);
    let block = [a.len().div_ceil(SIMILARITY_CELLS).max(1), b.len().div_ceil(SIMILARITY_CELLS).max(1)];
    let shape = [a.len().div_ceil(block[0]), b.len().div_ceil(block[1])];
    let mut cells = vec![0; shape[0] * shape[1]];
    for i in 1..matrix.rows() {
        for j in 1..matrix.cols() {
            let cell = &mut cells[((i - 1) / block[0]) * shape[1] + (j - 1) / block[1]];
            *cell = (*cell).max(matrix.get(i, j));
        }
    }
    let alignments = multi_align(&a, &b, &similarity, &align)
        .into_iter()
        .take(12)
        .map(|al| (al.score, [al.a_range.start, al.b_range.start], [al.a_range.end, al.b_range.end]))
        .collect();
    Some(SimilarityMatrix { a: first.name.clone(), b: second.name.clone(), lengths: [a.len(), b.len()], shape, cells, alignments })
}
