//! The shapes of the collision check: the arm's parts and the scene's boxes placed in the
//! world, their bounds, and the signed distance between two of them.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::math::Pose as PPose;
use parry3d_f64::query;
use parry3d_f64::shape::{Capsule, Cuboid, Segment, Shape};

use crate::geometry::{Solid, cylinder, signed_distance, to_parry, to_vector};
use crate::world::BlockState;

/// What can be hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Thing {
    /// Link capsule `k` of the robot's collision model.
    Link(usize),
    /// The stick from the flange to a `tool` point.
    Tool,
    /// Block `k` of the world, in the cup.
    Held(usize),
    /// The table.
    Table,
    /// Scene obstacle `k`.
    Obstacle(usize),
    /// Block `k` of the world, standing.
    Block(usize),
}

/// The shape of a part, placed in the world.
pub(super) enum Geometry {
    /// A segment swept by a sphere: links and the tool stick.
    Capsule {
        a: Vector3<f64>,
        b: Vector3<f64>,
        radius: f64,
    },
    /// A cylinder with flat ends at `a` and `b`: the base column.
    Cylinder {
        a: Vector3<f64>,
        b: Vector3<f64>,
        radius: f64,
    },
    /// A box: a block.
    Cuboid {
        pose: PPose,
        /// The same pose, and the half extents, for the closed-form distance to a capsule.
        frame: Isometry3<f64>,
        half: Vector3<f64>,
        cuboid: Cuboid,
        /// Height of its lowest corner.
        bottom: f64,
    },
}

/// A part with its bounds.
pub(super) struct Placed {
    pub(super) thing: Thing,
    pub(super) geometry: Geometry,
    pub(super) bounds: Bounds,
}

/// A bounding sphere and an axis-aligned bounding box: cheap lower bounds on distances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Bounds {
    pub(super) centre: Vector3<f64>,
    pub(super) radius: f64,
    pub(super) lo: Vector3<f64>,
    pub(super) hi: Vector3<f64>,
}

impl Bounds {
    /// The bounds of `points` thickened by `radius`.
    pub(super) fn of(points: &[Vector3<f64>], radius: f64) -> Bounds {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let centre = (lo + hi) / 2.0;
        let spread = points
            .iter()
            .map(|p| (p - centre).norm())
            .fold(0.0, f64::max);
        Bounds {
            centre,
            radius: spread + radius,
            lo: lo.add_scalar(-radius),
            hi: hi.add_scalar(radius),
        }
    }

    /// A lower bound on the signed distance between anything inside `self` and anything
    /// inside `other`: the better of the spheres' and the boxes' bounds. Overlapping boxes
    /// bound the penetration by their smallest overlap, the shift along that axis that
    /// separates them.
    pub(super) fn gap(&self, other: &Bounds) -> f64 {
        let spheres = (self.centre - other.centre).norm() - self.radius - other.radius;
        let apart = (other.lo - self.hi).sup(&(self.lo - other.hi));
        let boxes = if apart.iter().any(|&d| d > 0.0) {
            apart.sup(&Vector3::zeros()).norm()
        } else {
            apart.max()
        };
        spheres.max(boxes)
    }
}

impl Placed {
    pub(super) fn capsule(thing: Thing, a: Vector3<f64>, b: Vector3<f64>, radius: f64) -> Placed {
        Placed {
            thing,
            bounds: Bounds::of(&[a, b], radius),
            geometry: Geometry::Capsule { a, b, radius },
        }
    }

    pub(super) fn cylinder(thing: Thing, a: Vector3<f64>, b: Vector3<f64>, radius: f64) -> Placed {
        Placed {
            thing,
            bounds: Bounds::of(&[a, b], radius),
            geometry: Geometry::Cylinder { a, b, radius },
        }
    }

    pub(super) fn block(thing: Thing, block: &BlockState) -> Placed {
        let Solid {
            centre: centre_pose,
            half,
        } = Solid::block(&block.pose, &block.size);
        let corners: [Vector3<f64>; 8] = std::array::from_fn(|i| {
            let sign = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
            let corner = Point3::new(sign(1) * half.x, sign(2) * half.y, sign(4) * half.z);
            (centre_pose * corner).coords
        });
        let bounds = Bounds::of(&corners, 0.0);
        Placed {
            thing,
            geometry: Geometry::Cuboid {
                pose: to_parry(&centre_pose),
                frame: centre_pose,
                half,
                cuboid: Cuboid::new(to_vector(&half)),
                bottom: bounds.lo.z,
            },
            bounds,
        }
    }

