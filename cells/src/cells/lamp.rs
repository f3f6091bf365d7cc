//! Desk-lamp assembly (thesis §6.2.5, Fig 6.2, Table 6.1): the robot picks the lamp-body parts
//! P1–P4 from their locations l1–l4 and places them on the assembly fixture.
//!
//! Behaviours follow the PDDL models of `assets/domains/lamp.pddl`: `pick(o, l)` requires
//! `(free)` and `(at o l)` and makes `(holding o)` true and `(at o l)`, `(free)` false;
//! `place(o, l)` requires `(holding o)` and makes `(free)`, `(at o l)` true and `(holding o)`
//! false. Both are durative: the end effector travels at its speed to the part's current pose
//! (or the location's), then grasps or releases.
//!
//! Parts can be moved at run time ([`LampCell::move_part`], or the `moves` schedule of the
//! configuration): a part is moved together with its location (its tray), so the symbolic
//! state stays and the geometry — the travel costs a dynamic sequence would optimise — changes.
//! A pick that is travelling to a part that moves re-targets on the next tick.
//!
//! For evaluations the layout can be random (`random_layout`: l1–l4 uniform over the tray
//! area, seeded) and parts can be moved by a seeded disturbance (`random_moves` moves at
//! uniform times in `random_move_window_secs` to uniform positions of the tray area; a part in
//! the gripper or on the fixture is not moved). Dynamic Sequence Nodes see the robot through
//! [`LampMotion`]: the end-effector is the tool centre point and paths go over the transit
//! height, as the robot moves. Perception also keeps `(nearer a b)` — part `a` is nearer the
//! robot's home than part `b` — for condition-guarded designs like the thesis's Fig 6.4.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use umbra_engine::Status;
use umbra_engine::exec::{ActionBehavior, BehaviorRegistry, BehaviourCatalogue, BehaviourKind, LeafContext};
use umbra_engine::kb::KnowledgeBase;

use crate::cell::{Cell, CellError, CellInfo, EventLevel, Metric, SimClock};
use crate::geometry::{Route, translation_pose};
use crate::scene::{Scene, colors};

/// The parts, in the order of Fig 6.2.
pub const PARTS: [&str; 4] = ["p1", "p2", "p3", "p4"];
const PART_HALF: [Vector3<f64>; 4] =
    [Vector3::new(0.06, 0.06, 0.015), Vector3::new(0.015, 0.015, 0.1), Vector3::new(0.015, 0.015, 0.08), Vector3::new(0.05, 0.03, 0.03)];

/// The index of part `name` in [`PARTS`] (case-insensitive).
fn part_index(name: &str) -> Option<usize> {
    PARTS.iter().position(|p| p.eq_ignore_ascii_case(name))
}

/// A scheduled run-time move of a part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartMove {
    /// When.
    pub at_secs: f64,
    /// Which part (`p1`…`p4`).
    pub part: String,
    /// Where to (metres).
    pub to_m: [f64; 3],
}

/// Configuration of the desk-lamp cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LampConfig {
    /// Simulation step.
    pub tick_period_secs: f64,
    /// End-effector speed.
    pub tcp_speed_m_per_s: f64,
    /// Height of transfer moves.
    pub transit_z_m: f64,
    /// Gripper closing time.
    pub grasp_secs: f64,
    /// Release time.
    pub release_secs: f64,
    /// Positions of l1–l4.
    pub locations_m: [[f64; 3]; 4],
    /// Position of the fixture.
    pub fixture_m: [f64; 3],
    /// Run-time moves of parts.
    pub moves: Vec<PartMove>,
    /// How far (seeded, uniform per axis) the worker who filled the trays put each part off its
    /// location's centre.
    pub placement_jitter_m: f64,
    /// Put l1–l4 at seeded uniform positions of the tray area instead of `locations_m`.
    pub random_layout: bool,
    /// How many seeded run-time moves of parts (to uniform positions of the tray area).
    pub random_moves: u32,
    /// When the seeded moves happen (uniform), seconds.
    pub random_move_window_secs: [f64; 2],
}

