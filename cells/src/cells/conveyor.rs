//! Conveyor pick-and-place (thesis §2.3.1, Fig 2.3): a dropper puts red, green and blue cubes
//! on a black source belt at random (seeded) times and positions; a delta robot above the
//! belts picks them inside its reach window and places them in a 9×9 grid on the white
//! target belt. The Fig 2.4 and Fig 2.5 trees run in it.
//!
//! Behaviours: `pick(x)` (durative: track the most downstream detected cube of colour x that
//! is still reachable, grasp it; FAILURE if none is detected or it leaves the reach window),
//! `place` (durative: carry the held cube to the next free grid slot of its colour, release).
//! Perception keeps `(has x)` true while a detected cube of colour x is on the belt upstream of
//! the end of the reach window.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use umbra_engine::Status;
use umbra_engine::exec::{ActionBehavior, BehaviorRegistry, BehaviourCatalogue, BehaviourKind, LeafContext};
use umbra_engine::kb::KnowledgeBase;

use crate::cell::{Cell, CellError, CellInfo, EventLevel, Metric, SimClock};
use crate::geometry::{Route, step_towards};
use crate::random::SimRng;
use crate::scene::{Scene, colors};

/// The cube colours, in the order of Fig 2.4.
pub const COLORS: [&str; 3] = ["red", "green", "blue"];
const CUBE_HALF_M: f64 = 0.02;
const GRID: usize = 9;
const TARGET_BELT_Y_M: f64 = 0.5;
const TRANSIT_Z_M: f64 = 0.15;

/// Configuration of the conveyor cell (all fields optional in JSON).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConveyorConfig {
    /// Simulation step.
    pub tick_period_secs: f64,
    /// How many cubes the dropper releases.
    pub cube_count: u32,
    /// Mean time between two drops (exponential, at least `min_drop_gap_secs`).
    pub mean_drop_interval_secs: f64,
    /// Minimum time between two drops.
    pub min_drop_gap_secs: f64,
    /// Source belt speed.
    pub belt_speed_m_per_s: f64,
    /// Source belt length (cubes fall off its end: missed).
    pub belt_length_m: f64,
    /// Source belt width (cubes land within it).
    pub belt_width_m: f64,
    /// Detection window along the belt, `[start, end]` in metres from the dropper.
    pub detection_window_m: [f64; 2],
    /// Reach window of the robot along the source belt.
    pub reach_window_m: [f64; 2],
    /// End-effector speed.
    pub robot_speed_m_per_s: f64,
    /// Time to close the gripper on a cube.
    pub grasp_secs: f64,
    /// Time to release a cube.
    pub release_secs: f64,
    /// Pitch of the 9×9 target grid.
    pub grid_pitch_m: f64,
}

impl Default for ConveyorConfig {
    fn default() -> Self {
        Self {
            tick_period_secs: 0.05,
            cube_count: 30,
            mean_drop_interval_secs: 3.0,
            min_drop_gap_secs: 1.0,
            belt_speed_m_per_s: 0.08,
            belt_length_m: 2.0,
            belt_width_m: 0.3,
            detection_window_m: [0.3, 0.55],
            reach_window_m: [0.7, 1.3],
            robot_speed_m_per_s: 1.0,
            grasp_secs: 0.2,
            release_secs: 0.2,
            grid_pitch_m: 0.045,
        }
    }
}

/// Where a cube is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CubeState {
    /// On the source belt.
    OnBelt,
    /// In the gripper.
    Held,
    /// In grid slot `(row, column)`.
    Placed(usize, usize),
    /// Fell off the end of the source belt.
    Missed,
}

/// A cube of the simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct Cube {
    /// `cube_k`.
    pub name: String,
    /// Index into [`COLORS`].
    pub color: usize,
    /// Centre position.
    pub position: Point3<f64>,
    /// Where it is.
    pub state: CubeState,
    /// `true` once it passed the detection window.
    pub detected: bool,
}