    /// Height of the lowest point.
    pub(super) fn bottom(&self) -> f64 {
        match &self.geometry {
            Geometry::Capsule { a, b, radius } => a.z.min(b.z) - radius,
            Geometry::Cylinder { a, b, radius } => {
                // The rim of the lower end reaches below its centre as far as the end tilts.
                let axis = (b - a).try_normalize(1e-12).unwrap_or_else(Vector3::z);
                a.z.min(b.z) - radius * (1.0 - axis.z * axis.z).max(0.0).sqrt()
            }
            Geometry::Cuboid { bottom, .. } => *bottom,
        }
    }

    /// The part as a parry shape with its pose.
    pub(super) fn parry(&self) -> (PPose, Box<dyn Shape>) {
        match &self.geometry {
            Geometry::Capsule { a, b, radius } => (
                PPose::IDENTITY,
                Box::new(Capsule::new(to_vector(a), to_vector(b), *radius)),
            ),
            Geometry::Cylinder { a, b, radius } => {
                let (pose, shape) = cylinder(a, b, *radius);
                (pose, Box::new(shape))
            }
            Geometry::Cuboid { pose, cuboid, .. } => (*pose, Box::new(*cuboid)),
        }
    }

    /// Signed distance to another part.
    pub(super) fn distance_to(&self, other: &Placed) -> f64 {
        if let (
            Geometry::Capsule { a, b, radius },
            Geometry::Capsule {
                a: c,
                b: d,
                radius: r,
            },
        ) = (&self.geometry, &other.geometry)
        {
            let one = Segment::new(to_vector(a), to_vector(b));
            let two = Segment::new(to_vector(c), to_vector(d));
            return query::details::distance_segment_segment(&PPose::IDENTITY, &one, &two)
                - radius
                - r;
        }
        let capsule_and_box = match (&self.geometry, &other.geometry) {
            (Geometry::Capsule { a, b, radius }, Geometry::Cuboid { frame, half, .. })
            | (Geometry::Cuboid { frame, half, .. }, Geometry::Capsule { a, b, radius }) => {
                Some((a, b, *radius, frame, half))
            }
            _ => None,
        };
        if let Some((a, b, radius, frame, half)) = capsule_and_box {
            let a = frame.inverse_transform_point(&Point3::from(*a)).coords;
            let b = frame.inverse_transform_point(&Point3::from(*b)).coords;
            // Apart from the box, or overlapping it less than its radius: the capsule's signed
            // distance is its segment's distance less the radius, exactly (the penetration of
            // a segment swept by a ball is the ball's radius less the segment's distance).
            // A segment into the box itself (or within rounding of it) is left to parry3d's
            // penetration depth.
            if let Some(d) = segment_box_distance(&a, &b, half).filter(|&d| d > 1e-6) {
                return d - radius;
            }
        }
        let (p1, s1) = self.parry();
        let (p2, s2) = other.parry();
        signed_distance(&p1, s1.as_ref(), &p2, s2.as_ref())
    }
}

