//! Open-die forging teleoperation (thesis §5.2.1, Fig 5.2, Table 5.1): an operator moves a
//! billet with a heavy manipulator between a furnace and a 630 t press along a pass schedule;
//! the billet cools outside the furnace and is re-heated when it gets too cold.
//!
//! The schedule of one execution is drawn (seeded) from Table 5.1's ranges: forging direction,
//! material, furnace temperature, height reduction, bite width, 5–8 passes, 93–302 strokes,
//! operator experience (1 or 6 years), start and end geometry. The tree's actions are the
//! operator's: each plans moves (one axis at a time, sometimes two; trapezoidal velocity
//! profiles) that the simulated operator executes with 50 Hz velocity commands carrying
//! shaky-hand noise (low-pass filtered Gaussian, twice as strong for the 1-year operator),
//! occasional unintentional twitches (Fig 5.3) and, before some hits, small slow intentional
//! height corrections. The ground-truth labels are the signs of the intended velocity per axis.
//!
//! Behaviours: `withdraw`, `transport(press|furnace|deposit)`, `reheat`, `stroke`,
//! `rotate_billet`; the KB holds `(billet-temp)` (°C), `(pass-done)` and `(schedule-done)`.
//! With `record_demonstration`, every tick is recorded as a sample of a node-library
//! demonstration ([`umbra_library::demo::Demonstration`], written by the library's one CSV
//! writer); [`generate_demonstrations`] runs the reference tree once per demonstration.

mod operator;

use std::collections::BTreeMap;

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use umbra_engine::Status;
use umbra_engine::exec::{ActionBehavior, BehaviorRegistry, BehaviourCatalogue, BehaviourKind, LeafContext};
use umbra_engine::kb::KnowledgeBase;

use crate::cell::{Cell, CellError, CellInfo, EventLevel, Metric, SimClock};
use crate::random::SimRng;
use crate::runner::{NoObserver, RunOptions, Simulation};
use crate::scene::{Scene, colors};
use operator::{Operator, Plan, PlannedStep};
use umbra_library::demo::Demonstration;

const FURNACE: Point3<f64> = Point3::new(0.0, -1.5, 0.8);
const PRESS_X_M: f64 = 2.0;
const WORK_Z_M: f64 = 0.8;
const LIFT_M: f64 = 0.25;
const DEPOSIT_Y_M: f64 = 1.4;

/// Configuration: Table 5.1's ranges (`[low, high]`) and the operator model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ForgingConfig {
    /// Simulation step (thesis: joint configurations at 50 Hz).
    pub tick_period_secs: f64,
    /// Total number of strokes (Table 5.1: 93–302).
    pub strokes: [u32; 2],
    /// Number of passes (Table 5.1: 5–8).
    pub passes: [u32; 2],
    /// Bite width in mm (Table 5.1: 20–110).
    pub bite_width_mm: [f64; 2],
    /// Height reduction in % (Table 5.1: 3–22); provenance.
    pub height_reduction_pct: [f64; 2],
    /// Furnace temperature in °C (Table 5.1: 1150–1200).
    pub furnace_temp_c: [f64; 2],
    /// Cooling outside the furnace (°C/s at 1180 °C; Newton cooling towards 20 °C).
    pub cooling_c_per_sec: [f64; 2],
    /// Heating rate in the furnace.
    pub heating_c_per_sec: f64,
    /// Press hit duration (manipulator idle).
    pub press_hit_secs: [f64; 2],
    /// Feed speed of a bite: the small, slow moves.
    pub feed_speed_m_per_s: [f64; 2],
    /// Transport speed.
    pub transport_speed_m_per_s: [f64; 2],
    /// Shaky-hand noise of a 1-year operator (m/s); a 6-year operator has half.
    pub shake_m_per_s: f64,
    /// Unintentional twitches per second.
    pub twitches_per_sec: f64,
    /// Peak speed of a twitch.
    pub twitch_peak_m_per_s: [f64; 2],
    /// Encoder noise of the measured position.
    pub position_noise_m: f64,
    /// Probability of moving two axes at once during transport.
    pub combined_move_probability: f64,
    /// Probability per stroke of a small slow height correction before the hit.
    pub correction_probability: f64,
    /// Size of a correction.
    pub correction_m: [f64; 2],
    /// Speed of a correction.
    pub correction_speed_m_per_s: [f64; 2],
    /// Record every tick as a demonstration sample.
    pub record_demonstration: bool,
}

