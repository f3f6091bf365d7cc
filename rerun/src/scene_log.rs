//! Logging a cell's [`Scene`] (the one writer of the `world/…` and `signals/…` entities): static
//! parts once, then per tick the end-effector pose and trail, the items (cleared when they
//! disappear) and the signals. Both streamers — one tree, several dispatched trees — use it.

use std::collections::BTreeSet;

use rerun::RecordingStream;
use umbra_cells::CellError;
use umbra_cells::scene::{Scene, SceneItem, Shape};

use crate::observer_error;

/// What the scene logging keeps between ticks.
#[derive(Default)]
pub(crate) struct SceneLog {
    trail: Vec<[f32; 3]>,
    dynamic_paths: BTreeSet<String>,
    scene: Scene,
}

impl SceneLog {
    /// Logs the static part of the scene (`fill` draws it).
    pub fn log_static(stream: &RecordingStream, fill: impl FnOnce(&mut Scene)) -> Result<(), CellError> {
        let mut scene = Scene::default();
        fill(&mut scene);
        log_items(stream, &scene.items, true)
    }

    /// Logs this tick's scene (`fill` draws it).
    pub fn log_tick(&mut self, stream: &RecordingStream, fill: impl FnOnce(&mut Scene)) -> Result<(), CellError> {
        let log = |result: rerun::RecordingStreamResult<()>| result.map_err(|e| observer_error("log", e));
        let mut scene = std::mem::take(&mut self.scene);
        scene.clear();
        fill(&mut scene);
        if let Some(pose) = scene.world_from_tcp {
            let t = pose.translation.vector;
            let q = pose.rotation.quaternion();
            let transform = rerun::Transform3D::from_translation_rotation(
                [t.x as f32, t.y as f32, t.z as f32],
                rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
            );
            log(stream.log("world/robot/tcp", &transform))?;
            log(stream.log("world/robot/tcp", &rerun::TransformAxes3D::new(0.08)))?;
            let point = [t.x as f32, t.y as f32, t.z as f32];
            if self.trail.last().is_none_or(|last| (0..3).map(|i| (last[i] - point[i]).powi(2)).sum::<f32>() > 1e-6) {
                self.trail.push(point);
                if self.trail.len() > 4000 {
                    self.trail.drain(..1000);
                }
                log(stream.log(
                    "world/robot/trail",
                    &rerun::LineStrips3D::new([self.trail.clone()]).with_radii([0.003_f32]).with_colors([rgba([255, 200, 0, 255])]),
                ))?;
            }
        }
        log_items(stream, &scene.items, false)?;
        let paths: BTreeSet<String> = scene.items.iter().map(|item| format!("world/{}", item.path)).collect();
        for gone in self.dynamic_paths.difference(&paths) {
            log(stream.log(gone.as_str(), &rerun::Clear::flat()))?;
        }
        self.dynamic_paths = paths;
        for (name, value) in &scene.signals {
            log(stream.log(format!("signals/{name}"), &rerun::Scalars::single(*value)))?;
        }
        self.scene = scene;
        Ok(())
    }
}

fn log_items(stream: &RecordingStream, items: &[SceneItem], is_static: bool) -> Result<(), CellError> {
    for item in items {
        let path = format!("world/{}", item.path);
        let color = rerun::Color::from_unmultiplied_rgba(item.color[0], item.color[1], item.color[2], item.color[3]);
        let labels: Vec<String> = item.label.iter().cloned().collect();
        let result = match &item.shape {
            Shape::Box { center, half_size, rotation } => {
                let q = rotation.quaternion();
                let archetype = rerun::Boxes3D::from_centers_and_half_sizes([f32x3(center.coords)], [f32x3(*half_size)])
                    .with_quaternions([rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])])
                    .with_colors([color])
                    .with_fill_mode(rerun::FillMode::Solid)
                    .with_labels(labels);
                if is_static { stream.log_static(path, &archetype) } else { stream.log(path, &archetype) }
            }
            Shape::Point { position, radius_m } => {
                let archetype =
                    rerun::Points3D::new([f32x3(position.coords)]).with_radii([*radius_m as f32]).with_colors([color]).with_labels(labels);
                if is_static { stream.log_static(path, &archetype) } else { stream.log(path, &archetype) }
            }
            Shape::Line { points, radius_m } => {
                let strip: Vec<[f32; 3]> = points.iter().map(|p| f32x3(p.coords)).collect();
                let archetype = rerun::LineStrips3D::new([strip]).with_radii([*radius_m as f32]).with_colors([color]);
                if is_static { stream.log_static(path, &archetype) } else { stream.log(path, &archetype) }
            }
        };
        result.map_err(|e| observer_error("log", e))?;
    }
    Ok(())
}

fn f32x3(v: nalgebra::Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// An RGBA colour for rerun.
pub(crate) fn rgba(c: [u8; 4]) -> rerun::Color {
    rerun::Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])
}
