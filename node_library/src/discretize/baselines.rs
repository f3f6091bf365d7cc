//! The two discretisation baselines of the Table 5.2 comparison.
//!
//! - [`threshold_labels`]: a single threshold τ on the smoothed gradient θ̄ (no hysteresis):
//!   a_t = sign(θ̄_t) if |θ̄_t| ≥ τ, else 0.
//! - [`GmmBaseline`]: unsupervised clustering of the smoothed gradient with a Gaussian mixture
//!   fitted by expectation maximisation, per axis, pooled over all demonstrations (the role
//!   TSC's DPGMM plays in thesis §5.2.3). Three components initialised at −m, 0, +m (m: the
//!   99th percentile of |θ̄|); components are mapped to labels by the order of their means, so
//!   no ground truth is used.

use serde::{Deserialize, Serialize};

use super::hysteresis::{box_filter, gradient};
use crate::demo::{AxisLabels, Demonstration};

/// A single threshold on the smoothed gradient of each axis.
pub fn threshold_labels(demo: &Demonstration, stride: usize, radius: usize, threshold: f64) -> Vec<AxisLabels> {
    let mut labels = vec![[0i8; 3]; demo.len()];
    for axis in 0..3 {
        let signal: Vec<f64> = demo.position_m.iter().map(|p| p[axis]).collect();
        let smoothed = box_filter(&gradient(&signal, stride), radius);
        for (t, value) in smoothed.iter().enumerate() {
            labels[t][axis] = if value.abs() >= threshold { value.signum() as i8 } else { 0 };
        }
    }
    labels
}

/// A one-dimensional Gaussian mixture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gmm1d {
    /// Mixture weights (sum 1).
    pub weights: Vec<f64>,
    /// Component means.
    pub means: Vec<f64>,
    /// Component variances.
    pub variances: Vec<f64>,
    /// Log-likelihood per sample after the last EM iteration.
    pub mean_log_likelihood: f64,
    /// EM iterations run.
    pub iterations: usize,
}

impl Gmm1d {
    /// Fits by EM from the given initial means (equal weights, the data variance), until the
    /// mean log-likelihood improves by less than `tolerance` or after `max_iterations`.
    pub fn fit(data: &[f64], initial_means: &[f64], max_iterations: usize, tolerance: f64) -> Self {
        let k = initial_means.len().max(1);
        let n = data.len().max(1) as f64;
        let mean = data.iter().sum::<f64>() / n;
        let variance = (data.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).max(1e-18);
        let mut model = Self {
            weights: vec![1.0 / k as f64; k],
            means: initial_means.to_vec(),
            variances: vec![variance; k],
            mean_log_likelihood: f64::NEG_INFINITY,
            iterations: 0,
        };
        if data.is_empty() {
            return model;
        }
        let floor = variance * 1e-9;
        let mut sums = vec![[0.0f64; 3]; k];
        let mut responsibilities = vec![0.0; k];
        for iteration in 0..max_iterations {
            sums.fill([0.0; 3]);
            let mut log_likelihood = 0.0;
            for &x in data {
                let total = model.responsibilities(x, &mut responsibilities);
                log_likelihood += total.max(f64::MIN_POSITIVE).ln();
                for (sum, r) in sums.iter_mut().zip(&responsibilities) {
                    sum[0] += r;
                    sum[1] += r * x;
                    sum[2] += r * x * x;
                }
            }
            for (c, sum) in sums.iter().enumerate() {
                if sum[0] <= 1e-12 {
                    continue;
                }
                model.weights[c] = sum[0] / n;
                model.means[c] = sum[1] / sum[0];
                model.variances[c] = (sum[2] / sum[0] - model.means[c].powi(2)).max(floor);
            }
            let previous = model.mean_log_likelihood;
            model.mean_log_likelihood = log_likelihood / n;
            model.iterations = iteration + 1;
            if (model.mean_log_likelihood - previous).abs() < tolerance {
                break;
            }
        }
        model
    }

    /// Writes the normalised responsibilities of `x` and returns the mixture density p(x).
    fn responsibilities(&self, x: f64, out: &mut [f64]) -> f64 {
        let mut total = 0.0;
        for (c, slot) in out.iter_mut().enumerate() {
            let variance = self.variances[c];
            let density = (-(x - self.means[c]).powi(2) / (2.0 * variance)).exp() / (std::f64::consts::TAU * variance).sqrt();
            *slot = self.weights[c] * density;
            total += *slot;
        }
        if total > 0.0 {
            for slot in out.iter_mut() {
                *slot /= total;
            }
        } else {
            // Far in a tail: the nearest mean takes it.
            let nearest = (0..out.len()).min_by(|&a, &b| (x - self.means[a]).abs().total_cmp(&(x - self.means[b]).abs())).unwrap_or(0);
            out.fill(0.0);
            out[nearest] = 1.0;
        }
        total
    }