/// The distance from the segment `a`-`b` to the box of half extents `half` centred on the
/// origin along the axes (`None` if not finite): the squared distance to the box is, along the
/// segment, a convex piecewise quadratic whose pieces change where a coordinate crosses a face
/// plane, so its least value is the least over those (at most seven) pieces of each piece's
/// vertex clamped into it.
fn segment_box_distance(a: &Vector3<f64>, b: &Vector3<f64>, half: &Vector3<f64>) -> Option<f64> {
    let d = b - a;
    let outside = |t: f64| {
        let p = a + d * t;
        (0..3)
            .map(|i| (p[i].abs() - half[i]).max(0.0).powi(2))
            .sum::<f64>()
    };
    let mut cuts = [0.0; 8];
    cuts[0] = 0.0;
    let mut n = 1;
    for i in 0..3 {
        if d[i] != 0.0 {
            for face in [-half[i], half[i]] {
                let t = (face - a[i]) / d[i];
                if t > 0.0 && t < 1.0 {
                    cuts[n] = t;
                    n += 1;
                }
            }
        }
    }
    cuts[n] = 1.0;
    n += 1;
    let cuts = &mut cuts[..n];
    cuts.sort_unstable_by(f64::total_cmp);
    let mut best = outside(0.0).min(outside(1.0));
    for w in cuts.windows(2) {
        let (lo, hi) = (w[0], w[1]);
        if hi <= lo {
            continue;
        }
        // On this piece each coordinate is below, within or above the box throughout: its
        // excess is `alpha + beta t` (or 0), and the squared distance `sum (alpha + beta t)^2`.
        let mid = a + d * f64::midpoint(lo, hi);
        let (mut aa, mut ab) = (0.0, 0.0);
        for i in 0..3 {
            let (alpha, beta) = if mid[i] > half[i] {
                (a[i] - half[i], d[i])
            } else if mid[i] < -half[i] {
                (-half[i] - a[i], -d[i])
            } else {
                continue;
            };
            aa += beta * beta;
            ab += alpha * beta;
        }
        if aa > 0.0 {
            best = best.min(outside((-ab / aa).clamp(lo, hi)));
        }
    }
    let distance = best.sqrt();
    distance.is_finite().then_some(distance)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_segment_box_distance_is_the_least_along_the_segment() {
        let mut seed = 3_u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 100.0 - 50.0
        };
        for _ in 0..500 {
            let a = Vector3::new(next(), next(), next());
            let b = Vector3::new(next(), next(), next());
            let half = Vector3::new(next().abs() / 2.0, next().abs() / 2.0, next().abs() / 2.0);
            let Some(d) = segment_box_distance(&a, &b, &half) else {
                panic!("not finite");
            };
            // Dense samples never come nearer, and the nearest comes within their spacing.
            let sampled = (0..=10_000)
                .map(|k| {
                    let p = a + (b - a) * (f64::from(k) / 10_000.0);
                    (p.abs() - half).sup(&Vector3::zeros()).norm()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(d <= sampled + 1e-9, "{d} > {sampled}");
            assert!(d >= sampled - (b - a).norm() / 10_000.0, "{d} << {sampled}");
        }
    }

    #[test]
    fn bounds_never_exceed_the_true_signed_distance() {
        // A fixed pseudo-random walk over capsules and boxes, overlapping and apart.
        let mut seed = 7_u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 200.0 - 100.0
        };
        let mut overlapping = 0;
        for _ in 0..2000 {
            let a = Placed::capsule(
                Thing::Tool,
                Vector3::new(next(), next(), next()),
                Vector3::new(next(), next(), next()),
                next().abs() / 4.0,
            );
            let rotation = nalgebra::UnitQuaternion::from_euler_angles(next(), next(), next());
            let b = Placed::block(
                Thing::Block(0),
                &BlockState {
                    name: "b".to_string(),
                    pose: Isometry3::from_parts(
                        nalgebra::Translation3::new(next(), next(), next()),
                        rotation,
                    ),
                    size: Vector3::new(next().abs() / 2.0 + 1.0, next().abs() / 2.0 + 1.0, 20.0),
                },
            );
            let exact = a.distance_to(&b);
            // The closed form for a capsule apart from a box (or in it less than its radius)
            // agrees with parry3d's general query, whose distance (GJK's, between two points
            // it found on the shapes) is never below the true one, and is within its tolerance.
            let (p1, s1) = a.parry();
            let (p2, s2) = b.parry();
            let general = signed_distance(&p1, s1.as_ref(), &p2, s2.as_ref());
            assert!(
                (exact - general).abs() < 1e-5 && (exact <= general + 1e-9 || exact <= 0.0),
                "closed form {exact}, parry3d {general}"
            );
            assert!((b.distance_to(&a) - exact).abs() < 1e-12);
            let bound = a.bounds.gap(&b.bounds);
            assert!(bound <= exact + 1e-9, "bound {bound} > distance {exact}");
            if exact < 0.0 {
                overlapping += 1;
            }
        }
        assert!(overlapping > 50, "{overlapping}");
    }
}
