//! Nut-and-bolt assembly with CBF safety nodes (thesis §4.3.2, Fig 4.9–4.12): a Franka-like
//! arm picks identical nuts from a container and places them on the next free bolt.
//!
//! The world publishes two torque topics at `torque_rate_hz` — `gripper_torque` (the finger
//! motor torque: high while a nut is held, low when the gripper closed on nothing) and
//! `joint_torque_residual` (the external torque estimate of the arm: noise, plus contact
//! torque when the tool presses into an obstacle) — and tracks the frames `tcp` and `hand`.
//! Faults are injected from a schedule in the configuration (seeded random slips optional):
//! a nut slipping out of the gripper while it is carried, an obstacle appearing on the route,
//! a human hand entering the workspace.
//!
//! The knowledge base is the robot's belief: `pick` asserts `(holding n)` and `place` asserts
//! `(assembled b)` whether or not a nut really is in the gripper — only the torque CBFs of the
//! Fig 4.11 tree notice a slip. Metrics report the truth.

mod actions;

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use umbra_engine::exec::{BehaviorRegistry, BehaviourCatalogue};
use umbra_engine::kb::KnowledgeBase;

use crate::cell::{Cell, CellError, CellInfo, EventLevel, Metric, SimClock};
use crate::geometry::{Aabb, Route};
use crate::random::SimRng;
use crate::safety::{BarrierLibrary, SafetyWorld, SignalStream};
use crate::scene::{Scene, colors};

const NUT_HALF: Vector3<f64> = Vector3::new(0.012, 0.012, 0.008);
const BOLT_TOP_Z_M: f64 = 0.06;
const TOOL_RADIUS_M: f64 = 0.02;
const CONTACT_COMPLIANCE_M: f64 = 0.004;

/// An injected fault.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Fault {
    /// The carried nut slips out of the gripper at the first moment ≥ `at_secs` at which a nut
    /// has been carried for at least 0.3 s.
    NutSlip {
        /// Earliest time.
        at_secs: f64,
    },
    /// A box appears at `at_secs`.
    Obstacle {
        /// When it appears.
        at_secs: f64,
        /// Centre in metres.
        center_m: [f64; 3],
        /// Half extents in metres.
        half_size_m: [f64; 3],
    },
    /// A hand enters the workspace at `at_secs`, reaches to `reach_to_m`, stays there until
    /// `duration_secs` after it started, and leaves.
    HandEnters {
        /// When it starts to move in.
        at_secs: f64,
        /// How long until it starts to leave.
        duration_secs: f64,
        /// Where it reaches to.
        reach_to_m: [f64; 3],
    },
}

/// Configuration of the nut-and-bolt cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NutBoltConfig {
    /// Simulation step.
    pub tick_period_secs: f64,
    /// Sample rate of both torque topics.
    pub torque_rate_hz: f64,
    /// Number of bolts to fill.
    pub bolt_count: u32,
    /// Number of nuts in the container (3 per row).
    pub nut_count: u32,
    /// Tool speed.
    pub tcp_speed_m_per_s: f64,
    /// Speed of the collision-reaction retreat.
    pub retreat_speed_m_per_s: f64,
    /// How far the collision reaction backs off.
    pub retreat_m: f64,
    /// Height of transfer moves.
    pub transit_z_m: f64,
    /// Gripper closing time.
    pub grasp_secs: f64,
    /// Time to put a nut on a bolt and turn it (τ_N, Fig 4.12b).
    pub place_secs: f64,
    /// Gripper torque while a nut is held.
    pub grip_torque_nm: f64,
    /// Gripper torque noise (standard deviation).
    pub gripper_noise_nm: f64,
    /// Joint torque residual noise (standard deviation).
    pub joint_noise_nm: f64,
    /// Contact stiffness of an obstacle (torque per metre of penetration).
    pub contact_stiffness_nm_per_m: f64,
    /// Hand speed.
    pub hand_speed_m_per_s: f64,
    /// Where the hand rests, outside the workspace.
    pub hand_rest_m: [f64; 3],
    /// The `ticks_moving_near_hand` metric counts ticks the tool moved closer than this to the hand.
    pub hand_alarm_distance_m: f64,
    /// How far (seeded, uniform per axis) each nut lies off its slot in the container.
    pub nut_jitter_m: f64,
    /// Probability that a carried nut slips (seeded, per carry), in addition to `faults`.
    pub slip_probability_per_carry: f64,
    /// The fault schedule.
    pub faults: Vec<Fault>,
}

