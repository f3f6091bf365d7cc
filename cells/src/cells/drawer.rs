//! Opening a drawer by teleoperation (thesis §6.4.1's example of an SCT): approach the handle
//! along a line, align the gripper with one of the handle's two grasp poses, then pull
//! parallel to the horizon. A simulated operator ([`crate::operator::Hand`]) drives the TCP with
//! a 6-D device; the PHAST tree `drawer_phast.json` constrains the input per phase
//! (`project_to(handle)`, `restrict_axes(rx ry rz)`, `restrict_axes(x)`), the baseline
//! `drawer_direct.json` passes it through (𝓘).
//!
//! The world: the drawer slides along −x (towards the robot); its handle starts at
//! `handle_m`, and the grasp pose points the gripper's z axis along +x (a 180° roll about it
//! grasps as well). The gripper closes by itself when the TCP is within `grasp_distance_m` of
//! the handle and `grasp_tolerance_deg` of a grasp pose. The drawer front stops the TCP; reaching
//! it beside the handle (farther than the grasp distance) is a **handle miss**, bumping into the
//! handle a **front hit**, and the grip slipping while pulling (the TCP more than
//! `slip_distance_m` off the rail or `slip_tolerance_deg` off the grasp pose) a handle miss too. The task is done when the drawer
//! is `target_open_m` open.
//!
//! The KB holds `(pose tcp)`, `(pose handle)`, `(misalignment tcp)` (degrees to the nearer grasp
//! pose), `(opened drawer)` (m) and `(grasped)`.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use umbra_engine::exec::{BehaviorRegistry, BehaviourCatalogue};
use umbra_engine::kb::KnowledgeBase;
use umbra_engine::phast::scan::{ScanLibrary, ScanState, ScanTick, ScanWorld, Twist};
use umbra_engine::phast::{SharedControlWorld, register_scans, with_scans};

use crate::cell::{Cell, CellError, CellInfo, EventLevel, Metric, SimClock, Tally};
use crate::operator::{Hand, OperatorModel};
use crate::random::SimRng;
use crate::scene::{Scene, colors};

/// Configuration of the drawer cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DrawerConfig {
    /// Simulation step (the input device's rate).
    pub tick_period_secs: f64,
    /// The handle of the closed drawer.
    pub handle_m: [f64; 3],
    /// The TCP starts this far from the handle (in a random direction towards the robot).
    pub start_distance_m: f64,
    /// The TCP starts up to this far off a grasp pose (random axis).
    pub start_misalignment_deg: f64,
    /// How far the drawer must open.
    pub target_open_m: f64,
    /// The gripper closes within this distance of the handle …
    pub grasp_distance_m: f64,
    /// … and this angle of a grasp pose.
    pub grasp_tolerance_deg: f64,
    /// While pulling the grip slips beyond this distance off the rail …
    pub slip_distance_m: f64,
    /// … or this angle off the grasp pose.
    pub slip_tolerance_deg: f64,
    /// The operator's top speed and their gain towards the goal (1/s).
    pub operator_speed_m_per_s: f64,
    /// Proportional gain of the operator's intention towards the goal position (1/s).
    pub operator_gain_per_s: f64,
    /// The operator's top turning rate (deg/s).
    pub operator_turn_deg_per_s: f64,
    /// How fast the operator pulls the drawer (m/s).
    pub pull_speed_m_per_s: f64,
    /// The simulated operator's hand.
    pub operator: OperatorModel,
}

impl Default for DrawerConfig {
    fn default() -> Self {
        Self {
            tick_period_secs: 0.02,
            handle_m: [0.55, 0.0, 0.3],
            start_distance_m: 0.45,
            start_misalignment_deg: 35.0,
            target_open_m: 0.25,
            grasp_distance_m: 0.01,
            grasp_tolerance_deg: 8.0,
            slip_distance_m: 0.02,
            slip_tolerance_deg: 20.0,
            operator_speed_m_per_s: 0.15,
            operator_gain_per_s: 1.5,
            operator_turn_deg_per_s: 30.0,
            pull_speed_m_per_s: 0.1,
            operator: OperatorModel::default(),
        }
    }
}

