//! Behaviours of the nut-and-bolt cell: `move_to(nut|bolt)`, `pick`, `place`, and the Fig 4.11
//! reactions `select_new_nut`, `stop`, `plan_new_route`, plus `hold_position` (Fig 4.12a).

use nalgebra::Point3;
use umbra_engine::Status;
use umbra_engine::exec::{ActionBehavior, BehaviorRegistry, BehaviourCatalogue, BehaviourKind, LeafContext};
use umbra_engine::kb::KnowledgeBase;
use umbra_engine::tree::LeafCall;

use super::NutBoltCell;
use crate::cell::EventLevel;
use crate::geometry::{Route, step_towards};

type Ctx<'a, 'b> = LeafContext<'a, NutBoltCell>;

/// The actions of [`register`], as data.
pub(super) fn catalogue(catalogue: BehaviourCatalogue) -> BehaviourCatalogue {
    catalogue
        .with(BehaviourKind::Action, "move_to", &["target"], "moves the tool to `nut` (the selected nut) or `bolt` (the next free bolt)")
        .with(BehaviourKind::Action, "pick", &[], "closes the gripper on the nut under the tool")
        .with(BehaviourKind::Action, "place", &[], "screws the held nut onto the bolt under the tool")
        .with(BehaviourKind::Action, "stop", &[], "stops and retreats from the human")
        .with(BehaviourKind::Action, "select_new_nut", &[], "selects another available nut after a drop")
        .with(BehaviourKind::Action, "plan_new_route", &[], "plans a route around the displaced obstacle")
        .with(BehaviourKind::Action, "hold_position", &[], "holds the current position (RUNNING)")
}

pub(super) fn register(registry: &mut BehaviorRegistry<NutBoltCell>) {
    registry.register_action("move_to", |call| {
        let target = match call.args.as_slice() {
            [target] if target == "nut" => Target::Nut,
            [target] if target == "bolt" => Target::Bolt,
            _ => return Err("move_to takes one target: `nut` (the selected nut) or `bolt` (the next free bolt)".to_owned()),
        };
        Ok(Box::new(MoveTo { target, route: None }) as Box<dyn ActionBehavior<NutBoltCell>>)
    });
    registry.register_action("pick", |call| no_args(call).map(|()| Box::new(Dwell::new(DwellKind::Pick)) as Box<dyn ActionBehavior<_>>));
    registry.register_action("place", |call| no_args(call).map(|()| Box::new(Dwell::new(DwellKind::Place)) as Box<dyn ActionBehavior<_>>));
    registry.register_action("stop", |call| no_args(call).map(|()| Box::new(Stop { retreat_to: None }) as Box<dyn ActionBehavior<_>>));
    registry.register_action_fn("select_new_nut", select_new_nut);
    registry.register_action_fn("plan_new_route", plan_new_route);
    registry.register_action_fn("hold_position", |_ctx: &mut Ctx<'_, '_>| Status::Running);
}

fn no_args(call: &LeafCall) -> Result<(), String> {
    if call.args.is_empty() { Ok(()) } else { Err(format!("`{}` takes no arguments", call.name)) }
}

/// The nut the robot believes it holds.
fn believed_held(kb: &KnowledgeBase, world: &NutBoltCell) -> Option<String> {
    world.nuts.iter().map(|nut| nut.name.clone()).find(|name| kb.holds("holding", &[name]))
}

/// The selected nut, or the nearest available one (then selected).
fn selected_nut(kb: &mut KnowledgeBase, world: &NutBoltCell) -> Option<(String, Point3<f64>)> {
    let names: Vec<String> = world.nuts.iter().map(|nut| nut.name.clone()).collect();
    let pose_of = |kb: &KnowledgeBase, name: &str| kb.pose("pose", &[name]).map(|pose| Point3::from(pose.translation.vector));
    if let Some(name) = names.iter().find(|name| kb.holds("selected", &[name.as_str()])) {
        return pose_of(kb, name).map(|p| (name.clone(), p));
    }
    let tcp = world.tcp;
    let nearest = names
        .iter()
        .filter(|name| kb.holds("available", &[name.as_str()]))
        .filter_map(|name| pose_of(kb, name).map(|p| (name.clone(), p)))
        .min_by(|a, b| (a.1 - tcp).norm().total_cmp(&(b.1 - tcp).norm()))?;
    kb.assert_atom("selected", &[&nearest.0]);
    Some(nearest)
}

