//! Synthetic open-die forging teleoperation demonstrations (thesis §5.2.1, Fig 5.2, Table 5.1).
//!
//! Each demonstration is one execution: furnace withdrawal, transport to the press, a pass
//! schedule (passes × strokes; each stroke is a press hit with the manipulator idle followed by a
//! small slow feed of one bite width along x; the billet is rotated between passes and the
//! forging direction alternates), re-heating in the furnace whenever the billet cooled below a
//! threshold, and the final deposition for cooling. Process parameters are drawn from the
//! ranges of Table 5.1.
//!
//! The operator is simulated at 50 Hz: trapezoidal velocity commands per planned move, plus
//! shaky-hand noise (low-pass filtered Gaussian), occasional short unintentional twitches
//! (Fig 5.3) and a small bias; less experienced operators shake more. Now and then the operator
//! makes a small, slow height correction before a hit: an intended move that is hardly larger
//! than a twitch, but slower and longer — what hysteresis has to tell apart from noise. The manipulator
//! integrates the commands; the measured end-effector position has encoder noise. The
//! ground-truth labels are the intended moves: sign of the planned velocity per axis, 0 while
//! the operator only shakes or twitches.
//!
//! Deterministic: same `seed` and parameters ⇒ identical demonstrations.

use std::collections::BTreeMap;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{standard_normal, uniform, whole};
use crate::demo::{AxisLabels, Demonstration};

/// Generator parameters. Ranges are `[low, high]`; defaults follow Table 5.1 where it gives
/// one, with durations compressed so that one execution is ≈ 15,000 samples (§5.2.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ForgingParams {
    /// Sampling rate (thesis: 50 Hz).
    pub sample_rate_hz: f64,
    /// Total number of strokes (Table 5.1: 93–302).
    pub strokes: [u32; 2],
    /// Number of passes (Table 5.1: 5–8).
    pub passes: [u32; 2],
    /// Bite width in mm (Table 5.1: 20–110).
    pub bite_width_mm: [f64; 2],
    /// Height reduction per pass in % (Table 5.1: 3–22); recorded as provenance.
    pub height_reduction_pct: [f64; 2],
    /// Furnace temperature in °C (Table 5.1: 1150–1200).
    pub furnace_temp_c: [f64; 2],
    /// Re-heat when the billet is colder than this (°C).
    pub reheat_below_c: f64,
    /// Billet cooling rate outside the furnace at 1180 °C (°C per second; Newton cooling, so
    /// proportional to the difference to 20 °C).
    pub cooling_c_per_sec: [f64; 2],
    /// Time in the furnace when re-heating (s; compressed).
    pub reheat_secs: [f64; 2],
    /// Press hit duration, manipulator idle (s).
    pub press_hit_secs: [f64; 2],
    /// Feed speed for a bite (m/s): the small, slow moves.
    pub feed_speed_mps: [f64; 2],
    /// Transport speed between furnace, press and deposit (m/s).
    pub transport_speed_mps: [f64; 2],
    /// Shaky-hand command noise (m/s, standard deviation) of a 1-year operator; a 6-year
    /// operator has half of it.
    pub shake_mps: f64,
    /// Unintentional twitches per second (Fig 5.3).
    pub twitches_per_sec: f64,
    /// Peak speed of a twitch (m/s).
    pub twitch_peak_mps: [f64; 2],
    /// Encoder noise of the measured end-effector position (m, standard deviation).
    pub position_noise_m: f64,
    /// Probability that an operator moves two axes at once during transport.
    pub combined_move_probability: f64,
    /// Probability per stroke of a small, slow intentional height correction before the hit.
    pub correction_probability: f64,
    /// Size of a correction (m).
    pub correction_m: [f64; 2],
    /// Speed of a correction (m/s).
    pub correction_speed_mps: [f64; 2],
}

