//! Where the tool can be with a given orientation, and the reachable pose nearest one that is
//! not.
//!
//! - [`Robot::reach_ball`]: a ball round the shoulder that holds every pose the tool can take
//!   (the links laid end to end): outside it nothing is reachable, whatever the orientation.
//! - [`Robot::reach_at`]: what the arm can do at one pose ([`Reach`]): reach it facing it, only
//!   by reaching back over the shoulder, only beyond a joint limit, or not at all.
//! - [`Robot::reach_grid`]: [`Reach`] over a plane grid of positions with one orientation (what
//!   `arm reach` draws).
//! - [`Robot::nearest_reachable`]: the position nearest a target, with the target's orientation,
//!   where the arm has a solution within its limits (what the help of an unreachable target
//!   names). Searched on spheres round the target, refined by a pattern search, rounded to whole
//!   millimetres, and the rounded pose solved by IK again.
//!
//! Pure, like the rest of `robot`.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::branch::{Branch, Singularities};
use super::ik::{BranchMiss, IkSolution};
use super::model::{DOF, Joints, Robot};

/// What the arm can do at one pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Reach {
    /// No branch places the wrist there.
    OutOfReach,
    /// Some branch reaches it geometrically, but every one needs a joint beyond its limit.
    BeyondLimits,
    /// Reachable within the limits, but only by reaching back over the shoulder: joint 1 turned
    /// about half a turn away from the target (the shoulder label that does not face it).
    ReachingBack,
    /// Reachable within the limits facing the target.
    Facing,
}

impl Reach {
    /// Every kind, in the order of [`Reach::code`].
    pub const ALL: [Reach; 4] = [
        Reach::OutOfReach,
        Reach::BeyondLimits,
        Reach::ReachingBack,
        Reach::Facing,
    ];

    /// Whether the arm has a solution within its limits.
    pub fn reachable(self) -> bool {
        matches!(self, Reach::ReachingBack | Reach::Facing)
    }

    /// A small number for a grid in JSON: 0 out of reach, 1 beyond a joint limit, 2 only
    /// reaching back, 3 facing.
    pub fn code(self) -> u8 {
        match self {
            Reach::OutOfReach => 0,
            Reach::BeyondLimits => 1,
            Reach::ReachingBack => 2,
            Reach::Facing => 3,
        }
    }

    /// What it means, in words (for a legend).
    pub fn words(self) -> &'static str {
        match self {
            Reach::OutOfReach => "out of reach",
            Reach::BeyondLimits => "reachable only beyond a joint limit",
            Reach::ReachingBack => "reachable only reaching back over the shoulder",
            Reach::Facing => "reachable facing it",
        }
    }
}

/// A ball that holds every position the tool point can take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReachBall {
    /// Its centre: the origin of DH frame 1, on joint 1's axis at the shoulder's height (the
    /// same for every value of joint 1, as `a1 = 0`).
    pub centre: Vector3<f64>,
    /// Its radius, mm: every link length and offset after joint 1, and the tool's offset, laid
    /// end to end.
    pub radius: f64,
}

impl ReachBall {
    /// Whether `p` lies in the ball (on its surface counts).
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        length(&(p - self.centre)) <= self.radius
    }
}

/// The length of `v` without overflow, whatever its (finite) coordinates: scaled by its largest
/// coordinate first, and saturating at the largest `f64` (which a vector of three coordinates
/// near it exceeds).
pub(crate) fn length(v: &Vector3<f64>) -> f64 {
    let scale = v.amax();
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    (scale * (v / scale).norm()).min(f64::MAX)
}

/// A rectangular grid of positions on a plane: cell `(column, row)` is at
/// `origin + column * step * across + row * step * up`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridPlane {
    /// The position of cell `(0, 0)`, mm.
    pub origin: Vector3<f64>,
    /// The unit direction columns go along.
    pub across: Vector3<f64>,
    /// The unit direction rows go along.
    pub up: Vector3<f64>,
    /// Distance between neighbouring cells, mm.
    pub step: f64,
    /// Number of columns.
    pub columns: usize,
    /// Number of rows.
    pub rows: usize,
}

