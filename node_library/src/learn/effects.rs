//! Effect models (thesis §5.3.2, eq 5.10–5.12): for an action a, a state attribute i and each
//! time step t = 1..t_max after the action, a linear regression y_{i,t} = X W_{i,t} of the
//! change of attribute i over t steps on X = [1, v] (v: the state vector when the action
//! started). Fitted as ridge regression on standardised features (the penalty keeps rare
//! actions, with fewer samples than features, solvable); weights are reported on raw features.
//! Features that are (nearly) constant in the training samples get no weight.
//!
//! The penalty is chosen per attribute and step by k-fold cross-validation on the training
//! samples (contiguous folds, so samples of one demonstration mostly stay together) among
//! [`RIDGE_FACTORS`] × [`EffectParams::ridge`] and the mean change alone (the λ → ∞ end): the
//! change t steps after an action is often dominated by what the demonstrator did next, and a
//! state-dependent fit that does not beat the mean on held-out samples is not kept.
//!
//! Predictions clamp every feature to the range it had in the training samples
//! ([`EffectModel::input_range`], [`StepRegression::predict_within`]): a linear model is only
//! evidence inside the data it was fitted on, and a late-game state with, say, 18 warp prisms
//! where training saw at most 3 would otherwise be extrapolated into a mineral change of
//! −2000 (measured: test R² of `build_pylon` went from ≈ −35 to the values in the report).
//!
//! The lingering effect (§5.3.3) is the *idle* pattern: the same regressions over windows in
//! which no action was taken.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::metrics::r_squared;

/// Multiples of [`EffectParams::ridge`] tried by the cross-validation.
pub const RIDGE_FACTORS: [f64; 4] = [1.0, 10.0, 100.0, 1000.0];

/// The fewest test samples a step's R² is computed on (see [`EffectModel::r_squared_per_step`]).
pub const MIN_R2_SAMPLES: usize = 10;

/// Effect-model parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EffectParams {
    /// t_max: the largest expected delay, in steps (the thesis averages over 20).
    pub t_max: usize,
    /// Ridge penalty λ per sample on standardised features.
    pub ridge: f64,
    /// Fewest samples needed to fit a step at all.
    pub min_samples: usize,
    /// Samples per weight (features + intercept) needed for a state-dependent regression;
    /// with fewer, the step's model is the mean change (intercept only). Above it the
    /// cross-validation decides. (10 per weight left the idle pattern's later steps and most
    /// forging actions mean-only; with 3, the cross-validation and the feature floor of
    /// `Standardisation`, the forging cell's mean effect test R² went from 0.09 to 0.25.)
    pub samples_per_weight: f64,
    /// Folds of the cross-validation choosing the penalty (0 or 1: always [`Self::ridge`]).
    pub cross_validation_folds: usize,
}

impl Default for EffectParams {
    fn default() -> Self {
        Self { t_max: 20, ridge: 0.05, min_samples: 3, samples_per_weight: 3.0, cross_validation_folds: 5 }
    }
}

/// One training or test sample: the state when the action started and the states after
/// 1, 2, … steps (shorter than t_max at the end of a demonstration).
#[derive(Clone, Debug, PartialEq)]
pub struct EffectSample {
    /// v: the start state.
    pub state: Vec<f64>,
    /// `future[t − 1]`: the state t steps later.
    pub future: Vec<Vec<f64>>,
}

/// The regression of one attribute at one step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRegression {
    /// t (1-based).
    pub step: usize,
    /// W: intercept, then one weight per state feature (raw units); only the intercept for a
    /// step that is not state-dependent.
    pub weights: Vec<f64>,
    /// Mean observed change over the training samples.
    pub mean_change: f64,
    /// Training samples.
    pub samples: usize,
    /// `false` for the mean change only: too few samples for weights on the state, or the
    /// cross-validation found the mean predicts held-out samples at least as well.
    pub state_dependent: bool,
    /// The ridge penalty the cross-validation chose (none for the mean change only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ridge: Option<f64>,
}

impl StepRegression {
    /// The predicted change of the attribute after `step` steps from `state`, extrapolating
    /// linearly (prefer [`StepRegression::predict_within`]).
    pub fn predict(&self, state: &[f64]) -> f64 {
        self.weights.first().copied().unwrap_or(0.0) + self.weights.iter().skip(1).zip(state).map(|(w, x)| w * x).sum::<f64>()
    }