impl Default for ForgingConfig {
    fn default() -> Self {
        Self {
            tick_period_secs: 0.02,
            strokes: [93, 302],
            passes: [5, 8],
            bite_width_mm: [20.0, 110.0],
            height_reduction_pct: [3.0, 22.0],
            furnace_temp_c: [1150.0, 1200.0],
            cooling_c_per_sec: [0.8, 1.4],
            heating_c_per_sec: 25.0,
            press_hit_secs: [0.35, 0.7],
            feed_speed_m_per_s: [0.03, 0.08],
            transport_speed_m_per_s: [0.25, 0.45],
            shake_m_per_s: 0.008,
            twitches_per_sec: 0.15,
            twitch_peak_m_per_s: [0.02, 0.06],
            position_noise_m: 0.0003,
            combined_move_probability: 0.3,
            correction_probability: 0.08,
            correction_m: [0.004, 0.012],
            correction_speed_m_per_s: [0.012, 0.025],
            record_demonstration: false,
        }
    }
}

/// The pass schedule of one execution.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    /// Strokes of each pass.
    pub strokes_per_pass: Vec<u32>,
    /// Bite width.
    pub bite_m: f64,
    /// Feeding (`true`) or withdrawal forging direction.
    pub feeding: bool,
    /// Furnace temperature.
    pub furnace_temp_c: f64,
    /// Cooling rate at 1180 °C.
    pub cooling_c_per_sec: f64,
    /// Table 5.1 parameters as metadata.
    pub metadata: BTreeMap<String, String>,
}

fn draw_schedule(rng: &mut SimRng, config: &ForgingConfig, seed: u64) -> (Schedule, f64) {
    let passes = rng.integer(config.passes[0], config.passes[1]).max(1);
    let strokes = rng.integer(config.strokes[0], config.strokes[1]).max(passes);
    let weights: Vec<f64> = (0..passes).map(|_| rng.uniform(0.8, 1.2)).collect();
    let total: f64 = weights.iter().sum();
    let mut strokes_per_pass: Vec<u32> = weights
        .iter()
        .map(|w| u32::try_from(crate::geometry::count(((w / total) * f64::from(strokes)).floor().max(1.0))).unwrap_or(u32::MAX))
        .collect();
    let assigned: u32 = strokes_per_pass.iter().sum();
    if let Some(first) = strokes_per_pass.first_mut() {
        *first += strokes.saturating_sub(assigned);
    }
    let bite_mm = rng.in_range(config.bite_width_mm);
    let feeding = rng.chance(0.5);
    let material = if rng.chance(0.5) { "C45" } else { "42CrMo4" };
    let operator_years = if rng.chance(0.5) { 1 } else { 6 };
    let start_geometry = if rng.chance(0.5) { "80x80" } else { "150x150" };
    let end_geometry = ["45x45", "50x50", "80x80"][rng.index(3)];
    let furnace_temp_c = rng.in_range(config.furnace_temp_c);
    let height_reduction = rng.in_range(config.height_reduction_pct);
    let cooling_c_per_sec = rng.in_range(config.cooling_c_per_sec);
    let shake = if operator_years >= 6 { config.shake_m_per_s * 0.5 } else { config.shake_m_per_s };
    let metadata = BTreeMap::from([
        ("source".to_owned(), format!("umbra-cells forging seed={seed}")),
        ("forging_direction".to_owned(), if feeding { "feeding" } else { "withdrawal" }.to_owned()),
        ("material".to_owned(), material.to_owned()),
        ("furnace_temp_c".to_owned(), format!("{furnace_temp_c:.0}")),
        ("height_reduction_pct".to_owned(), format!("{height_reduction:.1}")),
        ("bite_width_mm".to_owned(), format!("{bite_mm:.0}")),
        ("passes".to_owned(), passes.to_string()),
        ("strokes".to_owned(), strokes.to_string()),
        ("operator_years".to_owned(), operator_years.to_string()),
        ("start_geometry_mm2".to_owned(), start_geometry.to_owned()),
        ("end_geometry_mm2".to_owned(), end_geometry.to_owned()),
        ("lingering_features".to_owned(), "billet_temp_c".to_owned()),
    ]);
    (Schedule { strokes_per_pass, bite_m: bite_mm / 1000.0, feeding, furnace_temp_c, cooling_c_per_sec, metadata }, shake)
}