impl GridPlane {
    /// The horizontal plane at height `z`, over the square that holds the robot's reach ball,
    /// with `step` between cells: columns along x, rows along y.
    pub fn top(ball: &ReachBall, z: f64, step: f64) -> GridPlane {
        let (half, count) = cover(ball.radius, step);
        GridPlane {
            origin: Vector3::new(ball.centre.x - half, ball.centre.y - half, z),
            across: Vector3::x(),
            up: Vector3::y(),
            step,
            columns: count,
            rows: count,
        }
    }

    /// The vertical plane through the base along x (y = 0), over the square that holds the
    /// robot's reach ball: columns along x, rows along z.
    pub fn side(ball: &ReachBall, step: f64) -> GridPlane {
        let (half, count) = cover(ball.radius, step);
        GridPlane {
            origin: Vector3::new(ball.centre.x - half, 0.0, ball.centre.z - half),
            across: Vector3::x(),
            up: Vector3::z(),
            step,
            columns: count,
            rows: count,
        }
    }

    /// The position of a cell.
    pub fn at(&self, column: usize, row: usize) -> Vector3<f64> {
        self.origin + self.across * (column as f64 * self.step) + self.up * (row as f64 * self.step)
    }
}

/// Half the side of a square of cells `step` apart, centred on the ball, that covers its
/// radius, and the number of cells along that side.
fn cover(radius: f64, step: f64) -> (f64, usize) {
    let half_cells = (radius / step).ceil().max(0.0);
    (half_cells * step, 2 * half_cells as usize + 1)
}

/// What [`Robot::nearest_reachable`] looks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wanted {
    /// The joint state the arm would come from: solutions are picked nearest it.
    pub from: Joints,
    /// Only positions at or above this height (the table), if given.
    pub floor: Option<f64>,
    /// Only solutions facing the target (not reaching back over the shoulder).
    pub facing: bool,
}

/// The reachable pose [`Robot::nearest_reachable`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    /// The pose: the target's orientation, at a position in whole millimetres (unless no
    /// rounding of it is reachable, which is rare: then as found).
    pub pose: Isometry3<f64>,
    /// Its IK solution within the limits, nearest [`Wanted::from`].
    pub solution: IkSolution,
    /// How far it is from the target, mm (saturating at the largest `f64`).
    pub distance: f64,
}

/// The search's smallest step, mm: the spacing of the smallest spheres and of points on them.
const MIN_STEP_MM: f64 = 2.0;
/// Each sphere's radius grows by this fraction of the one before (and at least [`MIN_STEP_MM`]).
const SHELL_GROWTH: f64 = 0.15;
/// Points on a sphere are this fraction of its radius apart (and at least [`MIN_STEP_MM`]).
const SHELL_SPACING: f64 = 0.25;
/// The pattern search stops refining below this step, mm.
const REFINE_STOP_MM: f64 = 0.05;
/// The pattern search takes at most this many moves.
const REFINE_MOVES: usize = 400;
/// Beyond this distance from the shoulder a target is searched for by its direction alone (a
/// stand-in target this far away along it): distances to a point much farther differ by less
/// than their rounding.
const FAR_PROXY_MM: f64 = 1e5;
/// How many of the first sphere's hits are refined.
const REFINED_HITS: usize = 3;

impl Robot {
    /// The ball every position of the tool point lies in (see [`ReachBall`]).
    pub fn reach_ball(&self) -> ReachBall {
        let dh = self.dh();
        let centre = Vector3::new(0.0, 0.0, dh[0].d);
        let links: f64 = dh[1..DOF].iter().map(|l| l.a.abs() + l.d.abs()).sum();
        ReachBall {
            centre,
            radius: links + self.tool().translation.vector.norm(),
        }
    }