    /// The prediction with every feature clamped to `range[f] = [low, high]` (the training
    /// range, [`EffectModel::input_range`]); features without a range are used as given.
    pub fn predict_within(&self, state: &[f64], range: &[[f64; 2]]) -> f64 {
        let clamped =
            state.iter().enumerate().map(|(f, &x)| range.get(f).map_or(x, |&[low, high]| if low <= high { x.clamp(low, high) } else { x }));
        self.weights.first().copied().unwrap_or(0.0) + self.weights.iter().skip(1).zip(clamped).map(|(w, x)| w * x).sum::<f64>()
    }
}

/// The effect model of one attribute over t = 1..t_max.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EffectModel {
    /// Attribute name.
    pub attribute: String,
    /// Attribute index in the state vector.
    pub index: usize,
    /// One regression per step (steps without enough samples are missing).
    pub steps: Vec<StepRegression>,
    /// `[min, max]` of every state feature over the training samples; predictions clamp to it.
    pub input_range: Vec<[f64; 2]>,
}

impl EffectModel {
    /// R² of each step on `samples` (eq 5.16): `(t, R²)`. Steps with fewer than
    /// [`MIN_R2_SAMPLES`] samples, or where the observed change's standard deviation is below
    /// `min_std`, are skipped: R² compares against the variance of the observations and is
    /// meaningless (and explodes) when there are a handful of them or they hardly vary.
    pub fn r_squared_per_step(&self, samples: &[EffectSample], min_std: f64) -> Vec<(usize, f64)> {
        self.steps
            .iter()
            .filter_map(|regression| {
                let (observed, predicted): (Vec<f64>, Vec<f64>) = samples
                    .iter()
                    .filter_map(|s| {
                        s.future
                            .get(regression.step - 1)
                            .map(|later| (later[self.index] - s.state[self.index], regression.predict_within(&s.state, &self.input_range)))
                    })
                    .unzip();
                if observed.len() < MIN_R2_SAMPLES {
                    return None;
                }
                let n = observed.len() as f64;
                let mean = observed.iter().sum::<f64>() / n;
                let std = (observed.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / n).sqrt();
                if std < min_std {
                    return None;
                }
                r_squared(&observed, &predicted).map(|r2| (regression.step, r2))
            })
            .collect()
    }
}

/// Fits the effect models of `attributes` (indices) from `samples`; `names` names the
/// features.
pub fn fit_effects(samples: &[EffectSample], attributes: &[usize], names: &[String], params: &EffectParams) -> Vec<EffectModel> {
    let width = samples.first().map_or(0, |s| s.state.len());
    let mut input_range = vec![[f64::INFINITY, f64::NEG_INFINITY]; width];
    for sample in samples {
        for (range, &x) in input_range.iter_mut().zip(&sample.state) {
            *range = [range[0].min(x), range[1].max(x)];
        }
    }
    let mut models: Vec<EffectModel> = attributes
        .iter()
        .map(|&index| EffectModel {
            attribute: names.get(index).cloned().unwrap_or_default(),
            index,
            steps: Vec::new(),
            input_range: input_range.clone(),
        })
        .collect();
    for step in 1..=params.t_max {
        let used: Vec<&EffectSample> = samples.iter().filter(|s| s.future.len() >= step).collect();
        if used.len() < params.min_samples.max(1) {
            continue;
        }
        let rows: Vec<&[f64]> = used.iter().map(|s| s.state.as_slice()).collect();
        let targets: Vec<Vec<f64>> =
            used.iter().map(|s| attributes.iter().map(|&i| s.future[step - 1][i] - s.state[i]).collect()).collect();
        let width = rows.first().map_or(0, |r| r.len());
        let enough = used.len() as f64 >= params.samples_per_weight * (width + 1) as f64;
        let penalties: Vec<Option<f64>> = if !enough {
            vec![None; attributes.len()]
        } else if params.cross_validation_folds >= 2 {
            let candidates: Vec<f64> = RIDGE_FACTORS.iter().map(|factor| factor * params.ridge).collect();
            cross_validate(&rows, &targets, &candidates, params.cross_validation_folds)
        } else {
            vec![Some(params.ridge); attributes.len()]
        };
        let mut solutions: Vec<(Option<f64>, Vec<Vec<f64>>)> = Vec::new();
        for penalty in &penalties {
            if !solutions.iter().any(|(p, _)| p == penalty) {
                solutions.push((*penalty, ridge(&rows, &targets, penalty.unwrap_or(0.0), penalty.is_some())));
            }
        }
        for (k, (model, penalty)) in models.iter_mut().zip(&penalties).enumerate() {
            let mean_change = targets.iter().map(|t| t[k]).sum::<f64>() / targets.len() as f64;
            let solution = solutions.iter().find(|(p, _)| p == penalty).map(|(_, solution)| &solution[k]);
            // A mean-only step keeps just its intercept (predict treats missing weights as 0).
            let weights = match (solution, penalty) {
                (Some(solution), Some(_)) => solution.clone(),
                (Some(solution), None) => solution[..1].to_vec(),
                (None, _) => vec![mean_change],
            };
            model.steps.push(StepRegression {
                step,
                weights,
                mean_change,
                samples: used.len(),
                state_dependent: penalty.is_some(),
                ridge: *penalty,
            });
        }
    }
    models
}

