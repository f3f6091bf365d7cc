//! The forging operator: plans as trapezoidal velocity profiles, executed frame by frame, and
//! the shaky hand that adds noise to every command.

use std::collections::VecDeque;

use nalgebra::Vector3;

use super::ForgingConfig;
use crate::random::SimRng;

/// What the operator intends during one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct PlannedStep {
    /// Intended velocity.
    pub velocity: Vector3<f64>,
    /// Sign of the intended motion per axis (the ground-truth label).
    pub labels: [i8; 3],
    /// Billet rotation rate (rad/s).
    pub rotation_rate: f64,
}

/// A queue of frames.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Plan {
    frames: VecDeque<PlannedStep>,
}

impl Plan {
    /// A move by `delta` with a trapezoidal profile reaching `speed` along the longest axis.
    pub fn push_move(&mut self, delta: Vector3<f64>, speed: f64, dt: f64) {
        let longest = delta.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
        if longest < 1e-9 || speed <= 0.0 {
            return;
        }
        let ramp = 0.25_f64.min(0.5 * longest / speed);
        let duration = longest / speed + ramp;
        let frames = crate::geometry::count((duration / dt).round().max(1.0));
        let labels = std::array::from_fn(|axis| if delta[axis].abs() > 1e-9 { delta[axis].signum() as i8 } else { 0 });
        for frame in 0..frames {
            let time = (frame as f64 + 0.5) * dt;
            let profile = (time / ramp).min(1.0).min((duration - time) / ramp).max(0.0);
            self.frames.push_back(PlannedStep { velocity: delta / longest * speed * profile, labels, rotation_rate: 0.0 });
        }
    }

    /// Holding still for `secs`.
    pub fn push_hold(&mut self, secs: f64, dt: f64) {
        for _ in 0..crate::geometry::count((secs / dt).round()) {
            self.frames.push_back(PlannedStep { velocity: Vector3::zeros(), labels: [0; 3], rotation_rate: 0.0 });
        }
    }

    /// Rotating the billet by `radians` over `secs` (a joint move: no Cartesian motion).
    pub fn push_rotation(&mut self, radians: f64, secs: f64, dt: f64) {
        let frames = crate::geometry::count((secs / dt).round().max(1.0));
        for _ in 0..frames {
            self.frames.push_back(PlannedStep {
                velocity: Vector3::zeros(),
                labels: [0; 3],
                rotation_rate: radians / (frames as f64 * dt),
            });
        }
    }

    /// The next frame, `None` when the plan is done.
    pub fn next_frame(&mut self) -> Option<PlannedStep> {
        self.frames.pop_front()
    }
}

/// A twitch in progress: axis, peak speed, elapsed frames, length in frames.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Twitch {
    axis: usize,
    peak: f64,
    elapsed: usize,
    length: usize,
}

/// Shaky hands: AR(1) noise, a small bias and occasional twitches (Fig 5.3).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Operator {
    shake: [f64; 3],
    bias: [f64; 3],
    twitch: Option<Twitch>,
    shake_m_per_s: f64,
}

impl Operator {
    pub fn new(rng: &mut SimRng, shake_m_per_s: f64) -> Self {
        Self { shake: [0.0; 3], bias: std::array::from_fn(|_| 0.1 * shake_m_per_s * rng.standard_normal()), twitch: None, shake_m_per_s }
    }

    /// The noise added to this frame's command.
    pub fn noise(&mut self, rng: &mut SimRng, config: &ForgingConfig, dt: f64) -> Vector3<f64> {
        const ALPHA: f64 = 0.9;
        let mut out = Vector3::zeros();
        for axis in 0..3 {
            self.shake[axis] = ALPHA * self.shake[axis] + (1.0 - ALPHA * ALPHA).sqrt() * self.shake_m_per_s * rng.standard_normal();
            out[axis] = self.shake[axis] + self.bias[axis];
        }
        match &mut self.twitch {
            Some(twitch) => {
                let phase = twitch.elapsed as f64 / twitch.length as f64;
                out[twitch.axis] += twitch.peak * (std::f64::consts::PI * phase).sin();
                twitch.elapsed += 1;
                if twitch.elapsed >= twitch.length {
                    self.twitch = None;
                }
            }
            None if rng.chance(config.twitches_per_sec * dt) => {
                let length = crate::geometry::count((rng.uniform(0.15, 0.4) / dt).round().max(2.0));
                let sign = if rng.chance(0.5) { 1.0 } else { -1.0 };
                self.twitch =
                    Some(Twitch { axis: rng.index(3), peak: sign * rng.in_range(config.twitch_peak_m_per_s), elapsed: 0, length });
            }
            None => {}
        }
        out
    }
}
