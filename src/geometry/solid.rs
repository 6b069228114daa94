//! The bridge to parry3d: our nalgebra poses as parry's, signed distances between its shapes,
//! and the boxes of a scene (blocks, obstacles) as solids.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose as PPose, Rotation, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::{Capsule, Cuboid, Cylinder, Shape};

/// A pose as parry3d's.
pub fn to_parry(p: &Isometry3<f64>) -> PPose {
    let t = p.translation.vector;
    let q = p.rotation.coords;
    PPose::from_parts(
        Vector::new(t.x, t.y, t.z),
        Rotation::from_xyzw(q.x, q.y, q.z, q.w),
    )
}

/// A vector as parry3d's.
pub fn to_vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// The distance between two placed shapes, negative by the penetration depth when they overlap.
pub fn signed_distance(p1: &PPose, s1: &dyn Shape, p2: &PPose, s2: &dyn Shape) -> f64 {
    match query::distance(p1, s1, p2, s2) {
        Ok(d) if d.distance > 0.0 => d.distance,
        _ => match query::contact(p1, s1, p2, s2, 0.0) {
            Ok(Some(c)) => c.dist.min(0.0),
            _ => 0.0,
        },
    }
}

/// The cylinder with flat ends at `a` and `b` and `radius` as parry3d's (which stands on its
/// y axis, centred on the origin), with its pose.
pub fn cylinder(a: &Vector3<f64>, b: &Vector3<f64>, radius: f64) -> (PPose, Cylinder) {
    let axis = b - a;
    let rotation = UnitQuaternion::rotation_between(&Vector3::y(), &axis).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    let centre = Isometry3::from_parts(Translation3::from((a + b) / 2.0), rotation);
    (to_parry(&centre), Cylinder::new(axis.norm() / 2.0, radius))
}

/// How far (mm) two footprints must overlap for one box to stand on the other.
pub const FOOTPRINT_OVERLAP: f64 = 0.01;

/// Whether the point `p` lies inside the convex hull of `points` (or on its edge): where a
/// block's centre must be over its supports' footprints for it to stand.
pub fn hull_contains(points: &[(f64, f64)], p: (f64, f64)) -> bool {
    let mut pts = points.to_vec();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    // Andrew's monotone chain: the lower and the upper half, counter-clockwise.
    let mut hull = half_hull(pts.iter());
    hull.extend(half_hull(pts.iter().rev()));
    match hull.len() {
        0 => pts.first() == Some(&p),
        n => (0..n).all(|k| cross(hull[k], hull[(k + 1) % n], p) >= -1e-9),
    }
}

/// One half of a convex hull of sorted points, its last point left to the other half.
fn half_hull<'p>(points: impl Iterator<Item = &'p (f64, f64)>) -> Vec<(f64, f64)> {
    let mut half: Vec<(f64, f64)> = Vec::new();
    for &q in points {
        while half.len() >= 2 && cross(half[half.len() - 2], half[half.len() - 1], q) <= 0.0 {
            half.pop();
        }
        half.push(q);
    }
    half.pop();
    half
}

/// The z component of `(a - o) x (b - o)`: positive when `o`, `a`, `b` turn left.
fn cross(o: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
}

/// A box placed in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solid {
    /// Pose of its centre.
    pub centre: Isometry3<f64>,
    /// Half its extents along its own axes, mm.
    pub half: Vector3<f64>,
}

impl Solid {
    /// A block: `bottom` is the pose of its bottom-face centre, `size` its full extents.
    pub fn block(bottom: &Isometry3<f64>, size: &Vector3<f64>) -> Solid {
        Solid {
            centre: bottom * Isometry3::translation(0.0, 0.0, size.z / 2.0),
            half: size / 2.0,
        }
    }

    /// An axis-aligned box around `centre` with full extents `size`.
    pub fn aligned(centre: &Vector3<f64>, size: &Vector3<f64>) -> Solid {
        Solid {
            centre: Isometry3::translation(centre.x, centre.y, centre.z),
            half: size / 2.0,
        }
    }

    /// The distance to `other`, negative by the depth when they overlap, mm.
    pub fn distance_to(&self, other: &Solid) -> f64 {
        signed_distance(
            &to_parry(&self.centre),
            &Cuboid::new(to_vector(&self.half)),
            &to_parry(&other.centre),
            &Cuboid::new(to_vector(&other.half)),
        )
    }

    /// The distance to the capsule around the segment `a`-`b` with `radius`, negative by the
    /// depth when they overlap, mm.
    pub fn distance_to_capsule(&self, a: &Vector3<f64>, b: &Vector3<f64>, radius: f64) -> f64 {
        signed_distance(
            &to_parry(&self.centre),
            &Cuboid::new(to_vector(&self.half)),
            &PPose::IDENTITY,
            &Capsule::new(to_vector(a), to_vector(b), radius),
        )
    }

