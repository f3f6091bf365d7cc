//! Grouping demonstrations into domains and turning each into episodes of state vectors and
//! actions at a fixed model time step.

use std::collections::BTreeSet;

use super::{LearnError, LearnParams};
use crate::demo::{AnyDemonstration, AxisLabels, Demonstration, StateActionTrace};
use crate::discretize::discretize;
use crate::learn::FeatureInfo;
use crate::library::DomainInfo;
use crate::symbols::symbol_runs;
use crate::synthetic::whole;

/// A demonstration on its way to an [`Episode`]: source, states, named actions with their step,
/// Alg 1 labels and idle steps (trajectories).
type RawEpisode = (usize, Vec<Vec<f64>>, Vec<(String, usize)>, Option<Vec<AxisLabels>>, Option<Vec<bool>>);

/// Which kind of demonstrations a domain holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DomainKind {
    /// Teleoperation trajectories (discretised by Alg 1).
    Trajectory,
    /// State–action traces.
    StateAction,
}

/// One demonstration at the model time step.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    /// The demonstration's name.
    pub name: String,
    /// Index into the demonstrations given to the pipeline.
    pub source: usize,
    /// State vectors per step.
    pub states: Vec<Vec<f64>>,
    /// The action started in each step (the first one, if several).
    pub actions: Vec<Option<u32>>,
    /// Every action in order, with the step it started in.
    pub sequence: Vec<(u32, usize)>,
    /// Steps in which nothing happens: no action (traces) or the manipulator holds
    /// (trajectories) — the windows of the idle pattern.
    pub idle: Vec<bool>,
    /// Held out for the test metrics.
    pub test: bool,
    /// For trajectories: the Alg 1 labels per sample.
    pub labels: Option<Vec<AxisLabels>>,
}

/// A group of demonstrations over one state vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Domain {
    /// Name (entry prefix).
    pub name: String,
    /// Trajectories or traces.
    pub kind: DomainKind,
    /// State features.
    pub features: Vec<FeatureInfo>,
    /// Seconds per step.
    pub step_secs: f64,
    /// Action names; ids index this.
    pub alphabet: Vec<String>,
    /// The demonstrations.
    pub episodes: Vec<Episode>,
    /// Feature indices the idle pattern models.
    pub lingering: Vec<usize>,
    /// Metadata `ground_truth` shared by all demonstrations, if any.
    pub ground_truth: Option<String>,
}

impl Domain {
    /// The library's description of the domain.
    pub fn info(&self) -> DomainInfo {
        DomainInfo { name: self.name.clone(), features: self.features.clone(), step_secs: self.step_secs }
    }

    /// Feature names.
    pub fn feature_names(&self) -> Vec<String> {
        self.features.iter().map(|f| f.name.clone()).collect()
    }
}

pub(crate) fn build_domains(demos: &[AnyDemonstration], params: &LearnParams) -> Result<Vec<Domain>, LearnError> {
    // Group by (kind, domain name), keeping first-seen order.
    let mut groups: Vec<(DomainKind, String, Vec<usize>)> = Vec::new();
    for (index, demo) in demos.iter().enumerate() {
        let kind = match demo {
            AnyDemonstration::Trajectory(_) => DomainKind::Trajectory,
            AnyDemonstration::StateAction(_) => DomainKind::StateAction,
        };
        let default_name = if kind == DomainKind::Trajectory { "teleop" } else { "trace" };
        let name =
            demo.metadata().get("domain").filter(|n| crate::demo::is_valid_name(n)).cloned().unwrap_or_else(|| default_name.to_owned());
        match groups.iter_mut().find(|(k, n, _)| *k == kind && *n == name) {
            Some((_, _, members)) => members.push(index),
            None => groups.push((kind, name, vec![index])),
        }
    }
    groups.into_iter().map(|(kind, name, members)| build_domain(demos, kind, name, &members, params)).collect()
}

