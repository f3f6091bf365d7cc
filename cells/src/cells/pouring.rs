//! Pouring teleoperation with a PHAST tree (thesis §6.4.7, Fig 6.13): an operator pours water
//! from a bottle held by the robot into a cup with a joystick; Shared Control Action Nodes map
//! the operator's input per phase — translate towards the cup (`project_to`, eq 6.17), rotate
//! around the bottle's base and then around its neck (`rotate_around`, eq 6.18/6.19) — and δ
//! decorators allow only the phase transitions of the activity.
//!
//! The operator model (a stand-in for a person at a joystick) intends to bring the bottle next
//! to the cup, then tilt it until the cup holds `target_l`; its intention reaches the joystick
//! through a simulated hand ([`crate::operator::Hand`]: delay, overshoot, drift, tremor, noise). The world keeps `(pose bottle)` (the
//! bottle's base), `(pose cup)` (the cup's rim centre), `(tilt bottle)` (degrees from upright)
//! and `(poured cup)` (litres) in the knowledge base for the δ conditions.
//!
//! The SCANs are the engine's ([`umbra_engine::phast::scan`], eq 6.17–6.19 corrected): the frame
//! they move is the bottle's (its origin the base), the scene names the cup's rim `cup`, the
//! bottle's `base` and `neck`, and eq 6.18's axis `pour` = `(l_c − p_c) × (l_b − p_c)`
//! normalised. A tick's SCANs map the operator's command; the world moves the bottle at the
//! start of the next step.

use nalgebra::{Isometry3, Point3, Translation3, Unit, Vector3};
use serde::{Deserialize, Serialize};
use umbra_engine::exec::{BehaviorRegistry, BehaviourCatalogue};
use umbra_engine::kb::KnowledgeBase;
use umbra_engine::phast::scan::{ScanLibrary, ScanState, ScanTick, ScanWorld, Twist};
use umbra_engine::phast::{SharedControlWorld, register_scans, with_scans};

use crate::cell::{Cell, CellError, CellInfo, EventLevel, Metric, SimClock, Tally};
use crate::operator::{Hand, OperatorModel};
use crate::scene::{Scene, colors};

const BOTTLE_HEIGHT_M: f64 = 0.22;
const BOTTLE_RADIUS_M: f64 = 0.035;
const GRASP_HEIGHT_M: f64 = 0.1;
const CUP_HEIGHT_M: f64 = 0.1;
const CUP_RADIUS_M: f64 = 0.04;

/// Configuration of the pouring cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PouringConfig {
    /// Simulation step (the joystick rate).
    pub tick_period_secs: f64,
    /// Where the cup stands (base centre).
    pub cup_m: [f64; 3],
    /// Where the bottle's base starts.
    pub bottle_start_m: [f64; 3],
    /// Water in the bottle at the start.
    pub bottle_content_l: f64,
    /// How much the operator wants in the cup.
    pub target_l: f64,
    /// The operator's top translation speed.
    pub operator_speed_m_per_s: f64,
    /// The operator's tilting rate.
    pub operator_tilt_deg_per_s: f64,
    /// The simulated operator's hand (delay, overshoot, drift, tremor, noise).
    pub operator: OperatorModel,
    /// Time to switch the joystick between translation and rotation mode.
    pub mode_switch_secs: f64,
    /// The operator starts correcting the neck position when it is this far off the cup centre
    /// while water is about to flow, and stops when it is within a third of it (or gives up
    /// after 1.5 s without progress).
    pub correction_threshold_m: f64,
}

impl Default for PouringConfig {
    fn default() -> Self {
        Self {
            tick_period_secs: 0.02,
            cup_m: [0.6, 0.0, 0.0],
            bottle_start_m: [0.15, -0.32, 0.15],
            bottle_content_l: 0.5,
            target_l: 0.2,
            operator_speed_m_per_s: 0.12,
            operator_tilt_deg_per_s: 30.0,
            operator: OperatorModel::default(),
            mode_switch_secs: 0.5,
            correction_threshold_m: 0.025,
        }
    }
}