/// The forging cell's world.
#[derive(Clone, Debug)]
pub struct ForgingCell {
    config: ForgingConfig,
    schedule: Schedule,
    plan_rng: SimRng,
    noise_rng: SimRng,
    operator: Operator,
    position: Point3<f64>,
    rotate_rad: f64,
    temperature_c: f64,
    in_furnace: bool,
    intent: Option<(Vector3<f64>, [i8; 3], f64)>,
    forge_x_m: f64,
    pass: usize,
    strokes_in_pass: u32,
    strokes_done: u32,
    reheats: u32,
    deposited: bool,
    /// The recording (samples only when `record_demonstration`).
    recording: Demonstration,
    trail: Vec<Point3<f64>>,
    /// Simulated time and the world's events.
    clock: SimClock,
}

impl ForgingCell {
    fn now(&self) -> f64 {
        self.clock.now_secs()
    }

    /// The drawn pass schedule.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// The recorded demonstration with the schedule's Table 5.1 parameters as metadata (no
    /// samples unless `record_demonstration`): measured end-effector position, the billet
    /// rotation joint, the operator's commands, the billet temperature and the ground-truth
    /// labels (the sign of the intended motion per axis, 0 while only shaking).
    pub fn demonstration(&self, name: String) -> Demonstration {
        let mut demo = self.recording.clone();
        demo.name = name;
        demo.metadata = self.schedule.metadata.clone();
        demo
    }

    fn event(&mut self, message: String) {
        self.clock.event(EventLevel::Info, message);
    }

    fn speed(&mut self, range: [f64; 2]) -> f64 {
        self.plan_rng.in_range(range)
    }

    /// Moves from `from` to `to` one axis at a time in `order` (two at once with some probability).
    fn transport(&mut self, plan: &mut Plan, from: Point3<f64>, to: Point3<f64>, order: [usize; 3]) {
        let speed = self.speed(self.config.transport_speed_m_per_s);
        let mut pending: Vec<usize> = order.iter().copied().filter(|&axis| (to[axis] - from[axis]).abs() > 1e-6).collect();
        while !pending.is_empty() {
            let take = if pending.len() >= 2 && self.plan_rng.chance(self.config.combined_move_probability) { 2 } else { 1 };
            let mut delta = Vector3::zeros();
            for axis in pending.drain(..take) {
                delta[axis] = to[axis] - from[axis];
            }
            plan.push_move(delta, speed, self.config.tick_period_secs);
            let pause = self.plan_rng.uniform(0.3, 0.9);
            plan.push_hold(pause, self.config.tick_period_secs);
        }
    }

