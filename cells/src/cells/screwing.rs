//! Human–robot screwing cell (thesis §6.3.5, Fig 6.8–6.10, Table 6.2): a robot with an
//! electric screwdriver and a human co-worker assemble a desk lamp (screws s1–s3) and an e-bike
//! gearbox (g1–g3) on one bench.
//!
//! The action models are those of `assets/domains/screwing.pddl`, parsed with
//! `umbra_engine::pddl`: `fasten(?s)` (robot; pre `(screw ?s)`, `(in-place ?s)`; add
//! `(fastened ?s)`), `place-screws(?s1 ?s2 ?s3)` and `remove-lamp` (human). The human actions
//! are Human Action Nodes: ticking one asks the simulated human to do the task (once) and
//! returns PAUSED until perception shows the task's effects in the knowledge base. The human
//! works through requests in order, each taking a seeded random time; perception reports what
//! the human did after `perception_latency_secs`. The runner re-activates a paused tree when a
//! paused HAN's effects hold (eq 6.8); the robot meanwhile works on the other product.

use std::collections::BTreeMap;

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use umbra_engine::exec::{ActionBehavior, BehaviorRegistry, BehaviourCatalogue, BehaviourKind, LeafContext};
use umbra_engine::kb::KnowledgeBase;
use umbra_engine::logic::{CompiledFormula, parse_formula};
use umbra_engine::model::ModelAtom;
use umbra_engine::pddl::{self, Domain};
use umbra_engine::tree::LeafCall;
use umbra_engine::{ActionModel, Status};

use crate::cell::{Cell, CellError, CellInfo, EventLevel, Metric, SimClock};
use crate::geometry::Route;
use crate::random::SimRng;
use crate::scene::{Scene, colors};

const DOMAIN: &str = include_str!("../../../assets/domains/screwing.pddl");
const PROBLEM: &str = include_str!("../../../assets/cells/screwing_problem.pddl");
/// The height the screwdriver travels at between holes (the DSN's paths assume the same).
const TRANSIT_Z_M: f64 = 0.2;
/// The screws: the lamp's, then the gearbox's.
pub const SCREWS: [&str; 6] = ["s1", "s2", "s3", "g1", "g2", "g3"];

/// Configuration of the screwing cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScrewingConfig {
    /// Simulation step.
    pub tick_period_secs: f64,
    /// Screwdriver travel speed.
    pub tcp_speed_m_per_s: f64,
    /// Time to fasten one screw, `[min, max]` (seeded uniform).
    pub fasten_secs: [f64; 2],
    /// Time the human needs to place three screws, `[min, max]`.
    pub place_screws_secs: [f64; 2],
    /// Time the human needs to remove the lamp, `[min, max]`.
    pub remove_lamp_secs: [f64; 2],
    /// Delay before the human starts a requested task, `[min, max]`.
    pub human_start_delay_secs: [f64; 2],
    /// How long after the human's change the KB shows it.
    pub perception_latency_secs: f64,
    /// The human works on their own, without being asked (thesis Fig 6.14): they place the six
    /// screws one at a time in a seeded random order (each taking a third of `place_screws_secs`)
    /// and remove the lamp once its three screws are fastened; HAN requests are ignored.
    pub human_in_any_order: bool,
    /// Dynamic Sequence Nodes see paths that end within this distance of the human's hand as
    /// longer (the robot keeps clear of the human, Fig 6.14), metres.
    pub human_clearance_m: f64,
    /// How much longer such a path looks at the hand itself (falling linearly to 0 at the
    /// clearance), metres.
    pub human_clearance_penalty_m: f64,
}

impl ScrewingConfig {
    /// This configuration with a human `factor` times as slow (placing, removing and the delay
    /// before starting; 1.5 = slow, 0.6 = fast).
    #[must_use]
    pub fn with_human_pace(&self, factor: f64) -> Self {
        let scale = |range: [f64; 2]| range.map(|secs| secs * factor);
        Self {
            place_screws_secs: scale(self.place_screws_secs),
            remove_lamp_secs: scale(self.remove_lamp_secs),
            human_start_delay_secs: scale(self.human_start_delay_secs),
            ..self.clone()
        }
    }
}