impl Default for NutBoltConfig {
    fn default() -> Self {
        Self {
            tick_period_secs: 0.01,
            torque_rate_hz: 1000.0,
            bolt_count: 4,
            nut_count: 9,
            tcp_speed_m_per_s: 0.25,
            retreat_speed_m_per_s: 0.05,
            retreat_m: 0.02,
            transit_z_m: 0.2,
            grasp_secs: 0.3,
            place_secs: 0.5,
            grip_torque_nm: 0.9,
            gripper_noise_nm: 0.02,
            joint_noise_nm: 0.05,
            contact_stiffness_nm_per_m: 500.0,
            hand_speed_m_per_s: 0.6,
            hand_rest_m: [1.0, 0.3, 0.25],
            hand_alarm_distance_m: 0.25,
            nut_jitter_m: 0.003,
            slip_probability_per_carry: 0.0,
            faults: vec![
                Fault::NutSlip { at_secs: 2.0 },
                Fault::Obstacle { at_secs: 12.0, center_m: [0.45, -0.05, 0.2], half_size_m: [0.04, 0.03, 0.06] },
                Fault::HandEnters { at_secs: 26.0, duration_secs: 3.0, reach_to_m: [0.52, 0.3, 0.15] },
            ],
        }
    }
}

/// Where a nut is (ground truth).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NutState {
    /// In the container.
    InContainer,
    /// In the gripper.
    Held,
    /// Fell on the table.
    Dropped,
    /// On bolt `b`.
    OnBolt(usize),
}

/// A nut (ground truth).
#[derive(Clone, Debug, PartialEq)]
pub struct Nut {
    /// `nut_k`.
    pub name: String,
    /// Centre.
    pub position: Point3<f64>,
    /// Where it is.
    pub state: NutState,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum HandPhase {
    Resting,
    Entering { leave_at_secs: f64, to: Point3<f64> },
    Leaving,
}

/// The nut-and-bolt cell's world.
#[derive(Clone, Debug)]
pub struct NutBoltCell {
    config: NutBoltConfig,
    noise: SimRng,
    faults_rng: SimRng,
    pub(crate) tcp: Point3<f64>,
    previous_tcp: Point3<f64>,
    last_motion: Vector3<f64>,
    pub(crate) nuts: Vec<Nut>,
    bolts: Vec<Point3<f64>>,
    pub(crate) held: Option<usize>,
    gripper_closed: bool,
    grasping: Option<usize>,
    carry_started_secs: Option<f64>,
    pending_slip_secs: Vec<f64>,
    obstacle: Option<Aabb>,
    obstacle_start: Option<Point3<f64>>,
    penetration_m: f64,
    contact_point: Option<Point3<f64>>,
    hand: Point3<f64>,
    hand_phase: HandPhase,
    gripper_torque: SignalStream,
    joint_torque: SignalStream,
    // Metrics.
    nuts_picked: u32,
    nuts_dropped: u32,
    empty_placements: u32,
    contacts: u32,
    ticks_pushing_obstacle: u32,
    ticks_moving_near_hand: u32,
    min_separation_m: f64,
    /// Simulated time and the world's events.
    clock: SimClock,
}

impl NutBoltCell {
    fn now(&self) -> f64 {
        self.clock.now_secs()
    }

    pub(crate) fn config(&self) -> &NutBoltConfig {
        &self.config
    }

    pub(crate) fn event(&mut self, level: EventLevel, message: String) {
        self.clock.event(level, message);
    }

    /// The place point on top of bolt `index`.
    pub(crate) fn bolt_place_point(&self, index: usize) -> Point3<f64> {
        let bolt = self.bolts[index];
        Point3::new(bolt.x, bolt.y, BOLT_TOP_Z_M + NUT_HALF.z)
    }

    /// The route to `goal` at transit height, over a known obstacle when `detour_z_m` is set.
    pub(crate) fn route_to(&self, goal: Point3<f64>, detour_z_m: Option<f64>) -> Route {
        Route::via_transit_height(self.tcp, goal, detour_z_m.unwrap_or(self.config.transit_z_m).max(self.config.transit_z_m))
    }

