//! The line's path: the tool pose at every place along it, and the joints that put the tool
//! there (IK on the line's branch per place), with their first and second derivatives along
//! the path. Nothing here knows about time; [`super::timing`] times the path.
//!
//! The path is `p(u) = p0 + u (p1 - p0)`, `R(u) = R0 exp(u w)` (slerp), `u` in `[0, 1]`; its
//! tool twist per unit `u` is a constant `T`. Joint values are IK at the pose itself, on the
//! branch the line starts on (nearest the grid point, so it cannot jump); joint rates follow
//! from `J q' = T` and `q'' = -J^-1 J-dot(q, q') q'`, so `qd = q' u-dot` and
//! `qdd = q'' u-dot^2 + q' u-ddot`.

use nalgebra::{Translation3, UnitQuaternion, Vector3, Vector6};

use crate::geometry::{Pose, wrap_to_pi};
use crate::plan::joint_state::JointState;
use crate::robot::{Branch, DOF, IkError, Joints, LinkFrames, Robot, Singularity};

/// Grid spacing along the line: one point per mm and per degree of rotation.
const GRID_PER_MM: f64 = 1.0;
const GRID_PER_DEG: f64 = 1.0;
const MIN_GRID: usize = 16;
/// The step of the differences [`LinePath`] takes `q'''` from, as a share of a grid interval.
const THIRD_DERIVATIVE_STEP: f64 = 0.05;
/// A change of the grid's `q'''` between two intervals, as a share of the largest on the line
/// (any joint), up to which `q'''` is taken as linear there (no IK between grid points).
const SMOOTH_THIRD: f64 = 0.02;
const MAX_GRID: usize = 4000;

/// Below this singularity measure (smallest scaled singular value) the line is taken to cross a
/// singularity: joint speeds there are unbounded.
pub const LINE_SINGULAR: f64 = 2e-3;

/// Largest joint step between two grid points (rad) that is still continuous motion.
const MAX_GRID_STEP: f64 = 0.25;

/// A line shorter than this (mm) only turns the tool: places on it are told in degrees.
const MIN_LINE_LENGTH: f64 = 0.5;

/// A place along a line: how far from its start, in distance and in turn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Along {
    /// Distance travelled by the tool point, mm.
    pub mm: f64,
    /// Angle the tool has turned, rad.
    pub rad: f64,
    /// Whether the line moves the tool point at all (else it only turns the tool).
    pub moves: bool,
}

/// Why a line cannot be drawn.
#[derive(Clone, Debug, PartialEq)]
pub enum LineError {
    /// The pose this far along the line has no solution on the line's branch.
    Unreachable {
        /// Where.
        at: Along,
        /// Why.
        error: IkError,
    },
    /// The line passes (too near) a singularity here.
    Singular {
        /// Where.
        at: Along,
        /// Which one.
        which: Singularity,
    },
    /// A joint would jump here (the branch's solution is not continuous along the line).
    Jump {
        /// Where.
        at: Along,
        /// 1-based joint.
        joint: usize,
        /// The singularity nearest the place.
        near: Singularity,
    },
}

/// The joint state at one place along a line, with what the dense check needs besides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineSample {
    /// The joints and their rates.
    pub state: JointState,
    /// The place along the line, `u` in `[0, 1]`.
    pub u: f64,
    /// The link frames at `state.q`, with the line's tool.
    pub frames: LinkFrames,
}

/// Joint state, first and second derivative along `u` at one grid point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct GridPoint {
    /// Joints, rad.
    pub(super) q: Joints,
    /// `q'`, rad per unit `u`.
    pub(super) dq: Joints,
    /// `q''`.
    pub(super) ddq: Joints,
    /// `q'''`, from `q''` at places a small fraction of an interval to either side (so the
    /// third derivative where it is, not an interval's mean: it can change by a tenth within
    /// one).
    pub(super) dddq: Joints,
}

/// The geometric line, analysed.
#[derive(Clone, Debug)]
pub struct LinePath {
    robot: Robot,
    start: Pose,
    position_delta: Vector3<f64>,
    rotation_delta: Vector3<f64>,
    twist: Vector6<f64>,
    branch: Branch,
    grid: Vec<GridPoint>,
}

