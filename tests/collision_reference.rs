//! An independent reference for the collision promise: every mission `arm check` accepts keeps
//! every pair within its allowance at every instant, sampled densely.
//!
//! Written apart from `src/collision` and `src/verify`, so that a fault in one cannot hide one
//! in the other: its own forward kinematics (from the robot model's DH table), its own signed
//! distances (segments, boxes and the base cylinder, by support functions and separating axes
//! rather than parry3d), its own sampling (every millisecond, and at 20 kHz wherever anything is
//! within 5 mm of its allowance, or within twice the farthest any point can move in that
//! millisecond, by its own bound on point speeds). It covers `tests/good`, `scripts/` and
//! `examples/`. What it shares with the checker is data: the robot model's
//! shapes and pairs, the planned trajectory, and the world's pick-up and set-down rules.
//!
//! The allowances are the weaker promise: how deep each pair may overlap at all (0 for parts
//! kept apart, 0.5 mm for what rests, 5 mm for the cup on a block, the stick's radius plus
//! that for the stick on the block the cup holds). The check is stricter (a press may not
//! slide), so a mission it accepts must pass here.

use std::path::{Path, PathBuf};

use armscript::lang::{Loader, load};
use armscript::pipeline::run_loaded;
use armscript::plan::trajectory::{EventKind, Motion, Trajectory};
use armscript::robot::{DOF, Joints, LinkKind, Robot};
use armscript::state::ArmState;
use armscript::world::{BlockState, World};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

struct Fs;

impl Loader for Fs {
    fn load(&self, path: &Path) -> std::io::Result<String> {
        std::fs::read_to_string(path)
    }
}

/// Allowance of parts that rest on something, mm.
const REST: f64 = 0.5;
/// Allowance of the cup pressed onto a block, mm.
const PRESS: f64 = 5.0;
/// Below this margin to an allowance (mm), the next millisecond is sampled at 20 kHz (or
/// below twice the travel of a point in it, when that is more).
const CLOSE: f64 = 5.0;
/// Beyond this distance (mm) a pair is far: its exact distance does not matter.
const FAR: f64 = 20.0;

/// Forward kinematics from the DH table: frame 0 (the base) to frame 6 (the flange).
fn frames(robot: &Robot, q: &Joints) -> [Isometry3<f64>; DOF + 1] {
    let mut out = [Isometry3::identity(); DOF + 1];
    for (i, link) in robot.dh().iter().enumerate() {
        let theta = q[i] + link.theta_offset;
        let step = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, link.d),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
        ) * Isometry3::from_parts(
            Translation3::new(link.a, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), link.alpha),
        );
        out[i + 1] = out[i] * step;
    }
    out
}

/// A convex shape in the world.
#[derive(Clone, Debug)]
enum Shape {
    /// Segment `a`-`b` swept by a ball.
    Capsule(Vector3<f64>, Vector3<f64>, f64),
    /// Flat-ended cylinder from `a` to `b`.
    Cylinder(Vector3<f64>, Vector3<f64>, f64),
    /// Box: centre, its three unit axes, half extents.
    Cuboid(Vector3<f64>, [Vector3<f64>; 3], Vector3<f64>),
}

impl Shape {
    fn block(b: &BlockState) -> Shape {
        let centre = b.pose * Point3::new(0.0, 0.0, b.size.z / 2.0);
        let axes = [
            b.pose.rotation * Vector3::x(),
            b.pose.rotation * Vector3::y(),
            b.pose.rotation * Vector3::z(),
        ];
        Shape::Cuboid(centre.coords, axes, b.size / 2.0)
    }

    fn aligned(centre: Vector3<f64>, size: Vector3<f64>) -> Shape {
        Shape::Cuboid(
            centre,
            [Vector3::x(), Vector3::y(), Vector3::z()],
            size / 2.0,
        )
    }