/// The tray area parts lie in when the layout or the moves are random: `[x_min, x_max]`,
/// `[y_min, y_max]` in metres.
pub const TRAY_AREA_M: [[f64; 2]; 2] = [[0.25, 0.95], [-0.65, -0.1]];
/// Where the robot's tool waits before the first pick (metres).
pub const HOME_M: [f64; 2] = [0.5, 0.0];

impl Default for LampConfig {
    fn default() -> Self {
        Self {
            tick_period_secs: 0.02,
            tcp_speed_m_per_s: 0.3,
            transit_z_m: 0.3,
            grasp_secs: 0.4,
            release_secs: 0.4,
            locations_m: [[0.35, -0.45, 0.0], [0.5, -0.45, 0.0], [0.65, -0.45, 0.0], [0.8, -0.45, 0.0]],
            fixture_m: [0.6, 0.3, 0.0],
            moves: vec![PartMove { at_secs: 8.0, part: "p3".to_owned(), to_m: [0.9, -0.1, 0.0] }],
            placement_jitter_m: 0.01,
            random_layout: false,
            random_moves: 0,
            random_move_window_secs: [2.0, 20.0],
        }
    }
}

/// The desk-lamp cell's world.
#[derive(Clone, Debug)]
pub struct LampCell {
    config: LampConfig,
    tcp: Point3<f64>,
    parts: [Point3<f64>; 4],
    locations: [Point3<f64>; 4],
    fixture: Point3<f64>,
    held: Option<usize>,
    on_fixture: [bool; 4],
    pending_kb_updates: Vec<usize>,
    travel_m: f64,
    /// Simulated time and the world's events.
    clock: SimClock,
}

impl LampCell {
    fn now(&self) -> f64 {
        self.clock.now_secs()
    }

    /// The part positions (ground truth).
    pub fn part_positions(&self) -> [Point3<f64>; 4] {
        self.parts
    }

    /// Moves `part` (and the location it sits at) to `to` between ticks; perception updates the
    /// knowledge base at the next step. A held part or one on the fixture cannot be moved.
    pub fn move_part(&mut self, part: &str, to: Point3<f64>) -> Result<(), String> {
        let Some(index) = part_index(part) else {
            return Err(format!("unknown part `{part}`; expected p1, p2, p3 or p4"));
        };
        if self.held == Some(index) || self.on_fixture[index] {
            return Err(format!("{part} is in the gripper or already assembled"));
        }
        let position = Point3::new(to.x, to.y, PART_HALF[index].z);
        if let Some(location) = self.locations.iter().position(|l| (l.xy() - self.parts[index].xy()).norm() < 1e-6) {
            self.locations[location] = Point3::new(to.x, to.y, 0.0);
        }
        self.parts[index] = position;
        self.pending_kb_updates.push(index);
        self.clock.event(EventLevel::Warning, format!("{part} moved to {to}"));
        Ok(())
    }

    fn location_index(name: &str) -> Option<usize> {
        name.strip_prefix('l').and_then(|n| n.parse::<usize>().ok()).filter(|n| (1..=4).contains(n)).map(|n| n - 1)
    }

    fn location_point(&self, name: &str, part: usize) -> Option<Point3<f64>> {
        if name == "fixture" {
            // Parts are put side by side on the fixture, in part order.
            return Some(Point3::new(self.fixture.x - 0.09 + 0.06 * part as f64, self.fixture.y, PART_HALF[part].z));
        }
        Self::location_index(name).map(|l| Point3::new(self.locations[l].x, self.locations[l].y, PART_HALF[part].z))
    }

    fn perceive(&mut self, kb: &mut KnowledgeBase) {
        let moved = !self.pending_kb_updates.is_empty();
        for index in std::mem::take(&mut self.pending_kb_updates) {
            kb.set_pose("pose", &[PARTS[index]], translation_pose(self.parts[index]));
            for (l, location) in self.locations.iter().enumerate() {
                kb.set_pose("pose", &[&format!("l{}", l + 1)], translation_pose(*location));
            }
        }
        if moved {
            set_nearer(kb, &self.parts);
        }
    }

    /// The tool centre point (ground truth).
    pub fn tcp(&self) -> Point3<f64> {
        self.tcp
    }
}