/// The drawer cell's world.
#[derive(Clone, Debug)]
pub struct DrawerCell {
    config: DrawerConfig,
    hand: Hand,
    world_from_tcp: Isometry3<f64>,
    start_m: Point3<f64>,
    opened_m: f64,
    grasped: bool,
    /// While grasped: the TCP and the opening when the gripper closed.
    grip: Option<(Point3<f64>, f64)>,
    finished: bool,
    touching_front: bool,
    command: Twist,
    scan: ScanTick,
    handle_misses: u32,
    front_hits: u32,
    /// The TCP's distance from the ideal path, per tick (m).
    deviation_m: Tally,
    /// The grip's misalignment while pulling, per tick (degrees).
    pull_error_deg: Tally,
    trail: Vec<Point3<f64>>,
    clock: SimClock,
}

/// The pull direction: towards the robot.
fn pull_direction() -> Vector3<f64> {
    -Vector3::x()
}

/// The grasp pose's orientation: the gripper's z axis along +x.
fn grasp_rotation() -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), &Vector3::x()).unwrap_or_else(UnitQuaternion::identity)
}

impl DrawerCell {
    fn now(&self) -> f64 {
        self.clock.now_secs()
    }

    /// The handle now (it moves with the drawer).
    pub fn handle(&self) -> Point3<f64> {
        Point3::from(self.config.handle_m) + pull_direction() * self.opened_m
    }

    fn tcp(&self) -> Point3<f64> {
        Point3::from(self.world_from_tcp.translation.vector)
    }

    /// Degrees from the TCP's orientation to the nearer of the handle's two grasp poses.
    pub fn misalignment_deg(&self) -> f64 {
        self.world_from_tcp.rotation.angle_to(&self.nearer_grasp()).to_degrees()
    }

    /// The grasp pose nearer to the TCP's orientation.
    fn nearer_grasp(&self) -> UnitQuaternion<f64> {
        let grasp = grasp_rotation();
        let flipped = grasp * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
        let rotation = self.world_from_tcp.rotation;
        if rotation.angle_to(&grasp) <= rotation.angle_to(&flipped) { grasp } else { flipped }
    }

    /// The ideal path: straight from the start to the handle, then along the rail.
    fn deviation_m(&self) -> f64 {
        let closed = Point3::from(self.config.handle_m);
        let open = closed + pull_direction() * self.config.target_open_m;
        distance_to_segment(self.tcp(), self.start_m, closed).min(distance_to_segment(self.tcp(), closed, open))
    }

    /// The operator's intention: to the handle while turning to the nearer grasp pose; once
    /// grasped, pull along the rail keeping the grasp.
    fn intention(&self) -> Twist {
        let turn = {
            let error = (self.nearer_grasp() * self.world_from_tcp.rotation.inverse()).scaled_axis();
            let limit = self.config.operator_turn_deg_per_s.to_radians();
            let wanted = error * self.config.operator_gain_per_s * 2.0;
            if wanted.norm() > limit { wanted.normalize() * limit } else { wanted }
        };
        if self.finished {
            return Twist::zero();
        }
        if self.grasped {
            return Twist::new(pull_direction() * self.config.pull_speed_m_per_s, turn);
        }
        let error = self.handle() - self.tcp();
        let speed = (self.config.operator_gain_per_s * error.norm()).min(self.config.operator_speed_m_per_s);
        Twist::new(error.try_normalize(1e-9).map_or_else(Vector3::zeros, |direction| direction * speed), turn)
    }

    /// Moves the TCP to `pose`: into the drawer front it stops; grasped, the drawer follows
    /// along the rail and the grip may slip.
    fn move_tcp(&mut self, mut pose: Isometry3<f64>) {
        let front_x = self.handle().x + 0.01;
        let touching = !self.grasped && pose.translation.vector.x > front_x;
        if touching {
            pose.translation.vector.x = front_x;
            if !self.touching_front {
                let lateral = (pose.translation.vector.yz() - self.handle().coords.yz()).norm();
                if lateral > self.config.grasp_distance_m {
                    self.handle_misses += 1;
                    self.clock.event(
                        EventLevel::Warning,
                        format!("the gripper reached the drawer front {:.0} mm beside the handle", 1000.0 * lateral),
                    );
                } else {
                    self.front_hits += 1;
                    self.clock.event(EventLevel::Warning, "the gripper bumped into the handle".to_owned());
                }
            }
        }
        // One contact until the TCP backs off by a centimetre (noise at the front is not a new one).
        self.touching_front = touching || (self.touching_front && pose.translation.vector.x > front_x - 0.01);
        self.world_from_tcp = pose;
        if let Some((tcp_at_grasp, opened_at_grasp)) = self.grip {
            // The handle moves with the TCP along the rail; off the rail the grip strains.
            let moved = self.tcp() - tcp_at_grasp;
            let along = moved.dot(&pull_direction());
            self.opened_m = (opened_at_grasp + along).clamp(0.0, 0.4);
            let off_rail = (moved - pull_direction() * along).norm();
            if off_rail > self.config.slip_distance_m || self.misalignment_deg() > self.config.slip_tolerance_deg {
                self.grip = None;
                self.grasped = false;
                self.handle_misses += 1;
                self.clock.event(EventLevel::Warning, format!("the grip slipped off the handle at {:.3} m open", self.opened_m));
            }
        }
    }