/// For each target column, the penalty among `candidates` (or `None`: the mean alone) with the
/// least squared error on held-out folds. The features are standardised once on all rows (as
/// [`ridge`] does); each fold's model is fitted on the other folds' centred sufficient
/// statistics, so the cost is one pass over the rows plus `folds × candidates` small solves.
fn cross_validate(rows: &[&[f64]], targets: &[Vec<f64>], candidates: &[f64], folds: usize) -> Vec<Option<f64>> {
    let n = rows.len();
    let m = targets.first().map_or(0, Vec::len);
    let folds = folds.min(n);
    if folds < 2 {
        return vec![candidates.first().copied(); m];
    }
    let standard = Standardisation::new(rows, true);
    let d = standard.mean.len();
    let z_rows: Vec<Vec<f64>> = rows.iter().map(|row| standard.apply(row)).collect();
    // Uncentred sums per fold: Σzzᵀ, Σzyᵀ, Σz, Σy, count.
    let fold_of = |index: usize| index * folds / n;
    let mut stats: Vec<FoldSums> = (0..folds).map(|_| FoldSums::new(d, m)).collect();
    for (index, (z, y)) in z_rows.iter().zip(targets).enumerate() {
        stats[fold_of(index)].add(z, y);
    }
    let mut total = FoldSums::new(d, m);
    for fold in &stats {
        total.merge(fold, 1.0);
    }
    // errors[c][k]: held-out squared error of candidate c (the last one: the mean) on target k.
    let mut errors = vec![vec![0.0; m]; candidates.len() + 1];
    for (held_out, fold) in stats.iter().enumerate() {
        let mut train = total.clone();
        train.merge(fold, -1.0);
        if train.count < 2.0 {
            continue;
        }
        let count = train.count;
        let z_mean: Vec<f64> = train.z.iter().map(|v| v / count).collect();
        let y_mean: Vec<f64> = train.y.iter().map(|v| v / count).collect();
        let mut gram = DMatrix::<f64>::zeros(d, d);
        let mut right = DMatrix::<f64>::zeros(d, m);
        for a in 0..d {
            for b in 0..d {
                gram[(a, b)] = train.zz[(a, b)] - count * z_mean[a] * z_mean[b];
            }
            for k in 0..m {
                right[(a, k)] = train.zy[(a, k)] - count * z_mean[a] * y_mean[k];
            }
        }
        let members: Vec<usize> = (0..n).filter(|&index| fold_of(index) == held_out).collect();
        for (c, &lambda) in candidates.iter().enumerate() {
            let mut penalised = gram.clone();
            for a in 0..d {
                penalised[(a, a)] += lambda * count + 1e-9;
            }
            let Some(cholesky) = penalised.cholesky() else {
                // Not solvable: count it as no better than the mean.
                errors[c].fill(f64::INFINITY);
                continue;
            };
            let weights = cholesky.solve(&right);
            for &index in &members {
                for k in 0..m {
                    let predicted = y_mean[k] + (0..d).map(|f| weights[(f, k)] * (z_rows[index][f] - z_mean[f])).sum::<f64>();
                    errors[c][k] += (targets[index][k] - predicted).powi(2);
                }
            }
        }
        for &index in &members {
            for k in 0..m {
                errors[candidates.len()][k] += (targets[index][k] - y_mean[k]).powi(2);
            }
        }
    }
    (0..m)
        .map(|k| {
            let mean_error = errors[candidates.len()][k];
            let best = (0..candidates.len()).min_by(|&a, &b| errors[a][k].total_cmp(&errors[b][k]));
            // Strictly better than the mean, or the mean change is kept.
            best.filter(|&c| errors[c][k] < mean_error).map(|c| candidates[c])
        })
        .collect()
}