    /// Starts closing the gripper: the fingers touch the nut under the tool, if there is one.
    pub(crate) fn begin_grasp(&mut self) {
        self.gripper_closed = true;
        let tcp = self.tcp;
        self.grasping = self.nuts.iter().position(|nut| nut.state == NutState::InContainer && (nut.position - tcp).norm() < 0.01);
    }

    /// Finishes closing the gripper: the touched nut is held.
    pub(crate) fn close_gripper(&mut self) -> Option<usize> {
        self.gripper_closed = true;
        let nut = self.grasping.take()?;
        self.nuts[nut].state = NutState::Held;
        self.held = Some(nut);
        self.nuts_picked += 1;
        self.carry_started_secs = Some(self.now());
        if self.faults_rng.chance(self.config.slip_probability_per_carry) {
            let at = self.now() + self.faults_rng.uniform(0.5, 2.0);
            self.pending_slip_secs.push(at);
        }
        Some(nut)
    }

    /// Opens the gripper over bolt `bolt`: the nut (if any) ends up on it; returns whether a
    /// nut was placed.
    pub(crate) fn release_on_bolt(&mut self, bolt: usize) -> bool {
        self.gripper_closed = false;
        self.carry_started_secs = None;
        if let Some(nut) = self.held.take() {
            self.nuts[nut].state = NutState::OnBolt(bolt);
            self.nuts[nut].position = self.bolt_place_point(bolt);
            true
        } else {
            self.empty_placements += 1;
            let message = format!("placed nothing on bolt_{bolt}: the gripper was empty");
            self.event(EventLevel::Warning, message);
            false
        }
    }

    /// Opens the gripper (after a detected drop, or an interrupted grasp).
    pub(crate) fn open_gripper(&mut self) {
        self.gripper_closed = false;
        self.grasping = None;
        self.carry_started_secs = None;
    }

    /// Where the last contact happened.
    pub(crate) fn contact_point(&self) -> Option<Point3<f64>> {
        self.contact_point
    }

    /// The direction of the last motion of the tool.
    pub(crate) fn last_motion(&self) -> Vector3<f64> {
        self.last_motion
    }

    /// How many bolts really carry a nut.
    pub fn bolts_with_nut(&self) -> usize {
        self.nuts.iter().filter(|nut| matches!(nut.state, NutState::OnBolt(_))).count()
    }

    fn drop_held_nut(&mut self) {
        let Some(nut) = self.held.take() else { return };
        self.nuts[nut].state = NutState::Dropped;
        self.nuts[nut].position = Point3::new(self.tcp.x + 0.03, self.tcp.y, NUT_HALF.z);
        self.nuts_dropped += 1;
        self.carry_started_secs = None;
        let message = format!("fault: {} slipped out of the gripper", self.nuts[nut].name);
        self.event(EventLevel::Warning, message);
    }

    fn inject_faults(&mut self) {
        let now = self.now();
        let dt = self.config.tick_period_secs;
        let faults = self.config.faults.clone();
        for fault in &faults {
            match *fault {
                Fault::NutSlip { at_secs } if at_secs <= now && at_secs > now - dt => {
                    self.pending_slip_secs.push(at_secs);
                }
                Fault::Obstacle { at_secs, center_m, half_size_m } if at_secs <= now && at_secs > now - dt => {
                    let center = Point3::from(center_m);
                    self.obstacle = Some(Aabb::new(center, Vector3::from(half_size_m)));
                    self.obstacle_start = Some(center);
                    self.event(EventLevel::Warning, format!("fault: an obstacle appeared at {center_m:?}"));
                }
                Fault::HandEnters { at_secs, duration_secs, reach_to_m } if at_secs <= now && at_secs > now - dt => {
                    self.hand_phase = HandPhase::Entering { leave_at_secs: at_secs + duration_secs, to: Point3::from(reach_to_m) };
                    self.event(EventLevel::Warning, "fault: a hand enters the workspace".to_owned());
                }
                _ => {}
            }
        }
        let carried_long_enough = self.carry_started_secs.is_some_and(|start| now - start >= 0.3) && self.last_motion.norm() > 0.0;
        if carried_long_enough && let Some(position) = self.pending_slip_secs.iter().position(|&at| at <= now) {
            self.pending_slip_secs.remove(position);
            self.drop_held_nut();
        }
    }