/// One joystick command: linear (m/s) and angular (rad/s) velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OperatorCommand {
    /// Linear velocity.
    pub linear_m_per_s: Vector3<f64>,
    /// Angular velocity.
    pub angular_rad_per_s: Vector3<f64>,
}

/// The joystick mode: a 3-axis joystick moves either the position or the orientation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JoystickMode {
    /// The three axes translate.
    Translate,
    /// The three axes rotate.
    Rotate,
}

/// The pouring cell's world.
#[derive(Clone, Debug)]
pub struct PouringCell {
    config: PouringConfig,
    hand: Hand,
    world_from_bottle: Isometry3<f64>,
    command: OperatorCommand,
    mode: JoystickMode,
    switching_until_secs: f64,
    correcting: Option<(f64, f64)>,
    give_up_until_secs: f64,
    reached_cup: bool,
    mode_switches: u32,
    bottle_l: f64,
    poured_l: f64,
    spilled_l: f64,
    path_m: f64,
    max_tilt_deg: f64,
    /// The neck's horizontal distance from the cup's centre while water flows, per tick (m):
    /// the path deviation that matters when pouring.
    neck_offset_m: Tally,
    /// The largest angle of the bottle's axis out of the ideal tilting plane while water flows.
    off_plane_max_deg: f64,
    trail: Vec<Point3<f64>>,
    finished: bool,
    /// What this tick's SCANs made of the operator's command (the bottle is the frame they move).
    scan: ScanTick,
    /// Simulated time and the world's events.
    clock: SimClock,
}

impl PouringCell {
    fn now(&self) -> f64 {
        self.clock.now_secs()
    }

    /// The cup's rim centre, l_c.
    pub fn cup_rim(&self) -> Point3<f64> {
        Point3::new(self.config.cup_m[0], self.config.cup_m[1], self.config.cup_m[2] + CUP_HEIGHT_M)
    }

    fn cup_base(&self) -> Point3<f64> {
        Point3::from(self.config.cup_m)
    }

    /// The bottle's base, l_b.
    pub fn bottle_base(&self) -> Point3<f64> {
        Point3::from(self.world_from_bottle.translation.vector)
    }

    /// The bottle's neck (mouth).
    pub fn bottle_neck(&self) -> Point3<f64> {
        self.world_from_bottle * Point3::new(0.0, 0.0, BOTTLE_HEIGHT_M)
    }

    fn grasp_point(&self) -> Point3<f64> {
        self.world_from_bottle * Point3::new(0.0, 0.0, GRASP_HEIGHT_M)
    }

    /// Degrees between the bottle's axis and the vertical.
    pub fn tilt_deg(&self) -> f64 {
        tilt_deg_of(&self.world_from_bottle)
    }

    /// The rotation axis of eq 6.18 (corrected: normalised), `r = (l_c − p_c) × (l_b − p_c)`
    /// with the cup's base l_c and pouring point (rim) p_c and the bottle's base l_b.
    pub fn pour_axis(&self) -> Option<Unit<Vector3<f64>>> {
        let rim = self.cup_rim();
        let l1 = self.cup_base() - rim;
        let l2 = self.bottle_base() - rim;
        Unit::try_new(l1.cross(&l2), 1e-9)
    }