fn next_free_bolt(kb: &KnowledgeBase, world: &NutBoltCell) -> Option<usize> {
    (0..world.bolts.len()).find(|b| !kb.holds("assembled", &[&format!("bolt_{b}")]))
}

fn detour_z(kb: &KnowledgeBase) -> Option<f64> {
    kb.fluent("detour-z", &[])
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Target {
    Nut,
    Bolt,
}

/// `move_to(nut|bolt)`: travel at transit height (or over a known obstacle), Running until there.
struct MoveTo {
    target: Target,
    route: Option<Route>,
}

impl ActionBehavior<NutBoltCell> for MoveTo {
    fn tick(&mut self, ctx: &mut Ctx<'_, '_>) -> Status {
        if self.route.is_none() {
            let goal = match self.target {
                Target::Nut => match selected_nut(ctx.kb, ctx.world) {
                    Some((_, position)) => position,
                    None => return Status::Failure,
                },
                Target::Bolt => match next_free_bolt(ctx.kb, ctx.world) {
                    Some(bolt) => {
                        ctx.kb.assert_atom("target-bolt", &[&format!("bolt_{bolt}")]);
                        ctx.world.bolt_place_point(bolt)
                    }
                    None => return Status::Failure,
                },
            };
            self.route = Some(ctx.world.route_to(goal, detour_z(ctx.kb)));
        }
        let Some(route) = self.route.as_mut() else { return Status::Failure };
        let world = &mut *ctx.world;
        let (next, arrived) = route.advance(world.tcp, world.config().tcp_speed_m_per_s, world.config().tick_period_secs);
        world.tcp = next;
        if arrived {
            self.route = None;
            Status::Success
        } else {
            Status::Running
        }
    }

    fn halt(&mut self, _ctx: &mut Ctx<'_, '_>) {
        self.route = None;
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum DwellKind {
    Pick,
    Place,
}

/// `pick` / `place`: close or open the gripper over `grasp_secs` / `place_secs`.
struct Dwell {
    kind: DwellKind,
    ticks: u32,
}

impl Dwell {
    fn new(kind: DwellKind) -> Self {
        Self { kind, ticks: 0 }
    }
}

impl ActionBehavior<NutBoltCell> for Dwell {
    fn tick(&mut self, ctx: &mut Ctx<'_, '_>) -> Status {
        let config = ctx.world.config();
        let needed = match self.kind {
            DwellKind::Pick => config.grasp_secs,
            DwellKind::Place => config.place_secs,
        };
        let dt = config.tick_period_secs;
        if self.ticks == 0 && self.kind == DwellKind::Pick {
            ctx.world.begin_grasp();
        }
        self.ticks += 1;
        if f64::from(self.ticks) * dt + 1e-9 < needed {
            return Status::Running;
        }
        self.ticks = 0;
        match self.kind {
            DwellKind::Pick => pick(ctx),
            DwellKind::Place => place(ctx),
        }
    }

    fn halt(&mut self, ctx: &mut Ctx<'_, '_>) {
        if self.kind == DwellKind::Pick && self.ticks > 0 && ctx.world.held.is_none() {
            ctx.world.open_gripper();
        }
        self.ticks = 0;
    }
}

/// Closes the gripper. The belief follows the action's model (holding the selected nut) when a
/// nut is under the tool; with none there, the pick fails.
fn pick(ctx: &mut Ctx<'_, '_>) -> Status {
    let Some((name, _)) = selected_nut(ctx.kb, ctx.world) else { return Status::Failure };
    if ctx.world.close_gripper().is_none() {
        ctx.world.open_gripper();
        return Status::Failure;
    }
    ctx.kb.retract_atom("selected", &[&name]);
    ctx.kb.retract_atom("available", &[&name]);
    ctx.kb.retract_atom("free", &[]);
    ctx.kb.assert_atom("holding", &[&name]);
    Status::Success
}

/// Puts whatever is in the gripper on the target bolt; the belief is the model's effect
/// `(assembled bolt)` — the naive tree of Fig 4.10 cannot tell that nothing was placed.
fn place(ctx: &mut Ctx<'_, '_>) -> Status {
    let Some(bolt) = next_free_bolt(ctx.kb, ctx.world) else { return Status::Failure };
    let name = format!("bolt_{bolt}");
    if (ctx.world.tcp - ctx.world.bolt_place_point(bolt)).norm() > 0.01 {
        return Status::Failure;
    }
    ctx.world.release_on_bolt(bolt);
    if let Some(nut) = believed_held(ctx.kb, ctx.world) {
        ctx.kb.retract_atom("holding", &[&nut]);
    }
    ctx.kb.retract_atom("target-bolt", &[&name]);
    ctx.kb.assert_atom("assembled", &[&name]);
    ctx.kb.assert_atom("free", &[]);
    Status::Success
}

/// Fig 4.11: a gripper anomaly means the nut was dropped — forget it and select a new one.
fn select_new_nut(ctx: &mut Ctx<'_, '_>) -> Status {
    if let Some(nut) = believed_held(ctx.kb, ctx.world) {
        ctx.kb.retract_atom("holding", &[&nut]);
        ctx.kb.assert_atom("dropped", &[&nut]);
        ctx.world.event(EventLevel::Info, format!("gripper anomaly: {nut} considered dropped, selecting a new nut"));
    }
    ctx.world.open_gripper();
    ctx.kb.assert_atom("free", &[]);
    if selected_nut(ctx.kb, ctx.world).is_some() { Status::Success } else { Status::Failure }
}

/// Fig 4.11: after a collision, remember the obstacle and route over it from now on.
fn plan_new_route(ctx: &mut Ctx<'_, '_>) -> Status {
    let Some(contact) = ctx.world.contact_point() else { return Status::Failure };
    ctx.kb.assert_atom("obstacle-known", &[]);
    ctx.kb.set_pose("pose", &["obstacle"], crate::geometry::translation_pose(contact));
    // The height of the obstacle is unknown: clear the contact point by 12 cm.
    let clearance = contact.z + 0.12;
    let _ = ctx.kb.set_fluent("detour-z", &[], clearance);
    ctx.world.event(EventLevel::Info, format!("new route: transfers now at z = {clearance:.2} m"));
    Status::Success
}

/// Fig 4.11 collision reaction: stop, then back off along the reverse of the last motion.
struct Stop {
    retreat_to: Option<Point3<f64>>,
}

impl ActionBehavior<NutBoltCell> for Stop {
    fn tick(&mut self, ctx: &mut Ctx<'_, '_>) -> Status {
        let world = &mut *ctx.world;
        let config = world.config().clone();
        let target = *self.retreat_to.get_or_insert_with(|| {
            let motion = world.last_motion();
            let back = if motion.norm() > 1e-9 { -motion.normalize() } else { nalgebra::Vector3::z() };
            world.tcp + back * config.retreat_m
        });
        let (next, arrived) = step_towards(world.tcp, target, config.retreat_speed_m_per_s, config.tick_period_secs);
        world.tcp = next;
        if arrived {
            self.retreat_to = None;
            Status::Success
        } else {
            Status::Running
        }
    }

    fn halt(&mut self, _ctx: &mut Ctx<'_, '_>) {
        self.retreat_to = None;
    }
}