    fn plan_for(&mut self, action: ForgingAction) -> Plan {
        let mut plan = Plan::default();
        let dt = self.config.tick_period_secs;
        let lifted = |p: Point3<f64>| Point3::new(p.x, p.y, p.z + LIFT_M);
        let here = Point3::new(self.forge_x_m, 0.0, WORK_Z_M);
        match action {
            ForgingAction::Withdraw => {
                self.transport(&mut plan, FURNACE, lifted(FURNACE), [2, 0, 1]);
            }
            ForgingAction::TransportPress => {
                let target = Point3::new(self.forge_x_m, 0.0, WORK_Z_M + LIFT_M);
                self.transport(&mut plan, lifted(FURNACE), target, [1, 0, 2]);
                self.transport(&mut plan, target, here, [2, 0, 1]);
            }
            ForgingAction::TransportFurnace => {
                self.transport(&mut plan, here, lifted(here), [2, 0, 1]);
                self.transport(&mut plan, lifted(here), lifted(FURNACE), [0, 1, 2]);
                self.transport(&mut plan, lifted(FURNACE), FURNACE, [2, 0, 1]);
            }
            ForgingAction::TransportDeposit => {
                let deposit = Point3::new(self.forge_x_m, DEPOSIT_Y_M, WORK_Z_M + LIFT_M);
                self.transport(&mut plan, here, lifted(here), [2, 0, 1]);
                self.transport(&mut plan, lifted(here), deposit, [1, 0, 2]);
                self.transport(&mut plan, deposit, Point3::new(deposit.x, deposit.y, WORK_Z_M - 0.3), [2, 0, 1]);
                let hold = self.plan_rng.uniform(1.0, 2.0);
                plan.push_hold(hold, dt);
            }
            ForgingAction::Reheat => {
                let missing = (self.schedule.furnace_temp_c - self.temperature_c).max(0.0);
                plan.push_hold((missing / self.config.heating_c_per_sec).max(2.0), dt);
            }
            ForgingAction::Stroke => {
                if self.plan_rng.chance(self.config.correction_probability) {
                    let size = self.plan_rng.in_range(self.config.correction_m) * if self.plan_rng.chance(0.5) { 1.0 } else { -1.0 };
                    let speed = self.speed(self.config.correction_speed_m_per_s);
                    plan.push_move(Vector3::new(0.0, 0.0, size), speed, dt);
                    let pause = self.plan_rng.uniform(0.2, 0.4);
                    plan.push_hold(pause, dt);
                }
                let hit = self.plan_rng.in_range(self.config.press_hit_secs);
                plan.push_hold(hit, dt);
                let bite = self.schedule.bite_m * self.plan_rng.uniform(0.9, 1.1);
                let speed = self.speed(self.config.feed_speed_m_per_s);
                plan.push_move(Vector3::new(self.feed_sign() * bite, 0.0, 0.0), speed, dt);
            }
            ForgingAction::RotateBillet => {
                let (before, turn, after) =
                    (self.plan_rng.uniform(0.3, 0.6), self.plan_rng.uniform(1.0, 1.6), self.plan_rng.uniform(0.3, 0.6));
                plan.push_hold(before, dt);
                plan.push_rotation(std::f64::consts::FRAC_PI_2, turn, dt);
                plan.push_hold(after, dt);
            }
        }
        plan
    }

    fn feed_sign(&self) -> f64 {
        let direction = if self.schedule.feeding { 1.0 } else { -1.0 };
        if self.pass.is_multiple_of(2) { direction } else { -direction }
    }