    /// The distance to the cylinder with flat ends at `a` and `b` and `radius`, negative by
    /// the depth when they overlap, mm.
    pub fn distance_to_cylinder(&self, a: &Vector3<f64>, b: &Vector3<f64>, radius: f64) -> f64 {
        let (pose, shape) = cylinder(a, b, radius);
        signed_distance(
            &to_parry(&self.centre),
            &Cuboid::new(to_vector(&self.half)),
            &pose,
            &shape,
        )
    }

    /// Whether this box, dropped straight down onto `lower`, would land on it: their
    /// footprints overlap by more than [`FOOTPRINT_OVERLAP`] (boxes side by side, touching, do
    /// not).
    pub fn over(&self, lower: &Solid) -> bool {
        // Dropped a little into it: only an overlap with area makes a penetration.
        let drop = self.bottom() - lower.top() + FOOTPRINT_OVERLAP;
        let dropped = Solid {
            centre: nalgebra::Translation3::new(0.0, 0.0, -drop) * self.centre,
            half: self.half,
        };
        dropped.distance_to(lower) < -FOOTPRINT_OVERLAP / 2.0
    }

    /// The corners of the footprint, `(x, y)`, for a box resting flat.
    pub fn footprint(&self) -> [(f64, f64); 4] {
        let (h, t) = (self.half, &self.centre);
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(sx, sy)| {
            let p = t * nalgebra::Point3::new(sx * h.x, sy * h.y, 0.0);
            (p.x, p.y)
        })
    }

    /// Height of the bottom face, mm (for a box resting flat).
    pub fn bottom(&self) -> f64 {
        self.centre.translation.vector.z - self.half.z
    }

    /// Height of the top face, mm (for a box resting flat).
    pub fn top(&self) -> f64 {
        self.centre.translation.vector.z + self.half.z
    }
}

/// The suction pose on top of a block whose bottom-face centre is at `bottom` (a rotation
/// about z by the yaw): `Rx(180 deg) * Rz(yaw)`, as `p(x, y, z + height, 180, 0, yaw)` writes it.
pub fn top_of(bottom: &Isometry3<f64>, height: f64) -> Isometry3<f64> {
    let flip = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    Isometry3::from_parts(
        Translation3::from(bottom.translation.vector + Vector3::new(0.0, 0.0, height)),
        flip * bottom.rotation,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_side_by_side_overlapping_and_turned() {
        let size = Vector3::new(30.0, 30.0, 30.0);
        let a = Solid::block(&Isometry3::identity(), &size);
        let beside = Solid::block(&Isometry3::translation(40.0, 0.0, 0.0), &size);
        assert!((a.distance_to(&beside) - 10.0).abs() < 1e-9);
        let into = Solid::block(&Isometry3::translation(20.0, 0.0, 0.0), &size);
        assert!((a.distance_to(&into) + 10.0).abs() < 1e-9);
        // Turned 45 deg, a corner reaches 15 * sqrt(2) from the centre.
        let turned = Isometry3::new(
            Vector3::new(40.0, 0.0, 0.0),
            Vector3::z() * std::f64::consts::FRAC_PI_4,
        );
        let d = a.distance_to(&Solid::block(&turned, &size));
        assert!((d - (40.0 - 15.0 - 15.0 * 2f64.sqrt())).abs() < 1e-6, "{d}");
        let on_top = Solid::block(&Isometry3::translation(0.0, 0.0, 30.0), &size);
        assert!(a.distance_to(&on_top).abs() < 1e-9);
        assert!((a.top() - 30.0).abs() < 1e-12);
        // High above, a box lands on another where their footprints overlap, even off-centre.
        let high = |x: f64| Solid::block(&Isometry3::translation(x, 0.0, 100.0), &size);
        assert!(high(29.0).over(&a) && !high(30.0).over(&a) && !high(30.1).over(&a));
        let (p, q) = (Vector3::new(25.0, 0.0, 0.0), Vector3::new(25.0, 0.0, 50.0));
        assert!((a.distance_to_capsule(&p, &q, 5.0) - 5.0).abs() < 1e-9);
        assert!((a.distance_to_capsule(&p, &q, 12.0) + 2.0).abs() < 1e-9);
    }

    #[test]
    fn the_hull_of_footprints_holds_a_bridge_and_not_an_overhang() {
        let size = Vector3::new(30.0, 30.0, 30.0);
        let pillar = |y: f64| Solid::block(&Isometry3::translation(0.0, y, 0.0), &size);
        let corners: Vec<(f64, f64)> = [pillar(-30.0), pillar(30.0)]
            .iter()
            .flat_map(Solid::footprint)
            .collect();
        // Between two pillars, over neither: held up by both.
        assert!(hull_contains(&corners, (0.0, 0.0)));
        assert!(hull_contains(&corners, (15.0, 45.0)));
        assert!(!hull_contains(&corners, (15.1, 0.0)));
        assert!(!hull_contains(&corners, (0.0, 45.1)));
        assert!(!hull_contains(&[], (0.0, 0.0)));
    }
}