    /// The support function: the largest `n . x` over the shape.
    fn support(&self, n: &Vector3<f64>) -> f64 {
        match self {
            Shape::Capsule(a, b, r) => n.dot(a).max(n.dot(b)) + r * n.norm(),
            Shape::Cylinder(a, b, r) => {
                let u = (b - a).normalize();
                let across = (n - u * n.dot(&u)).norm();
                n.dot(a).max(n.dot(b)) + r * across
            }
            Shape::Cuboid(c, axes, h) => {
                n.dot(c) + (0..3).map(|i| n.dot(&axes[i]).abs() * h[i]).sum::<f64>()
            }
        }
    }

    /// Height of the lowest point.
    fn bottom(&self) -> f64 {
        -self.support(&-Vector3::z())
    }

    fn centre(&self) -> Vector3<f64> {
        match self {
            Shape::Capsule(a, b, _) | Shape::Cylinder(a, b, _) => (a + b) / 2.0,
            Shape::Cuboid(c, _, _) => *c,
        }
    }

    /// Directions that separate it from others where any do: a box's face normals, a
    /// segment's or cylinder's axis.
    fn axes(&self) -> Vec<Vector3<f64>> {
        match self {
            Shape::Capsule(a, b, _) | Shape::Cylinder(a, b, _) => {
                (b - a).try_normalize(1e-12).into_iter().collect()
            }
            Shape::Cuboid(_, axes, _) => axes.to_vec(),
        }
    }
}

/// The closest points of segments `p1`-`q1` and `p2`-`q2` (Ericson, Real-Time Collision
/// Detection, 5.1.9): their distance.
fn segment_distance(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.dot(&d1), d2.dot(&d2), d2.dot(&r));
    let (s, t) = if a <= 1e-12 && e <= 1e-12 {
        (0.0, 0.0)
    } else if a <= 1e-12 {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= 1e-12 {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > 1e-12 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

/// How far `shape` is from `other` along `n` (unit): the gap between their projections,
/// negative where they overlap. Every direction gives a lower bound on the signed distance,
/// and the best one gives it exactly (both shapes are convex).
fn separation(one: &Shape, other: &Shape, n: &Vector3<f64>) -> f64 {
    -other.support(&-n) - one.support(n)
}

/// The signed distance of two convex shapes (negative: penetration depth), mm. Capsules
/// against capsules in closed form; otherwise the best separation over the candidate axes
/// (face normals and their cross products: exact for boxes and segments) and the direction
/// between the shapes, then climbed to a local best over the sphere of directions.
fn signed_distance(one: &Shape, other: &Shape) -> f64 {
    if let (Shape::Capsule(a, b, r1), Shape::Capsule(c, d, r2)) = (one, other) {
        return segment_distance(a, b, c, d) - r1 - r2;
    }
    let mut candidates: Vec<Vector3<f64>> = Vec::new();
    let (x, y) = (one.axes(), other.axes());
    candidates.extend(x.iter().chain(&y).copied());
    for u in &x {
        for v in &y {
            if let Some(c) = u.cross(v).try_normalize(1e-9) {
                candidates.push(c);
            }
        }
    }
    let between = other.centre() - one.centre();
    if let Some(c) = between.try_normalize(1e-9) {
        candidates.push(c);
    }
    // The horizontal direction from a cylinder's axis (the base) out to the other shape.
    for (s, t, sign) in [(one, other, 1.0), (other, one, -1.0)] {
        if let Shape::Cylinder(..) = s {
            let mut d = t.centre() - s.centre();
            d.z = 0.0;
            if let Some(d) = d.try_normalize(1e-9) {
                candidates.push(d * sign);
            }
        }
    }
    let mut best = Vector3::z();
    let mut best_gap = f64::NEG_INFINITY;
    for c in candidates {
        for n in [c, -c] {
            let gap = separation(one, other, &n);
            if gap > best_gap {
                best_gap = gap;
                best = n;
            }
        }
    }
    // Far apart is all the sampling needs to know.
    if best_gap > FAR {
        return best_gap;
    }
    // Climb: tilt the direction a little each way while that helps, then less.
    let mut angle = 0.2;
    while angle > 1e-7 {
        let (u, v) = {
            let helper = if best.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            let u = best.cross(&helper).normalize();
            (u, best.cross(&u))
        };
        let mut improved = false;
        for (du, dv) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
            let n = (best + (u * du + v * dv) * angle).normalize();
            let gap = separation(one, other, &n);
            if gap > best_gap {
                best_gap = gap;
                best = n;
                improved = true;
            }
        }
        if !improved {
            angle /= 2.0;
        }
    }
    best_gap
}

/// How far from joint `j`'s axis any part beyond it can be, mm: the links' lengths and
/// offsets after it, the tool offset, a block of diagonal `block` and the widest radius.
fn levers(robot: &Robot, tool: &Isometry3<f64>, block: f64) -> [f64; DOF] {
    let dh = robot.dh();
    let model = robot.collision();
    let widest = (model.links.iter().map(|l| l.radius)).fold(model.tool_radius, f64::max);
    let extra = tool.translation.vector.norm() + block + widest;
    std::array::from_fn(|j| dh[j..].iter().map(|l| l.a.abs() + l.d.abs()).sum::<f64>() + extra)
}

/// The radius of a sphere round a shape's centre that holds it.
fn reach(s: &Shape) -> f64 {
    match s {
        Shape::Capsule(a, b, r) | Shape::Cylinder(a, b, r) => (a - b).norm() / 2.0 + r,
        Shape::Cuboid(_, _, h) => h.norm(),
    }
}

/// What a part is, for the rules.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Part {
    Link(usize),
    Tool,
    Held,
}