impl Default for ScrewingConfig {
    fn default() -> Self {
        Self {
            tick_period_secs: 0.05,
            tcp_speed_m_per_s: 0.25,
            fasten_secs: [1.2, 1.8],
            place_screws_secs: [6.0, 12.0],
            remove_lamp_secs: [3.0, 6.0],
            human_start_delay_secs: [0.0, 2.0],
            perception_latency_secs: 0.3,
            human_in_any_order: false,
            human_clearance_m: 0.25,
            human_clearance_penalty_m: 1.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum HumanTask {
    PlaceScrews(Vec<usize>),
    RemoveLamp,
}

#[derive(Clone, Debug, PartialEq)]
struct Work {
    task: HumanTask,
    starts_at_secs: f64,
    ends_at_secs: f64,
}

/// The screwing cell's world.
#[derive(Clone, Debug)]
pub struct ScrewingCell {
    config: ScrewingConfig,
    domain: Domain,
    rng: SimRng,
    tcp: Point3<f64>,
    holes: [Point3<f64>; 6],
    in_place: [bool; 6],
    fastened: [bool; 6],
    lamp_removed: bool,
    requested: Vec<HumanTask>,
    queue: Vec<HumanTask>,
    working: Option<Work>,
    hand: Point3<f64>,
    perceived: Vec<(f64, String, bool)>,
    tool_owner: Option<usize>,
    robot_busy_secs: f64,
    human_busy_secs: f64,
    /// Simulated time and the world's events.
    clock: SimClock,
}

/// The ground STRIPS model of `call` from the screwing domain.
fn ground_model(domain: &Domain, call: &LeafCall) -> Result<ActionModel, String> {
    let schema = pddl::schema_model(domain, &call.name).map_err(|error| error.to_string())?;
    let action = domain.action(&call.name).ok_or_else(|| format!("no action `{}` in the screwing domain", call.name))?;
    if action.parameters.len() != call.args.len() {
        return Err(format!("`{}` takes {} arguments, got {}", call.name, action.parameters.len(), call.args.len()));
    }
    let binding: BTreeMap<String, String> =
        action.parameters.iter().map(|p| p.name.to_lowercase()).zip(call.args.iter().map(|a| a.to_lowercase())).collect();
    let ground = |atom: &ModelAtom| ModelAtom {
        predicate: atom.predicate.clone(),
        args: atom.args.iter().map(|a| binding.get(a).cloned().unwrap_or_else(|| a.clone())).collect(),
    };
    Ok(ActionModel {
        pre: schema.pre.iter().map(|l| umbra_engine::model::Literal { positive: l.positive, atom: ground(&l.atom) }).collect(),
        add: schema.add.iter().map(ground).collect(),
        del: schema.del.iter().map(ground).collect(),
    })
}

fn parse_domain() -> Result<Domain, CellError> {
    pddl::parse_domain(DOMAIN).map_err(|error| CellError::Pddl { cell: "screwing".into(), message: error.to_string() })
}

fn screw_index(name: &str) -> Option<usize> {
    SCREWS.iter().position(|s| s.eq_ignore_ascii_case(name))
}

impl ScrewingCell {
    fn now(&self) -> f64 {
        self.clock.now_secs()
    }

    fn event(&mut self, message: String) {
        self.clock.event(EventLevel::Info, message);
    }

    /// Asks the human to do `task` (once: repeated requests are ignored).
    fn request(&mut self, task: HumanTask) {
        if !self.config.human_in_any_order && !self.requested.contains(&task) {
            self.requested.push(task.clone());
            self.queue.push(task);
        }
    }

    fn human_step(&mut self, dt: f64) {
        let now = self.now();
        if self.config.human_in_any_order && self.fastened[..3].iter().all(|&f| f) && !self.requested.contains(&HumanTask::RemoveLamp) {
            self.requested.push(HumanTask::RemoveLamp);
            self.queue.push(HumanTask::RemoveLamp);
        }
        if self.working.is_none() && !self.queue.is_empty() {
            let task = self.queue.remove(0);
            let delay = self.rng.in_range(self.config.human_start_delay_secs);
            let duration = match &task {
                HumanTask::PlaceScrews(screws) => self.rng.in_range(self.config.place_screws_secs) * screws.len() as f64 / 3.0,
                HumanTask::RemoveLamp => self.rng.in_range(self.config.remove_lamp_secs),
            };
            self.event(format!("human starts {task:?} ({duration:.1} s)"));
            self.working = Some(Work { task, starts_at_secs: now + delay, ends_at_secs: now + delay + duration });
        }
        let Some(work) = self.working.clone() else {
            self.hand = crate::geometry::step_towards(self.hand, Point3::new(0.95, 0.0, 0.2), 0.5, dt).0;
            return;
        };
        if now < work.starts_at_secs {
            return;
        }
        self.human_busy_secs += dt;
        let progress = ((now - work.starts_at_secs) / (work.ends_at_secs - work.starts_at_secs).max(1e-9)).clamp(0.0, 1.0);
        let latency = self.config.perception_latency_secs;
        match &work.task {
            HumanTask::PlaceScrews(screws) => {
                let done = crate::geometry::count((progress * screws.len() as f64).floor());
                let current = screws[done.min(screws.len() - 1)];
                self.hand = crate::geometry::step_towards(self.hand, self.holes[current] + Vector3::new(0.0, 0.0, 0.03), 0.6, dt).0;
                for &screw in &screws[..done.min(screws.len())] {
                    if !self.in_place[screw] {
                        self.in_place[screw] = true;
                        self.perceived.push((now + latency, SCREWS[screw].to_owned(), true));
                    }
                }
            }
            HumanTask::RemoveLamp => {
                self.hand = crate::geometry::step_towards(self.hand, Point3::new(0.5, -0.2, 0.1), 0.6, dt).0;
                if progress >= 1.0 {
                    for (screw, name) in SCREWS.iter().enumerate().take(3) {
                        self.in_place[screw] = false;
                        self.perceived.push((now + latency, (*name).to_owned(), false));
                    }
                    self.lamp_removed = true;
                }
            }
        }
        if progress >= 1.0 {
            self.event(format!("human finished {:?}", work.task));
            self.working = None;
        }
    }
}

impl Cell for ScrewingCell {
    type Config = ScrewingConfig;

    fn info() -> CellInfo {
        CellInfo {
            name: "screwing",
            title: "Human–robot screwing of a lamp and a gearbox (HAN, PAUSED)",
            thesis: "§6.3.5, Fig 6.8–6.10, Table 6.2",
            default_max_ticks: 6_000,
            reference_tree_json: include_str!("../../../assets/trees/cells/screwing_parallel.json"),
        }
    }

    fn new(config: &ScrewingConfig, seed: u64) -> Result<(Self, KnowledgeBase), CellError> {
        if !(config.tick_period_secs > 0.0 && config.tcp_speed_m_per_s > 0.0) {
            return Err(CellError::Config { cell: "screwing".into(), message: "tick period and speed must be positive".into() });
        }
        let domain = parse_domain()?;
        let problem =
            pddl::parse_problem(PROBLEM).map_err(|error| CellError::Pddl { cell: "screwing".into(), message: error.to_string() })?;
        let kb =
            pddl::initial_kb(&domain, &problem).map_err(|error| CellError::Pddl { cell: "screwing".into(), message: error.to_string() })?;
        let holes = std::array::from_fn(|i| {
            let (x, y) = if i < 3 { (0.45, -0.25) } else { (0.45, 0.25) };
            Point3::new(x + 0.05 * (i % 3) as f64, y, 0.08)
        });
        let mut world = Self {
            config: config.clone(),
            domain,
            rng: SimRng::new(seed, "screwing/human"),
            tcp: Point3::new(0.3, 0.0, 0.3),
            holes,
            in_place: [false; 6],
            fastened: [false; 6],
            lamp_removed: false,
            requested: Vec::new(),
            queue: Vec::new(),
            working: None,
            hand: Point3::new(0.95, 0.0, 0.2),
            perceived: Vec::new(),
            tool_owner: None,
            robot_busy_secs: 0.0,
            human_busy_secs: 0.0,
            clock: SimClock::new(config.tick_period_secs),
        };
        if config.human_in_any_order {
            // The human's own order: a seeded shuffle (Fisher–Yates) of the six screws.
            let mut order: Vec<usize> = (0..SCREWS.len()).collect();
            let mut shuffle = SimRng::new(seed, "screwing/human-order");
            for last in (1..order.len()).rev() {
                order.swap(last, shuffle.index(last + 1));
            }
            world.queue = order.into_iter().map(|screw| HumanTask::PlaceScrews(vec![screw])).collect();
            world.requested.clone_from(&world.queue);
        }
        Ok((world, kb))
    }

    fn behaviours() -> BehaviourCatalogue {
        BehaviourCatalogue::new("the screwing cell")
            .with(BehaviourKind::Action, "fasten", &["screw"], "the robot fastens a placed screw")
            .with(BehaviourKind::HumanAction, "place-screws", &["screw1", "screw2", "screw3"], "the human places three screws")
            .with(BehaviourKind::HumanAction, "remove-lamp", &[], "the human removes the finished lamp")
    }

    fn registry() -> BehaviorRegistry<Self> {
        let mut registry = BehaviorRegistry::new();
        registry.set_motion_model(ScrewingMotion);
        registry.register_action("fasten", |call| {
            let [screw] = call.args.as_slice() else { return Err("fasten(?s) takes one screw".to_owned()) };
            let index = screw_index(screw).ok_or_else(|| format!("unknown screw `{screw}`; expected one of {}", SCREWS.join(", ")))?;
            let model = parse_domain().map_err(|e| e.to_string()).and_then(|domain| ground_model(&domain, call))?;
            Ok(Box::new(Fasten { screw: index, model, route: None, remaining_secs: None }) as Box<dyn ActionBehavior<Self>>)
        });
        for name in ["place-screws", "remove-lamp"] {
            registry.register_human_action(name, |call| {
                let model = parse_domain().map_err(|e| e.to_string()).and_then(|domain| ground_model(&domain, call))?;
                let task = if call.name == "remove-lamp" {
                    HumanTask::RemoveLamp
                } else {
                    HumanTask::PlaceScrews(
                        call.args.iter().map(|a| screw_index(a).ok_or_else(|| format!("unknown screw `{a}`"))).collect::<Result<_, _>>()?,
                    )
                };
                Ok(Box::new(HumanActionNode { task, model, expectation: None }) as Box<dyn ActionBehavior<Self>>)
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
        let dt = self.config.tick_period_secs;
        self.human_step(dt);
        let now = self.now();
        let (due, later): (Vec<_>, Vec<_>) = std::mem::take(&mut self.perceived).into_iter().partition(|(at, _, _)| *at <= now);
        self.perceived = later;
        for (_, screw, in_place) in due {
            kb.set_atom("in-place", &[&screw], in_place);
        }
        if self.tool_owner.is_some() {
            self.robot_busy_secs += dt;
        }
    }

    /// Done when the robot's knowledge shows every screw fastened and the lamp removed.
    fn is_done(&self, kb: &KnowledgeBase) -> bool {
        self.lamp_removed
            && SCREWS.iter().all(|screw| kb.holds("fastened", &[screw]))
            && SCREWS[..3].iter().all(|screw| !kb.holds("in-place", &[screw]))
    }

    fn metrics(&self) -> Vec<Metric> {
        let makespan = self.now();
        vec![
            Metric::new("screws_fastened", self.fastened.iter().filter(|&&f| f).count() as f64),
            Metric::new("makespan_s", makespan),
            Metric::new("robot_busy_s", self.robot_busy_secs),
            Metric::new("robot_idle_s", (makespan - self.robot_busy_secs).max(0.0)),
            Metric::new("human_busy_s", self.human_busy_secs),
        ]
    }

    fn static_scene(&self, scene: &mut Scene) {
        scene.add_box("static/bench", Point3::new(0.55, 0.0, -0.01), Vector3::new(0.4, 0.6, 0.01), colors::WOOD);
        scene.add_box("static/gearbox", Point3::new(0.5, 0.25, 0.035), Vector3::new(0.09, 0.06, 0.035), colors::STEEL);
        scene.add_box("static/screen", Point3::new(0.1, 0.55, 0.3), Vector3::new(0.01, 0.15, 0.1), colors::BELT_BLACK);
    }

    fn scene(&self, scene: &mut Scene) {
        scene.world_from_tcp = Some(crate::geometry::tool_down_pose(self.tcp));
        scene.add_line(
            "robot/arm",
            vec![Point3::new(0.0, 0.0, 0.0), Point3::new(0.0, 0.0, 0.4), self.tcp + Vector3::new(0.0, 0.0, 0.12)],
            0.03,
            colors::BELT_WHITE,
        );
        scene.add_box("robot/screwdriver", self.tcp + Vector3::new(0.0, 0.0, 0.06), Vector3::new(0.015, 0.015, 0.06), colors::TOOL);
        if !self.lamp_removed {
            scene.add_box("objects/lamp", Point3::new(0.5, -0.25, 0.035), Vector3::new(0.09, 0.05, 0.035), colors::BLUE);
        }
        for (i, screw) in SCREWS.iter().enumerate() {
            if i < 3 && self.lamp_removed {
                continue;
            }
            let color = if self.fastened[i] {
                colors::GREEN
            } else if self.in_place[i] {
                colors::TOOL
            } else {
                colors::WINDOW_YELLOW
            };
            scene.add_point(format!("objects/{screw}"), self.holes[i], 0.008, color, Some((*screw).to_owned()));
        }
        scene.add_point("human/hand", self.hand, 0.04, colors::HUMAN, Some("hand".to_owned()));
        scene.add_box("human/body", Point3::new(1.15, 0.0, 0.4), Vector3::new(0.12, 0.2, 0.4), colors::HUMAN);
        scene.add_line("human/arm", vec![Point3::new(1.1, 0.0, 0.6), self.hand], 0.03, colors::HUMAN);
    }

    fn human_action_model(&self, call: &LeafCall) -> Option<ActionModel> {
        ground_model(&self.domain, call).ok()
    }
}

/// Dynamic Sequence Nodes' view of the screwdriver: the tool centre point, transit paths at
/// [`TRANSIT_Z_M`], the screw holes as `fasten` targets, and paths ending near the human's hand made
/// longer (`human_clearance_m`, `human_clearance_penalty_m`) so the robot works away from the
/// human first (thesis Fig 6.14).
pub struct ScrewingMotion;

impl umbra_engine::dsn::weigh::MotionModel<ScrewingCell> for ScrewingMotion {
    fn end_effector_m(&self, world: &ScrewingCell, _kb: &KnowledgeBase) -> Option<Point3<f64>> {
        Some(world.tcp)
    }

    fn path_length_m(&self, world: &ScrewingCell, from: Point3<f64>, to: Point3<f64>) -> f64 {
        let clearance = world.config.human_clearance_m;
        let near_human = if clearance > 0.0 { (1.0 - (to - world.hand).norm() / clearance).max(0.0) } else { 0.0 };
        Route::transit_length(from, to, TRANSIT_Z_M) + near_human * world.config.human_clearance_penalty_m
    }

    fn target_m(&self, world: &ScrewingCell, _kb: &KnowledgeBase, call: &LeafCall) -> Option<Point3<f64>> {
        let [screw] = call.args.as_slice() else { return None };
        (call.name == "fasten").then(|| screw_index(screw).map(|index| world.holes[index])).flatten()
    }
}

/// `fasten(?s)`: travel to the hole, then drive the screw in. Waits (RUNNING) while the
/// screwdriver is busy with another screw (parallel branches share one tool).
struct Fasten {
    screw: usize,
    model: ActionModel,
    route: Option<Route>,
    remaining_secs: Option<f64>,
}

impl ActionBehavior<ScrewingCell> for Fasten {
    fn tick(&mut self, ctx: &mut LeafContext<'_, ScrewingCell>) -> Status {
        if ctx.kb.holds("fastened", &[SCREWS[self.screw]]) {
            return Status::Success;
        }
        let pre_holds = self
            .model
            .pre
            .iter()
            .all(|l| ctx.kb.holds(&l.atom.predicate, &l.atom.args.iter().map(String::as_str).collect::<Vec<_>>()) == l.positive);
        if !pre_holds {
            return Status::Failure;
        }
        let world = &mut *ctx.world;
        match world.tool_owner {
            Some(owner) if owner != self.screw => return Status::Running,
            _ => world.tool_owner = Some(self.screw),
        }
        let dt = world.config.tick_period_secs;
        let hole = world.holes[self.screw];
        let route = self.route.get_or_insert_with(|| Route::via_transit_height(world.tcp, hole, TRANSIT_Z_M));
        let (next, arrived) = route.advance(world.tcp, world.config.tcp_speed_m_per_s, dt);
        world.tcp = next;
        if !arrived {
            return Status::Running;
        }
        let remaining = self.remaining_secs.get_or_insert_with(|| world.rng.in_range(world.config.fasten_secs));
        *remaining -= dt;
        if *remaining > 1e-9 {
            return Status::Running;
        }
        world.fastened[self.screw] = true;
        world.tool_owner = None;
        self.route = None;
        self.remaining_secs = None;
        for atom in &self.model.add {
            ctx.kb.assert_atom(&atom.predicate, &atom.args.iter().map(String::as_str).collect::<Vec<_>>());
        }
        Status::Success
    }

    fn halt(&mut self, ctx: &mut LeafContext<'_, ScrewingCell>) {
        if ctx.world.tool_owner == Some(self.screw) {
            ctx.world.tool_owner = None;
        }
        self.route = None;
        self.remaining_secs = None;
    }
}

/// A Human Action Node: asks the human once, PAUSED until the model's effects are perceived.
struct HumanActionNode {
    task: HumanTask,
    model: ActionModel,
    expectation: Option<CompiledFormula>,
}

impl ActionBehavior<ScrewingCell> for HumanActionNode {
    fn tick(&mut self, ctx: &mut LeafContext<'_, ScrewingCell>) -> Status {
        if self.expectation.is_none() {
            let text = self.model.expectation_formula().unwrap_or_else(|| "(and)".to_owned());
            self.expectation = parse_formula(&text).and_then(|formula| CompiledFormula::compile(&formula, &text, ctx.kb)).ok();
        }
        let Some(expectation) = self.expectation.as_mut() else { return Status::Failure };
        if expectation.evaluate(ctx.kb) {
            return Status::Success;
        }
        ctx.world.request(self.task.clone());
        Status::Paused
    }
}