/// Uncentred sufficient statistics of a set of standardised rows and their targets.
#[derive(Clone)]
struct FoldSums {
    zz: DMatrix<f64>,
    zy: DMatrix<f64>,
    z: Vec<f64>,
    y: Vec<f64>,
    count: f64,
}

impl FoldSums {
    fn new(d: usize, m: usize) -> Self {
        Self { zz: DMatrix::zeros(d, d), zy: DMatrix::zeros(d, m), z: vec![0.0; d], y: vec![0.0; m], count: 0.0 }
    }

    fn add(&mut self, z: &[f64], y: &[f64]) {
        for (a, &za) in z.iter().enumerate() {
            if za == 0.0 {
                continue;
            }
            for (b, &zb) in z.iter().enumerate() {
                self.zz[(a, b)] += za * zb;
            }
            for (k, &yk) in y.iter().enumerate() {
                self.zy[(a, k)] += za * yk;
            }
            self.z[a] += za;
        }
        for (sum, &yk) in self.y.iter_mut().zip(y) {
            *sum += yk;
        }
        self.count += 1.0;
    }

    /// `self += sign × other`.
    fn merge(&mut self, other: &FoldSums, sign: f64) {
        self.zz += &other.zz * sign;
        self.zy += &other.zy * sign;
        for (a, b) in self.z.iter_mut().zip(&other.z) {
            *a += sign * b;
        }
        for (a, b) in self.y.iter_mut().zip(&other.y) {
            *a += sign * b;
        }
        self.count += sign * other.count;
    }
}

/// Multi-output ridge regression; returns per target [intercept, weights…] on raw features.
/// Without `use_features` every weight is 0 and the intercept is the mean.
fn ridge(rows: &[&[f64]], targets: &[Vec<f64>], lambda: f64, use_features: bool) -> Vec<Vec<f64>> {
    let n = rows.len();
    let m = targets.first().map_or(0, Vec::len);
    let standard = Standardisation::new(rows, use_features);
    let d = standard.mean.len();
    let target_mean: Vec<f64> = (0..m).map(|k| targets.iter().map(|t| t[k]).sum::<f64>() / n as f64).collect();
    let mut gram = DMatrix::<f64>::zeros(d, d);
    let mut right = DMatrix::<f64>::zeros(d, m);
    for (row, target) in rows.iter().zip(targets) {
        let z = standard.apply(row);
        for a in 0..d {
            if z[a] == 0.0 {
                continue;
            }
            for b in a..d {
                gram[(a, b)] += z[a] * z[b];
            }
            for k in 0..m {
                right[(a, k)] += z[a] * (target[k] - target_mean[k]);
            }
        }
    }
    for a in 0..d {
        for b in 0..a {
            gram[(a, b)] = gram[(b, a)];
        }
        gram[(a, a)] += lambda * n as f64 + 1e-9;
    }
    let solved = gram.cholesky().map_or_else(|| DMatrix::zeros(d, m), |c| c.solve(&right));
    (0..m)
        .map(|k| {
            let coefficients: Vec<f64> =
                (0..d).map(|f| if standard.scale[f] > 1e-12 { solved[(f, k)] / standard.scale[f] } else { 0.0 }).collect();
            let intercept = target_mean[k] - coefficients.iter().zip(&standard.mean).map(|(w, mu)| w * mu).sum::<f64>();
            std::iter::once(intercept).chain(coefficients).collect()
        })
        .collect()
}

/// Per-feature mean and scale of the training rows; a scale of 0 drops the feature.
struct Standardisation {
    mean: Vec<f64>,
    scale: Vec<f64>,
}