/// The arm's shapes at `q` with the tool offset `tool` and the block the cup holds.
fn arm_shapes(
    robot: &Robot,
    q: &Joints,
    tool: &Isometry3<f64>,
    held: Option<&BlockState>,
) -> Vec<(Part, Shape)> {
    let f = frames(robot, q);
    let model = robot.collision();
    let mut out = Vec::new();
    for (k, l) in model.links.iter().enumerate() {
        let a = (f[l.frame] * Point3::from(l.a)).coords;
        let b = (f[l.frame] * Point3::from(l.b)).coords;
        let shape = match l.kind {
            LinkKind::Capsule => Shape::Capsule(a, b, l.radius),
            LinkKind::Cylinder => Shape::Cylinder(a, b, l.radius),
        };
        out.push((Part::Link(k), shape));
    }
    let reach = tool.translation.vector;
    let length = reach.norm();
    if length > 1e-9 {
        let r = model.tool_radius.min(length / 2.0);
        let tip = f[DOF] * Point3::from(reach * (1.0 - r / length));
        out.push((
            Part::Tool,
            Shape::Capsule(f[DOF].translation.vector, tip.coords, r),
        ));
    }
    if let Some(b) = held {
        out.push((Part::Held, Shape::block(b)));
    }
    out
}

/// The smallest margin to an allowance at one instant (negative: an overlap beyond it), the
/// overlap of that pair (its negative distance), and the pair.
fn margin(
    robot: &Robot,
    q: &Joints,
    tool: &Isometry3<f64>,
    world: &World,
    fixed: &[(String, Shape)],
    table: Option<f64>,
) -> (f64, f64, String) {
    let model = robot.collision();
    let held = world.held.map(|h| h.block);
    let parts = arm_shapes(robot, q, tool, held.and_then(|k| world.blocks.get(k)));
    let cup = model.links.len() - 1;
    let mut worst = (f64::INFINITY, 0.0, String::new());
    let mut note = |gap: f64, allowance: f64, what: String| {
        if gap + allowance < worst.0 {
            worst = (gap + allowance, -gap, what);
        }
    };
    let standing: Vec<(String, Shape)> = (world.blocks.iter().enumerate())
        .filter(|(k, _)| Some(*k) != held)
        .map(|(_, b)| (format!("block {}", b.name), Shape::block(b)))
        .collect();
    for (part, shape) in &parts {
        let base = matches!(part, Part::Link(k) if model.links[*k].frame == 0);
        let rests = matches!(part, Part::Tool | Part::Held);
        if let (Some(z), false) = (table, base) {
            note(
                shape.bottom() - z,
                if rests { REST } else { 0.0 },
                format!("{part:?} table"),
            );
        }
        for (name, other) in fixed.iter().chain(&standing) {
            // Bounding spheres first: far pairs cannot matter.
            if (shape.centre() - other.centre()).norm() - reach(shape) - reach(other) > FAR {
                continue;
            }
            let is_block = name.starts_with("block");
            let allowance = if rests || base {
                REST
            } else if *part == Part::Link(cup) && is_block {
                PRESS
            } else {
                0.0
            };
            note(
                signed_distance(shape, other),
                allowance,
                format!("{part:?} {name}"),
            );
        }
    }
    for (i, (p, s)) in parts.iter().enumerate() {
        for (r, t) in &parts[i + 1..] {
            if (s.centre() - t.centre()).norm() - reach(s) - reach(t) > FAR {
                continue;
            }
            let allowance = match (*p, *r) {
                (Part::Link(a), Part::Link(b)) if model.pairs.contains(&(a.min(b), a.max(b))) => {
                    0.0
                }
                (Part::Link(a), Part::Tool) if a != cup => 0.0,
                (Part::Link(a), Part::Held) if !model.holds.contains(&a) => 0.0,
                (Part::Tool, Part::Held) => model.tool_radius + robot.suction().max_gap,
                _ => continue,
            };
            note(signed_distance(s, t), allowance, format!("{p:?} {r:?}"));
        }
    }
    worst
}

