//! The bridge to parry3d: our nalgebra poses as parry's, signed distances between its shapes,
//! and the boxes of a scene (blocks, obstacles) as solids.

use nalgebra::{Isometry3, Vector3};
use parry3d_f64::math::{Pose as PPose, Rotation, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::{Capsule, Cuboid, Shape};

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

    /// Whether the point `(x, y)` lies over (or under) the box's footprint.
    pub fn covers(&self, x: f64, y: f64) -> bool {
        let local =
            self.centre.inverse() * nalgebra::Point3::new(x, y, self.centre.translation.vector.z);
        local.x.abs() <= self.half.x && local.y.abs() <= self.half.y
    }

    /// Whether this box, dropped straight down onto the height of `lower`'s top face, would
    /// land on it: their footprints overlap (touching counts).
    pub fn over(&self, lower: &Solid) -> bool {
        let drop = self.centre.translation.vector.z - self.half.z - lower.top();
        let dropped = Solid {
            centre: nalgebra::Translation3::new(0.0, 0.0, -drop) * self.centre,
            half: self.half,
        };
        dropped.distance_to(lower) <= 1e-6
    }

    /// Height of the top face, mm (for a box resting flat).
    pub fn top(&self) -> f64 {
        self.centre.translation.vector.z + self.half.z
    }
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
        assert!(a.covers(14.9, -14.9) && !a.covers(15.1, 0.0));
        // High above, a box lands on another where their footprints overlap, even off-centre.
        let high = |x: f64| Solid::block(&Isometry3::translation(x, 0.0, 100.0), &size);
        assert!(high(29.0).over(&a) && high(30.0).over(&a) && !high(30.1).over(&a));
        let (p, q) = (Vector3::new(25.0, 0.0, 0.0), Vector3::new(25.0, 0.0, 50.0));
        assert!((a.distance_to_capsule(&p, &q, 5.0) - 5.0).abs() < 1e-9);
        assert!((a.distance_to_capsule(&p, &q, 12.0) + 2.0).abs() < 1e-9);
    }
}