impl LinePath {
    /// Analyses the line from joint state `from` (whose tool pose is its start) to `end`, on
    /// `branch`. `robot` carries the tool in effect.
    pub fn analyse(
        robot: &Robot,
        from: &Joints,
        end: &Pose,
        branch: Branch,
    ) -> Result<LinePath, LineError> {
        let start = robot.fk(from);
        let position_delta = end.translation.vector - start.translation.vector;
        let rotation_delta = (start.rotation.inverse() * end.rotation).scaled_axis();
        let length = position_delta.norm();
        let angle = rotation_delta.norm();
        let mut twist = Vector6::zeros();
        twist.fixed_rows_mut::<3>(0).copy_from(&position_delta);
        twist
            .fixed_rows_mut::<3>(3)
            .copy_from(&(start.rotation * rotation_delta));
        let steps = ((length * GRID_PER_MM)
            .max(angle.to_degrees() * GRID_PER_DEG)
            .ceil() as usize)
            .clamp(MIN_GRID, MAX_GRID);
        let mut path = LinePath {
            robot: robot.clone(),
            start,
            position_delta,
            rotation_delta,
            twist,
            branch,
            grid: Vec::with_capacity(steps + 1),
        };
        let mut previous = *from;
        for k in 0..=steps {
            let u = k as f64 / steps as f64;
            let at = Along {
                mm: u * length,
                rad: u * angle,
                moves: length > MIN_LINE_LENGTH,
            };
            let q = if k == 0 {
                *from
            } else {
                path.robot
                    .ik_on_branch(&path.pose_at(u), branch, &previous)
                    .map_err(|error| LineError::Unreachable { at, error })?
                    .joints
            };
            if let Some(joint) = (0..DOF).find(|&i| (q[i] - previous[i]).abs() > MAX_GRID_STEP) {
                // A joint that would carry on past its limit is wrapped round by IK to the
                // other end of its range: that is the limit, not a change of configuration.
                let step = wrap_to_pi(q[joint] - previous[joint]);
                let onward = previous[joint] + step;
                let limits = &path.robot.limits()[joint];
                if step.abs() <= MAX_GRID_STEP && limits.excess(onward) > 0.0 {
                    return Err(LineError::Unreachable {
                        at,
                        error: IkError::JointLimit {
                            joint: joint + 1,
                            needed: onward,
                            limit: limits.nearest_limit(onward),
                            branch,
                        },
                    });
                }
                return Err(LineError::Jump {
                    at,
                    joint: joint + 1,
                    near: path.robot.nearest_singularity(&previous),
                });
            }
            if path.robot.singularity_measure(&q) < LINE_SINGULAR {
                return Err(LineError::Singular {
                    at,
                    which: path.robot.nearest_singularity(&q),
                });
            }
            let (dq, ddq) = path.rates(&q).ok_or(LineError::Singular {
                at,
                which: path.robot.nearest_singularity(&q),
            })?;
            path.grid.push(GridPoint {
                q,
                dq,
                ddq,
                dddq: Joints::zeros(),
            });
            previous = q;
        }
        path.third_derivatives(steps);
        Ok(path)
    }

    /// Fills in every grid point's `q'''`. Where the differences of the grid's `q''` over the
    /// intervals beside the point change by at most [`SMOOTH_THIRD`] of the line's largest
    /// (so `q'''` is near linear there), from those differences, interpolated to the point
    /// (extrapolated at the ends); elsewhere, a central difference of `q''` over
    /// [`THIRD_DERIVATIVE_STEP`] of an interval (one-sided at the ends, second order), or the
    /// interpolated differences where IK or the rates fail there.
    fn third_derivatives(&mut self, steps: usize) {
        let n = self.grid.len() - 1;
        let means: Vec<Joints> = self
            .grid
            .windows(2)
            .map(|w| (w[1].ddq - w[0].ddq) * steps as f64)
            .collect();
        if n < 2 {
            for p in &mut self.grid {
                p.dddq = means[0];
            }
            return;
        }
        // Every joint has the same jerk setting: an error small against the line's largest
        // `q'''` is small for any joint.
        let peak = means.iter().map(Joints::amax).fold(0.0, f64::max);
        for k in 0..=n {
            // The two intervals the point's value is read from, and where the point is from
            // the first one's midpoint, in intervals.
            let (i, x) = match k {
                0 => (0, -0.5),
                _ if k == n => (n - 2, 1.5),
                _ => (k - 1, 0.5),
            };
            let (m0, m1) = (means[i], means[i + 1]);
            let estimate = m0 + (m1 - m0) * x;
            let smooth = (0..DOF).all(|j| (m1[j] - m0[j]).abs() <= SMOOTH_THIRD * peak);
            self.grid[k].dddq = if smooth {
                estimate
            } else {
                self.third_derivative_at(k, steps).unwrap_or(estimate)
            };
        }
    }

    /// `q'''` at grid point `k` from `q''` a [`THIRD_DERIVATIVE_STEP`] of an interval to either
    /// side (both on one side at the ends), `None` where IK or the rates fail there.
    fn third_derivative_at(&self, k: usize, steps: usize) -> Option<Joints> {
        let h = THIRD_DERIVATIVE_STEP / steps as f64;
        let n = self.grid.len() - 1;
        let u = k as f64 / steps as f64;
        let near = self.grid[k].q;
        let here = self.grid[k].ddq;
        let ddq_at = |u: f64| -> Option<Joints> {
            let q = self
                .robot
                .ik_on_branch(&self.pose_at(u), self.branch, &near)
                .ok()?
                .joints;
            self.rates(&q).map(|(_, ddq)| ddq)
        };
        Some(if k == 0 {
            let (a, b) = (ddq_at(u + h)?, ddq_at(u + 2.0 * h)?);
            (a * 4.0 - here * 3.0 - b) / (2.0 * h)
        } else if k == n {
            let (a, b) = (ddq_at(u - h)?, ddq_at(u - 2.0 * h)?);
            (here * 3.0 - a * 4.0 + b) / (2.0 * h)
        } else {
            (ddq_at(u + h)? - ddq_at(u - h)?) / (2.0 * h)
        })
    }

