//! Shared Control Action Node functions (thesis §6.4.3, eq 6.10–6.12, eq 6.17–6.19 corrected):
//! each maps the operator's 6-D input and the controlled frame's pose to the next state,
//! `s' = f(I, s)`, and the SCANs of one phase compose in order, `s' = f_k(I, … f_1(I, s))`.
//!
//! **The state** a phase's functions pass along is a [`ScanState`]: the pose so far and the
//! command still to apply. An input mapping changes the command (restricts it to world axes,
//! scales it); an active constraint turns it into motion of its own (a rotation about a point)
//! or constrains it (onto a line). After the last function the rest of the command moves the
//! frame for one time step ([`ScanState::finish`]). So composition order matters as eq 6.12
//! says: scaling before a rotation speeds the rotation up, scaling after it does nothing.
//!
//! **The built-ins** ([`ScanFunction::from_call`]), by their SCAN node's call:
//! - `identity` (𝓘, Alg 11's p₀): passes the command on;
//! - `restrict_axes(a…)`: keeps the command's components along the named world axes (`x y z`
//!   linear, `rx ry rz` angular) — the input mapping of an SCT;
//! - `project_to(target)`: eq 6.17 corrected, the frame's position moves only along the line
//!   from where it is to the named point: `l' = l + ((lᵘ − l)·û)û`, `û = (target − l)/‖target −
//!   l‖`; its orientation stays free (add `restrict_axes(x y z)` to hold it);
//! - `rotate_around(pivot, axis)`: eq 6.18/6.19 corrected, the frame turns about the named
//!   point around the named (normalised) axis by the command's angular component along it:
//!   `T(p)·R(r̂, θ)·T(−p)` with `R` from `Rotation3::from_axis_angle`;
//! - `scale(k)` or `scale(k_linear, k_angular)`: scales the command.
//!
//! **More functions** come from the caller: [`ScanFunction::Custom`] holds any
//! [`CustomScan`], built by a [`ScanLibrary`] entry registered under its call name.
//!
//! Points and axes are named (`cup`, `neck`, `pour`) and resolved by the world each tick
//! through [`ScanWorld`], since they move with the scene.

use std::collections::BTreeMap;
use std::fmt;
use std::rc::Rc;

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::tree::LeafCall;

/// The operator's 6-D input, in the world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Twist {
    /// Linear velocity (m/s).
    pub linear_m_per_s: Vector3<f64>,
    /// Angular velocity (rad/s), an axis scaled by the rate.
    pub angular_rad_per_s: Vector3<f64>,
}

impl Twist {
    /// A twist from its linear and angular parts.
    pub fn new(linear_m_per_s: Vector3<f64>, angular_rad_per_s: Vector3<f64>) -> Self {
        Self { linear_m_per_s, angular_rad_per_s }
    }

    /// No motion.
    pub fn zero() -> Self {
        Self::default()
    }
}

/// What the functions of one phase pass along (eq 6.12).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanState {
    /// The controlled frame (the TCP, or the object it holds) in the world, as moved so far.
    pub world_from_frame: Isometry3<f64>,
    /// The command still to apply.
    pub command: Twist,
    /// The step's duration (s).
    pub dt_secs: f64,
}

impl ScanState {
    /// The state at the start of a step: the frame where it is, the operator's input unmapped.
    pub fn new(world_from_frame: Isometry3<f64>, input: Twist, dt_secs: f64) -> Self {
        Self { world_from_frame, command: input, dt_secs }
    }

    /// The pose after the step: the rest of the command applied for `dt_secs` — translated by
    /// the linear part, turned about the frame's origin by the angular part.
    pub fn finish(&self) -> Isometry3<f64> {
        let origin = Point3::from(self.world_from_frame.translation.vector);
        let turned = rotation_about(origin, &UnitQuaternion::from_scaled_axis(self.command.angular_rad_per_s * self.dt_secs));
        Translation3::from(self.command.linear_m_per_s * self.dt_secs) * turned * self.world_from_frame
    }
}

/// `T(p)·R·T(−p)`: the rigid motion that turns about `pivot` (eq 6.19 as a transform).
fn rotation_about(pivot: Point3<f64>, rotation: &UnitQuaternion<f64>) -> Isometry3<f64> {
    Translation3::from(pivot.coords) * Isometry3::from_parts(Translation3::identity(), *rotation) * Translation3::from(-pivot.coords)
}

/// Named points and axes of the scene, resolved each step.
pub trait ScanWorld {
    /// The point called `name` (e.g. `cup`), in the world frame.
    fn point(&self, name: &str) -> Option<Point3<f64>>;
    /// The axis called `name` (e.g. `pour`), in the world frame; need not be normalised.
    fn axis(&self, name: &str) -> Option<Vector3<f64>>;
}