    fn move_hand(&mut self) {
        let dt = self.config.tick_period_secs;
        let speed = self.config.hand_speed_m_per_s;
        let rest = Point3::from(self.config.hand_rest_m);
        match self.hand_phase {
            HandPhase::Resting => {}
            HandPhase::Entering { leave_at_secs, to } => {
                self.hand = crate::geometry::step_towards(self.hand, to, speed, dt).0;
                if self.now() >= leave_at_secs {
                    self.hand_phase = HandPhase::Leaving;
                }
            }
            HandPhase::Leaving => {
                let (next, arrived) = crate::geometry::step_towards(self.hand, rest, speed, dt);
                self.hand = next;
                if arrived {
                    self.hand_phase = HandPhase::Resting;
                    self.event(EventLevel::Info, "the hand left the workspace".to_owned());
                }
            }
        }
    }

    /// Contact with the obstacle: penetration, pushing, and the contact torque.
    fn contact(&mut self) -> f64 {
        let Some(obstacle) = self.obstacle else { return 0.0 };
        let penetration = obstacle.inflated(TOOL_RADIUS_M).penetration(self.tcp);
        let mut torque = self.config.contact_stiffness_nm_per_m * penetration.min(CONTACT_COMPLIANCE_M);
        if penetration > 0.0 && self.penetration_m == 0.0 {
            self.contacts += 1;
            self.contact_point = Some(self.tcp);
            self.event(EventLevel::Warning, "collision: the tool touches the obstacle".to_owned());
        }
        if penetration > self.penetration_m + 1e-9 || penetration > CONTACT_COMPLIANCE_M {
            self.ticks_pushing_obstacle += 1;
        }
        if penetration > CONTACT_COMPLIANCE_M {
            // The arm keeps pushing: the obstacle slides along the tool's motion.
            let push = self.last_motion.normalize() * (penetration - CONTACT_COMPLIANCE_M);
            if push.iter().all(|v| v.is_finite()) {
                self.obstacle = Some(Aabb::new(obstacle.center + push, obstacle.half_size));
            }
            torque = self.config.contact_stiffness_nm_per_m * CONTACT_COMPLIANCE_M * 1.5;
        }
        self.penetration_m = penetration;
        torque
    }

    fn publish_torques(&mut self, contact_torque: f64) {
        let samples = self.samples_per_tick_count();
        let speed = self.last_motion.norm() / self.config.tick_period_secs;
        for _ in 0..samples {
            let grip = match (self.gripper_closed, self.held.is_some() || self.grasping.is_some()) {
                (true, true) => self.config.grip_torque_nm + 0.02 * speed,
                (true, false) => 0.05,
                (false, _) => 0.0,
            };
            self.gripper_torque.push(self.noise.normal(grip, self.config.gripper_noise_nm));
            self.joint_torque.push(self.noise.normal(contact_torque, self.config.joint_noise_nm));
        }
    }

    fn samples_per_tick_count(&self) -> u64 {
        crate::geometry::count_u64((self.config.torque_rate_hz * self.config.tick_period_secs).round().max(1.0))
    }

    fn protective_alarm(&mut self) {
        let distance = (self.tcp - self.hand).norm();
        self.min_separation_m = self.min_separation_m.min(distance);
        if distance < self.config.hand_alarm_distance_m && self.last_motion.norm() > 1e-6 {
            self.ticks_moving_near_hand += 1;
        }
    }
}

impl SafetyWorld for NutBoltCell {
    fn signal(&self, topic: &str) -> Option<&SignalStream> {
        match topic {
            "gripper_torque" => Some(&self.gripper_torque),
            "joint_torque_residual" => Some(&self.joint_torque),
            _ => None,
        }
    }

    fn samples_per_tick(&self, _topic: &str) -> u64 {
        self.samples_per_tick_count()
    }

    fn frame_position(&self, frame: &str) -> Option<Point3<f64>> {
        match frame {
            "tcp" => Some(self.tcp),
            "hand" => Some(self.hand),
            _ => None,
        }
    }

    fn frame_speed_m_per_s(&self, frame: &str) -> Option<f64> {
        match frame {
            "tcp" => Some(self.last_motion.norm() / self.config.tick_period_secs),
            "hand" => Some(0.0),
            _ => None,
        }
    }
}

impl Cell for NutBoltCell {
    type Config = NutBoltConfig;