/// What the dense reference sampling found past an allowance.
#[derive(Debug, Default)]
struct Excess {
    /// The largest excess over an allowance, mm, with the overlap it is of (mm), its time (s)
    /// and the pair.
    deepest: Option<(f64, f64, f64, String)>,
    /// When an excess was first sampled, s.
    first: Option<f64>,
    /// How long it lasted, in samples of the 20 kHz sampling (s).
    lasting: f64,
}

/// Samples the plan of a script densely, with the world following the suction: what went past
/// an allowance. With `accepted`, the script must pass `arm check`.
fn scan(path: &Path, accepted: bool) -> Excess {
    let robot = Robot::zju1();
    let loaded = load(path, &Fs, &robot).expect("the script exists");
    let scene = &loaded.mission.scene;
    let start = ArmState::new(scene, Joints::zeros());
    let outcome = run_loaded(&loaded, &robot, &start);
    assert!(
        !accepted || outcome.ok(),
        "{}: arm check refuses it: {:?}",
        path.display(),
        outcome.diagnostics
    );
    let trajectory: Trajectory = outcome.trajectory.expect("a plan");
    let fixed: Vec<(String, Shape)> = (scene.obstacles.iter())
        .map(|o| {
            (
                format!("obstacle {}", o.name),
                Shape::aligned(o.centre, o.size),
            )
        })
        .collect();
    let table = scene.table.map(|(z, _)| z);
    let mut world = start.world.clone();
    let mut found = Excess::default();
    let block = (scene.blocks.iter())
        .map(|b| b.size.norm())
        .fold(0.0, f64::max);
    for seg in &trajectory.segments {
        let levers = levers(&robot, &seg.tool, block);
        // How far any point can move in a millisecond from a sample with joint speeds `qd`
        // (each joint's speed growing at most at the arm's acceleration limit meanwhile).
        let travel = |qd: &Joints| -> f64 {
            (0..DOF)
                .map(|j| (qd[j].abs() + robot.limits()[j].max_acceleration * 1e-3) * levers[j])
                .sum::<f64>()
                * 1e-3
        };
        let mut at = |t: f64, world: &mut World, dense: bool| -> (f64, f64) {
            let state = seg.sample(t);
            let q = state.q;
            world.carry(&frames(&robot, &q)[DOF]);
            let (m, overlap, pair) = margin(&robot, &q, &seg.tool, world, &fixed, table);
            if m < 0.0 {
                let time = seg.start + t;
                if found.deepest.as_ref().is_none_or(|w| -m > w.0) {
                    found.deepest = Some((-m, overlap, time, pair));
                }
                found.first = Some(found.first.map_or(time, |f: f64| f.min(time)));
                if dense {
                    found.lasting += 5e-5;
                }
            }
            (m, travel(&state.qd))
        };
        // Close: within 5 mm of an allowance, or within what two parts closing on each other
        // can cover in the millisecond.
        let near = |(m, travel): (f64, f64)| m < CLOSE.max(2.0 * travel);
        let mut t = 0.0;
        let mut close = near(at(t, &mut world, false));
        if let Motion::Hold(_) = seg.motion {
            // Still: what holds at its start holds throughout (a wait may last days).
            t = seg.duration;
        }
        while t < seg.duration {
            let next = (t + 1e-3).min(seg.duration);
            let far = !near(at(next, &mut world, false));
            if close || !far {
                // 20 kHz through this millisecond.
                let mut u = t + 5e-5;
                while u < next {
                    at(u, &mut world, true);
                    u += 5e-5;
                }
            }
            close = !far;
            t = next;
        }
        if let Some(event) = seg.event.and_then(|e| trajectory.events.get(e)) {
            if let EventKind::Suction(on) = event.kind {
                let flange = frames(&robot, &seg.sample(0.0).q)[DOF];
                world.switch_suction(on, &flange, robot.suction());
            }
        }
    }
    found
}