    /// The operator: bring the bottle next to the cup, then tilt until the target is poured,
    /// correcting the neck position when it drifts off the cup. A 3-axis joystick either
    /// translates or rotates; switching modes takes `mode_switch_secs`, during which nothing moves
    /// (the usual limit of assistive teleoperation that shared control addresses).
    fn operate(&mut self) {
        let t = self.now();
        let rim = self.cup_rim();
        let base = self.bottle_base();
        let neck = self.bottle_neck();
        let neck_error = Vector3::new(rim.x - neck.x, rim.y - neck.y, 0.0);
        let mut linear = Vector3::zeros();
        let mut tilt_rate = 0.0;
        let mut wanted = self.mode;
        if !self.finished {
            self.reached_cup |= (base - rim).norm() <= 0.2;
            if self.reached_cup {
                let threshold = self.config.correction_threshold_m;
                let error = neck_error.norm();
                let about_to_pour = self.tilt_deg() >= self.critical_tilt_deg() - 5.0;
                self.correcting = match self.correcting {
                    None if about_to_pour && error > threshold && t >= self.give_up_until_secs => Some((t, error)),
                    Some(_) if error < threshold / 3.0 => None,
                    Some((since, start_error)) if t - since > 1.5 && error > 0.8 * start_error => {
                        self.give_up_until_secs = t + 3.0;
                        None
                    }
                    other => other,
                };
                if self.correcting.is_some() {
                    linear = neck_error * 2.0;
                    wanted = JoystickMode::Translate;
                } else {
                    tilt_rate = self.config.operator_tilt_deg_per_s.to_radians() * if self.tilt_deg() > 100.0 { 0.3 } else { 1.0 };
                    wanted = JoystickMode::Rotate;
                }
            } else {
                let away = Vector3::new(base.x - rim.x, base.y - rim.y, 0.0).try_normalize(1e-9).unwrap_or_else(Vector3::x);
                let goal = Point3::new(rim.x + 0.18 * away.x, rim.y + 0.18 * away.y, rim.z + 0.05);
                let error = goal - base;
                linear = error.try_normalize(1e-9).unwrap_or_default() * (1.5 * error.norm()).min(self.config.operator_speed_m_per_s);
                wanted = JoystickMode::Translate;
            }
        }
        if wanted != self.mode {
            self.mode = wanted;
            self.mode_switches += 1;
            self.switching_until_secs = t + self.config.mode_switch_secs;
        }
        let axis = self.pour_axis().map_or_else(Vector3::y, Unit::into_inner);
        let angular = axis * tilt_rate;
        // The hand sends what the operator intends, late, with overshoot, drift, tremor and noise.
        let sent = self.hand.command(Twist::new(linear, angular), t);
        let (linear, angular) = (sent.linear_m_per_s, sent.angular_rad_per_s);
        self.command = if t < self.switching_until_secs || self.finished {
            OperatorCommand::default()
        } else if self.mode == JoystickMode::Translate {
            OperatorCommand { linear_m_per_s: linear, angular_rad_per_s: Vector3::zeros() }
        } else {
            OperatorCommand { linear_m_per_s: Vector3::zeros(), angular_rad_per_s: angular }
        };
    }

    fn set_bottle(&mut self, pose: Isometry3<f64>) {
        let before = self.bottle_base();
        self.world_from_bottle = pose;
        self.path_m += (self.bottle_base() - before).norm();
    }

    /// The tilt at which water reaches the neck: 60° for a full bottle, 110° for an empty one.
    fn critical_tilt_deg(&self) -> f64 {
        110.0 - 50.0 * self.bottle_l / self.config.bottle_content_l.max(1e-9)
    }

    fn pour(&mut self) {
        let dt = self.config.tick_period_secs;
        let critical_deg = self.critical_tilt_deg();
        let flow = (0.004 * (self.tilt_deg() - critical_deg)).clamp(0.0, 0.08) * dt;
        let flow = flow.min(self.bottle_l);
        if flow <= 0.0 {
            return;
        }
        self.bottle_l -= flow;
        let neck = self.bottle_neck();
        let rim = self.cup_rim();
        let over_cup = (neck.xy() - rim.xy()).norm() < CUP_RADIUS_M - 0.005 && neck.z > rim.z;
        if over_cup {
            self.poured_l += flow;
        } else {
            self.spilled_l += flow;
        }
        let offset_m = (neck.xy() - rim.xy()).norm();
        self.neck_offset_m.add(offset_m);
        // The ideal tilt turns the bottle's axis about eq 6.18's axis r, in the plane normal to
        // it: how far the axis leans out of that plane, in degrees.
        if let Some(pour_axis) = self.pour_axis() {
            let axis = self.world_from_bottle.rotation * Vector3::z();
            let off_plane_deg = axis.dot(&pour_axis).clamp(-1.0, 1.0).asin().abs().to_degrees();
            self.off_plane_max_deg = self.off_plane_max_deg.max(off_plane_deg);
        }
    }