    /// Bookkeeping when an action's plan is done.
    fn finish(&mut self, action: ForgingAction, kb: &mut KnowledgeBase) {
        match action {
            ForgingAction::Withdraw | ForgingAction::TransportPress => self.in_furnace = false,
            ForgingAction::TransportFurnace => self.in_furnace = true,
            ForgingAction::Reheat => {
                self.reheats += 1;
                self.event(format!("re-heated to {:.0} °C", self.temperature_c));
            }
            ForgingAction::Stroke => {
                let bite = self.schedule.bite_m;
                self.forge_x_m += self.feed_sign() * bite;
                self.strokes_in_pass += 1;
                self.strokes_done += 1;
                if self.strokes_in_pass >= self.schedule.strokes_per_pass[self.pass] {
                    kb.assert_atom("pass-done", &[]);
                    if self.pass + 1 >= self.schedule.strokes_per_pass.len() {
                        kb.assert_atom("schedule-done", &[]);
                    }
                }
            }
            ForgingAction::RotateBillet => {
                self.pass = (self.pass + 1).min(self.schedule.strokes_per_pass.len() - 1);
                self.strokes_in_pass = 0;
                kb.retract_atom("pass-done", &[]);
                let message = format!("pass {} of {}", self.pass + 1, self.schedule.strokes_per_pass.len());
                self.event(message);
            }
            ForgingAction::TransportDeposit => self.deposited = true,
        }
    }
}

impl Cell for ForgingCell {
    type Config = ForgingConfig;

    fn info() -> CellInfo {
        CellInfo {
            name: "forging",
            title: "Open-die forging teleoperation (writes demonstration CSVs)",
            thesis: "§5.2.1, Fig 5.2, Table 5.1",
            default_max_ticks: 150_000,
            reference_tree_json: include_str!("../../../../assets/trees/cells/forging.json"),
        }
    }

    fn new(config: &ForgingConfig, seed: u64) -> Result<(Self, KnowledgeBase), CellError> {
        if !(config.tick_period_secs > 0.0 && config.passes[0] >= 1) {
            return Err(CellError::Config {
                cell: "forging".into(),
                message: "the tick period must be positive and there must be a pass".into(),
            });
        }
        let mut schedule_rng = SimRng::new(seed, "forging/schedule");
        let (schedule, shake) = draw_schedule(&mut schedule_rng, config, seed);
        let mut noise_rng = SimRng::new(seed, "forging/operator");
        let operator = Operator::new(&mut noise_rng, shake);
        let mut kb = KnowledgeBase::new();
        let temperature_c = schedule.furnace_temp_c;
        kb.set_fluent("billet-temp", &[], temperature_c)?;
        let world = Self {
            config: config.clone(),
            schedule,
            plan_rng: SimRng::new(seed, "forging/plans"),
            noise_rng,
            operator,
            position: FURNACE,
            rotate_rad: 0.0,
            temperature_c,
            in_furnace: true,
            intent: None,
            forge_x_m: PRESS_X_M,
            pass: 0,
            strokes_in_pass: 0,
            strokes_done: 0,
            reheats: 0,
            deposited: false,
            recording: Demonstration {
                joint_names: vec!["rotate_rad".to_owned()],
                feature_names: vec!["billet_temp_c".to_owned()],
                commands_mps: Some(Vec::new()),
                labels: Some(Vec::new()),
                ..Demonstration::default()
            },
            trail: Vec::new(),
            clock: SimClock::new(config.tick_period_secs),
        };
        Ok((world, kb))
    }

    fn behaviours() -> BehaviourCatalogue {
        let teleoperated =
            |catalogue: BehaviourCatalogue, name: &str, description: &str| catalogue.with(BehaviourKind::Action, name, &[], description);
        let catalogue = BehaviourCatalogue::new("the forging cell");
        let catalogue = teleoperated(catalogue, "withdraw", "the operator takes the billet out of the furnace");
        let catalogue = teleoperated(catalogue, "reheat", "the operator holds the billet in the furnace until it is hot");
        let catalogue = teleoperated(catalogue, "stroke", "one press stroke with the bite of the current pass");
        let catalogue = teleoperated(catalogue, "rotate_billet", "the operator turns the billet by 90°");
        catalogue.with(
            BehaviourKind::Action,
            "transport",
            &["destination"],
            "the operator carries the billet to `press`, `furnace` or `deposit`",
        )
    }