    /// Whether a solution on `branch` reaches back over the shoulder: its shoulder label is the
    /// one that does not face the wrist centre, and it is not on the shoulder singularity
    /// (where both labels meet).
    pub fn reaches_back(&self, branch: Branch, singular: Singularities) -> bool {
        branch.shoulder != self.structure.facing && !singular.shoulder
    }

    /// What the arm can do at `pose` (see [`Reach`]).
    pub fn reach_at(&self, pose: &Isometry3<f64>) -> Reach {
        let Ok(report) = self.ik_report(pose, &Joints::zeros()) else {
            return Reach::OutOfReach;
        };
        if report
            .solutions
            .iter()
            .any(|s| !self.reaches_back(s.branch, s.singular))
        {
            Reach::Facing
        } else if !report.solutions.is_empty() {
            Reach::ReachingBack
        } else if report
            .misses
            .iter()
            .any(|(_, m)| matches!(m, BranchMiss::JointLimit { .. }))
        {
            Reach::BeyondLimits
        } else {
            Reach::OutOfReach
        }
    }

    /// [`Reach`] at every cell of `plane` with the tool turned to `rotation`, row by row from
    /// row 0 (cells outside [`Robot::reach_ball`] are out of reach without solving).
    pub fn reach_grid(&self, rotation: &UnitQuaternion<f64>, plane: &GridPlane) -> Vec<Reach> {
        let ball = self.reach_ball();
        let mut cells = Vec::with_capacity(plane.columns.saturating_mul(plane.rows));
        for row in 0..plane.rows {
            for column in 0..plane.columns {
                let p = plane.at(column, row);
                cells.push(if ball.contains(&p) {
                    self.reach_at(&Isometry3::from_parts(Translation3::from(p), *rotation))
                } else {
                    Reach::OutOfReach
                });
            }
        }
        cells
    }

    /// The pose nearest `target` with its orientation where the arm has a solution within its
    /// limits (and as [`Wanted`] asks), or `None` if no position has one (or the target is not
    /// finite).
    ///
    /// The search: spheres of growing radius round the target (or, for a target outside
    /// [`Robot::reach_ball`], round the nearest point of the ball) until one holds a reachable
    /// point; a pattern search from the nearest few of those, moving while it gets closer to
    /// the target and halving its step when it cannot (to 0.05 mm); then the position rounded
    /// to whole millimetres, trying the eight roundings nearest first, and the pose solved
    /// again. About 2,000 to 10,000 IK solutions (2 to 8 ms).
    pub fn nearest_reachable(&self, target: &Isometry3<f64>, wanted: &Wanted) -> Option<Nearest> {
        let p0 = target.translation.vector;
        if !p0.iter().all(|v| v.is_finite()) {
            return None;
        }
        let search = Search {
            robot: self,
            rotation: target.rotation,
            wanted,
            ball: self.reach_ball(),
        };
        let ball = search.ball;
        // The point searched towards (a stand-in for a target too far to measure against) and
        // the centre of the spheres. The direction is taken from the scaled offset, which
        // cannot overflow.
        let d = p0 - ball.centre;
        let distance = length(&d);
        let unit = (d / d.amax().max(f64::MIN_POSITIVE))
            .try_normalize(0.0)
            .unwrap_or_else(Vector3::z);
        let aim = if distance > FAR_PROXY_MM {
            ball.centre + unit * FAR_PROXY_MM
        } else {
            p0
        };
        let mut start = if distance > ball.radius {
            ball.centre + unit * ball.radius
        } else {
            p0
        };
        if let Some(floor) = wanted.floor {
            start.z = start.z.max(floor);
        }
        let hits = search.first_sphere(&start, &aim)?;
        let mut best: Option<(f64, Vector3<f64>, Vector3<f64>)> = None;
        for &(_, hit) in hits.points.iter().take(REFINED_HITS) {
            let refined = search.refine(hit, &aim, hits.spacing);
            let gap = (refined - aim).norm();
            if best.is_none_or(|(g, ..)| gap < g) {
                best = Some((gap, refined, hit));
            }
        }
        let (_, refined, hit) = best?;
        let (position, solution) = search
            .rounded(&refined, &hit, &aim)
            .or_else(|| search.solve(&refined).map(|s| (refined, s)))?;
        Some(Nearest {
            pose: Isometry3::from_parts(Translation3::from(position), target.rotation),
            solution,
            distance: length(&(position - p0)),
        })
    }
}