    fn perceive(&self, kb: &mut KnowledgeBase) {
        kb.set_pose("pose", &["bottle"], crate::geometry::translation_pose(self.bottle_base()));
        let _ = kb.set_fluent("tilt", &["bottle"], self.tilt_deg());
        let _ = kb.set_fluent("poured", &["cup"], self.poured_l);
    }
}

impl Cell for PouringCell {
    type Config = PouringConfig;

    fn info() -> CellInfo {
        CellInfo {
            name: "pouring",
            title: "Pouring teleoperation with a PHAST shared-control tree",
            thesis: "§6.4.7, Fig 6.13",
            default_max_ticks: 3_000,
            reference_tree_json: include_str!("../../../assets/trees/cells/pouring_phast.json"),
        }
    }

    fn new(config: &PouringConfig, seed: u64) -> Result<(Self, KnowledgeBase), CellError> {
        if !(config.tick_period_secs > 0.0 && config.bottle_content_l > 0.0 && config.target_l > 0.0) {
            return Err(CellError::Config { cell: "pouring".into(), message: "tick period, content and target must be positive".into() });
        }
        if let Some(problem) = config.operator.problem(config.tick_period_secs) {
            return Err(CellError::Config { cell: "pouring".into(), message: problem });
        }
        let mut kb = KnowledgeBase::new();
        kb.add_object("bottle", None)?;
        kb.add_object("cup", None)?;
        let world = Self {
            config: config.clone(),
            hand: Hand::new(&config.operator, config.tick_period_secs, seed, "pouring/operator"),
            world_from_bottle: crate::geometry::translation_pose(Point3::from(config.bottle_start_m)),
            command: OperatorCommand::default(),
            mode: JoystickMode::Translate,
            switching_until_secs: 0.0,
            correcting: None,
            give_up_until_secs: 0.0,
            reached_cup: false,
            mode_switches: 0,
            bottle_l: config.bottle_content_l,
            poured_l: 0.0,
            spilled_l: 0.0,
            path_m: 0.0,
            max_tilt_deg: 0.0,
            neck_offset_m: Tally::default(),
            off_plane_max_deg: 0.0,
            trail: Vec::new(),
            finished: false,
            scan: ScanTick::begin(Isometry3::identity(), Twist::zero(), config.tick_period_secs),
            clock: SimClock::new(config.tick_period_secs),
        };
        kb.set_pose("pose", &["cup"], crate::geometry::translation_pose(world.cup_rim()));
        world.perceive(&mut kb);
        Ok((world, kb))
    }

    fn behaviours() -> BehaviourCatalogue {
        with_scans(BehaviourCatalogue::new("the pouring cell"))
    }

    fn registry() -> BehaviorRegistry<Self> {
        let mut registry = BehaviorRegistry::new();
        register_scans(&mut registry, &ScanLibrary::new());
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
        // The previous tick's SCANs moved the bottle (eq 6.12); never beyond 150° (it would
        // point at the ceiling of the cup).
        if let Some(pose) = self.scan.end()
            && tilt_deg_of(&pose) <= 150.0
        {
            self.set_bottle(pose);
        }
        self.pour();
        self.max_tilt_deg = self.max_tilt_deg.max(self.tilt_deg());
        if !self.finished && (self.poured_l >= self.config.target_l || self.bottle_l <= 1e-9) {
            self.finished = true;
            let message = format!("poured {:.3} l", self.poured_l);
            self.clock.event(EventLevel::Info, message);
        }
        if self.clock.steps().is_multiple_of(5) {
            self.trail.push(self.bottle_neck());
        }
        self.operate();
        let input = Twist::new(self.command.linear_m_per_s, self.command.angular_rad_per_s);
        self.scan = ScanTick::begin(self.world_from_bottle, input, self.config.tick_period_secs);
        self.perceive(kb);
    }

    fn is_done(&self, _kb: &KnowledgeBase) -> bool {
        self.finished
    }