impl Standardisation {
    /// Constant features get scale 0 and weight 0, and so do nearly constant ones (fewer than
    /// max(10, 0.5 % of n) samples off the most common value): their standardised values would
    /// be huge on test states where they differ, and a handful of samples must not set a slope.
    /// (A 2 % floor also dropped the number of bases of the macro domain, which differs from 1
    /// in the few expansion games only and decides their income: the idle pattern's test R² at
    /// t = 1 rose from 0.30 to 0.7 with the lower floor.) Without `use_features` every scale
    /// is 0.
    fn new(rows: &[&[f64]], use_features: bool) -> Self {
        let n = rows.len();
        let d = rows.first().map_or(0, |r| r.len());
        let mut mean = vec![0.0; d];
        for row in rows {
            for f in 0..d {
                mean[f] += row[f];
            }
        }
        for value in &mut mean {
            *value /= n as f64;
        }
        let mut scale = vec![0.0; d];
        for row in rows {
            for f in 0..d {
                scale[f] += (row[f] - mean[f]).powi(2);
            }
        }
        let rare = (n / 200).max(10);
        for (f, value) in scale.iter_mut().enumerate() {
            *value = (*value / n as f64).sqrt();
            let mut column: Vec<f64> = rows.iter().map(|row| row[f]).collect();
            column.sort_by(f64::total_cmp);
            let mut mode_count = 0;
            let mut run = 0;
            for k in 0..column.len() {
                run = if k > 0 && column[k].total_cmp(&column[k - 1]).is_eq() { run + 1 } else { 1 };
                mode_count = mode_count.max(run);
            }
            if n - mode_count < rare || !use_features {
                *value = 0.0;
            }
        }
        Self { mean, scale }
    }