    /// The most responsible component of `x`.
    pub fn classify(&self, x: f64) -> usize {
        let mut responsibilities = vec![0.0; self.means.len()];
        self.responsibilities(x, &mut responsibilities);
        (0..responsibilities.len()).max_by(|&a, &b| responsibilities[a].total_cmp(&responsibilities[b])).unwrap_or(0)
    }
}

/// The GMM/EM clustering baseline, one mixture per axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GmmBaseline {
    /// Stride used for the gradient.
    pub stride: usize,
    /// Box radius used for smoothing.
    pub radius: usize,
    /// The fitted mixture of each axis.
    pub axes: Vec<Gmm1d>,
}

impl GmmBaseline {
    /// Fits one three-component mixture per axis on the smoothed gradients of all `demos`.
    pub fn fit(demos: &[&Demonstration], stride: usize, radius: usize) -> Self {
        let axes = (0..3)
            .map(|axis| {
                let data: Vec<f64> = demos.iter().flat_map(|demo| smoothed_axis(demo, axis, stride, radius)).collect();
                let mut magnitudes: Vec<f64> = data.iter().map(|x| x.abs()).collect();
                magnitudes.sort_by(f64::total_cmp);
                let m = magnitudes.get(magnitudes.len() * 99 / 100).copied().unwrap_or(1.0).max(1e-9);
                Gmm1d::fit(&data, &[-m, 0.0, m], 200, 1e-9)
            })
            .collect();
        Self { stride, radius, axes }
    }

    /// Labels a demonstration: component with the lowest mean → −1, highest → +1, middle → 0.
    pub fn labels(&self, demo: &Demonstration) -> Vec<AxisLabels> {
        let mut labels = vec![[0i8; 3]; demo.len()];
        for (axis, model) in self.axes.iter().enumerate() {
            let mut order: Vec<usize> = (0..model.means.len()).collect();
            order.sort_by(|&a, &b| model.means[a].total_cmp(&model.means[b]));
            let label_of = |component: usize| -> i8 {
                match order.iter().position(|&c| c == component) {
                    Some(0) => -1,
                    Some(rank) if rank + 1 == order.len() => 1,
                    _ => 0,
                }
            };
            for (t, value) in smoothed_axis(demo, axis, self.stride, self.radius).into_iter().enumerate() {
                labels[t][axis] = label_of(model.classify(value));
            }
        }
        labels
    }
}

fn smoothed_axis(demo: &Demonstration, axis: usize, stride: usize, radius: usize) -> Vec<f64> {
    let signal: Vec<f64> = demo.position_m.iter().map(|p| p[axis]).collect();
    box_filter(&gradient(&signal, stride), radius)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn em_separates_two_well_separated_clusters() {
        let data: Vec<f64> = (0..100).map(|i| f64::from(i % 5) * 0.01).chain((0..100).map(|i| 10.0 + f64::from(i % 5) * 0.01)).collect();
        let model = Gmm1d::fit(&data, &[1.0, 9.0], 100, 1e-12);
        assert!((model.means[0] - 0.02).abs() < 1e-6, "{model:?}");
        assert!((model.means[1] - 10.02).abs() < 1e-6);
        assert!((model.weights[0] - 0.5).abs() < 1e-9);
        // Variance of {0, .01, .02, .03, .04} = 0.0002.
        assert!((model.variances[0] - 0.0002).abs() < 1e-9);
        assert_eq!(model.classify(0.5), 0);
        assert_eq!(model.classify(9.0), 1);
    }

    #[test]
    fn single_threshold_by_hand() {
        let demo = Demonstration {
            time_secs: (0..6).map(f64::from).collect(),
            position_m: [0.0, 0.0, 1.0, 2.0, 2.0, 2.0].iter().map(|&x| [x, 0.0, -x]).collect(),
            joints: vec![vec![]; 6],
            features: vec![vec![]; 6],
            ..Demonstration::default()
        };
        let labels = threshold_labels(&demo, 1, 0, 0.5);
        let x: Vec<i8> = labels.iter().map(|l| l[0]).collect();
        let z: Vec<i8> = labels.iter().map(|l| l[2]).collect();
        assert_eq!(x, [0, 0, 1, 1, 0, 0]);
        assert_eq!(z, [0, 0, -1, -1, 0, 0]);
    }
}
