//! A simulated teleoperator's hand: how a person at a 6-D input device turns what they intend
//! (a velocity of the robot's frame) into the command the device sends, seeded so that a run is
//! reproducible. The teleoperation cells (pouring, drawer) compute the intention from the task
//! and pass it through a [`Hand`].
//!
//! The model, per component of the 6-D command, in this order:
//! 1. **reaction delay**: the hand follows the intention `reaction_delay_secs` late;
//! 2. **overshoot**: it follows through a second-order response with damping ratio
//!    `damping_ratio` and natural frequency `response_hz` (ζ = 0.5 overshoots a step by about
//!    16 %; `response_hz = 0` follows exactly);
//! 3. **drift**: a slow bias, an Ornstein–Uhlenbeck process with stationary standard deviation
//!    `drift_m_per_s` / `drift_deg_per_s` and correlation time `drift_secs`;
//! 4. **tremor**: a physiological tremor, a sinusoid of amplitude `tremor_m_per_s` /
//!    `tremor_deg_per_s` at a frequency drawn per run from `tremor_hz` (8–12 Hz), random phase
//!    per axis;
//! 5. **noise**: white noise of standard deviation `noise_m_per_s` / `noise_deg_per_s`.
//!
//! [`OperatorModel::perfect`] has none of them: the command is the intention.

use std::collections::VecDeque;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use umbra_engine::phast::scan::Twist;

use crate::random::SimRng;

/// The longest reaction delay a model may have (s).
pub const MAX_DELAY_SECS: f64 = 10.0;

/// The parameters of a simulated operator (see the module documentation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OperatorModel {
    /// How late the hand follows the intention (s).
    pub reaction_delay_secs: f64,
    /// Damping ratio ζ of the hand's response (≥ 1: no overshoot).
    pub damping_ratio: f64,
    /// Natural frequency of the hand's response (Hz); 0 follows the intention exactly.
    pub response_hz: f64,
    /// Stationary standard deviation of the linear drift (m/s).
    pub drift_m_per_s: f64,
    /// Stationary standard deviation of the angular drift (deg/s).
    pub drift_deg_per_s: f64,
    /// Correlation time of the drift (s).
    pub drift_secs: f64,
    /// Tremor amplitude of the linear command (m/s).
    pub tremor_m_per_s: f64,
    /// Tremor amplitude of the angular command (deg/s).
    pub tremor_deg_per_s: f64,
    /// Tremor frequency range (Hz; one is drawn per run).
    pub tremor_hz: [f64; 2],
    /// White noise on the linear command (standard deviation, m/s).
    pub noise_m_per_s: f64,
    /// White noise on the angular command (standard deviation, deg/s).
    pub noise_deg_per_s: f64,
}

impl Default for OperatorModel {
    /// A medium operator: what the cells use unless configured.
    fn default() -> Self {
        Self {
            reaction_delay_secs: 0.15,
            damping_ratio: 0.6,
            response_hz: 2.0,
            drift_m_per_s: 0.01,
            drift_deg_per_s: 2.0,
            drift_secs: 2.0,
            tremor_m_per_s: 0.02,
            tremor_deg_per_s: 4.0,
            tremor_hz: [8.0, 12.0],
            noise_m_per_s: 0.02,
            noise_deg_per_s: 6.0,
        }
    }
}

impl OperatorModel {
    /// No delay, no overshoot, no drift, tremor or noise: the command is the intention.
    pub fn perfect() -> Self {
        Self {
            reaction_delay_secs: 0.0,
            damping_ratio: 1.0,
            response_hz: 0.0,
            drift_m_per_s: 0.0,
            drift_deg_per_s: 0.0,
            drift_secs: 1.0,
            tremor_m_per_s: 0.0,
            tremor_deg_per_s: 0.0,
            tremor_hz: [8.0, 12.0],
            noise_m_per_s: 0.0,
            noise_deg_per_s: 0.0,
        }
    }

    /// Why the parameters cannot be used with a step of `dt_secs`, if they cannot: negative or
    /// non-finite values, a delay over 10 s, a response too fast for the step (2π·f·dt ≥ 1).
    pub fn problem(&self, dt_secs: f64) -> Option<String> {
        let values = [
            self.reaction_delay_secs,
            self.damping_ratio,
            self.response_hz,
            self.drift_m_per_s,
            self.drift_deg_per_s,
            self.drift_secs,
            self.tremor_m_per_s,
            self.tremor_deg_per_s,
            self.noise_m_per_s,
            self.noise_deg_per_s,
            self.tremor_hz[0],
            self.tremor_hz[1],
        ];
        if values.iter().any(|value| !value.is_finite() || *value < 0.0) {
            return Some("operator parameters must be finite and ≥ 0".to_owned());
        }
        if self.drift_secs <= 0.0 || self.damping_ratio <= 0.0 || self.tremor_hz[0] > self.tremor_hz[1] {
            return Some("operator drift_secs and damping_ratio must be > 0 and tremor_hz a range [low, high]".to_owned());
        }
        if self.reaction_delay_secs > MAX_DELAY_SECS {
            return Some(format!("operator reaction_delay_secs is {}; at most {MAX_DELAY_SECS} s", self.reaction_delay_secs));
        }
        if std::f64::consts::TAU * self.response_hz * dt_secs >= 1.0 {
            return Some(format!(
                "operator response_hz {} is too fast for a {dt_secs} s step (2π·f·dt must stay below 1)",
                self.response_hz
            ));
        }
        None
    }
}