/// The conveyor cell's world.
#[derive(Clone, Debug)]
pub struct ConveyorCell {
    config: ConveyorConfig,
    rng: SimRng,
    next_drop_secs: f64,
    dropped: u32,
    cubes: Vec<Cube>,
    tcp: Point3<f64>,
    tcp_speed_m_per_s: f64,
    held: Option<usize>,
    grid: [[bool; GRID]; GRID],
    placed: u32,
    missed: u32,
    pick_failures: u32,
    /// Simulated time and the world's events.
    clock: SimClock,
}

impl ConveyorCell {
    /// The cubes (on the belt, held, placed and missed).
    pub fn cubes(&self) -> &[Cube] {
        &self.cubes
    }

    /// The end-effector position.
    pub fn tcp(&self) -> Point3<f64> {
        self.tcp
    }

    fn now(&self) -> f64 {
        self.clock.now_secs()
    }

    fn event(&mut self, level: EventLevel, message: String) {
        self.clock.event(level, message);
    }

    fn reachable(&self, cube: &Cube) -> bool {
        cube.state == CubeState::OnBelt && cube.detected && cube.position.x < self.config.reach_window_m[1] - 0.02
    }

    fn slot_position(&self, row: usize, column: usize) -> Point3<f64> {
        let pitch = self.config.grid_pitch_m;
        let center_x = 0.5 * (self.config.reach_window_m[0] + self.config.reach_window_m[1]);
        let offset = (GRID as f64 - 1.0) / 2.0;
        Point3::new(center_x + (column as f64 - offset) * pitch, TARGET_BELT_Y_M + (row as f64 - offset) * pitch, CUBE_HALF_M)
    }

    /// The next free slot for colour `color`: rows 3c..3c+3 of the grid.
    fn free_slot(&self, color: usize) -> Option<(usize, usize)> {
        (3 * color..3 * color + 3).flat_map(|row| (0..GRID).map(move |column| (row, column))).find(|&(row, column)| !self.grid[row][column])
    }

    fn perceive(&self, kb: &mut KnowledgeBase) {
        for (index, color) in COLORS.iter().enumerate() {
            let seen = self.cubes.iter().any(|cube| cube.color == index && self.reachable(cube));
            kb.set_atom("has", &[color], seen);
        }
    }

    fn move_tcp(&mut self, to: Point3<f64>, dt: f64) -> bool {
        let (next, arrived) = step_towards(self.tcp, to, self.config.robot_speed_m_per_s, dt);
        self.tcp_speed_m_per_s = (next - self.tcp).norm() / dt;
        self.tcp = next;
        arrived
    }
}

impl Cell for ConveyorCell {
    type Config = ConveyorConfig;

    fn info() -> CellInfo {
        CellInfo {
            name: "conveyor",
            title: "Conveyor pick-and-place of coloured cubes into a 9×9 grid",
            thesis: "§2.3.1, Fig 2.3–2.5",
            default_max_ticks: 12_000,
            reference_tree_json: include_str!("../../../assets/trees/cells/conveyor.json"),
        }
    }

    fn new(config: &ConveyorConfig, seed: u64) -> Result<(Self, KnowledgeBase), CellError> {
        if !(config.tick_period_secs > 0.0 && config.belt_speed_m_per_s > 0.0 && config.robot_speed_m_per_s > 0.0) {
            return Err(CellError::Config { cell: "conveyor".into(), message: "tick period and speeds must be positive".into() });
        }
        let mut rng = SimRng::new(seed, "conveyor/drops");
        let first = rng.uniform(0.0, config.mean_drop_interval_secs);
        let mut kb = KnowledgeBase::new();
        kb.add_type("color", None)?;
        for color in COLORS {
            kb.add_object(color, Some("color"))?;
        }
        kb.assert_atom("free", &[]);
        let home = Point3::new(0.5 * (config.reach_window_m[0] + config.reach_window_m[1]), 0.25, TRANSIT_Z_M);
        let world = Self {
            config: config.clone(),
            rng,
            next_drop_secs: first,
            dropped: 0,
            cubes: Vec::new(),
            tcp: home,
            tcp_speed_m_per_s: 0.0,
            held: None,
            grid: [[false; GRID]; GRID],
            placed: 0,
            missed: 0,
            pick_failures: 0,
            clock: SimClock::new(config.tick_period_secs),
        };
        Ok((world, kb))
    }