    /// Path length, mm.
    pub fn length(&self) -> f64 {
        self.position_delta.norm()
    }

    /// Whether the line does not move at all.
    pub fn is_still(&self) -> bool {
        self.length() < 1e-9 && self.rotation_delta.norm() < 1e-12
    }

    /// How long the path is for timing the joins between lines, mm: the distance travelled,
    /// and the angle turned times the robot's characteristic length, combined as a norm.
    /// Lines that fly into each other have parallel twists, so matching this per second
    /// matches their whole tool velocity, also for a line that only turns the tool (whose
    /// length is 0).
    pub fn extent(&self) -> f64 {
        let turn = self.rotation_delta.norm() * self.robot.characteristic_length();
        self.length().hypot(turn)
    }

    /// The tool twist per unit `u` (mm and rad), base frame.
    pub fn twist(&self) -> Vector6<f64> {
        self.twist
    }

    /// The branch the line keeps.
    pub fn branch(&self) -> Branch {
        self.branch
    }

    /// The robot (with its tool) the line was planned for.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The ideal tool pose at `u`.
    pub fn pose_at(&self, u: f64) -> Pose {
        Pose::from_parts(
            Translation3::from(self.start.translation.vector + self.position_delta * u),
            self.start.rotation * UnitQuaternion::from_scaled_axis(self.rotation_delta * u),
        )
    }

    /// `q'` and `q''` at joint state `q`.
    fn rates(&self, q: &Joints) -> Option<(Joints, Joints)> {
        self.robot.link_frames(q).path_rates(&self.twist)
    }

    /// The grid points, `u` evenly spaced from 0 to 1.
    pub(super) fn grid(&self) -> &[GridPoint] {
        &self.grid
    }

    /// `q'`, `q''` and `q'''` at `u`: the first two interpolated linearly between grid points,
    /// the third the slope of `q''` between them (so that it is the derivative of the `q''`
    /// given).
    pub(super) fn rates_at(&self, u: f64) -> (Joints, Joints, Joints) {
        let (_, dq, ddq, dddq) = self.interpolated(u);
        (dq, ddq, dddq)
    }

    /// The grid point nearest `u`, `q'`, `q''` and `q'''` there.
    fn interpolated(&self, u: f64) -> (Joints, Joints, Joints, Joints) {
        let n = self.grid.len() - 1;
        let x = (u.clamp(0.0, 1.0) * n as f64).min(n as f64);
        let k = (x.floor() as usize).min(n.saturating_sub(1));
        let f = x - k as f64;
        let (a, b) = (&self.grid[k], &self.grid[(k + 1).min(n)]);
        let nearest = if f < 0.5 { a.q } else { b.q };
        (
            nearest,
            a.dq.lerp(&b.dq, f),
            a.ddq.lerp(&b.ddq, f),
            a.dddq.lerp(&b.dddq, f),
        )
    }

    /// The joint state at `u` moving at `u-dot`, `u-ddot` and `u-dddot`: IK at the pose
    /// itself; the jerk `q' u-dddot + 3 q'' u-dot u-ddot + q''' u-dot^3` with `q'''` from the
    /// grid.
    pub fn state_at(&self, u: f64, ud: f64, udd: f64, uddd: f64) -> JointState {
        self.sample_at(u, ud, udd, uddd).state
    }

    /// [`LinePath::state_at`], with the link frames of the joints found (which its rates were
    /// computed from), for checks that look at the pose too.
    pub fn sample_at(&self, u: f64, ud: f64, udd: f64, uddd: f64) -> LineSample {
        let (hint, dq_grid, ddq_grid, dddq) = self.interpolated(u);
        let q = self
            .robot
            .ik_on_branch(&self.pose_at(u), self.branch, &hint)
            .map_or(hint, |s| s.joints);
        let frames = self.robot.link_frames(&q);
        let (dq, ddq) = frames
            .path_rates(&self.twist)
            .unwrap_or((dq_grid, ddq_grid));
        LineSample {
            state: JointState {
                q,
                qd: dq * ud,
                qdd: ddq * (ud * ud) + dq * udd,
                qddd: dq * uddd + ddq * (3.0 * ud * udd) + dddq * (ud * ud * ud),
            },
            u,
            frames,
        }
    }

    /// The joint velocity per unit `u` and its derivative at the start (`at_end` false) or end.
    pub fn rates_at_end(&self, at_end: bool) -> (Joints, Joints) {
        let p = if at_end {
            self.grid[self.grid.len() - 1]
        } else {
            self.grid[0]
        };
        (p.dq, p.ddq)
    }
}