/// The reachable points of one sphere, nearest the aim first, and the spacing of points on it.
struct Hits {
    points: Vec<(f64, Vector3<f64>)>,
    spacing: f64,
}

/// One nearest-pose search: the orientation, what is wanted, and the robot's reach ball.
struct Search<'a> {
    robot: &'a Robot,
    rotation: UnitQuaternion<f64>,
    wanted: &'a Wanted,
    ball: ReachBall,
}

impl Search<'_> {
    /// The solution at position `p` that the search accepts, nearest where the arm comes from.
    fn solve(&self, p: &Vector3<f64>) -> Option<IkSolution> {
        if self.wanted.floor.is_some_and(|floor| p.z < floor) || !self.ball.contains(p) {
            return None;
        }
        let pose = Isometry3::from_parts(Translation3::from(*p), self.rotation);
        let report = self.robot.ik_report(&pose, &self.wanted.from).ok()?;
        report
            .solutions
            .nearest_where(self.robot, &self.wanted.from, |s| {
                !self.wanted.facing || !self.robot.reaches_back(s.branch, s.singular)
            })
    }

    fn reachable(&self, p: &Vector3<f64>) -> bool {
        self.solve(p).is_some()
    }

    /// The reachable points of the first sphere round `centre` that has any; `None` when no
    /// sphere up to the ball's diameter has one.
    fn first_sphere(&self, centre: &Vector3<f64>, aim: &Vector3<f64>) -> Option<Hits> {
        if self.reachable(centre) {
            return Some(Hits {
                points: vec![(0.0, *centre)],
                spacing: MIN_STEP_MM,
            });
        }
        let mut radius = MIN_STEP_MM;
        while radius <= 2.0 * self.ball.radius + MIN_STEP_MM {
            let spacing = (SHELL_SPACING * radius).max(MIN_STEP_MM);
            let count = (4.0 * std::f64::consts::PI * radius * radius / (spacing * spacing))
                .ceil()
                .max(6.0) as usize;
            let mut hits: Vec<(f64, Vector3<f64>)> = sphere_points(count)
                .map(|u| centre + u * radius)
                .filter(|p| self.reachable(p))
                .map(|p| ((p - aim).norm(), p))
                .collect();
            if !hits.is_empty() {
                hits.sort_by(|a, b| a.0.total_cmp(&b.0));
                return Some(Hits {
                    points: hits,
                    spacing,
                });
            }
            radius += (SHELL_GROWTH * radius).max(MIN_STEP_MM);
        }
        None
    }

    /// A pattern search from the reachable point `start`: move by `step` in one of 26
    /// directions (or straight at `aim`) to the reachable point nearest `aim`, while that gets
    /// closer; otherwise halve the step.
    fn refine(&self, start: Vector3<f64>, aim: &Vector3<f64>, step: f64) -> Vector3<f64> {
        let directions = neighbour_directions();
        let mut p = start;
        let mut gap = (p - aim).norm();
        let mut step = step;
        let mut moves = 0;
        while step > REFINE_STOP_MM && moves < REFINE_MOVES {
            let towards = (aim - p).try_normalize(1e-12);
            let mut best: Option<(f64, Vector3<f64>)> = None;
            for d in directions.iter().copied().chain(towards) {
                let q = p + d * step.min(gap);
                let g = (q - aim).norm();
                if g < gap && best.is_none_or(|(b, _)| g < b) && self.reachable(&q) {
                    best = Some((g, q));
                }
            }
            match best {
                Some((g, q)) => {
                    p = q;
                    gap = g;
                    moves += 1;
                }
                None => step *= 0.5,
            }
        }
        p
    }

    /// `p` rounded to whole millimetres where that is reachable: the eight roundings nearest
    /// `aim` first, then the same a millimetre or a few further towards `inside` (a reachable
    /// point the search came from).
    fn rounded(
        &self,
        p: &Vector3<f64>,
        inside: &Vector3<f64>,
        aim: &Vector3<f64>,
    ) -> Option<(Vector3<f64>, IkSolution)> {
        let inward = (inside - p)
            .try_normalize(1e-9)
            .unwrap_or_else(Vector3::zeros);
        for k in 0..=4 {
            let q = p + inward * f64::from(k);
            let mut corners: Vec<Vector3<f64>> = (0..8)
                .map(|bits| {
                    Vector3::new(
                        if bits & 1 == 0 {
                            q.x.floor()
                        } else {
                            q.x.ceil()
                        },
                        if bits & 2 == 0 {
                            q.y.floor()
                        } else {
                            q.y.ceil()
                        },
                        if bits & 4 == 0 {
                            q.z.floor()
                        } else {
                            q.z.ceil()
                        },
                    )
                })
                .collect();
            corners.sort_by(|a, b| (a - aim).norm().total_cmp(&(b - aim).norm()));
            corners.dedup();
            for c in corners {
                if let Some(s) = self.solve(&c) {
                    return Some((c, s));
                }
            }
        }
        None
    }
}