/// `(nearer a b)` for every pair of parts, by horizontal distance from [`HOME_M`].
fn set_nearer(kb: &mut KnowledgeBase, parts: &[Point3<f64>; 4]) {
    let home = nalgebra::Point2::from(HOME_M);
    for (a, first) in parts.iter().enumerate() {
        for (b, second) in parts.iter().enumerate() {
            if a != b {
                kb.set_atom("nearer", &[PARTS[a], PARTS[b]], (first.xy() - home).norm() < (second.xy() - home).norm());
            }
        }
    }
}

/// Dynamic Sequence Nodes' view of the lamp robot: the tool centre point, and paths over the
/// transit height ([`Route::via_transit_height`]).
pub struct LampMotion;

impl umbra_engine::dsn::weigh::MotionModel<LampCell> for LampMotion {
    fn end_effector_m(&self, world: &LampCell, _kb: &KnowledgeBase) -> Option<Point3<f64>> {
        Some(world.tcp)
    }

    fn path_length_m(&self, world: &LampCell, from: Point3<f64>, to: Point3<f64>) -> f64 {
        Route::transit_length(from, to, world.config.transit_z_m)
    }

    /// Where `pick` and `place` really go: above the part as perceived, above its fixture slot.
    fn target_m(&self, world: &LampCell, kb: &KnowledgeBase, call: &umbra_engine::tree::LeafCall) -> Option<Point3<f64>> {
        let [part, location] = call.args.as_slice() else { return None };
        let index = part_index(part)?;
        let point = match call.name.as_str() {
            "pick" => Point3::from(kb.pose("pose", &[PARTS[index]])?.translation.vector),
            "place" => world.location_point(location, index)?,
            _ => return None,
        };
        Some(Point3::new(point.x, point.y, point.z + PART_HALF[index].z))
    }
}

impl Cell for LampCell {
    type Config = LampConfig;

    fn info() -> CellInfo {
        CellInfo {
            name: "lamp",
            title: "Desk-lamp assembly: parts P1–P4 from l1–l4 to the fixture",
            thesis: "§6.2.5, Fig 6.2, Table 6.1",
            default_max_ticks: 10_000,
            reference_tree_json: include_str!("../../../assets/trees/cells/lamp.json"),
        }
    }

    fn new(config: &LampConfig, seed: u64) -> Result<(Self, KnowledgeBase), CellError> {
        if !(config.tick_period_secs > 0.0 && config.tcp_speed_m_per_s > 0.0) {
            return Err(CellError::Config { cell: "lamp".into(), message: "tick period and speed must be positive".into() });
        }
        let mut kb = KnowledgeBase::new();
        kb.add_type("part", None)?;
        kb.add_type("location", None)?;
        let mut rng = crate::random::SimRng::new(seed, "lamp/placement");
        let jitter = config.placement_jitter_m.abs();
        let [[x_min, x_max], [y_min, y_max]] = TRAY_AREA_M;
        let mut layout = crate::random::SimRng::new(seed, "lamp/layout");
        let centres = if config.random_layout {
            std::array::from_fn(|_| [layout.uniform(x_min, x_max), layout.uniform(y_min, y_max), 0.0])
        } else {
            config.locations_m
        };
        let locations = centres.map(|l| Point3::new(l[0] + rng.uniform(-jitter, jitter), l[1] + rng.uniform(-jitter, jitter), l[2]));
        let parts: [Point3<f64>; 4] = std::array::from_fn(|i| Point3::new(locations[i].x, locations[i].y, PART_HALF[i].z));
        for (i, part) in PARTS.iter().enumerate() {
            let location = format!("l{}", i + 1);
            kb.add_object(part, Some("part"))?;
            kb.add_object(&location, Some("location"))?;
            kb.assert_atom("at", &[part, &location]);
            kb.set_pose("pose", &[part], translation_pose(parts[i]));
            kb.set_pose("pose", &[&location], translation_pose(locations[i]));
        }
        kb.add_object("fixture", Some("location"))?;
        kb.set_pose("pose", &["fixture"], translation_pose(Point3::from(config.fixture_m)));
        kb.assert_atom("free", &[]);
        set_nearer(&mut kb, &parts);
        let mut moves = config.moves.clone();
        let mut disturbance = crate::random::SimRng::new(seed, "lamp/disturbance");
        for _ in 0..config.random_moves {
            let at_secs = disturbance.in_range(config.random_move_window_secs);
            let part = PARTS[disturbance.index(PARTS.len())].to_owned();
            let to_m = [disturbance.uniform(x_min, x_max), disturbance.uniform(y_min, y_max), 0.0];
            moves.push(PartMove { at_secs, part, to_m });
        }
        let world = Self {
            config: LampConfig { moves, ..config.clone() },
            tcp: Point3::new(HOME_M[0], HOME_M[1], config.transit_z_m),
            parts,
            locations,
            fixture: Point3::from(config.fixture_m),
            held: None,
            on_fixture: [false; 4],
            pending_kb_updates: Vec::new(),
            travel_m: 0.0,
            clock: SimClock::new(config.tick_period_secs),
        };
        Ok((world, kb))
    }