/// A function registered by the caller (see [`ScanLibrary`]).
pub trait CustomScan {
    /// `s' = f(I, s)` for one step; `world` resolves named points and axes.
    fn apply(&self, state: ScanState, world: &dyn ScanWorld) -> ScanState;
}

/// Builds a [`CustomScan`] from its call's arguments (an `Err` explains a bad argument).
pub type CustomScanFactory = Rc<dyn Fn(&[String]) -> Result<Rc<dyn CustomScan>, String>>;

/// Functions beyond the built-ins, by call name.
#[derive(Clone, Default)]
pub struct ScanLibrary {
    custom: BTreeMap<String, CustomScanFactory>,
}

impl fmt::Debug for ScanLibrary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ScanLibrary").field("custom", &self.custom.keys().collect::<Vec<_>>()).finish()
    }
}

impl ScanLibrary {
    /// The built-ins only.
    pub fn new() -> Self {
        Self::default()
    }

    /// Registers `factory` under `name` (replacing a registered one; built-in names win).
    pub fn register(&mut self, name: &str, factory: impl Fn(&[String]) -> Result<Rc<dyn CustomScan>, String> + 'static) {
        self.custom.insert(name.to_owned(), Rc::new(factory));
    }

    /// The names the library knows: the built-ins, then the registered ones.
    pub fn names(&self) -> Vec<&str> {
        BUILT_INS.iter().copied().chain(self.custom.keys().map(String::as_str)).collect()
    }
}

/// The built-in functions' call names.
pub const BUILT_INS: [&str; 5] = ["identity", "restrict_axes", "project_to", "rotate_around", "scale"];

/// One SCAN function, its parameters parsed.
#[derive(Clone)]
pub enum ScanFunction {
    /// 𝓘: the command passes unchanged.
    Identity,
    /// Keeps the command's components along the chosen world axes.
    RestrictAxes {
        /// `x y z` kept.
        linear: [bool; 3],
        /// `rx ry rz` kept.
        angular: [bool; 3],
    },
    /// Eq 6.17 corrected: the position moves only along the line to the named point.
    ProjectTo {
        /// The target point's name.
        target: String,
    },
    /// Eq 6.18/6.19 corrected: a turn about the named point around the named axis.
    RotateAround {
        /// The pivot's name.
        pivot: String,
        /// The axis's name.
        axis: String,
    },
    /// Scales the command.
    Scale {
        /// Factor of the linear part.
        linear: f64,
        /// Factor of the angular part.
        angular: f64,
    },
    /// A registered function.
    Custom {
        /// Its call name.
        name: String,
        /// The function.
        function: Rc<dyn CustomScan>,
    },
}

impl fmt::Debug for ScanFunction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Identity => f.write_str("Identity"),
            Self::RestrictAxes { linear, angular } => {
                f.debug_struct("RestrictAxes").field("linear", linear).field("angular", angular).finish()
            }
            Self::ProjectTo { target } => f.debug_struct("ProjectTo").field("target", target).finish(),
            Self::RotateAround { pivot, axis } => f.debug_struct("RotateAround").field("pivot", pivot).field("axis", axis).finish(),
            Self::Scale { linear, angular } => f.debug_struct("Scale").field("linear", linear).field("angular", angular).finish(),
            Self::Custom { name, .. } => f.debug_struct("Custom").field("name", name).finish(),
        }
    }
}

/// The axis names of `restrict_axes`, in component order.
const AXES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