/// `count` points spread evenly over the unit sphere (a Fibonacci spiral).
fn sphere_points(count: usize) -> impl Iterator<Item = Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5.0_f64.sqrt());
    let n = count as f64;
    (0..count).map(move |i| {
        let z = 1.0 - (2.0 * i as f64 + 1.0) / n;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let (s, c) = (golden * i as f64).sin_cos();
        Vector3::new(r * c, r * s, z)
    })
}

/// The 26 unit directions to the neighbours of a cell in a cube grid.
fn neighbour_directions() -> Vec<Vector3<f64>> {
    let mut out = Vec::with_capacity(26);
    for x in -1..=1 {
        for y in -1..=1 {
            for z in -1..=1 {
                let v = Vector3::new(f64::from(x), f64::from(y), f64::from(z));
                if let Some(u) = v.try_normalize(1e-12) {
                    out.push(u);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose_from_xyz_euler;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn down(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        pose_from_xyz_euler([x, y, z], [PI, 0.0, -FRAC_PI_2])
    }

    fn any() -> Wanted {
        Wanted {
            from: Joints::zeros(),
            floor: None,
            facing: false,
        }
    }

    #[test]
    fn the_ball_holds_every_pose_the_arm_takes() {
        let robot = Robot::zju1();
        let ball = robot.reach_ball();
        assert!((ball.radius - 648.5).abs() < 1e-9, "{}", ball.radius);
        // The stretched arm reaches close to it, and random states stay inside.
        let mut worst: f64 = 0.0;
        let mut state: u64 = 7;
        for _ in 0..2000 {
            let q = Joints::from_fn(|i, _| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1);
                let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
                let l = robot.limits()[i];
                l.min + unit * (l.max - l.min)
            });
            let p = robot.fk(&q).translation.vector;
            assert!(ball.contains(&p), "{q:?} puts the tool outside the ball");
            worst = worst.max((p - ball.centre).norm());
        }
        assert!(worst > 0.7 * ball.radius, "{worst}");
    }

    #[test]
    fn reach_at_agrees_with_the_ik() {
        let robot = Robot::zju1();
        // The lab's point A: one solution, facing it.
        assert_eq!(robot.reach_at(&down(370.0, -90.0, 115.0)), Reach::Facing);
        // Close to the base with the cup down: only reaching back over the shoulder.
        assert_eq!(
            robot.reach_at(&down(150.0, 0.0, 100.0)),
            Reach::ReachingBack
        );
        // Joint 3 would need 126 deg.
        assert_eq!(
            robot.reach_at(&down(200.0, 0.0, 250.0)),
            Reach::BeyondLimits
        );
        assert_eq!(robot.reach_at(&down(900.0, 0.0, 100.0)), Reach::OutOfReach);
        assert_eq!(robot.reach_at(&down(1e308, 0.0, 100.0)), Reach::OutOfReach);
    }

    #[test]
    fn a_grid_outside_the_ball_is_out_of_reach_and_inside_matches_reach_at() {
        let robot = Robot::zju1();
        let ball = robot.reach_ball();
        let plane = GridPlane::top(&ball, 115.0, 50.0);
        assert_eq!(plane.columns, 2 * 13 + 1);
        let rotation = down(0.0, 0.0, 0.0).rotation;
        let cells = robot.reach_grid(&rotation, &plane);
        assert_eq!(cells.len(), plane.columns * plane.rows);
        for row in 0..plane.rows {
            for column in 0..plane.columns {
                let p = plane.at(column, row);
                let cell = cells[row * plane.columns + column];
                let pose = Isometry3::from_parts(Translation3::from(p), rotation);
                assert_eq!(cell, robot.reach_at(&pose), "at {p:?}");
                if !ball.contains(&p) {
                    assert_eq!(cell, Reach::OutOfReach);
                }
            }
        }
        assert!(cells.contains(&Reach::Facing));
    }

    #[test]
    fn with_the_cup_down_the_reach_is_a_ring_round_the_base() {
        // Turning a pose with a vertical tool about the base axis is a symmetry (joint 1 turns
        // with it and joint 6 turns back), so at one height what the arm can do depends on the
        // distance from the axis alone: a ring.
        let robot = Robot::zju1();
        let ball = robot.reach_ball();
        let plane = GridPlane::top(&ball, 115.0, 10.0);
        let rotation = down(0.0, 0.0, 0.0).rotation;
        let cells = robot.reach_grid(&rotation, &plane);
        let mut inner = f64::INFINITY;
        let mut outer: f64 = 0.0;
        for row in 0..plane.rows {
            for column in 0..plane.columns {
                if cells[row * plane.columns + column] == Reach::Facing {
                    let p = plane.at(column, row);
                    let r = p.x.hypot(p.y);
                    inner = inner.min(r);
                    outer = outer.max(r);
                }
            }
        }
        // At the lab's carrying height the ring runs from about 255 to 430 mm (A and B, 381 and
        // 407 mm out, lie in it).
        assert!(
            inner > 200.0 && outer < 500.0 && outer - inner > 100.0,
            "{inner} {outer}"
        );
        // Every cell between the two radii (off its edges by a cell) is reachable facing it.
        for row in 0..plane.rows {
            for column in 0..plane.columns {
                let p = plane.at(column, row);
                let r = p.x.hypot(p.y);
                if r > inner + 15.0 && r < outer - 15.0 {
                    assert_eq!(cells[row * plane.columns + column], Reach::Facing, "{p:?}");
                }
            }
        }
    }

    /// A reachable point of a grid `step` apart round the target nearer to it than `within`,
    /// if there is one: an independent check that the search found the nearest.
    fn nearer_reachable(
        robot: &Robot,
        target: &Isometry3<f64>,
        within: f64,
        step: f64,
    ) -> Option<Vector3<f64>> {
        let p0 = target.translation.vector;
        let n = (within / step).ceil() as i32;
        for i in -n..=n {
            for j in -n..=n {
                for k in -n..=n {
                    let d = Vector3::new(f64::from(i), f64::from(j), f64::from(k)) * step;
                    if d.norm() >= within {
                        continue;
                    }
                    let pose = Isometry3::from_parts(Translation3::from(p0 + d), target.rotation);
                    if robot.reach_at(&pose).reachable() {
                        return Some(p0 + d);
                    }
                }
            }
        }
        None
    }

    #[test]
    fn the_nearest_reachable_pose_is_reachable_and_nothing_on_a_grid_is_nearer() {
        let robot = Robot::zju1();
        for target in [
            down(200.0, 0.0, 250.0),
            down(600.0, 0.0, 30.0),
            down(300.0, 0.0, 700.0),
            down(-150.0, 420.0, 20.0),
            pose_from_xyz_euler([100.0, 100.0, 100.0], [0.0, 0.0, 0.0]),
        ] {
            assert!(!robot.reach_at(&target).reachable());
            let found = robot.nearest_reachable(&target, &any()).expect("a pose");
            let p = found.pose.translation.vector;
            // Whole millimetres, the target's orientation, solved again.
            assert!(p.iter().all(|v| v.fract() == 0.0), "{p:?}");
            assert!(found.pose.rotation.angle_to(&target.rotation) < 1e-12);
            assert!(robot.within_limits(&found.solution.joints));
            let (mm, rad) = pose_gap(&robot.fk(&found.solution.joints), &found.pose);
            assert!(mm < 1e-6 && rad < 1e-9, "{mm} mm, {rad} rad");
            assert!(
                (found.distance - (p - target.translation.vector).norm()).abs() < 1e-9,
                "{found:?}"
            );
            // Rounding to whole millimetres moves it by at most 0.87 mm.
            let step = (found.distance / 15.0).max(2.0);
            let nearer = nearer_reachable(&robot, &target, found.distance - 1.0, step);
            assert!(
                nearer.is_none(),
                "{target:?}: found {p:?} at {} mm, but {nearer:?} is nearer",
                found.distance
            );
        }
    }

    fn pose_gap(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
        (
            (a.translation.vector - b.translation.vector).norm(),
            a.rotation.angle_to(&b.rotation),
        )
    }

    #[test]
    fn absurd_targets_find_the_edge_of_the_reach_without_overflow() {
        let robot = Robot::zju1();
        for target in [
            down(1e308, 0.0, 200.0),
            down(-f64::MAX, f64::MAX, -f64::MAX),
            down(0.0, 0.0, 1e12),
        ] {
            let found = robot.nearest_reachable(&target, &any()).expect("a pose");
            assert!(robot.ball_holds(&found.pose));
            assert!(
                found.distance.is_finite() && found.distance > 1e11,
                "{found:?}"
            );
        }
        let nan = pose_from_xyz_euler([f64::NAN, 0.0, 0.0], [0.0, 0.0, 0.0]);
        assert!(robot.nearest_reachable(&nan, &any()).is_none());
    }

    impl Robot {
        fn ball_holds(&self, pose: &Isometry3<f64>) -> bool {
            self.reach_ball().contains(&pose.translation.vector)
        }
    }

    #[test]
    fn facing_and_floor_are_kept() {
        let robot = Robot::zju1();
        // Reachable, but only reaching back: facing it, the nearest pose is farther out.
        let target = down(150.0, 0.0, 100.0);
        let wanted = Wanted {
            facing: true,
            ..any()
        };
        let found = robot.nearest_reachable(&target, &wanted).expect("a pose");
        assert_eq!(robot.reach_at(&found.pose), Reach::Facing);
        assert!(!robot.reaches_back(found.solution.branch, found.solution.singular));
        let p = found.pose.translation.vector;
        assert!(p.x.hypot(p.y) > 150.0 && found.distance > 5.0, "{found:?}");
        // Without the wish, the target itself.
        let itself = robot.nearest_reachable(&target, &any()).expect("a pose");
        assert!(itself.distance < 1e-9);
        // A floor keeps the answer above it.
        let low = down(600.0, 0.0, 30.0);
        let floor = Wanted {
            floor: Some(20.0),
            ..any()
        };
        let found = robot.nearest_reachable(&low, &floor).expect("a pose");
        assert!(found.pose.translation.z >= 20.0, "{found:?}");
    }
}