/// A simulated operator's hand at a fixed step (see the module documentation).
#[derive(Clone, Debug)]
pub struct Hand {
    model: OperatorModel,
    dt_secs: f64,
    rng: SimRng,
    delayed: VecDeque<[f64; 6]>,
    delay_steps: usize,
    velocity: [f64; 6],
    rate: [f64; 6],
    drift: [f64; 6],
    tremor_phase: [f64; 6],
    tremor_hz: f64,
}

impl Hand {
    /// A hand with `model` stepping every `dt_secs`, its randomness from `seed` and `stream`
    /// (a model with a [`OperatorModel::problem`] for that step should be refused first; the
    /// delay is capped at [`MAX_DELAY_SECS`] regardless).
    pub fn new(model: &OperatorModel, dt_secs: f64, seed: u64, stream: &str) -> Self {
        let mut rng = SimRng::new(seed, stream);
        let tremor_phase = std::array::from_fn(|_| rng.uniform(0.0, std::f64::consts::TAU));
        let tremor_hz = rng.in_range(model.tremor_hz);
        // Whole steps of delay: the hand acts on the intention of that many steps ago.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // finite, ≥ 0, small
        let delay_steps = (model.reaction_delay_secs.min(MAX_DELAY_SECS) / dt_secs).round() as usize;
        Self {
            model: model.clone(),
            dt_secs,
            rng,
            delayed: VecDeque::with_capacity(delay_steps + 1),
            delay_steps,
            velocity: [0.0; 6],
            rate: [0.0; 6],
            drift: [0.0; 6],
            tremor_phase,
            tremor_hz,
        }
    }

    /// The command the device sends at `t_secs` when the operator intends `intent`.
    pub fn command(&mut self, intent: Twist, t_secs: f64) -> Twist {
        let wanted = components(intent);
        self.delayed.push_back(wanted);
        let acted_on = if self.delayed.len() > self.delay_steps { self.delayed.pop_front().unwrap_or(wanted) } else { [0.0; 6] };
        let model = &self.model;
        let dt = self.dt_secs;
        let mut out = [0.0; 6];
        for axis in 0..6 {
            // 2: the hand's second-order response (semi-implicit Euler, stable for ω·dt < 1).
            if model.response_hz > 0.0 {
                let omega = std::f64::consts::TAU * model.response_hz;
                let acceleration =
                    omega * omega * (acted_on[axis] - self.velocity[axis]) - 2.0 * model.damping_ratio * omega * self.rate[axis];
                self.rate[axis] += acceleration * dt;
                self.velocity[axis] += self.rate[axis] * dt;
            } else {
                self.velocity[axis] = acted_on[axis];
            }
            let (drift_sd, tremor, noise) = if axis < 3 {
                (model.drift_m_per_s, model.tremor_m_per_s, model.noise_m_per_s)
            } else {
                (model.drift_deg_per_s.to_radians(), model.tremor_deg_per_s.to_radians(), model.noise_deg_per_s.to_radians())
            };
            // 3: Ornstein–Uhlenbeck drift with stationary deviation `drift_sd`.
            let decay = (-dt / model.drift_secs).exp();
            self.drift[axis] = self.drift[axis] * decay + drift_sd * (1.0 - decay * decay).sqrt() * self.rng.normal(0.0, 1.0);
            // 4, 5: tremor and white noise.
            let shake = tremor * (std::f64::consts::TAU * self.tremor_hz * t_secs + self.tremor_phase[axis]).sin();
            out[axis] = self.velocity[axis] + self.drift[axis] + shake + self.rng.normal(0.0, noise);
        }
        Twist::new(Vector3::new(out[0], out[1], out[2]), Vector3::new(out[3], out[4], out[5]))
    }
}

fn components(twist: Twist) -> [f64; 6] {
    let (v, w) = (twist.linear_m_per_s, twist.angular_rad_per_s);
    [v.x, v.y, v.z, w.x, w.y, w.z]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step_response(model: &OperatorModel) -> Vec<f64> {
        let mut hand = Hand::new(model, 0.01, 1, "test");
        (0..300).map(|tick| hand.command(Twist::new(Vector3::x(), Vector3::zeros()), f64::from(tick) * 0.01).linear_m_per_s.x).collect()
    }

    #[test]
    fn a_perfect_hand_sends_the_intention() {
        let response = step_response(&OperatorModel::perfect());
        assert!(response.iter().all(|value| (value - 1.0).abs() < 1e-15));
    }

    #[test]
    fn delay_and_overshoot_are_as_configured() {
        let model = OperatorModel { reaction_delay_secs: 0.2, damping_ratio: 0.5, response_hz: 2.0, ..OperatorModel::perfect() };
        let response = step_response(&model);
        assert!(response[..20].iter().all(|value| *value == 0.0), "nothing before the reaction delay");
        let peak = response.iter().copied().fold(f64::MIN, f64::max);
        // ζ = 0.5 overshoots by exp(−ζπ/√(1−ζ²)) ≈ 16 %.
        assert!((peak - 1.163).abs() < 0.02, "peak {peak}");
        assert!((response[299] - 1.0).abs() < 0.01);
    }

    #[test]
    fn noise_is_seeded_and_has_the_configured_spread() {
        let model = OperatorModel { noise_m_per_s: 0.05, ..OperatorModel::perfect() };
        let samples = |seed| {
            let mut hand = Hand::new(&model, 0.01, seed, "test");
            (0..4000).map(|tick| hand.command(Twist::zero(), f64::from(tick) * 0.01).linear_m_per_s.y).collect::<Vec<_>>()
        };
        assert_eq!(samples(3), samples(3));
        assert_ne!(samples(3), samples(4));
        let values = samples(3);
        let spread = (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt();
        assert!((spread - 0.05).abs() < 0.003, "{spread}");
    }
}