impl Default for ForgingParams {
    fn default() -> Self {
        Self {
            sample_rate_hz: 50.0,
            strokes: [93, 302],
            passes: [5, 8],
            bite_width_mm: [20.0, 110.0],
            height_reduction_pct: [3.0, 22.0],
            furnace_temp_c: [1150.0, 1200.0],
            reheat_below_c: 900.0,
            cooling_c_per_sec: [0.8, 1.4],
            reheat_secs: [8.0, 14.0],
            press_hit_secs: [0.35, 0.7],
            feed_speed_mps: [0.03, 0.08],
            transport_speed_mps: [0.25, 0.45],
            shake_mps: 0.008,
            twitches_per_sec: 0.15,
            twitch_peak_mps: [0.02, 0.06],
            position_noise_m: 0.0003,
            combined_move_probability: 0.3,
            correction_probability: 0.08,
            correction_m: [0.004, 0.012],
            correction_speed_mps: [0.012, 0.025],
        }
    }
}

/// Where the manipulator works (metres): furnace, press and deposit.
const FURNACE: [f64; 3] = [0.0, -1.5, 0.8];
const PRESS_X: f64 = 2.0;
const WORK_Z: f64 = 0.8;
const LIFT_M: f64 = 0.25;
const DEPOSIT_Y: f64 = 1.4;

/// Generates `count` forging demonstrations from `seed`. Demonstration `i` is named
/// `forging_{seed}_{i:03}` and depends only on `seed`, `i` and `params`.
pub fn generate_forging_demonstrations(count: usize, seed: u64, params: &ForgingParams) -> Vec<Demonstration> {
    (0..count).map(|index| generate_one(seed, index, params)).collect()
}

/// A planned step of the operator.
#[derive(Clone, Copy, Debug)]
enum Step {
    /// Move by `delta_m` (per axis) at `speed_mps` along the longest axis.
    Move { delta_m: [f64; 3], speed_mps: f64 },
    /// Hold still (press hit, furnace dwell, waiting) for `secs`.
    Hold { secs: f64, in_furnace: bool },
    /// Rotate the billet (a joint move; no Cartesian motion).
    Rotate { radians: f64, secs: f64 },
}

struct Schedule {
    metadata: BTreeMap<String, String>,
    strokes_per_pass: Vec<u32>,
    bite_m: f64,
    feeding: bool,
    furnace_temp_c: f64,
    cooling_c_per_sec: f64,
    shake_mps: f64,
}

fn draw_schedule(rng: &mut ChaCha8Rng, seed: u64, index: usize, params: &ForgingParams) -> Schedule {
    let passes = rng.random_range(params.passes[0]..=params.passes[1].max(params.passes[0]));
    let strokes = rng.random_range(params.strokes[0]..=params.strokes[1].max(params.strokes[0])).max(passes);
    // Strokes are spread over passes with ±20 % jitter, adding up to the total.
    let weights: Vec<f64> = (0..passes).map(|_| uniform(rng, 0.8, 1.2)).collect();
    let total: f64 = weights.iter().sum();
    let mut strokes_per_pass: Vec<u32> = weights.iter().map(|w| whole(((w / total) * f64::from(strokes)).floor()).max(1) as u32).collect();
    let assigned: u32 = strokes_per_pass.iter().sum();
    if let Some(first) = strokes_per_pass.first_mut() {
        *first += strokes.saturating_sub(assigned);
    }
    let bite_mm = uniform(rng, params.bite_width_mm[0], params.bite_width_mm[1]);
    let feeding = rng.random_bool(0.5);
    let material = if rng.random_bool(0.5) { "C45" } else { "42CrMo4" };
    let operator_years: u32 = if rng.random_bool(0.5) { 1 } else { 6 };
    let start_geometry = if rng.random_bool(0.5) { "80x80" } else { "150x150" };
    let end_geometry = ["45x45", "50x50", "80x80"][rng.random_range(0..3usize)];
    let furnace_temp_c = uniform(rng, params.furnace_temp_c[0], params.furnace_temp_c[1]);
    let height_reduction = uniform(rng, params.height_reduction_pct[0], params.height_reduction_pct[1]);
    let cooling_c_per_sec = uniform(rng, params.cooling_c_per_sec[0], params.cooling_c_per_sec[1]);
    let shake_mps = if operator_years >= 6 { params.shake_mps * 0.5 } else { params.shake_mps };
    let mut metadata = BTreeMap::new();
    metadata.insert("source".to_owned(), format!("synthetic-forging seed={seed} index={index}"));
    metadata.insert("forging_direction".to_owned(), if feeding { "feeding" } else { "withdrawal" }.to_owned());
    metadata.insert("material".to_owned(), material.to_owned());
    metadata.insert("furnace_temp_c".to_owned(), format!("{furnace_temp_c:.0}"));
    metadata.insert("height_reduction_pct".to_owned(), format!("{height_reduction:.1}"));
    metadata.insert("bite_width_mm".to_owned(), format!("{bite_mm:.0}"));
    metadata.insert("passes".to_owned(), passes.to_string());
    metadata.insert("strokes".to_owned(), strokes.to_string());
    metadata.insert("operator_years".to_owned(), operator_years.to_string());
    metadata.insert("start_geometry_mm2".to_owned(), start_geometry.to_owned());
    metadata.insert("end_geometry_mm2".to_owned(), end_geometry.to_owned());
    metadata.insert("lingering_features".to_owned(), "billet_temp_c".to_owned());
    Schedule { metadata, strokes_per_pass, bite_m: bite_mm / 1000.0, feeding, furnace_temp_c, cooling_c_per_sec, shake_mps }
}

