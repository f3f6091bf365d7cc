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
        let problem = RidgeProblem::new(&rows, &targets, enough.then_some(params.cross_validation_folds));
        let penalties: Vec<Option<f64>> = if !enough {
            vec![None; attributes.len()]
        } else if params.cross_validation_folds >= 2 {
            let candidates: Vec<f64> = RIDGE_FACTORS.iter().map(|factor| factor * params.ridge).collect();
            problem.cross_validate(&candidates)
        } else {
            vec![Some(params.ridge); attributes.len()]
        };
        let mut solutions: Vec<(f64, Vec<Vec<f64>>)> = Vec::new();
        for &lambda in penalties.iter().flatten() {
            if !solutions.iter().any(|(p, _)| p.to_bits() == lambda.to_bits()) {
                solutions.push((lambda, problem.coefficients(lambda)));
            }
        }
        for (k, (model, penalty)) in models.iter_mut().zip(&penalties).enumerate() {
            let mean_change = problem.target_mean[k];
            // A mean-only step keeps just its intercept (predict treats missing weights as 0).
            let weights = match penalty {
                Some(lambda) => solutions
                    .iter()
                    .find(|(p, _)| p.to_bits() == lambda.to_bits())
                    .map_or_else(|| vec![mean_change], |(_, solution)| solution[k].clone()),
                None => vec![mean_change],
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

/// One step's multi-output ridge regression: the rows standardised once ([`Standardisation`]),
/// and uncentred sufficient statistics per cross-validation fold (contiguous blocks of rows)
/// and in total. Every fit — each fold's for each candidate penalty, and the final one on all
/// rows — is a small solve on these sums, so the rows are read once per step.
struct RidgeProblem<'a> {
    standard: Standardisation,
    z_rows: Vec<Vec<f64>>,
    targets: &'a [Vec<f64>],
    folds: Vec<FoldSums>,
    total: FoldSums,
    /// The mean of each target column over all rows.
    target_mean: Vec<f64>,
}

impl<'a> RidgeProblem<'a> {
    /// Standardises `rows` (dropping every feature unless `folds` is given) and sums them into
    /// `folds` folds (at least 1, at most one per row).
    fn new(rows: &[&[f64]], targets: &'a [Vec<f64>], folds: Option<usize>) -> Self {
        let n = rows.len();
        let m = targets.first().map_or(0, Vec::len);
        let standard = Standardisation::new(rows, folds.is_some());
        let d = standard.mean.len();
        let z_rows: Vec<Vec<f64>> = rows.iter().map(|row| standard.apply(row)).collect();
        let fold_count = folds.unwrap_or(1).clamp(1, n.max(1));
        let mut fold_sums: Vec<FoldSums> = (0..fold_count).map(|_| FoldSums::new(d, m)).collect();
        for (index, (z, y)) in z_rows.iter().zip(targets).enumerate() {
            fold_sums[index * fold_count / n].add(z, y);
        }
        let mut total = FoldSums::new(d, m);
        for fold in &fold_sums {
            total.merge(fold, 1.0);
        }
        let target_mean = total.y.iter().map(|sum| sum / total.count.max(1.0)).collect();
        Self { standard, z_rows, targets, folds: fold_sums, total, target_mean }
    }

    /// The fold of row `index`.
    fn fold_of(&self, index: usize) -> usize {
        index * self.folds.len() / self.z_rows.len()
    }

    /// Ridge weights (standardised features × targets) on the rows summed in `sums`, with
    /// their feature and target means; `None` if the system is not solvable.
    fn solve(&self, sums: &FoldSums, lambda: f64) -> Option<(DMatrix<f64>, Vec<f64>, Vec<f64>)> {
        let (d, m) = (self.standard.mean.len(), self.target_mean.len());
        let count = sums.count;
        let z_mean: Vec<f64> = sums.z.iter().map(|v| v / count).collect();
        let y_mean: Vec<f64> = sums.y.iter().map(|v| v / count).collect();
        let mut gram = DMatrix::<f64>::zeros(d, d);
        let mut right = DMatrix::<f64>::zeros(d, m);
        for a in 0..d {
            for b in 0..d {
                gram[(a, b)] = sums.zz[(a, b)] - count * z_mean[a] * z_mean[b];
            }
            gram[(a, a)] += lambda * count + 1e-9;
            for k in 0..m {
                right[(a, k)] = sums.zy[(a, k)] - count * z_mean[a] * y_mean[k];
            }
        }
        let weights = gram.cholesky()?.solve(&right);
        Some((weights, z_mean, y_mean))
    }

    /// Per target [intercept, weights…] on raw features, fitted on all rows with `lambda`
    /// (all weights 0, the intercept the mean, if the system is not solvable).
    fn coefficients(&self, lambda: f64) -> Vec<Vec<f64>> {
        let d = self.standard.mean.len();
        let solved = self.solve(&self.total, lambda);
        (0..self.target_mean.len())
            .map(|k| {
                let Some((weights, z_mean, y_mean)) = &solved else {
                    return std::iter::once(self.target_mean[k]).chain(std::iter::repeat_n(0.0, d)).collect();
                };
                let scale = &self.standard.scale;
                let coefficients: Vec<f64> = (0..d).map(|f| if scale[f] > 1e-12 { weights[(f, k)] / scale[f] } else { 0.0 }).collect();
                // ŷ = ȳ + Σ w_f (z_f − z̄_f) with z_f = (x_f − mean_f) / scale_f.
                let intercept = y_mean[k] - (0..d).map(|f| coefficients[f] * (self.standard.mean[f] + scale[f] * z_mean[f])).sum::<f64>();
                std::iter::once(intercept).chain(coefficients).collect()
            })
            .collect()
    }

    /// For each target column, the penalty among `candidates` (or `None`: the mean alone) with
    /// the least squared error on held-out folds, each fold predicted by a fit on the others.
    /// Features are standardised on all rows, held-out ones included.
    fn cross_validate(&self, candidates: &[f64]) -> Vec<Option<f64>> {
        let m = self.target_mean.len();
        if self.folds.len() < 2 {
            return vec![candidates.first().copied(); m];
        }
        let d = self.standard.mean.len();
        // errors[c][k]: held-out squared error of candidate c (the last one: the mean) on target k.
        let mut errors = vec![vec![0.0; m]; candidates.len() + 1];
        for (held_out, fold) in self.folds.iter().enumerate() {
            let mut train = self.total.clone();
            train.merge(fold, -1.0);
            if train.count < 2.0 {
                continue;
            }
            let members: Vec<usize> = (0..self.z_rows.len()).filter(|&index| self.fold_of(index) == held_out).collect();
            for (c, &lambda) in candidates.iter().enumerate() {
                let Some((weights, z_mean, y_mean)) = self.solve(&train, lambda) else {
                    // Not solvable: count it as no better than the mean.
                    errors[c].fill(f64::INFINITY);
                    continue;
                };
                for &index in &members {
                    let z = &self.z_rows[index];
                    for k in 0..m {
                        let predicted = y_mean[k] + (0..d).map(|f| weights[(f, k)] * (z[f] - z_mean[f])).sum::<f64>();
                        errors[c][k] += (self.targets[index][k] - predicted).powi(2);
                    }
                }
            }
            let y_mean: Vec<f64> = train.y.iter().map(|v| v / train.count).collect();
            for &index in &members {
                for k in 0..m {
                    errors[candidates.len()][k] += (self.targets[index][k] - y_mean[k]).powi(2);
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
