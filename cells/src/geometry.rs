//! Geometry shared by the cells: straight-line end-effector travel at a fixed speed, routes of
//! waypoints, and axis-aligned boxes for contact and obstacle checks.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// Moves `from` towards `to` by at most `speed_m_per_s · dt_secs`; returns the new point and
/// whether `to` was reached. A durative motion therefore takes ⌈distance / (speed · dt)⌉ ticks.
pub fn step_towards(from: Point3<f64>, to: Point3<f64>, speed_m_per_s: f64, dt_secs: f64) -> (Point3<f64>, bool) {
    let delta = to - from;
    let distance = delta.norm();
    let step = speed_m_per_s.max(0.0) * dt_secs;
    if distance <= step || distance < 1e-12 { (to, true) } else { (from + delta * (step / distance), false) }
}

/// A route of waypoints followed at a constant speed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Route {
    waypoints: Vec<Point3<f64>>,
    next: usize,
}

impl Route {
    /// A route through `waypoints` in order.
    pub fn new(waypoints: Vec<Point3<f64>>) -> Self {
        Self { waypoints, next: 0 }
    }

    /// The straight route "up to `transit_z`, across, down to `to`" used for pick-and-place
    /// (vertical segments are skipped when already at that height).
    pub fn via_transit_height(from: Point3<f64>, to: Point3<f64>, transit_z: f64) -> Self {
        let mut waypoints = Vec::with_capacity(3);
        if from.z < transit_z - 1e-9 {
            waypoints.push(Point3::new(from.x, from.y, transit_z));
        }
        if to.z < transit_z - 1e-9 {
            waypoints.push(Point3::new(to.x, to.y, transit_z));
        }
        waypoints.push(to);
        Self::new(waypoints)
    }

    /// The length of [`Route::via_transit_height`] from `from` to `to`, without building it.
    pub fn transit_length(from: Point3<f64>, to: Point3<f64>, transit_z: f64) -> f64 {
        let up = (from.z < transit_z - 1e-9).then(|| Point3::new(from.x, from.y, transit_z));
        let across = (to.z < transit_z - 1e-9).then(|| Point3::new(to.x, to.y, transit_z));
        let mut length = 0.0;
        let mut at = from;
        for point in [up, across, Some(to)].into_iter().flatten() {
            length += (point - at).norm();
            at = point;
        }
        length
    }

    /// The remaining waypoints.
    pub fn remaining(&self) -> &[Point3<f64>] {
        &self.waypoints[self.next.min(self.waypoints.len())..]
    }

    /// All waypoints.
    pub fn waypoints(&self) -> &[Point3<f64>] {
        &self.waypoints
    }

    /// The final point, if any.
    pub fn goal(&self) -> Option<Point3<f64>> {
        self.waypoints.last().copied()
    }

    /// Advances `position` along the route for one tick; returns the new position and whether
    /// the route is finished. Leftover travel at a waypoint is carried to the next segment.
    pub fn advance(&mut self, position: Point3<f64>, speed_m_per_s: f64, dt_secs: f64) -> (Point3<f64>, bool) {
        let mut budget = speed_m_per_s.max(0.0) * dt_secs;
        let mut current = position;
        while let Some(&target) = self.waypoints.get(self.next) {
            let distance = (target - current).norm();
            if distance > budget {
                current += (target - current) * (budget / distance);
                return (current, false);
            }
            budget -= distance;
            current = target;
            self.next += 1;
        }
        (current, true)
    }

    /// Total length from `position` through the remaining waypoints.
    pub fn remaining_length(&self, position: Point3<f64>) -> f64 {
        let mut length = 0.0;
        let mut current = position;
        for &point in self.remaining() {
            length += (point - current).norm();
            current = point;
        }
        length
    }
}

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Centre.
    pub center: Point3<f64>,
    /// Half extents along x, y, z.
    pub half_size: Vector3<f64>,
}

impl Aabb {
    /// A box from its centre and half extents.
    pub fn new(center: Point3<f64>, half_size: Vector3<f64>) -> Self {
        Self { center, half_size }
    }

    /// The box grown by `margin` on every side.
    #[must_use]
    pub fn inflated(self, margin: f64) -> Self {
        Self { center: self.center, half_size: self.half_size.add_scalar(margin) }
    }

    /// How deep `point` is inside the box (0 outside): the smallest distance to a face.
    pub fn penetration(&self, point: Point3<f64>) -> f64 {
        let d = point - self.center;
        let inside = Vector3::new(self.half_size.x - d.x.abs(), self.half_size.y - d.y.abs(), self.half_size.z - d.z.abs());
        if inside.x > 0.0 && inside.y > 0.0 && inside.z > 0.0 { inside.x.min(inside.y).min(inside.z) } else { 0.0 }
    }