/// Transport from `from` to `to`: one axis at a time, or two at once with some probability.
fn transport(rng: &mut ChaCha8Rng, params: &ForgingParams, from: [f64; 3], to: [f64; 3], order: [usize; 3], steps: &mut Vec<Step>) {
    let speed = uniform(rng, params.transport_speed_mps[0], params.transport_speed_mps[1]);
    let mut pending: Vec<usize> = order.iter().copied().filter(|&axis| (to[axis] - from[axis]).abs() > 1e-6).collect();
    while !pending.is_empty() {
        let take = if pending.len() >= 2 && rng.random_bool(params.combined_move_probability) { 2 } else { 1 };
        let mut delta = [0.0; 3];
        for axis in pending.drain(..take) {
            delta[axis] = to[axis] - from[axis];
        }
        steps.push(Step::Move { delta_m: delta, speed_mps: speed });
        steps.push(Step::Hold { secs: uniform(rng, 0.3, 0.9), in_furnace: false });
    }
}

fn plan(rng: &mut ChaCha8Rng, params: &ForgingParams, schedule: &Schedule) -> Vec<Step> {
    let press = [PRESS_X, 0.0, WORK_Z];
    let lifted = |p: [f64; 3]| [p[0], p[1], p[2] + LIFT_M];
    let mut steps = vec![Step::Hold { secs: uniform(rng, 1.0, 2.0), in_furnace: true }];
    // Furnace withdrawal and transport to the press: lift, lateral, depth, lower.
    let withdraw = |rng: &mut ChaCha8Rng, steps: &mut Vec<Step>, at_x: f64| {
        transport(rng, params, FURNACE, lifted(FURNACE), [2, 0, 1], steps);
        transport(rng, params, lifted(FURNACE), [at_x, 0.0, WORK_Z + LIFT_M], [1, 0, 2], steps);
        transport(rng, params, [at_x, 0.0, WORK_Z + LIFT_M], [at_x, 0.0, WORK_Z], [2, 0, 1], steps);
    };
    withdraw(rng, &mut steps, press[0]);
    // Time and temperature bookkeeping for re-heating decisions (planning only).
    let mut temperature = schedule.furnace_temp_c;
    let mut x = press[0];
    let direction_sign = if schedule.feeding { 1.0 } else { -1.0 };
    for (pass, &strokes) in schedule.strokes_per_pass.iter().enumerate() {
        let sign = if pass % 2 == 0 { direction_sign } else { -direction_sign };
        for _ in 0..strokes {
            let hit = uniform(rng, params.press_hit_secs[0], params.press_hit_secs[1]);
            let bite = schedule.bite_m * uniform(rng, 0.9, 1.1);
            let speed = uniform(rng, params.feed_speed_mps[0], params.feed_speed_mps[1]);
            if rng.random_bool(params.correction_probability) {
                let size = uniform(rng, params.correction_m[0], params.correction_m[1]) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                let correction_speed = uniform(rng, params.correction_speed_mps[0], params.correction_speed_mps[1]);
                steps.push(Step::Move { delta_m: [0.0, 0.0, size], speed_mps: correction_speed });
                steps.push(Step::Hold { secs: uniform(rng, 0.2, 0.4), in_furnace: false });
            }
            steps.push(Step::Hold { secs: hit, in_furnace: false });
            steps.push(Step::Move { delta_m: [sign * bite, 0.0, 0.0], speed_mps: speed });
            x += sign * bite;
            temperature -= schedule.cooling_c_per_sec * (temperature - 20.0) / 1160.0 * (hit + bite / speed + 0.1);
            if temperature < params.reheat_below_c {
                // Back to the furnace, re-heat, and return to where forging stopped.
                transport(rng, params, [x, 0.0, WORK_Z], [x, 0.0, WORK_Z + LIFT_M], [2, 0, 1], &mut steps);
                transport(rng, params, [x, 0.0, WORK_Z + LIFT_M], lifted(FURNACE), [0, 1, 2], &mut steps);
                transport(rng, params, lifted(FURNACE), FURNACE, [2, 0, 1], &mut steps);
                steps.push(Step::Hold { secs: uniform(rng, params.reheat_secs[0], params.reheat_secs[1]), in_furnace: true });
                withdraw(rng, &mut steps, x);
                temperature = schedule.furnace_temp_c;
            }
        }
        if pass + 1 < schedule.strokes_per_pass.len() {
            steps.push(Step::Hold { secs: uniform(rng, 0.3, 0.6), in_furnace: false });
            steps.push(Step::Rotate { radians: std::f64::consts::FRAC_PI_2, secs: uniform(rng, 1.0, 1.6) });
            steps.push(Step::Hold { secs: uniform(rng, 0.3, 0.6), in_furnace: false });
        }
    }
    // Deposition for cooling: lift, lateral to the deposit, lower, release.
    transport(rng, params, [x, 0.0, WORK_Z], [x, 0.0, WORK_Z + LIFT_M], [2, 0, 1], &mut steps);
    transport(rng, params, [x, 0.0, WORK_Z + LIFT_M], [x, DEPOSIT_Y, WORK_Z + LIFT_M], [1, 0, 2], &mut steps);
    transport(rng, params, [x, DEPOSIT_Y, WORK_Z + LIFT_M], [x, DEPOSIT_Y, WORK_Z - 0.3], [2, 0, 1], &mut steps);
    steps.push(Step::Hold { secs: uniform(rng, 1.0, 2.0), in_furnace: false });
    steps
}