    fn metrics(&self) -> Vec<Metric> {
        vec![
            Metric::new("poured_l", self.poured_l),
            Metric::new("spilled_l", self.spilled_l),
            Metric::new("bottle_path_m", self.path_m),
            Metric::new("max_tilt_deg", self.max_tilt_deg),
            Metric::new("mode_switches", f64::from(self.mode_switches)),
            Metric::new("time_s", self.now()),
            Metric::new("neck_offset_mean_mm", 1000.0 * self.neck_offset_m.mean()),
            Metric::new("neck_offset_max_mm", 1000.0 * self.neck_offset_m.max()),
            Metric::new("tilt_off_plane_max_deg", self.off_plane_max_deg),
        ]
    }

    fn static_scene(&self, scene: &mut Scene) {
        scene.add_box("static/table", Point3::new(0.4, -0.1, -0.01), Vector3::new(0.45, 0.4, 0.01), colors::WOOD);
        let base = self.cup_base();
        scene.add_box(
            "static/cup",
            Point3::new(base.x, base.y, base.z + CUP_HEIGHT_M / 2.0),
            Vector3::new(CUP_RADIUS_M, CUP_RADIUS_M, CUP_HEIGHT_M / 2.0),
            colors::BELT_WHITE,
        );
    }

    fn scene(&self, scene: &mut Scene) {
        let world_from_tcp = Isometry3::from_parts(Translation3::from(self.grasp_point().coords), self.world_from_bottle.rotation);
        scene.world_from_tcp = Some(world_from_tcp);
        let center = self.world_from_bottle * Point3::new(0.0, 0.0, BOTTLE_HEIGHT_M / 2.0);
        let pose = Isometry3::from_parts(Translation3::from(center.coords), self.world_from_bottle.rotation);
        scene.add_oriented_box(
            "objects/bottle",
            &pose,
            Vector3::new(BOTTLE_RADIUS_M, BOTTLE_RADIUS_M, BOTTLE_HEIGHT_M / 2.0),
            colors::GREEN,
            Some("bottle".into()),
        );
        let fill_height = CUP_HEIGHT_M * (self.poured_l / 0.3).min(1.0);
        if fill_height > 0.0 {
            let base = self.cup_base();
            scene.add_box(
                "objects/water",
                Point3::new(base.x, base.y, base.z + fill_height / 2.0),
                Vector3::new(CUP_RADIUS_M * 0.95, CUP_RADIUS_M * 0.95, fill_height / 2.0),
                colors::WATER,
            );
        }
        scene.add_point("objects/neck", self.bottle_neck(), 0.01, colors::RED, Some("neck".into()));
        if self.trail.len() > 1 {
            scene.add_line("objects/neck_trail", self.trail.clone(), 0.002, colors::RED);
        }
        scene.add_line(
            "human/joystick_command",
            vec![self.grasp_point(), self.grasp_point() + self.command.linear_m_per_s],
            0.004,
            colors::HUMAN,
        );
        scene.add_signal("tilt_deg", self.tilt_deg());
        scene.add_signal("distance_to_cup_m", (self.bottle_base() - self.cup_rim()).norm());
        scene.add_signal("poured_l", self.poured_l);
        scene.add_signal("spilled_l", self.spilled_l);
    }
}

/// Degrees between the axis of a bottle at `world_from_bottle` and the vertical.
fn tilt_deg_of(world_from_bottle: &Isometry3<f64>) -> f64 {
    let axis = world_from_bottle.rotation * Vector3::z();
    axis.z.clamp(-1.0, 1.0).acos().to_degrees()
}

/// The scene the SCANs see: the cup's rim (`cup`), the bottle's base and neck (`base`, `neck`)
/// and eq 6.18's rotation axis (`pour`).
impl ScanWorld for PouringCell {
    fn point(&self, name: &str) -> Option<Point3<f64>> {
        match name {
            "cup" => Some(self.cup_rim()),
            "base" => Some(self.bottle_base()),
            "neck" => Some(self.bottle_neck()),
            _ => None,
        }
    }

    fn axis(&self, name: &str) -> Option<Vector3<f64>> {
        (name == "pour").then(|| self.pour_axis().map(Unit::into_inner)).flatten()
    }
}

