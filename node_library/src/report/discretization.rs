//! The discretisation comparison (thesis Table 5.2, §5.2.3) and its sensitivity to the Alg 1
//! parameters, on trajectories with ground-truth labels.

use serde::{Deserialize, Serialize};

use crate::demo::{AnyDemonstration, AxisLabels, Demonstration};
use crate::discretize::{GmmBaseline, HysteresisParams, analyze_axis, discretize, threshold_labels};
use crate::metrics::{LabelMetrics, LabelTally};
use crate::pipeline::{Domain, LearnParams};
use crate::synthetic::whole;

/// The thesis's Table 5.2 rows: (method, 𝒜, ℰ, 𝒫, ℒ).
pub const THESIS_TABLE_5_2: [(&str, f64, f64, f64, f64); 2] =
    [("TSLSTM (thesis)", 0.927, 0.695, 0.890, 0.073), ("Hysteresis thresholding (thesis)", 0.970, 0.866, 0.955, 0.029)];

/// One row of the comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MethodRow {
    /// Method and its parameters.
    pub method: String,
    /// Pooled over all labelled demonstrations.
    pub metrics: LabelMetrics,
}

/// One row of the sensitivity table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensitivityRow {
    /// `t̂`, `k`, `h` or `l`.
    pub parameter: String,
    /// Its value (samples for t̂ and k, metres per stride for h and l).
    pub value: f64,
    /// `true` for the default value.
    pub is_default: bool,
    /// Hysteresis metrics with that value (others at their defaults).
    pub metrics: LabelMetrics,
}

/// The signals of Fig 5.5 over a window of one demonstration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Timeline {
    /// The demonstration.
    pub demo: String,
    /// Sample times (s).
    pub time_secs: Vec<f64>,
    /// Per axis x, y, z: θ̂, θ̄, predicted and true labels.
    pub axes: Vec<AxisTimeline>,
    /// h and l.
    pub thresholds: [f64; 2],
}

/// One axis of a [`Timeline`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisTimeline {
    /// θ̂.
    pub gradient: Vec<f64>,
    /// θ̄.
    pub smoothed: Vec<f64>,
    /// Alg 1 labels.
    pub predicted: Vec<i8>,
    /// Ground truth.
    pub truth: Vec<i8>,
}

/// The discretisation section of the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiscretizationReport {
    /// Alg 1 parameters used.
    pub params: HysteresisParams,
    /// Labelled demonstrations and their samples.
    pub demonstrations: usize,
    /// Samples evaluated.
    pub samples: u64,
    /// Hysteresis and the baselines.
    pub rows: Vec<MethodRow>,
    /// Hysteresis per demonstration.
    pub per_demo: Vec<MethodRow>,
    /// Sensitivity to t̂, k, h and l.
    pub sensitivity: Vec<SensitivityRow>,
    /// Fig 5.5 data.
    pub timeline: Option<Timeline>,
}

fn tally(demos: &[&Demonstration], label: impl Fn(&Demonstration) -> Vec<AxisLabels>) -> LabelMetrics {
    let mut total = LabelTally::default();
    for demo in demos {
        if let Some(truth) = &demo.labels {
            total.add(truth, &label(demo));
        }
    }
    total.metrics()
}

pub(crate) fn evaluate(domain: &Domain, demos: &[AnyDemonstration], params: &LearnParams) -> Option<DiscretizationReport> {
    let labelled: Vec<&Demonstration> = domain
        .episodes
        .iter()
        .filter_map(|e| match &demos[e.source] {
            AnyDemonstration::Trajectory(demo) if demo.labels.is_some() => Some(demo),
            _ => None,
        })
        .collect();
    if labelled.is_empty() {
        return None;
    }
    let h = params.hysteresis;
    let mut rows = vec![MethodRow {
        method: format!("Hysteresis thresholding (Alg 1; t̂ = {}, k = {}, h = {} m, l = {} m)", h.stride, h.radius, h.high, h.low),
        metrics: tally(&labelled, |d| discretize(d, &h)),
    }];
    for (name, threshold) in [("h", h.high), ("l", h.low)] {
        rows.push(MethodRow {
            method: format!("Single threshold on θ̄, τ = {name} = {threshold} m"),
            metrics: tally(&labelled, |d| threshold_labels(d, h.stride, h.radius, threshold)),
        });
    }
    let gmm = GmmBaseline::fit(&labelled, h.stride, h.radius);
    rows.push(MethodRow {
        method: "GMM/EM clustering of θ̄ (3 components per axis, unsupervised)".to_owned(),
        metrics: tally(&labelled, |d| gmm.labels(d)),
    });
    let per_demo = labelled.iter().map(|d| MethodRow { method: d.name.clone(), metrics: tally(&[*d], |x| discretize(x, &h)) }).collect();
    let mut sensitivity = Vec::new();
    let mut vary = |parameter: &str, values: &[f64], set: &dyn Fn(&mut HysteresisParams, f64), current: f64| {
        for &value in values {
            let mut p = h;
            set(&mut p, value);
            sensitivity.push(SensitivityRow {
                parameter: parameter.to_owned(),
                value,
                is_default: (value - current).abs() < 1e-12,
                metrics: tally(&labelled, |d| discretize(d, &p)),
            });
        }
    };
    vary("t̂", &[1.0, 2.0, 3.0, 5.0, 8.0], &|p, v| p.stride = whole(v), h.stride as f64);
    vary("k", &[0.0, 2.0, 4.0, 6.0, 10.0, 16.0, 25.0], &|p, v| p.radius = whole(v), h.radius as f64);
    let highs: Vec<f64> = [0.5, 0.75, 1.0, 1.5, 2.0, 3.0].iter().map(|f| f * h.high).collect();
    vary("h", &highs, &|p, v| p.high = v, h.high);
    let lows: Vec<f64> = [0.25, 0.5, 1.0, 1.5, 2.0, 3.0].iter().map(|f| f * h.low).collect();
    vary("l", &lows, &|p, v| p.low = v, h.low);
    let samples = rows[0].metrics.samples;
    Some(DiscretizationReport {
        params: h,
        demonstrations: labelled.len(),
        samples,
        rows,
        per_demo,
        sensitivity,
        timeline: timeline(labelled[0], &h),
    })
}

/// A 40 s window of the first demonstration, starting 2 s before its first labelled move on x.
fn timeline(demo: &Demonstration, params: &HysteresisParams) -> Option<Timeline> {
    let truth = demo.labels.as_ref()?;
    let period = demo.sample_period_secs().max(1e-9);
    let first_move = truth.iter().position(|l| l[0] != 0).unwrap_or(0);
    let start = first_move.saturating_sub(whole(2.0 / period));
    let end = (start + whole(40.0 / period)).min(demo.len());
    let axes = (0..3)
        .map(|axis| {
            let signal: Vec<f64> = demo.position_m.iter().map(|p| p[axis]).collect();
            let analysis = analyze_axis(&signal, params);
            AxisTimeline {
                gradient: analysis.gradient[start..end].to_vec(),
                smoothed: analysis.smoothed[start..end].to_vec(),
                predicted: analysis.labels[start..end].to_vec(),
                truth: truth[start..end].iter().map(|l| l[axis]).collect(),
            }
        })
        .collect();
    Some(Timeline { demo: demo.name.clone(), time_secs: demo.time_secs[start..end].to_vec(), axes, thresholds: [params.high, params.low] })
}