    /// The standardised row (0 for dropped features).
    fn apply(&self, row: &[f64]) -> Vec<f64> {
        row.iter()
            .zip(self.mean.iter().zip(&self.scale))
            .map(|(&x, (&mean, &scale))| if scale > 1e-12 { (x - mean) / scale } else { 0.0 })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn recovers_a_linear_delayed_effect() {
        // Attribute 0 drops by 150 at once; attribute 1 grows by 1 from step 3 on; attribute 0
        // also gains 0.5 × attribute 2 per step (income proportional to workers).
        let samples: Vec<EffectSample> = (0..40)
            .map(|k| {
                let workers = f64::from(k % 10 + 5);
                let state = vec![200.0 + f64::from(k), 0.0, workers];
                let future = (1..=5)
                    .map(|t| vec![state[0] - 150.0 + 0.5 * workers * f64::from(t), if t >= 3 { 1.0 } else { 0.0 }, workers])
                    .collect();
                EffectSample { state, future }
            })
            .collect();
        let names: Vec<String> = ["minerals", "stargate", "probe"].iter().map(|s| (*s).to_owned()).collect();
        let params = EffectParams { t_max: 5, ridge: 1e-9, min_samples: 3, samples_per_weight: 2.0, cross_validation_folds: 0 };
        let models = fit_effects(&samples, &[0, 1], &names, &params);
        assert_eq!(models[0].attribute, "minerals");
        // Step 2: Δ = −150 + 1.0 × workers → intercept −150, weight 1.0 on workers.
        let step2 = &models[0].steps[1];
        assert!((step2.weights[0] + 150.0).abs() < 1e-4 && (step2.weights[3] - 1.0).abs() < 1e-6, "{:?}", step2.weights);
        assert!((step2.predict(&[0.0, 0.0, 10.0]) + 140.0).abs() < 1e-4);
        let stargate: Vec<f64> = models[1].steps.iter().map(|s| s.mean_change).collect();
        assert_eq!(stargate, [0.0, 0.0, 1.0, 1.0, 1.0]);
        let r2 = models[0].r_squared_per_step(&samples, 0.0);
        assert!(r2.iter().all(|&(_, r)| r > 0.999_999));
        // The stargate change is constant per step: R² undefined, skipped.
        assert!(models[1].r_squared_per_step(&samples, 0.0).is_empty());
        // Minerals vary by ±4.5 per step 1 sample: a floor above that skips them.
        assert!(models[0].r_squared_per_step(&samples, 100.0).is_empty());
    }

    #[test]
    fn short_samples_only_feed_the_steps_they_reach() {
        let samples = vec![
            EffectSample { state: vec![0.0], future: vec![vec![1.0]] },
            EffectSample { state: vec![1.0], future: vec![vec![2.0], vec![3.0]] },
        ];
        let models = fit_effects(
            &samples,
            &[0],
            &["x".to_owned()],
            &EffectParams { t_max: 2, ridge: 0.0, min_samples: 1, samples_per_weight: 2.0, cross_validation_folds: 0 },
        );
        assert_eq!(models[0].steps.iter().map(|s| s.samples).collect::<Vec<_>>(), [2, 1]);
        // Two samples cannot support two weights at two samples per weight: mean change only.
        assert!(!models[0].steps[0].state_dependent);
        assert_eq!(models[0].steps[0].weights, [1.0]);
        assert!((models[0].steps[0].predict(&[7.0]) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn predictions_do_not_extrapolate_beyond_the_training_range() {
        // Δ = 2·x on x ∈ [0, 19]; a test state x = 1000 predicts as x = 19.
        let samples: Vec<EffectSample> =
            (0..20).map(|k| EffectSample { state: vec![f64::from(k)], future: vec![vec![f64::from(k) * 3.0]] }).collect();
        let models = fit_effects(
            &samples,
            &[0],
            &["x".to_owned()],
            &EffectParams { t_max: 1, ridge: 1e-9, min_samples: 1, samples_per_weight: 2.0, cross_validation_folds: 0 },
        );
        let model = &models[0];
        assert_eq!(model.input_range, [[0.0, 19.0]]);
        let step = &model.steps[0];
        assert!((step.predict(&[1000.0]) - 2000.0).abs() < 1e-3, "raw extrapolation");
        assert!((step.predict_within(&[1000.0], &model.input_range) - 38.0).abs() < 1e-3);
        // Scoring uses the clamped prediction: an out-of-range test state costs bounded error.
        let mut test: Vec<EffectSample> =
            (0..40).map(|k| EffectSample { state: vec![f64::from(k % 20)], future: vec![vec![f64::from(k % 20) * 3.0]] }).collect();
        test.push(EffectSample { state: vec![1000.0], future: vec![vec![1038.0]] });
        assert!(model.r_squared_per_step(&test, 0.0)[0].1 > 0.9);
        // Fewer than MIN_R2_SAMPLES test samples: no R².
        assert!(model.r_squared_per_step(&test[..MIN_R2_SAMPLES - 1], 0.0).is_empty());
    }

    #[test]
    fn cross_validation_keeps_the_mean_when_the_state_does_not_help() {
        // Attribute 0 changes by 2·x₁ + noise; attribute 1 by noise alone (what the
        // demonstrator happened to do next). Three features, 200 samples.
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut noise = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1_u64 << 53) as f64 - 0.5
        };
        let samples: Vec<EffectSample> = (0..200)
            .map(|_| {
                let state = vec![10.0 * noise(), 10.0 * noise(), 10.0 * noise()];
                let future = vec![vec![state[0] + 2.0 * state[1] + noise(), state[1] + 20.0 * noise(), state[2]]];
                EffectSample { state, future }
            })
            .collect();
        let names: Vec<String> = ["a", "b", "c"].iter().map(|s| (*s).to_owned()).collect();
        let params = EffectParams { t_max: 1, ..EffectParams::default() };
        let models = fit_effects(&samples, &[0, 1], &names, &params);
        let (signal, chance) = (&models[0].steps[0], &models[1].steps[0]);
        assert!(signal.state_dependent && signal.ridge.is_some(), "{signal:?}");
        // The penalty shrinks the slope by about 1 / (1 + λ) on standardised features.
        assert!((signal.weights[2] - 2.0 / (1.0 + params.ridge)).abs() < 0.05, "{:?}", signal.weights);
        assert!(!chance.state_dependent && chance.ridge.is_none() && chance.weights.len() == 1, "{chance:?}");
        // Without cross-validation the noise gets (spurious) weights.
        let fixed = fit_effects(&samples, &[1], &names, &EffectParams { cross_validation_folds: 0, ..params });
        assert!(fixed[0].steps[0].state_dependent && fixed[0].steps[0].weights.len() == 4);
    }
}