    fn info() -> CellInfo {
        CellInfo {
            name: "nut_bolt",
            title: "Nut-and-bolt assembly with CBF safety nodes and injected faults",
            thesis: "§4.3.2, Fig 4.9–4.12",
            default_max_ticks: 20_000,
            reference_tree_json: include_str!("../../../../assets/trees/cells/nut_bolt_cbfbt.json"),
        }
    }

    fn new(config: &NutBoltConfig, seed: u64) -> Result<(Self, KnowledgeBase), CellError> {
        if !(config.tick_period_secs > 0.0 && config.tcp_speed_m_per_s > 0.0 && config.torque_rate_hz > 0.0) {
            return Err(CellError::Config { cell: "nut_bolt".into(), message: "tick period, speeds and rates must be positive".into() });
        }
        let mut kb = KnowledgeBase::new();
        kb.add_type("nut", None)?;
        kb.add_type("bolt", None)?;
        let mut nuts = Vec::new();
        let mut layout = SimRng::new(seed, "nut_bolt/layout");
        let jitter = config.nut_jitter_m.abs();
        for k in 0..config.nut_count {
            let (row, column) = (f64::from(k / 3), f64::from(k % 3));
            let (dx, dy) = (layout.uniform(-jitter, jitter), layout.uniform(-jitter, jitter));
            let position = Point3::new(0.41 + 0.04 * column + dx, -0.34 + 0.04 * row + dy, NUT_HALF.z);
            let name = format!("nut_{k}");
            kb.add_object(&name, Some("nut"))?;
            kb.assert_atom("available", &[&name]);
            kb.set_pose("pose", &[&name], crate::geometry::translation_pose(position));
            nuts.push(Nut { name, position, state: NutState::InContainer });
        }
        let bolts: Vec<Point3<f64>> = (0..config.bolt_count).map(|k| Point3::new(0.45, 0.2 + 0.06 * f64::from(k), 0.0)).collect();
        for k in 0..config.bolt_count {
            kb.add_object(&format!("bolt_{k}"), Some("bolt"))?;
        }
        kb.assert_atom("free", &[]);
        let capacity = crate::geometry::count(config.torque_rate_hz * 2.0);
        let home = Point3::new(0.35, 0.0, 0.3);
        let hand = Point3::from(config.hand_rest_m);
        let world = Self {
            config: config.clone(),
            noise: SimRng::new(seed, "nut_bolt/torque_noise"),
            faults_rng: SimRng::new(seed, "nut_bolt/faults"),
            tcp: home,
            previous_tcp: home,
            last_motion: Vector3::zeros(),
            nuts,
            bolts,
            held: None,
            gripper_closed: false,
            grasping: None,
            carry_started_secs: None,
            pending_slip_secs: Vec::new(),
            obstacle: None,
            obstacle_start: None,
            penetration_m: 0.0,
            contact_point: None,
            hand,
            hand_phase: HandPhase::Resting,
            gripper_torque: SignalStream::new(capacity),
            joint_torque: SignalStream::new(capacity),
            nuts_picked: 0,
            nuts_dropped: 0,
            empty_placements: 0,
            contacts: 0,
            ticks_pushing_obstacle: 0,
            ticks_moving_near_hand: 0,
            min_separation_m: f64::INFINITY,
            clock: SimClock::new(config.tick_period_secs),
        };
        Ok((world, kb))
    }

    fn behaviours() -> BehaviourCatalogue {
        BarrierLibrary::standard().catalogue(actions::catalogue(BehaviourCatalogue::new("the nut-and-bolt cell")))
    }

    fn registry() -> BehaviorRegistry<Self> {
        let mut registry = BehaviorRegistry::new();
        BarrierLibrary::standard().register(&mut registry);
        actions::register(&mut registry);
        registry
    }

    fn clock(&self) -> &SimClock {
        &self.clock
    }

    fn clock_mut(&mut self) -> &mut SimClock {
        &mut self.clock
    }

    fn step(&mut self, _kb: &mut KnowledgeBase) {
        self.clock.advance();
        self.last_motion = self.tcp - self.previous_tcp;
        self.previous_tcp = self.tcp;
        if let Some(nut) = self.held {
            self.nuts[nut].position = self.tcp;
        }
        self.inject_faults();
        self.move_hand();
        let contact_torque = self.contact();
        self.publish_torques(contact_torque);
        self.protective_alarm();
    }