/// The operator: shaky hands (AR(1) noise), a small bias and occasional twitches.
struct Operator {
    shake: [f64; 3],
    bias: [f64; 3],
    twitch: Option<(usize, f64, usize, usize)>,
    shake_mps: f64,
}

impl Operator {
    fn noise(&mut self, rng: &mut ChaCha8Rng, params: &ForgingParams, dt: f64) -> [f64; 3] {
        const ALPHA: f64 = 0.9;
        let mut out = [0.0; 3];
        for (axis, value) in out.iter_mut().enumerate() {
            self.shake[axis] = ALPHA * self.shake[axis] + (1.0 - ALPHA * ALPHA).sqrt() * self.shake_mps * standard_normal(rng);
            *value = self.shake[axis] + self.bias[axis];
        }
        match &mut self.twitch {
            Some((axis, peak, elapsed, length)) => {
                let phase = *elapsed as f64 / *length as f64;
                out[*axis] += *peak * (std::f64::consts::PI * phase).sin();
                *elapsed += 1;
                if *elapsed >= *length {
                    self.twitch = None;
                }
            }
            None if rng.random_bool((params.twitches_per_sec * dt).clamp(0.0, 1.0)) => {
                let length = whole(uniform(rng, 0.15, 0.4) / dt).max(2);
                let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                self.twitch = Some((
                    rng.random_range(0..3usize),
                    sign * uniform(rng, params.twitch_peak_mps[0], params.twitch_peak_mps[1]),
                    0,
                    length,
                ));
            }
            None => {}
        }
        out
    }
}