    /// `true` if `point` is inside (or on) the box.
    pub fn contains(&self, point: Point3<f64>) -> bool {
        let d = point - self.center;
        d.x.abs() <= self.half_size.x && d.y.abs() <= self.half_size.y && d.z.abs() <= self.half_size.z
    }

    /// `true` if the segment `a`–`b` passes through the box (slab test).
    pub fn intersects_segment(&self, a: Point3<f64>, b: Point3<f64>) -> bool {
        let direction = b - a;
        let (mut t_min, mut t_max) = (0.0_f64, 1.0_f64);
        for axis in 0..3 {
            let lo = self.center[axis] - self.half_size[axis];
            let hi = self.center[axis] + self.half_size[axis];
            if direction[axis].abs() < 1e-12 {
                if a[axis] < lo || a[axis] > hi {
                    return false;
                }
            } else {
                let t1 = (lo - a[axis]) / direction[axis];
                let t2 = (hi - a[axis]) / direction[axis];
                t_min = t_min.max(t1.min(t2));
                t_max = t_max.min(t1.max(t2));
                if t_min > t_max {
                    return false;
                }
            }
        }
        true
    }

    /// The top face height.
    pub fn top(&self) -> f64 {
        self.center.z + self.half_size.z
    }
}

/// `value` rounded down to a count: negative and NaN values give 0, huge ones saturate (`as`
/// casts from floats saturate in Rust, so the conversion is total).
#[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)]
pub fn count(value: f64) -> usize {
    value.max(0.0) as usize
}

/// `value` as a `u64` count (see [`count`]).
#[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)]
pub fn count_u64(value: f64) -> u64 {
    value.max(0.0) as u64
}

/// A colour channel from `value` in `[0, 255]` (clamped).
#[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)]
pub fn channel(value: f64) -> u8 {
    value.clamp(0.0, 255.0) as u8
}

/// A pose with a translation and the tool pointing down (z of the tool along −z of the world).
pub fn tool_down_pose(position: Point3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(position.coords), UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

/// A pose with a translation and no rotation.
pub fn translation_pose(position: Point3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(position.coords), UnitQuaternion::identity())
}

#[cfg(test)]
mod tests {
    #[test]
    fn transit_length_is_the_routes_length() {
        use nalgebra::Point3;
        for (from, to) in [
            (Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.5, 0.1)),
            (Point3::new(0.2, 0.1, 0.3), Point3::new(-0.4, 0.0, 0.0)),
            (Point3::new(0.2, 0.1, 0.5), Point3::new(-0.4, 0.0, 0.4)),
        ] {
            let route = super::Route::via_transit_height(from, to, 0.3);
            assert!((super::Route::transit_length(from, to, 0.3) - route.remaining_length(from)).abs() < 1e-12);
        }
    }

    use super::*;

    #[test]
    fn travel_takes_distance_over_speed_ticks() {
        let (mut p, to) = (Point3::origin(), Point3::new(0.3, 0.0, 0.0));
        let mut ticks = 0;
        loop {
            ticks += 1;
            let (next, done) = step_towards(p, to, 0.25, 0.01);
            p = next;
            if done {
                break;
            }
        }
        // 0.3 m at 0.25 m/s with 10 ms ticks: 120 ticks.
        assert_eq!(ticks, 120);
    }

    #[test]
    fn routes_carry_leftover_travel_over_waypoints() {
        let mut route = Route::via_transit_height(Point3::new(0.0, 0.0, 0.0), Point3::new(0.2, 0.0, 0.0), 0.1);
        assert_eq!(route.waypoints().len(), 3);
        assert!((route.remaining_length(Point3::origin()) - 0.4).abs() < 1e-12);
        let (p, done) = route.advance(Point3::origin(), 0.15, 1.0);
        assert!(!done);
        assert!((p - Point3::new(0.05, 0.0, 0.1)).norm() < 1e-12, "{p}");
        let (p, done) = route.advance(p, 1.0, 1.0);
        assert!(done);
        assert_eq!(p, Point3::new(0.2, 0.0, 0.0));
    }

    #[test]
    fn boxes_report_penetration_and_segment_hits() {
        let aabb = Aabb::new(Point3::new(0.0, 0.0, 0.0), Vector3::new(0.1, 0.1, 0.1));
        assert!((aabb.penetration(Point3::new(0.08, 0.0, 0.0)) - 0.02).abs() < 1e-12);
        assert!(aabb.penetration(Point3::new(0.2, 0.0, 0.0)).abs() < 1e-12);
        assert!(aabb.intersects_segment(Point3::new(-1.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0)));
        assert!(!aabb.intersects_segment(Point3::new(-1.0, 0.0, 0.3), Point3::new(1.0, 0.0, 0.3)));
        assert!(!aabb.intersects_segment(Point3::new(0.5, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0)));
    }
}