    fn is_done(&self, kb: &KnowledgeBase) -> bool {
        let all_believed = (0..self.bolts.len()).all(|b| kb.holds("assembled", &[&format!("bolt_{b}")]));
        let nothing_left = self.held.is_none() && !self.nuts.iter().any(|nut| nut.state == NutState::InContainer);
        all_believed || nothing_left
    }

    fn metrics(&self) -> Vec<Metric> {
        let displacement = match (self.obstacle, self.obstacle_start) {
            (Some(now), Some(start)) => (now.center - start).norm(),
            _ => 0.0,
        };
        vec![
            Metric::new("bolts", self.bolts.len() as f64),
            Metric::new("bolts_with_nut", self.bolts_with_nut() as f64),
            Metric::new("empty_placements", f64::from(self.empty_placements)),
            Metric::new("nuts_picked", f64::from(self.nuts_picked)),
            Metric::new("nuts_dropped", f64::from(self.nuts_dropped)),
            Metric::new("collisions", f64::from(self.contacts)),
            Metric::new("ticks_pushing_obstacle", f64::from(self.ticks_pushing_obstacle)),
            Metric::new("obstacle_displacement_m", displacement),
            Metric::new("ticks_moving_near_hand", f64::from(self.ticks_moving_near_hand)),
            Metric::new("min_separation_m", if self.min_separation_m.is_finite() { self.min_separation_m } else { 0.0 }),
        ]
    }

    fn static_scene(&self, scene: &mut Scene) {
        scene.add_box("static/table", Point3::new(0.45, 0.0, -0.01), Vector3::new(0.35, 0.55, 0.01), colors::WOOD);
        scene.add_box("static/container", Point3::new(0.45, -0.3, 0.005), Vector3::new(0.07, 0.07, 0.005), colors::BLUE);
        for (k, bolt) in self.bolts.iter().enumerate() {
            scene.add_box(
                format!("static/bolt_{k}"),
                Point3::new(bolt.x, bolt.y, BOLT_TOP_Z_M / 2.0),
                Vector3::new(0.005, 0.005, BOLT_TOP_Z_M / 2.0),
                colors::STEEL,
            );
        }
        scene.add_box("static/robot_base", Point3::new(0.0, 0.0, 0.05), Vector3::new(0.08, 0.08, 0.05), colors::BELT_WHITE);
    }

    fn scene(&self, scene: &mut Scene) {
        scene.world_from_tcp = Some(crate::geometry::tool_down_pose(self.tcp));
        let shoulder = Point3::new(0.0, 0.0, 0.33);
        let elbow = Point3::new(0.5 * self.tcp.x, 0.5 * self.tcp.y, 0.55);
        scene.add_line(
            "robot/arm",
            vec![Point3::new(0.0, 0.0, 0.1), shoulder, elbow, self.tcp + Vector3::new(0.0, 0.0, 0.1)],
            0.03,
            colors::BELT_WHITE,
        );
        let gripper_color = if self.gripper_closed { colors::TOOL } else { colors::STEEL };
        scene.add_box("robot/gripper", self.tcp + Vector3::new(0.0, 0.0, 0.05), Vector3::new(0.01, 0.04, 0.04), gripper_color);
        for nut in &self.nuts {
            let color = if nut.state == NutState::Dropped { colors::RED } else { colors::STEEL };
            scene.add_box(format!("objects/{}", nut.name), nut.position, NUT_HALF, color);
        }
        if let Some(obstacle) = self.obstacle {
            scene.add_box("objects/obstacle", obstacle.center, obstacle.half_size, colors::OBSTACLE);
        }
        scene.add_point("human/hand", self.hand, 0.04, colors::HUMAN, Some("hand".to_owned()));
        let rest = Point3::from(self.config.hand_rest_m) + Vector3::new(0.35, 0.0, 0.1);
        scene.add_line("human/forearm", vec![rest, self.hand], 0.03, colors::HUMAN);
        scene.add_signal("gripper_torque_nm", self.gripper_torque.latest().unwrap_or(0.0));
        scene.add_signal("joint_torque_residual_nm", self.joint_torque.latest().unwrap_or(0.0));
        scene.add_signal("separation_m", (self.tcp - self.hand).norm());
    }
}