    fn registry() -> BehaviorRegistry<Self> {
        let mut registry = BehaviorRegistry::new();
        for (name, action) in [
            ("withdraw", ForgingAction::Withdraw),
            ("reheat", ForgingAction::Reheat),
            ("stroke", ForgingAction::Stroke),
            ("rotate_billet", ForgingAction::RotateBillet),
        ] {
            registry.register_action(name, move |call| {
                if !call.args.is_empty() {
                    return Err(format!("`{name}` takes no arguments"));
                }
                Ok(Box::new(Teleop { action, plan: None }) as Box<dyn ActionBehavior<Self>>)
            });
        }
        registry.register_action("transport", |call| {
            let action = match call.args.as_slice() {
                [to] if to == "press" => ForgingAction::TransportPress,
                [to] if to == "furnace" => ForgingAction::TransportFurnace,
                [to] if to == "deposit" => ForgingAction::TransportDeposit,
                _ => return Err("transport takes one destination: press, furnace or deposit".to_owned()),
            };
            Ok(Box::new(Teleop { action, plan: None }) as Box<dyn ActionBehavior<Self>>)
        });
        registry
    }

    fn clock(&self) -> &SimClock {
        &self.clock
    }

    fn clock_mut(&mut self) -> &mut SimClock {
        &mut self.clock
    }

    fn step(&mut self, kb: &mut KnowledgeBase) {
        let dt = self.config.tick_period_secs;
        let (planned, labels, rotation_rate) = self.intent.take().unwrap_or((Vector3::zeros(), [0; 3], 0.0));
        let noise = self.operator.noise(&mut self.noise_rng, &self.config, dt);
        let command = planned + noise;
        self.position += command * dt;
        self.rotate_rad += rotation_rate * dt;
        self.temperature_c = if self.in_furnace {
            (self.temperature_c + self.config.heating_c_per_sec * dt).min(self.schedule.furnace_temp_c)
        } else {
            self.temperature_c - self.schedule.cooling_c_per_sec * (self.temperature_c - 20.0) / 1160.0 * dt
        };
        if self.config.record_demonstration {
            let measured = std::array::from_fn(|axis| self.position[axis] + self.noise_rng.normal(0.0, self.config.position_noise_m));
            let now = self.now();
            let recording = &mut self.recording;
            recording.time_secs.push(now);
            recording.position_m.push(measured);
            recording.joints.push(vec![self.rotate_rad]);
            recording.commands_mps.get_or_insert_with(Vec::new).push([command.x, command.y, command.z]);
            recording.features.push(vec![self.temperature_c]);
            recording.labels.get_or_insert_with(Vec::new).push(labels);
        }
        if self.clock.steps().is_multiple_of(25) {
            self.trail.push(self.position);
        }
        self.clock.advance();
        let _ = kb.set_fluent("billet-temp", &[], self.temperature_c);
    }

    fn is_done(&self, _kb: &KnowledgeBase) -> bool {
        self.deposited
    }

    fn metrics(&self) -> Vec<Metric> {
        vec![
            Metric::new("passes", self.schedule.strokes_per_pass.len() as f64),
            Metric::new("strokes_done", f64::from(self.strokes_done)),
            Metric::new("strokes_planned", f64::from(self.schedule.strokes_per_pass.iter().sum::<u32>())),
            Metric::new("reheats", f64::from(self.reheats)),
            Metric::new("billet_temp_c", self.temperature_c),
            Metric::new("samples", self.recording.len() as f64),
        ]
    }

    fn static_scene(&self, scene: &mut Scene) {
        scene.add_box("static/furnace", Point3::new(-0.3, -1.5, 0.8), Vector3::new(0.35, 0.4, 0.4), colors::RED);
        scene.add_box("static/press_anvil", Point3::new(PRESS_X_M + 0.3, 0.0, 0.35), Vector3::new(0.25, 0.3, 0.35), colors::STEEL);
        scene.add_box("static/press_ram", Point3::new(PRESS_X_M + 0.3, 0.0, 1.4), Vector3::new(0.25, 0.3, 0.3), colors::STEEL);
        scene.add_box("static/deposit", Point3::new(PRESS_X_M, DEPOSIT_Y_M, 0.2), Vector3::new(0.4, 0.3, 0.2), colors::WOOD);
    }