    fn behaviours() -> BehaviourCatalogue {
        BehaviourCatalogue::new("the lamp cell")
            .with(BehaviourKind::Action, "pick", &["part", "location"], "picks part p1–p4 at location l1–l4 or the fixture")
            .with(BehaviourKind::Action, "place", &["part", "location"], "places the held part at l1–l4 or on the fixture")
    }

    fn registry() -> BehaviorRegistry<Self> {
        let mut registry = BehaviorRegistry::new();
        registry.set_motion_model(LampMotion);
        for (name, picking) in [("pick", true), ("place", false)] {
            registry.register_action(name, move |call| {
                let [part, location] = call.args.as_slice() else { return Err(format!("{name}(o, l) takes a part and a location")) };
                let Some(part) = part_index(part) else {
                    return Err(format!("unknown part `{part}`; expected p1, p2, p3 or p4"));
                };
                if location != "fixture" && LampCell::location_index(location).is_none() {
                    return Err(format!("unknown location `{location}`; expected l1–l4 or fixture"));
                }
                Ok(Box::new(Transfer { picking, part, location: location.to_lowercase(), route: None, dwell_ticks: 0 })
                    as Box<dyn ActionBehavior<Self>>)
            });
        }
        registry
    }

    fn clock(&self) -> &SimClock {
        &self.clock
    }

    fn clock_mut(&mut self) -> &mut SimClock {
        &mut self.clock
    }

    fn step(&mut self, kb: &mut KnowledgeBase) {
        self.clock.advance();
        let (now, dt) = (self.now(), self.config.tick_period_secs);
        let due: Vec<PartMove> = self.config.moves.iter().filter(|m| m.at_secs <= now && m.at_secs > now - dt).cloned().collect();
        for scheduled in due {
            if let Err(message) = self.move_part(&scheduled.part, Point3::from(scheduled.to_m)) {
                self.clock.event(EventLevel::Warning, format!("scheduled move skipped: {message}"));
            }
        }
        self.perceive(kb);
    }

    fn is_done(&self, kb: &KnowledgeBase) -> bool {
        PARTS.iter().all(|part| kb.holds("at", &[part, "fixture"])) && kb.holds("free", &[])
    }

    fn metrics(&self) -> Vec<Metric> {
        vec![
            Metric::new("parts_assembled", self.on_fixture.iter().filter(|&&on| on).count() as f64),
            Metric::new("travel_m", self.travel_m),
            Metric::new("assembly_time_s", self.now()),
        ]
    }

    fn static_scene(&self, scene: &mut Scene) {
        scene.add_box("static/table", Point3::new(0.55, -0.05, -0.01), Vector3::new(0.5, 0.55, 0.01), colors::WOOD);
        scene.add_box("static/fixture", Point3::new(self.fixture.x, self.fixture.y, 0.002), Vector3::new(0.09, 0.09, 0.002), colors::STEEL);
    }

