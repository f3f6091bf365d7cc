//! What a cell looks like at one instant, independent of any viewer: boxes, points, lines and
//! frames with colours, the end-effector pose, and extra signals to plot.
//!
//! Cells describe themselves with a [`Scene`]; the rerun streamer (feature `rerun`) turns it
//! into `Boxes3D`, `Points3D`, `LineStrips3D` and `Transform3D` entities, and tests inspect it
//! directly. Paths are relative (`objects/cube_3`); the streamer puts them under `world/`.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

/// An RGBA colour.
pub type Rgba = [u8; 4];

/// Colours used across cells.
pub mod colors {
    use super::Rgba;
    /// Red cubes, alarms.
    pub const RED: Rgba = [220, 50, 47, 255];
    /// Green cubes, safe states.
    pub const GREEN: Rgba = [60, 180, 75, 255];
    /// Blue cubes.
    pub const BLUE: Rgba = [38, 110, 220, 255];
    /// The black source belt.
    pub const BELT_BLACK: Rgba = [40, 40, 40, 255];
    /// The white target belt.
    pub const BELT_WHITE: Rgba = [225, 225, 225, 255];
    /// Steel parts (nuts, bolts, the manipulator).
    pub const STEEL: Rgba = [150, 155, 165, 255];
    /// Furniture (tables, containers).
    pub const WOOD: Rgba = [170, 130, 90, 255];
    /// The human co-worker / operator.
    pub const HUMAN: Rgba = [240, 170, 120, 255];
    /// The robot's tool.
    pub const TOOL: Rgba = [255, 200, 0, 255];
    /// Transparent window overlays (detection, reach).
    pub const WINDOW_RED: Rgba = [220, 50, 47, 70];
    /// Transparent reach-window overlay.
    pub const WINDOW_GREEN: Rgba = [60, 180, 75, 70];
    /// Transparent tracking-window overlay.
    pub const WINDOW_YELLOW: Rgba = [230, 200, 40, 70];
    /// Obstacles.
    pub const OBSTACLE: Rgba = [200, 60, 160, 255];
    /// Hot metal.
    pub const HOT: Rgba = [255, 120, 30, 255];
    /// Water.
    pub const WATER: Rgba = [80, 160, 255, 200];
}

/// A geometric primitive.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// An oriented box.
    Box {
        /// Centre in metres.
        center: Point3<f64>,
        /// Half extents in metres.
        half_size: Vector3<f64>,
        /// Orientation.
        rotation: UnitQuaternion<f64>,
    },
    /// A sphere drawn as a point.
    Point {
        /// Position in metres.
        position: Point3<f64>,
        /// Radius in metres.
        radius_m: f64,
    },
    /// A polyline.
    Line {
        /// Vertices in metres.
        points: Vec<Point3<f64>>,
        /// Line radius in metres.
        radius_m: f64,
    },
}

/// One thing in the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneItem {
    /// Relative entity path, e.g. `objects/cube_3`.
    pub path: String,
    /// The primitive.
    pub shape: Shape,
    /// Colour.
    pub color: Rgba,
    /// Optional label shown next to the item.
    pub label: Option<String>,
}

/// The state of a cell at one instant.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// The robot's end-effector pose (`world_from_tcp`), if the cell has a robot.
    pub world_from_tcp: Option<Isometry3<f64>>,
    /// Primitives.
    pub items: Vec<SceneItem>,
    /// Extra signals to plot (name, value), e.g. `gripper_torque_nm`.
    pub signals: Vec<(String, f64)>,
}

impl Scene {
    /// Removes everything (keeps the allocations).
    pub fn clear(&mut self) {
        self.world_from_tcp = None;
        self.items.clear();
        self.signals.clear();
    }

    /// Adds an axis-aligned box.
    pub fn add_box(&mut self, path: impl Into<String>, center: Point3<f64>, half_size: Vector3<f64>, color: Rgba) {
        self.items.push(SceneItem {
            path: path.into(),
            shape: Shape::Box { center, half_size, rotation: UnitQuaternion::identity() },
            color,
            label: None,
        });
    }

    /// Adds an oriented box.
    pub fn add_oriented_box(
        &mut self,
        path: impl Into<String>,
        pose: &Isometry3<f64>,
        half_size: Vector3<f64>,
        color: Rgba,
        label: Option<String>,
    ) {
        self.items.push(SceneItem {
            path: path.into(),
            shape: Shape::Box { center: Point3::from(pose.translation.vector), half_size, rotation: pose.rotation },
            color,
            label,
        });
    }

    /// Adds a labelled point.
    pub fn add_point(&mut self, path: impl Into<String>, position: Point3<f64>, radius_m: f64, color: Rgba, label: Option<String>) {
        self.items.push(SceneItem { path: path.into(), shape: Shape::Point { position, radius_m }, color, label });
    }

    /// Adds a polyline.
    pub fn add_line(&mut self, path: impl Into<String>, points: Vec<Point3<f64>>, radius_m: f64, color: Rgba) {
        self.items.push(SceneItem { path: path.into(), shape: Shape::Line { points, radius_m }, color, label: None });
    }

    /// Adds a signal to plot.
    pub fn add_signal(&mut self, name: impl Into<String>, value: f64) {
        self.signals.push((name.into(), value));
    }

    /// The item at `path`, if any.
    pub fn item(&self, path: &str) -> Option<&SceneItem> {
        self.items.iter().find(|item| item.path == path)
    }
}
