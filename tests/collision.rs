//! The collision model of the ZJU-I and the collision part of the dense check.

use armscript::robot::{Joints, LinkKind, Robot};
use nalgebra::{Point3, Vector3};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::details::distance_segment_segment;
use parry3d_f64::shape::{Capsule, Segment, Shape};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::common::random_joints;

/// Signed distance between link solids `i` and `j` at `q`, mm: capsules in closed form, the
/// base cylinder through parry3d.
fn capsule_gap(robot: &Robot, q: &Joints, i: usize, j: usize) -> f64 {
    let frames = robot.link_frames(q).frames;
    let links = &robot.collision().links;
    let ends = |k: usize| -> (Vector3<f64>, Vector3<f64>) {
        let f = frames[links[k].frame];
        (
            (f * Point3::from(links[k].a)).coords,
            (f * Point3::from(links[k].b)).coords,
        )
    };
    let (a, b) = ends(i);
    let (c, d) = ends(j);
    let v = |p: Vector3<f64>| Vector::new(p.x, p.y, p.z);
    let solid = |k: usize, a: Vector3<f64>, b: Vector3<f64>| -> (Pose, Box<dyn Shape>) {
        match links[k].kind {
            LinkKind::Capsule => (
                Pose::IDENTITY,
                Box::new(Capsule::new(v(a), v(b), links[k].radius)),
            ),
            LinkKind::Cylinder => {
                let (pose, shape) = armscript::geometry::cylinder(&a, &b, links[k].radius);
                (pose, Box::new(shape))
            }
        }
    };
    if links[i].kind == LinkKind::Cylinder || links[j].kind == LinkKind::Cylinder {
        let (p1, s1) = solid(i, a, b);
        let (p2, s2) = solid(j, c, d);
        return armscript::geometry::signed_distance(&p1, s1.as_ref(), &p2, s2.as_ref());
    }
    let gap = distance_segment_segment(
        &Pose::IDENTITY,
        &Segment::new(v(a), v(b)),
        &Segment::new(v(c), v(d)),
    );
    gap - links[i].radius - links[j].radius
}

#[test]
fn the_self_pairs_are_exactly_those_that_can_touch_but_need_not() {
    let robot = Robot::zju1();
    let model = robot.collision();
    let n = model.links.len();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let poses: Vec<Joints> = (0..5000).map(|_| random_joints(&robot, &mut rng)).collect();
    for i in 0..n {
        for j in i + 2..n {
            let gaps: Vec<f64> = poses.iter().map(|q| capsule_gap(&robot, q, i, j)).collect();
            let closest = gaps.iter().copied().fold(f64::INFINITY, f64::min);
            let farthest = gaps.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let (a, b) = (model.links[i].name, model.links[j].name);
            if model.pairs.contains(&(i, j)) {
                // Checked pairs must be apart in some poses, or every pose would be a hit.
                assert!(farthest > 0.0, "{a} and {b} always overlap ({farthest} mm)");
            } else {
                // Pairs left out must never decide anything: always joined at their joint, or
                // never within 10 mm (wrist and wrist 3, wrist 2 and the cup: 16 mm or more,
                // as `src/robot/zju1.rs` says).
                assert!(
                    farthest <= 0.0 || closest > 10.0,
                    "{a} and {b} are left out but range from {closest} to {farthest} mm"
                );
                let never_close = [("wrist", "wrist 3"), ("wrist 2", "suction cup")];
                if never_close.contains(&(a, b)) {
                    assert!(closest > 15.9, "{a} and {b} come within {closest} mm");
                }
            }
        }
    }
}

#[test]
fn the_lab_poses_are_free_of_self_contact() {
    let robot = Robot::zju1();
    let model = robot.collision();
    let home = Joints::zeros();
    for &(i, j) in &model.pairs {
        let gap = capsule_gap(&robot, &home, i, j);
        assert!(
            gap > 0.0,
            "{} and {} touch at zero: {gap}",
            model.links[i].name,
            model.links[j].name
        );
    }
}