fn build_domain(
    demos: &[AnyDemonstration],
    kind: DomainKind,
    name: String,
    members: &[usize],
    params: &LearnParams,
) -> Result<Domain, LearnError> {
    let mut alphabet: Vec<String> = Vec::new();
    let mut raw: Vec<RawEpisode> = Vec::new();
    let mut feature_names: Option<(Vec<String>, String)> = None;
    let mut step_secs = params.trajectory_step_secs;
    for &index in members {
        let (names, states, sequence, labels, idle) = match &demos[index] {
            AnyDemonstration::Trajectory(demo) => {
                let (states, sequence, labels, idle) = trajectory_episode(demo, params)?;
                (demo.state_names(), states, sequence, Some(labels), Some(idle))
            }
            AnyDemonstration::StateAction(trace) => {
                step_secs = trace.step_secs;
                let (states, sequence) = trace_episode(trace);
                (trace.feature_names.clone(), states, sequence, None, None)
            }
        };
        match &feature_names {
            None => feature_names = Some((names, demos[index].name().to_owned())),
            Some((expected, first)) if *expected != names => {
                return Err(LearnError::MixedFeatures { name: demos[index].name().to_owned(), first: first.clone(), domain: name });
            }
            Some(_) => {}
        }
        for (action, _) in &sequence {
            if !alphabet.contains(action) {
                alphabet.push(action.clone());
            }
        }
        raw.push((index, states, sequence, labels, idle));
    }
    alphabet.sort();
    let id = |name: &str| alphabet.iter().position(|a| a == name).unwrap_or(0) as u32;
    let names = feature_names.map(|(names, _)| names).unwrap_or_default();
    let all_states: Vec<Vec<f64>> = raw.iter().flat_map(|(_, states, _, _, _)| states.iter().cloned()).collect();
    let features = FeatureInfo::infer(&names, &all_states);
    let count = raw.len();
    let episodes: Vec<Episode> = raw
        .into_iter()
        .enumerate()
        .map(|(position, (source, states, sequence, labels, idle))| {
            let mut actions = vec![None; states.len()];
            let sequence: Vec<(u32, usize)> = sequence.iter().map(|(action, step)| (id(action), *step)).collect();
            for &(action, step) in &sequence {
                if let Some(slot) = actions.get_mut(step)
                    && slot.is_none()
                {
                    *slot = Some(action);
                }
            }
            let test = params.test_every > 0
                && if count < params.test_every {
                    count >= 2 && position + 1 == count
                } else {
                    position % params.test_every == params.test_every - 1
                };
            let idle = idle.unwrap_or_else(|| actions.iter().map(Option::is_none).collect());
            Episode { name: demos[source].name().to_owned(), source, states, actions, sequence, idle, test, labels }
        })
        .collect();
    let ground_truth = {
        let tags: Vec<Option<&String>> = members.iter().map(|&i| demos[i].metadata().get("ground_truth")).collect();
        tags.first().copied().flatten().filter(|tag| tags.iter().all(|t| t == &Some(*tag))).cloned()
    };
    let lingering = lingering_features(demos, members, &features, &episodes, params);
    Ok(Domain { name, kind, features, step_secs, alphabet, episodes, lingering, ground_truth })
}

/// States every `step` samples and the symbol runs (with the step they start in).
#[allow(clippy::type_complexity)]
fn trajectory_episode(
    demo: &Demonstration,
    params: &LearnParams,
) -> Result<(Vec<Vec<f64>>, Vec<(String, usize)>, Vec<AxisLabels>, Vec<bool>), LearnError> {
    let period = demo.sample_period_secs();
    let stride = if period > 0.0 { whole(params.trajectory_step_secs / period).max(1) } else { 1 };
    if demo.len() < stride + 1 {
        return Err(LearnError::TooShort(demo.name.clone()));
    }
    let labels = discretize(demo, &params.hysteresis);
    let runs = symbol_runs(&labels, params.min_run_samples);
    let states: Vec<Vec<f64>> = (0..demo.len()).step_by(stride).map(|t| demo.state(t)).collect();
    let idle = (0..demo.len()).step_by(stride).map(|t| labels[t] == [0, 0, 0]).collect();
    let sequence = runs.into_iter().map(|run| (run.symbol, run.start / stride)).collect();
    Ok((states, sequence, labels, idle))
}

fn trace_episode(trace: &StateActionTrace) -> (Vec<Vec<f64>>, Vec<(String, usize)>) {
    let sequence = trace.actions.iter().enumerate().filter_map(|(step, action)| action.clone().map(|a| (a, step))).collect();
    (trace.states.clone(), sequence)
}

/// The lingering features: the parameter, else the demonstrations' metadata, else those whose
/// mean change per idle step is at least 0.2 · (their standard deviation) / t_max.
fn lingering_features(
    demos: &[AnyDemonstration],
    members: &[usize],
    features: &[FeatureInfo],
    episodes: &[Episode],
    params: &LearnParams,
) -> Vec<usize> {
    let index_of = |name: &str| features.iter().position(|f| f.name == name);
    if let Some(names) = &params.lingering_features {
        return names.iter().filter_map(|n| index_of(n)).collect();
    }
    let mut declared: BTreeSet<usize> = BTreeSet::new();
    for &member in members {
        if let Some(list) = demos[member].metadata().get("lingering_features") {
            for name in list.split([' ', ',']).filter(|s| !s.is_empty()) {
                if let Some(index) = index_of(name) {
                    declared.insert(index);
                }
            }
        }
    }
    if !declared.is_empty() {
        return declared.into_iter().collect();
    }
    let d = features.len();
    let (mut sum, mut count) = (vec![0.0; d], 0usize);
    let (mut mean, mut square) = (vec![0.0; d], vec![0.0; d]);
    let mut states = 0usize;
    for episode in episodes {
        for (step, window) in episode.states.windows(2).enumerate() {
            for f in 0..d {
                mean[f] += window[0][f];
                square[f] += window[0][f] * window[0][f];
            }
            states += 1;
            if episode.idle[step] && episode.idle.get(step + 1).copied().unwrap_or(false) {
                for f in 0..d {
                    sum[f] += window[1][f] - window[0][f];
                }
                count += 1;
            }
        }
    }
    if count == 0 || states == 0 {
        return Vec::new();
    }
    (0..d)
        .filter(|&f| {
            let m = mean[f] / states as f64;
            let std = (square[f] / states as f64 - m * m).max(0.0).sqrt();
            let drift = (sum[f] / count as f64).abs();
            std > 0.0 && drift >= 0.2 * std / params.effects.t_max.max(1) as f64
        })
        .collect()
}