    fn scene(&self, scene: &mut Scene) {
        scene.world_from_tcp = Some(crate::geometry::tool_down_pose(self.tcp));
        scene.add_line(
            "robot/arm",
            vec![Point3::new(0.5, 0.0, 0.0), Point3::new(0.5, 0.0, 0.5), self.tcp + Vector3::new(0.0, 0.0, 0.08)],
            0.03,
            colors::BELT_WHITE,
        );
        scene.add_box("robot/gripper", self.tcp + Vector3::new(0.0, 0.0, 0.04), Vector3::new(0.01, 0.04, 0.04), colors::TOOL);
        let palette = [colors::BLUE, colors::STEEL, colors::GREEN, colors::RED];
        for (i, part) in PARTS.iter().enumerate() {
            scene.items.push(crate::scene::SceneItem {
                path: format!("objects/{part}"),
                shape: crate::scene::Shape::Box {
                    center: self.parts[i],
                    half_size: PART_HALF[i],
                    rotation: nalgebra::UnitQuaternion::identity(),
                },
                color: palette[i],
                label: Some(part.to_uppercase()),
            });
        }
        for (l, location) in self.locations.iter().enumerate() {
            scene.add_point(format!("objects/l{}", l + 1), *location, 0.01, colors::WINDOW_YELLOW, Some(format!("l{}", l + 1)));
        }
    }
}

/// `pick(o, l)` and `place(o, l)` with the models of Table 6.1.
struct Transfer {
    picking: bool,
    part: usize,
    location: String,
    route: Option<Route>,
    dwell_ticks: u32,
}

impl ActionBehavior<LampCell> for Transfer {
    fn tick(&mut self, ctx: &mut LeafContext<'_, LampCell>) -> Status {
        let part = PARTS[self.part];
        let location = self.location.as_str();
        let precondition = if self.picking {
            ctx.kb.holds("free", &[]) && ctx.kb.holds("at", &[part, location])
        } else {
            ctx.kb.holds("holding", &[part])
        };
        if !precondition {
            return Status::Failure;
        }
        let world = &mut *ctx.world;
        let goal = if self.picking {
            // Track the perceived pose of the part (it may have been moved).
            let Some(pose) = ctx.kb.pose("pose", &[part]) else { return Status::Failure };
            let p = Point3::from(pose.translation.vector);
            Point3::new(p.x, p.y, p.z + PART_HALF[self.part].z)
        } else {
            let Some(p) = world.location_point(location, self.part) else { return Status::Failure };
            Point3::new(p.x, p.y, p.z + PART_HALF[self.part].z)
        };
        if self.route.as_ref().and_then(Route::goal).is_none_or(|g| (g - goal).norm() > 1e-9) {
            self.route = Some(Route::via_transit_height(world.tcp, goal, world.config.transit_z_m));
            self.dwell_ticks = 0;
        }
        let Some(route) = self.route.as_mut() else { return Status::Failure };
        let before = world.tcp;
        let (next, arrived) = route.advance(world.tcp, world.config.tcp_speed_m_per_s, world.config.tick_period_secs);
        world.tcp = next;
        world.travel_m += (next - before).norm();
        if let Some(held) = world.held {
            world.parts[held] = next - Vector3::new(0.0, 0.0, PART_HALF[held].z);
        }
        if !arrived {
            return Status::Running;
        }
        self.dwell_ticks += 1;
        let needed = if self.picking { world.config.grasp_secs } else { world.config.release_secs };
        if f64::from(self.dwell_ticks) * world.config.tick_period_secs + 1e-9 < needed {
            return Status::Running;
        }
        self.route = None;
        self.dwell_ticks = 0;
        if self.picking {
            world.held = Some(self.part);
            ctx.kb.assert_atom("holding", &[part]);
            ctx.kb.retract_atom("at", &[part, location]);
            ctx.kb.retract_atom("free", &[]);
        } else {
            world.held = None;
            if let Some(p) = world.location_point(location, self.part) {
                world.parts[self.part] = p;
            }
            world.on_fixture[self.part] = location == "fixture";
            ctx.kb.assert_atom("free", &[]);
            ctx.kb.assert_atom("at", &[part, location]);
            ctx.kb.retract_atom("holding", &[part]);
            ctx.kb.set_pose("pose", &[part], translation_pose(world.parts[self.part]));
        }
        Status::Success
    }

    fn halt(&mut self, _ctx: &mut LeafContext<'_, LampCell>) {
        self.route = None;
        self.dwell_ticks = 0;
    }
}