impl SharedControlWorld for PouringCell {
    fn scan_state(&self) -> ScanState {
        self.scan.state()
    }

    fn set_scan_state(&mut self, state: ScanState) {
        self.scan.set(state);
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use nalgebra::{Rotation3, UnitQuaternion};
    use umbra_engine::phast::scan::{ScanFunction, step};
    use umbra_engine::tree::LeafCall;

    use super::*;

    fn scan(name: &str, args: &[&str]) -> ScanFunction {
        ScanFunction::from_call(&LeafCall::new(name, args), &ScanLibrary::new()).unwrap()
    }

    #[test]
    fn eq_6_17_projects_on_the_unit_direction() {
        let (mut world, _) = PouringCell::new(&PouringConfig::default(), 1).unwrap();
        world.world_from_bottle = Isometry3::translation(world.cup_rim().x - 0.5, world.cup_rim().y, world.cup_rim().z);
        let input = Twist::new(Vector3::new(1.0, 2.0, 0.0), Vector3::zeros());
        let next = step(&[scan("project_to", &["cup"])], input, world.world_from_bottle, 0.01, &world);
        let moved = next.translation.vector - world.world_from_bottle.translation.vector;
        assert!((moved - Vector3::new(0.01, 0.0, 0.0)).norm() < 1e-12, "{moved}");
        // The printed form l_b + (lᵘ_b · ‖L‖)·‖L‖ scales by the squared length of L: with
        // ‖L‖ = 0.5 it would move by 0.25 of the along-line command — not the operator's input.
        let printed_step = 0.01 * 0.5 * 0.5;
        assert!((printed_step - moved.x).abs() > 1e-3);
    }

    #[test]
    #[allow(clippy::many_single_char_names)]
    fn eq_6_19_is_rodrigues_with_a_normalised_axis() {
        let raw = Vector3::new(1.0, 2.0, 3.0);
        let axis = Unit::new_normalize(raw);
        let theta: f64 = 0.7;
        let rotation = Rotation3::from_axis_angle(&axis, theta);
        let (x, y, z) = (axis.x, axis.y, axis.z);
        let (c, s) = (theta.cos(), theta.sin());
        // Entry (2,3), 1-based: yz(1−c) − xs (the printed yz(1−c) − zs is not a rotation).
        assert!((rotation[(1, 2)] - (y * z * (1.0 - c) - x * s)).abs() < 1e-12);
        assert!((rotation[(1, 2)] - (y * z * (1.0 - c) - z * s)).abs() > 1e-3);
        // The unnormalised axis in the printed matrix is not orthogonal.
        let (x, y, z) = (raw.x, raw.y, raw.z);
        let printed_00 = c + x * x * (1.0 - c);
        let printed_10 = x * y * (1.0 - c) + z * s;
        let printed_20 = x * z * (1.0 - c) - y * s;
        assert!((printed_00 * printed_00 + printed_10 * printed_10 + printed_20 * printed_20 - 1.0).abs() > 1e-2);
        // And the engine's rotation about a point is T(p)·R·T(−p).
        let pivot = Point3::new(0.3, -0.2, 0.5);
        let about = Translation3::from(pivot.coords) * UnitQuaternion::from_rotation_matrix(&rotation) * Translation3::from(-pivot.coords);
        assert!((about * pivot - pivot).norm() < 1e-12);
    }

    #[test]
    fn rotating_around_the_neck_keeps_the_mouth_in_place() {
        let (world, _) = PouringCell::new(&PouringConfig::default(), 1).unwrap();
        let neck = world.bottle_neck();
        let axis = world.pour_axis().unwrap();
        let input = Twist::new(Vector3::zeros(), axis.into_inner() * 5.0);
        let next = step(&[scan("rotate_around", &["neck", "pour"])], input, world.world_from_bottle, 0.1, &world);
        let moved_neck = next * Point3::new(0.0, 0.0, BOTTLE_HEIGHT_M);
        assert!((moved_neck - neck).norm() < 1e-12);
        assert!((tilt_deg_of(&next) - 0.5_f64.to_degrees()).abs() < 1e-9);
    }
}