fn generate_one(seed: u64, index: usize, params: &ForgingParams) -> Demonstration {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let schedule = draw_schedule(&mut rng, seed, index, params);
    let steps = plan(&mut rng, params, &schedule);
    let dt = 1.0 / params.sample_rate_hz;
    let mut operator = Operator {
        shake: [0.0; 3],
        bias: std::array::from_fn(|_| 0.1 * schedule.shake_mps * standard_normal(&mut rng)),
        twitch: None,
        shake_mps: schedule.shake_mps,
    };
    let mut demo = Demonstration {
        name: format!("forging_{seed}_{index:03}"),
        metadata: schedule.metadata.clone(),
        joint_names: vec!["rotate_rad".to_owned()],
        feature_names: vec!["billet_temp_c".to_owned()],
        commands_mps: Some(Vec::new()),
        labels: Some(Vec::new()),
        ..Demonstration::default()
    };
    let mut position = FURNACE;
    let mut rotation = 0.0;
    let mut temperature = schedule.furnace_temp_c;
    let mut sample = |planned: [f64; 3], label: AxisLabels, rotation_rate: f64, in_furnace: bool, rng: &mut ChaCha8Rng| {
        let noise = operator.noise(rng, params, dt);
        let command: [f64; 3] = std::array::from_fn(|axis| planned[axis] + noise[axis]);
        for axis in 0..3 {
            position[axis] += command[axis] * dt;
        }
        rotation += rotation_rate * dt;
        temperature =
            if in_furnace { (temperature + 25.0 * dt).min(schedule.furnace_temp_c) } else { temperature - schedule.cooling_c_per_sec * dt };
        let t = demo.time_secs.len() as f64 * dt;
        demo.time_secs.push(t);
        demo.position_m.push(std::array::from_fn(|axis| position[axis] + params.position_noise_m * standard_normal(rng)));
        demo.joints.push(vec![rotation]);
        demo.features.push(vec![temperature]);
        if let Some(commands) = demo.commands_mps.as_mut() {
            commands.push(command);
        }
        if let Some(labels) = demo.labels.as_mut() {
            labels.push(label);
        }
    };
    for step in steps {
        match step {
            Step::Hold { secs, in_furnace } => {
                for _ in 0..whole(secs / dt) {
                    sample([0.0; 3], [0; 3], 0.0, in_furnace, &mut rng);
                }
            }
            Step::Rotate { radians, secs } => {
                for _ in 0..whole(secs / dt) {
                    sample([0.0; 3], [0; 3], radians / secs, false, &mut rng);
                }
            }
            Step::Move { delta_m, speed_mps } => {
                let longest = delta_m.iter().fold(0.0f64, |m, d| m.max(d.abs()));
                // Trapezoidal profile: ramp up/down over `ramp`, cruise in between, so that the
                // integral covers `longest` at `speed_mps`.
                let ramp = (0.25f64).min(0.5 * longest / speed_mps);
                let duration = longest / speed_mps + ramp;
                let frames = whole(duration / dt).max(1);
                let label: AxisLabels =
                    std::array::from_fn(|axis| if delta_m[axis].abs() > 1e-9 { delta_m[axis].signum() as i8 } else { 0 });
                for frame in 0..frames {
                    let time = (frame as f64 + 0.5) * dt;
                    let profile = (time / ramp).min(1.0).min((duration - time) / ramp).max(0.0);
                    let planned: [f64; 3] = std::array::from_fn(|axis| delta_m[axis] / longest * speed_mps * profile);
                    sample(planned, label, 0.0, false, &mut rng);
                }
            }
        }
    }
    demo
}

/// Number of ground-truth moves per axis (runs of a non-zero label), for tests and reports.
pub fn ground_truth_moves(demo: &Demonstration) -> [usize; 3] {
    let mut moves = [0; 3];
    let Some(labels) = &demo.labels else { return moves };
    for (axis, count) in moves.iter_mut().enumerate() {
        *count = usize::from(labels.first().is_some_and(|l| l[axis] != 0))
            + labels.windows(2).filter(|w| w[1][axis] != 0 && w[1][axis] != w[0][axis]).count();
    }
    moves
}