fn scripts(dirs: &[&str]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in dirs {
        for entry in std::fs::read_dir(dir).expect("the folder") {
            let path = entry.expect("an entry").path();
            if path.extension().is_some_and(|e| e == "arm") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn the_reference_distances_agree_with_simple_cases() {
    let unit = Shape::aligned(Vector3::zeros(), Vector3::new(2.0, 2.0, 2.0));
    // A ball 3 mm above a 2 mm cube's top: 2 mm apart; 0.5 mm into it: -0.5.
    let ball = |z: f64| Shape::Capsule(Vector3::new(0.0, 0.0, z), Vector3::new(0.0, 0.0, z), 1.0);
    assert!((signed_distance(&ball(4.0), &unit) - 2.0).abs() < 1e-6);
    assert!((signed_distance(&ball(1.5), &unit) + 0.5).abs() < 1e-6);
    // Past a corner: the distance is to the corner.
    let corner = Shape::Capsule(
        Vector3::new(2.0, 2.0, 2.0),
        Vector3::new(2.0, 2.0, 2.0),
        0.0,
    );
    assert!((signed_distance(&corner, &unit) - 3.0_f64.sqrt()).abs() < 1e-6);
    // The base cylinder (r 50, from the table up): a box reaching 4 mm under its rim at the
    // foot overlaps it by 4 mm, as it would not a capsule standing on its round end.
    let base = Shape::Cylinder(Vector3::zeros(), Vector3::new(0.0, 0.0, 230.0), 50.0);
    let foot = Shape::aligned(
        Vector3::new(61.0, 0.0, 10.0),
        Vector3::new(30.0, 30.0, 20.0),
    );
    assert!((signed_distance(&foot, &base) + 4.0).abs() < 1e-4);
    let capsule = Shape::Capsule(
        Vector3::new(0.0, 0.0, 50.0),
        Vector3::new(0.0, 0.0, 180.0),
        50.0,
    );
    assert!(signed_distance(&foot, &capsule) > 0.0);
    // Two boxes, one turned 45 deg, its edge 1 mm into the other's face.
    let turned = Shape::Cuboid(
        Vector3::new(1.0 + 2.0_f64.sqrt() - 1.0, 0.0, 0.0),
        [
            Vector3::new(1.0, 1.0, 0.0).normalize(),
            Vector3::new(-1.0, 1.0, 0.0).normalize(),
            Vector3::z(),
        ],
        Vector3::new(1.0, 1.0, 1.0),
    );
    assert!((signed_distance(&turned, &unit) + 1.0).abs() < 1e-6);
}

/// Every sound script of `tests/good`, and every script and example: about 8 s in all in a
/// release build on the 2-core VM (the lab task 0.4 s, `scripts/palletize.arm` 1.8 s,
/// `tests/good/pyramid.arm` 2.9 s), so all of them are covered.
#[test]
fn every_accepted_mission_keeps_every_pair_within_its_allowance() {
    let mut failures = Vec::new();
    let paths = scripts(&["tests/good", "scripts", "examples"]);
    assert!(paths.len() >= 6, "{paths:?}");
    for path in paths {
        // Scene and library files run nothing.
        let robot = Robot::zju1();
        let loaded = load(&path, &Fs, &robot).expect("the script exists");
        if loaded.mission.instructions.is_empty() {
            continue;
        }
        if let Some((excess, _, time, pair)) = scan(&path, true).deepest {
            // Overlaps a probe of the check could miss are within its resolution.
            if excess > 0.02 {
                failures.push(format!(
                    "{}: {pair} overlaps {excess:.3} mm past its allowance at t = {time:.4} s",
                    path.display()
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The sharp contacts of the corpus, short enough to fall between millisecond probes: the
/// check reports each at the time the reference first sees it (to the millisecond) and as deep
/// as the reference finds it (to 0.01 mm).
#[test]
fn sharp_contacts_are_reported_when_and_as_deep_as_they_are() {
    let robot = Robot::zju1();
    for name in [
        "collision_carried_corner_swept_across_a_thin_fin",
        "collision_fast_long_tool_tip_across_a_thin_fin",
    ] {
        let path = PathBuf::from(format!("tests/bad/{name}.arm"));
        let found = scan(&path, false);
        let (excess, overlap, time, pair) = found.deepest.clone().expect("an overlap");
        assert!(excess > 0.02, "{name}: {found:?}");
        // A few milliseconds past the allowance at most: contacts as short as the probes of
        // a millisecond grid would see only a few times.
        assert!(found.lasting < 5e-3, "{name}: {found:?}");
        let loaded = load(&path, &Fs, &robot).expect("the script exists");
        let start = ArmState::new(&loaded.mission.scene, Joints::zeros());
        let outcome = run_loaded(&loaded, &robot, &start);
        let messages: Vec<&str> = outcome
            .diagnostics
            .iter()
            .map(|d| d.message.as_str())
            .collect();
        assert_eq!(messages.len(), 1, "{name}: {messages:?}");
        let message = messages[0];
        let number = |before: &str, after: &str| -> f64 {
            let from = message.find(before).expect("the number") + before.len();
            let rest = &message[from..];
            rest[..rest.find(after).expect("its end")]
                .parse()
                .expect("a number")
        };
        let (t, depth) = (number("at t = ", " s"), number("up to ", " mm deep"));
        let first = found.first.expect("a first time");
        assert!(
            (depth - overlap).abs() <= 0.01,
            "{name}: reported {depth} mm, the reference finds {overlap} mm ({pair} at {time} s)"
        );
        assert!(
            (t - first).abs() <= 1e-3,
            "{name}: reported at {t} s, the reference first at {first} s"
        );
        println!(
            "{name}: {overlap:.3} mm overlap ({excess:.3} past the allowance) for {:.2} ms, reported {depth} mm at {t} s",
            found.lasting * 1e3
        );
    }
}