    fn scene(&self, scene: &mut Scene) {
        scene.world_from_tcp = Some(crate::geometry::translation_pose(self.position));
        let glow = ((self.temperature_c - 700.0) / 500.0).clamp(0.0, 1.0);
        let color = [255, crate::geometry::channel(60.0 + 120.0 * glow), crate::geometry::channel(40.0 * glow), 255];
        let pose = nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::from(self.position.coords + Vector3::new(0.3, 0.0, 0.0)),
            nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), self.rotate_rad),
        );
        scene.add_oriented_box(
            "objects/billet",
            &pose,
            Vector3::new(0.3, 0.05, 0.05),
            color,
            Some(format!("{:.0} °C", self.temperature_c)),
        );
        scene.add_line(
            "robot/manipulator",
            vec![
                Point3::new(self.position.x - 1.2, self.position.y, 1.2),
                Point3::new(self.position.x - 0.6, self.position.y, self.position.z + 0.2),
                self.position,
            ],
            0.06,
            colors::STEEL,
        );
        if self.trail.len() > 1 {
            scene.add_line("objects/trajectory", self.trail.clone(), 0.005, colors::HOT);
        }
        scene.add_signal("billet_temp_c", self.temperature_c);
    }
}

/// The operator's actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ForgingAction {
    Withdraw,
    TransportPress,
    TransportFurnace,
    TransportDeposit,
    Reheat,
    Stroke,
    RotateBillet,
}

/// A teleoperated action: the operator executes its plan, one 50 Hz frame per tick.
struct Teleop {
    action: ForgingAction,
    plan: Option<Plan>,
}

impl ActionBehavior<ForgingCell> for Teleop {
    fn tick(&mut self, ctx: &mut LeafContext<'_, ForgingCell>) -> Status {
        let world = &mut *ctx.world;
        let plan = self.plan.get_or_insert_with(|| world.plan_for(self.action));
        if let Some(PlannedStep { velocity, labels, rotation_rate }) = plan.next_frame() {
            world.intent = Some((velocity, labels, rotation_rate));
            Status::Running
        } else {
            self.plan = None;
            world.finish(self.action, ctx.kb);
            Status::Success
        }
    }

    fn halt(&mut self, _ctx: &mut LeafContext<'_, ForgingCell>) {
        self.plan = None;
    }
}

/// Runs the reference tree `count` times (seeds `seed`, `seed + 1`, …) and hands each recorded
/// demonstration to `each` as soon as it is done, with its index: named
/// `forging_{seed}_{index:03}`, with metadata `domain: forging` (the library names its entries
/// after it), `source` (cell, seed, index) and the Table 5.1 parameters. The one generator of
/// forging demonstrations; one run is held in memory at a time.
pub fn generate_demonstrations<E: From<CellError>>(
    count: usize,
    seed: u64,
    config: &ForgingConfig,
    mut each: impl FnMut(usize, Demonstration) -> Result<(), E>,
) -> Result<(), E> {
    let config = ForgingConfig { record_demonstration: true, ..config.clone() };
    for index in 0..count {
        let run_seed = seed.wrapping_add(index as u64);
        let mut simulation = Simulation::<ForgingCell>::new(&config, None, RunOptions { seed: run_seed, ..RunOptions::default() })?;
        simulation.run(&mut NoObserver)?;
        let mut demo = simulation.world().demonstration(format!("forging_{seed}_{index:03}"));
        demo.metadata.insert("domain".to_owned(), "forging".to_owned());
        demo.metadata.insert("source".to_owned(), format!("umbra-cells forging seed={run_seed} index={index}"));
        each(index, demo)?;
    }
    Ok(())
}