    fn behaviours() -> BehaviourCatalogue {
        BehaviourCatalogue::new("the conveyor cell")
            .with(
                BehaviourKind::Action,
                "pick",
                &["colour"],
                "picks the nearest reachable cube of a colour (red, green or blue) from the belt",
            )
            .with(BehaviourKind::Action, "place", &[], "places the held cube in the next free grid cell")
    }

    fn registry() -> BehaviorRegistry<Self> {
        let mut registry = BehaviorRegistry::new();
        registry.register_action("pick", |call| {
            let [color] = call.args.as_slice() else { return Err("pick(x) takes one colour: red, green or blue".to_owned()) };
            let Some(color) = COLORS.iter().position(|c| c.eq_ignore_ascii_case(color)) else {
                return Err(format!("unknown colour `{color}`; expected red, green or blue"));
            };
            Ok(Box::new(Pick { color, target: None, grasp_ticks: 0 }) as Box<dyn ActionBehavior<Self>>)
        });
        registry.register_action("place", |call| {
            if !call.args.is_empty() {
                return Err("place takes no arguments: it places the held cube".to_owned());
            }
            Ok(Box::new(Place { route: None, release_ticks: 0 }) as Box<dyn ActionBehavior<Self>>)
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
        self.clock.advance();
        let dt = self.config.tick_period_secs;
        let now = self.now();
        if self.dropped < self.config.cube_count && now >= self.next_drop_secs {
            let color = self.rng.index(COLORS.len());
            let half_width = 0.5 * self.config.belt_width_m - CUBE_HALF_M - 0.01;
            let y = self.rng.uniform(-half_width, half_width);
            let name = format!("cube_{}", self.dropped);
            self.event(EventLevel::Info, format!("{name} ({}) dropped on the belt", COLORS[color]));
            self.cubes.push(Cube { name, color, position: Point3::new(0.05, y, CUBE_HALF_M), state: CubeState::OnBelt, detected: false });
            self.dropped += 1;
            self.next_drop_secs = now + self.config.min_drop_gap_secs.max(self.rng.exponential(self.config.mean_drop_interval_secs));
        }
        let mut missed = Vec::new();
        for cube in &mut self.cubes {
            if cube.state != CubeState::OnBelt {
                continue;
            }
            cube.position.x += self.config.belt_speed_m_per_s * dt;
            if cube.position.x >= self.config.detection_window_m[0] {
                cube.detected = true;
            }
            if cube.position.x > self.config.belt_length_m {
                cube.state = CubeState::Missed;
                missed.push(format!("{} ({}) fell off the belt: missed", cube.name, COLORS[cube.color]));
            }
        }
        for message in missed {
            self.missed += 1;
            self.event(EventLevel::Warning, message);
        }
        self.tcp_speed_m_per_s = 0.0;
        self.perceive(kb);
    }

    fn is_done(&self, _kb: &KnowledgeBase) -> bool {
        self.dropped == self.config.cube_count && self.held.is_none() && self.cubes.iter().all(|cube| cube.state != CubeState::OnBelt)
    }

    fn metrics(&self) -> Vec<Metric> {
        let minutes = self.now() / 60.0;
        vec![
            Metric::new("cubes_dropped", f64::from(self.dropped)),
            Metric::new("cubes_placed", f64::from(self.placed)),
            Metric::new("cubes_missed", f64::from(self.missed)),
            Metric::new("pick_failures", f64::from(self.pick_failures)),
            Metric::new("throughput_per_min", if minutes > 0.0 { f64::from(self.placed) / minutes } else { 0.0 }),
        ]
    }

    fn static_scene(&self, scene: &mut Scene) {
        let c = &self.config;
        let belt_half = Vector3::new(c.belt_length_m / 2.0, c.belt_width_m / 2.0, 0.005);
        scene.add_box("static/source_belt", Point3::new(c.belt_length_m / 2.0, 0.0, -0.005), belt_half, colors::BELT_BLACK);
        scene.add_box("static/target_belt", Point3::new(c.belt_length_m / 2.0, TARGET_BELT_Y_M, -0.005), belt_half, colors::BELT_WHITE);
        scene.add_box("static/dropper", Point3::new(0.05, 0.0, 0.25), Vector3::new(0.06, 0.12, 0.08), colors::BLUE);
        let window = |range: [f64; 2], y: f64| {
            (Point3::new(0.5 * (range[0] + range[1]), y, 0.03), Vector3::new(0.5 * (range[1] - range[0]), 0.5 * c.belt_width_m, 0.03))
        };
        let (center, half) = window(c.detection_window_m, 0.0);
        scene.add_box("static/detection_window", center, half, colors::WINDOW_RED);
        let (center, half) = window(c.reach_window_m, 0.0);
        scene.add_box("static/reach_window_source", center, half, colors::WINDOW_GREEN);
        let (center, half) = window(c.reach_window_m, TARGET_BELT_Y_M);
        scene.add_box("static/reach_window_target", center, half, colors::WINDOW_YELLOW);
        let corner = |row: usize, column: usize| {
            let mut p = self.slot_position(row, column);
            p.z = 0.001;
            p
        };
        let half_pitch = c.grid_pitch_m / 2.0;
        for i in 0..=GRID {
            let t = i as f64 * c.grid_pitch_m - half_pitch;
            let (a, b) = (corner(0, 0), corner(GRID - 1, GRID - 1));
            scene.add_line(
                format!("static/grid/row_{i}"),
                vec![
                    Point3::new(a.x - half_pitch, a.y - half_pitch + t, 0.001),
                    Point3::new(b.x + half_pitch, a.y - half_pitch + t, 0.001),
                ],
                0.001,
                colors::STEEL,
            );
            scene.add_line(
                format!("static/grid/column_{i}"),
                vec![
                    Point3::new(a.x - half_pitch + t, a.y - half_pitch, 0.001),
                    Point3::new(a.x - half_pitch + t, b.y + half_pitch, 0.001),
                ],
                0.001,
                colors::STEEL,
            );
        }
    }

    fn scene(&self, scene: &mut Scene) {
        scene.world_from_tcp = Some(crate::geometry::tool_down_pose(self.tcp));
        let base = Point3::new(self.tcp.x, 0.25, 0.8);
        for (k, angle) in [0.0_f64, 2.094, 4.189].into_iter().enumerate() {
            let anchor = base + Vector3::new(0.15 * angle.cos(), 0.15 * angle.sin(), 0.0);
            scene.add_line(format!("robot/arm_{k}"), vec![anchor, self.tcp + Vector3::new(0.0, 0.0, 0.03)], 0.006, colors::STEEL);
        }
        scene.add_box("robot/gripper", self.tcp + Vector3::new(0.0, 0.0, 0.035), Vector3::new(0.025, 0.025, 0.015), colors::TOOL);
        let palette = [colors::RED, colors::GREEN, colors::BLUE];
        for cube in &self.cubes {
            if cube.state != CubeState::Missed {
                scene.add_box(format!("objects/{}", cube.name), cube.position, Vector3::repeat(CUBE_HALF_M), palette[cube.color]);
            }
        }
        scene.add_signal("tcp_speed_m_per_s", self.tcp_speed_m_per_s);
    }
}

/// `pick(x)`.
struct Pick {
    color: usize,
    target: Option<usize>,
    grasp_ticks: u32,
}

impl ActionBehavior<ConveyorCell> for Pick {
    fn tick(&mut self, ctx: &mut LeafContext<'_, ConveyorCell>) -> Status {
        let world = &mut *ctx.world;
        let dt = world.config.tick_period_secs;
        if world.held.is_some() {
            return Status::Failure;
        }
        let target = match self.target {
            Some(index) if world.cubes[index].state == CubeState::OnBelt => index,
            _ => {
                // The most downstream detected cube of this colour that is still reachable.
                let candidate = (0..world.cubes.len())
                    .filter(|&i| world.cubes[i].color == self.color && world.reachable(&world.cubes[i]))
                    .max_by(|&a, &b| world.cubes[a].position.x.total_cmp(&world.cubes[b].position.x));
                let Some(index) = candidate else {
                    world.pick_failures += 1;
                    return Status::Failure;
                };
                self.target = Some(index);
                self.grasp_ticks = 0;
                index
            }
        };
        let cube = world.cubes[target].position;
        let [reach_start, reach_end] = world.config.reach_window_m;
        if cube.x > reach_end {
            self.target = None;
            world.pick_failures += 1;
            return Status::Failure;
        }
        // Wait above the entry of the reach window until the cube is reachable, then track it.
        let grasp_point = Point3::new(cube.x.max(reach_start), cube.y, cube.z + CUBE_HALF_M);
        let approach = Point3::new(grasp_point.x, grasp_point.y, TRANSIT_Z_M);
        let aligned = (world.tcp.xy() - grasp_point.xy()).norm() < 0.01;
        let arrived = if aligned && cube.x >= reach_start {
            world.move_tcp(grasp_point, dt)
        } else {
            world.move_tcp(approach, dt);
            false
        };
        if !arrived {
            self.grasp_ticks = 0;
            return Status::Running;
        }
        // Close the gripper while moving with the belt.
        world.cubes[target].position.z = grasp_point.z - CUBE_HALF_M;
        self.grasp_ticks += 1;
        if f64::from(self.grasp_ticks) * dt + 1e-9 < world.config.grasp_secs {
            return Status::Running;
        }
        world.cubes[target].state = CubeState::Held;
        world.held = Some(target);
        self.target = None;
        let color = COLORS[self.color];
        ctx.kb.retract_atom("free", &[]);
        ctx.kb.assert_atom("holding", &[color]);
        world.perceive(ctx.kb);
        Status::Success
    }

    fn halt(&mut self, _ctx: &mut LeafContext<'_, ConveyorCell>) {
        self.target = None;
        self.grasp_ticks = 0;
    }
}

/// `place`.
struct Place {
    route: Option<(Route, (usize, usize))>,
    release_ticks: u32,
}

impl ActionBehavior<ConveyorCell> for Place {
    fn tick(&mut self, ctx: &mut LeafContext<'_, ConveyorCell>) -> Status {
        let world = &mut *ctx.world;
        let dt = world.config.tick_period_secs;
        let Some(held) = world.held else { return Status::Failure };
        let color = world.cubes[held].color;
        if self.route.is_none() {
            let Some(slot) = world.free_slot(color) else { return Status::Failure };
            let goal = world.slot_position(slot.0, slot.1) + Vector3::new(0.0, 0.0, CUBE_HALF_M);
            self.route = Some((Route::via_transit_height(world.tcp, goal, TRANSIT_Z_M), slot));
            self.release_ticks = 0;
        }
        let Some((route, slot)) = self.route.as_mut() else { return Status::Failure };
        let slot = *slot;
        let before = world.tcp;
        let (next, arrived) = route.advance(world.tcp, world.config.robot_speed_m_per_s, dt);
        world.tcp = next;
        world.tcp_speed_m_per_s = (next - before).norm() / dt;
        world.cubes[held].position = next - Vector3::new(0.0, 0.0, CUBE_HALF_M);
        if !arrived {
            return Status::Running;
        }
        self.release_ticks += 1;
        if f64::from(self.release_ticks) * dt + 1e-9 < world.config.release_secs {
            return Status::Running;
        }
        world.cubes[held].state = CubeState::Placed(slot.0, slot.1);
        world.cubes[held].position = world.slot_position(slot.0, slot.1);
        world.grid[slot.0][slot.1] = true;
        world.held = None;
        world.placed += 1;
        self.route = None;
        let name = COLORS[color];
        ctx.kb.retract_atom("holding", &[name]);
        ctx.kb.assert_atom("free", &[]);
        ctx.kb.assert_atom("placed", &[name]);
        Status::Success
    }

    fn halt(&mut self, _ctx: &mut LeafContext<'_, ConveyorCell>) {
        self.route = None;
        self.release_ticks = 0;
    }
}