    fn update_grasp(&mut self) {
        let near = (self.tcp() - self.handle()).norm() <= self.config.grasp_distance_m;
        if near && !self.grasped && !self.finished && self.misalignment_deg() <= self.config.grasp_tolerance_deg {
            self.grasped = true;
            self.grip = Some((self.tcp(), self.opened_m));
            self.clock.event(EventLevel::Info, "grasped the handle".to_owned());
        }
        if !self.finished && self.opened_m >= self.config.target_open_m {
            self.finished = true;
            self.grasped = false;
            self.grip = None;
            self.clock.event(EventLevel::Info, format!("the drawer is {:.2} m open", self.opened_m));
        }
    }

    fn perceive(&self, kb: &mut KnowledgeBase) {
        kb.set_pose("pose", &["tcp"], crate::geometry::translation_pose(self.tcp()));
        kb.set_pose("pose", &["handle"], crate::geometry::translation_pose(self.handle()));
        let _ = kb.set_fluent("misalignment", &["tcp"], self.misalignment_deg());
        let _ = kb.set_fluent("opened", &["drawer"], self.opened_m);
        if self.grasped { kb.assert_atom("grasped", &[]) } else { kb.retract_atom("grasped", &[]) }
    }
}

fn distance_to_segment(point: Point3<f64>, from: Point3<f64>, to: Point3<f64>) -> f64 {
    let along = to - from;
    let t = if along.norm_squared() > 0.0 { ((point - from).dot(&along) / along.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
    (point - (from + along * t)).norm()
}

impl Cell for DrawerCell {
    type Config = DrawerConfig;

    fn info() -> CellInfo {
        CellInfo {
            name: "drawer",
            title: "Opening a drawer by teleoperation with a PHAST shared-control tree",
            thesis: "§6.4.1 (the SCT example of Quere et al. 2020)",
            default_max_ticks: 2_000,
            reference_tree_json: include_str!("../../../assets/trees/cells/drawer_phast.json"),
        }
    }

    fn new(config: &DrawerConfig, seed: u64) -> Result<(Self, KnowledgeBase), CellError> {
        let config_error = |message: String| CellError::Config { cell: "drawer".into(), message };
        if !(config.tick_period_secs > 0.0 && config.target_open_m > 0.0 && config.start_distance_m > config.grasp_distance_m) {
            return Err(config_error("tick period and target must be positive, the start farther than the grasp distance".into()));
        }
        if let Some(problem) = config.operator.problem(config.tick_period_secs) {
            return Err(config_error(problem));
        }
        let mut rng = SimRng::new(seed, "drawer/start");
        let handle = Point3::from(config.handle_m);
        // A start in front of the drawer: towards the robot, up to 40° off the rail.
        let yaw = rng.uniform(-0.7, 0.7);
        let pitch = rng.uniform(-0.4, 0.4);
        let direction = Vector3::new(-yaw.cos() * pitch.cos(), yaw.sin() * pitch.cos(), pitch.sin());
        let start = handle + direction * config.start_distance_m;
        let axis = nalgebra::Unit::new_normalize(Vector3::new(rng.normal(0.0, 1.0), rng.normal(0.0, 1.0), rng.normal(0.0, 1.0)));
        let off = UnitQuaternion::from_axis_angle(&axis, config.start_misalignment_deg.to_radians() * rng.uniform(0.5, 1.0));
        let world_from_tcp = Isometry3::from_parts(Translation3::from(start.coords), off * grasp_rotation());
        let mut kb = KnowledgeBase::new();
        for object in ["tcp", "handle", "drawer"] {
            kb.add_object(object, None)?;
        }
        let world = Self {
            hand: Hand::new(&config.operator, config.tick_period_secs, seed, "drawer/operator"),
            config: config.clone(),
            world_from_tcp,
            start_m: start,
            opened_m: 0.0,
            grasped: false,
            grip: None,
            finished: false,
            touching_front: false,
            command: Twist::zero(),
            scan: ScanTick::begin(world_from_tcp, Twist::zero(), config.tick_period_secs),
            handle_misses: 0,
            front_hits: 0,
            deviation_m: Tally::default(),
            pull_error_deg: Tally::default(),
            trail: Vec::new(),
            clock: SimClock::new(config.tick_period_secs),
        };
        world.perceive(&mut kb);
        Ok((world, kb))
    }

    fn registry() -> BehaviorRegistry<Self> {
        let mut registry = BehaviorRegistry::new();
        register_scans(&mut registry, &ScanLibrary::new());
        registry
    }

    fn behaviours() -> BehaviourCatalogue {
        with_scans(BehaviourCatalogue::new("the drawer cell"))
    }

    fn clock(&self) -> &SimClock {
        &self.clock
    }

    fn clock_mut(&mut self) -> &mut SimClock {
        &mut self.clock
    }

    fn step(&mut self, kb: &mut KnowledgeBase) {
        self.clock.advance();
        if let Some(pose) = self.scan.end() {
            self.move_tcp(pose);
        }
        self.update_grasp();
        let deviation = self.deviation_m();
        self.deviation_m.add(deviation);
        if self.grasped {
            let error = self.misalignment_deg();
            self.pull_error_deg.add(error);
        }
        if self.clock.steps().is_multiple_of(5) {
            self.trail.push(self.tcp());
        }
        let intention = self.intention();
        self.command = if self.finished { Twist::zero() } else { self.hand.command(intention, self.now()) };
        self.scan = ScanTick::begin(self.world_from_tcp, self.command, self.config.tick_period_secs);
        self.perceive(kb);
    }

    fn is_done(&self, _kb: &KnowledgeBase) -> bool {
        self.finished
    }

    fn metrics(&self) -> Vec<Metric> {
        vec![
            Metric::new("opened_m", self.opened_m),
            Metric::new("time_s", self.now()),
            Metric::new("path_deviation_mean_mm", 1000.0 * self.deviation_m.mean()),
            Metric::new("path_deviation_max_mm", 1000.0 * self.deviation_m.max()),
            Metric::new("pull_misalignment_mean_deg", self.pull_error_deg.mean()),
            Metric::new("pull_misalignment_max_deg", self.pull_error_deg.max()),
            Metric::new("handle_misses", f64::from(self.handle_misses)),
            Metric::new("front_hits", f64::from(self.front_hits)),
        ]
    }

    fn static_scene(&self, scene: &mut Scene) {
        let closed = Point3::from(self.config.handle_m);
        scene.add_box(
            "static/cabinet",
            Point3::new(closed.x + 0.23, closed.y, closed.z - 0.05),
            Vector3::new(0.2, 0.3, 0.25),
            colors::WOOD,
        );
        let open = closed + pull_direction() * self.config.target_open_m;
        scene.add_line("static/ideal_path", vec![self.start_m, closed, open], 0.002, colors::WINDOW_GREEN);
    }

    fn scene(&self, scene: &mut Scene) {
        scene.world_from_tcp = Some(self.world_from_tcp);
        let front = self.handle() + Vector3::new(0.02 + 0.01, 0.0, -0.05);
        scene.add_box("objects/drawer_front", front, Vector3::new(0.01, 0.25, 0.1), colors::STEEL);
        scene.add_point(
            "objects/handle",
            self.handle(),
            0.012,
            if self.grasped { colors::GREEN } else { colors::TOOL },
            Some("handle".into()),
        );
        if self.trail.len() > 1 {
            scene.add_line("objects/tcp_trail", self.trail.clone(), 0.002, colors::RED);
        }
        scene.add_line("human/command", vec![self.tcp(), self.tcp() + self.command.linear_m_per_s], 0.004, colors::HUMAN);
        scene.add_signal("distance_to_handle_m", (self.tcp() - self.handle()).norm());
        scene.add_signal("misalignment_deg", self.misalignment_deg());
        scene.add_signal("opened_m", self.opened_m);
    }
}

/// The scene the SCANs see: the handle (`handle`) and the rail's direction (`rail`).
impl ScanWorld for DrawerCell {
    fn point(&self, name: &str) -> Option<Point3<f64>> {
        (name == "handle").then(|| self.handle())
    }

    fn axis(&self, name: &str) -> Option<Vector3<f64>> {
        (name == "rail").then(pull_direction)
    }
}

impl SharedControlWorld for DrawerCell {
    fn scan_state(&self) -> ScanState {
        self.scan.state()
    }

    fn set_scan_state(&mut self, state: ScanState) {
        self.scan.set(state);
    }
}