impl ScanFunction {
    /// The function a SCAN node's call names, its arguments checked; `library` supplies the
    /// registered ones.
    pub fn from_call(call: &LeafCall, library: &ScanLibrary) -> Result<Self, String> {
        let args = &call.args;
        match call.name.as_str() {
            "identity" => match args.as_slice() {
                [] => Ok(Self::Identity),
                _ => Err("identity takes no arguments".to_owned()),
            },
            "restrict_axes" => {
                let mut kept = [false; 6];
                let names = args.iter().flat_map(|arg| arg.split([' ', ','])).filter(|name| !name.is_empty());
                for name in names {
                    let Some(index) = AXES.iter().position(|axis| axis.eq_ignore_ascii_case(name)) else {
                        return Err(format!("restrict_axes: `{name}` is not an axis; expected some of x y z rx ry rz"));
                    };
                    kept[index] = true;
                }
                if !kept.contains(&true) {
                    return Err("restrict_axes needs at least one axis of x y z rx ry rz".to_owned());
                }
                Ok(Self::RestrictAxes { linear: [kept[0], kept[1], kept[2]], angular: [kept[3], kept[4], kept[5]] })
            }
            "project_to" => match args.as_slice() {
                [target] => Ok(Self::ProjectTo { target: target.clone() }),
                _ => Err("project_to takes the target point, e.g. project_to(cup)".to_owned()),
            },
            "rotate_around" => match args.as_slice() {
                [pivot, axis] => Ok(Self::RotateAround { pivot: pivot.clone(), axis: axis.clone() }),
                _ => Err("rotate_around takes the pivot point and the axis, e.g. rotate_around(neck, pour)".to_owned()),
            },
            "scale" => {
                let number = |text: &String| {
                    text.trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|k| k.is_finite())
                        .ok_or_else(|| format!("scale: `{text}` is not a finite number"))
                };
                match args.as_slice() {
                    [k] => number(k).map(|k| Self::Scale { linear: k, angular: k }),
                    [linear, angular] => Ok(Self::Scale { linear: number(linear)?, angular: number(angular)? }),
                    _ => Err("scale takes one factor, or a linear and an angular factor".to_owned()),
                }
            }
            name => match library.custom.get(name) {
                Some(factory) => factory(args).map(|function| Self::Custom { name: name.to_owned(), function }),
                None => Err(format!("`{name}` is not a shared-control function; known: {}", library.names().join(", "))),
            },
        }
    }

    /// `s' = f(I, s)` for one step. Where the function cannot say how to move — a point or
    /// axis the world does not know, a zero-length axis — it drops the command, so the frame
    /// stays rather than following the unconstrained input.
    pub fn apply(&self, state: ScanState, world: &dyn ScanWorld) -> ScanState {
        let hold = ScanState { command: Twist::zero(), ..state };
        match self {
            Self::Identity => state,
            Self::RestrictAxes { linear, angular } => {
                let keep = |vector: Vector3<f64>, mask: &[bool; 3]| Vector3::from_fn(|row, _| if mask[row] { vector[row] } else { 0.0 });
                let command = Twist::new(keep(state.command.linear_m_per_s, linear), keep(state.command.angular_rad_per_s, angular));
                ScanState { command, ..state }
            }
            Self::ProjectTo { target } => {
                let Some(target) = world.point(target) else { return hold };
                let here = Point3::from(state.world_from_frame.translation.vector);
                let along = (target - here)
                    .try_normalize(1e-12)
                    .map_or_else(Vector3::zeros, |direction| direction * state.command.linear_m_per_s.dot(&direction));
                ScanState { command: Twist::new(along, state.command.angular_rad_per_s), ..state }
            }
            Self::RotateAround { pivot, axis } => {
                let (Some(pivot), Some(axis)) = (world.point(pivot), world.axis(axis)) else { return hold };
                let Some(axis) = Unit::try_new(axis, 1e-12) else { return hold };
                let angle = state.command.angular_rad_per_s.dot(&axis) * state.dt_secs;
                let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_axis_angle(&axis, angle));
                let world_from_frame = rotation_about(pivot, &rotation) * state.world_from_frame;
                ScanState { world_from_frame, command: Twist::zero(), dt_secs: state.dt_secs }
            }
            Self::Scale { linear, angular } => {
                let command = Twist::new(state.command.linear_m_per_s * *linear, state.command.angular_rad_per_s * *angular);
                ScanState { command, ..state }
            }
            Self::Custom { function, .. } => function.apply(state, world),
        }
    }
}

/// One step of a phase (eq 6.12): `functions` applied in order to the operator's `input` from
/// `world_from_frame`, then the rest of the command for `dt_secs`. With no function (no SCAN
/// ticked) the frame stays where it is.
pub fn step(
    functions: &[ScanFunction],
    input: Twist,
    world_from_frame: Isometry3<f64>,
    dt_secs: f64,
    world: &dyn ScanWorld,
) -> Isometry3<f64> {
    if functions.is_empty() {
        return world_from_frame;
    }
    functions.iter().fold(ScanState::new(world_from_frame, input, dt_secs), |state, function| function.apply(state, world)).finish()
}

/// One tick of a world's SCANs (what a [`super::SharedControlWorld`] keeps): begun with the
/// frame's pose and the operator's input, mapped by each SCAN ticked, and ended with the pose
/// to move to — `None` when no SCAN ran, so the frame stays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanTick {
    state: ScanState,
    touched: bool,
}

impl ScanTick {
    /// A tick starting from `world_from_frame` with the operator's `input`.
    pub fn begin(world_from_frame: Isometry3<f64>, input: Twist, dt_secs: f64) -> Self {
        Self { state: ScanState::new(world_from_frame, input, dt_secs), touched: false }
    }

    /// The state so far.
    pub fn state(&self) -> ScanState {
        self.state
    }

    /// Stores what a SCAN produced.
    pub fn set(&mut self, state: ScanState) {
        self.state = state;
        self.touched = true;
    }

    /// The pose after the tick, if a SCAN ran.
    pub fn end(&self) -> Option<Isometry3<f64>> {
        self.touched.then(|| self.state.finish())
    }
}
