//! Closed-form inverse kinematics for UR-style arms (three parallel middle axes, offset wrist).
//!
//! With `T(i-1 -> i) = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)` and the structure checked by
//! [`Robot::new`], the solution is found joint by joint, each step one sign choice:
//!
//! 1. The wrist centre `p5 = p6 - d6 z6` lies on the plane of joints 2-4, which is
//!    `D = d2 + d3 + d4` from joint 1's axis along `z1 = sin(alpha1) (sin t1, -cos t1, 0)`.
//!    With `p5 = r (cos phi, sin phi)` that gives `r sin(t1 - phi) = sin(alpha1) D`: two values
//!    of `t1` (shoulder).
//! 2. The tool axis against `z1`: `cos t5 = -sin(alpha4) sin(alpha5) (z6 . z1)`: `±t5` (wrist).
//! 3. `z1` seen from frame 6 is `sin(alpha4) (s5 c6, -s5 s6, ...)`: `t6` from `x6 . z1`, `y6 . z1`
//!    (free on the wrist singularity `s5 = 0`, where the caller's hint is used).
//! 4. `T14 = T01^-1 T06 T56^-1 T45^-1` is a planar two-link arm: the law of cosines gives `±t3`
//!    (elbow), then `t2`, and `t4 = t234 - t2 - t3`.
//!
//! Every angle comes from `atan2` with sines computed as cross-product norms where that is better
//! conditioned than `sqrt(1 - c^2)`, so no step can produce NaN: arguments are clamped only
//! within rounding, and anything further out is a typed [`IkError`] saying by how much.

mod limits;
mod solver;

use std::ops::Deref;

use arrayvec::ArrayVec;
use nalgebra::Isometry3;

use super::branch::{Branch, Singularities};
use super::model::{Joints, MAX_FULL_TURN_JOINTS, Robot};
use crate::geometry::rad_to_deg;

/// Most solutions one pose can have: eight branches, each doubled by every joint that can turn
/// a full turn or more (a wrapped copy, e.g. joint 1 at 170 deg and at -190 deg).
pub const MAX_SOLUTIONS: usize = 8 << MAX_FULL_TURN_JOINTS;

/// One joint state that puts the tool at the requested pose, with its branch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSolution {
    /// Joint values, rad, within the robot's limits.
    pub joints: Joints,
    /// The branch the solution lies on.
    pub branch: Branch,
    /// The singularities it lies on (where branches meet).
    pub singular: Singularities,
}

/// Every solution of a pose within the joint limits (at most [`MAX_SOLUTIONS`], no heap).
#[derive(Clone, Debug, Default)]
pub struct IkSolutions {
    items: ArrayVec<IkSolution, MAX_SOLUTIONS>,
}

impl Deref for IkSolutions {
    type Target = [IkSolution];
    fn deref(&self) -> &[IkSolution] {
        &self.items
    }
}

impl IkSolutions {
    /// Orders the solutions by distance from `from` (see [`Robot::joint_move_time`]), nearest
    /// first; ties go to the smaller summed squared joint move.
    pub fn sort_by_distance(&mut self, robot: &Robot, from: &Joints) {
        self.items
            .sort_by(|a, b| distance_key(robot, from, a).total_cmp(&distance_key(robot, from, b)));
    }

    /// The solution nearest `from`.
    pub fn nearest(&self, robot: &Robot, from: &Joints) -> Option<IkSolution> {
        self.nearest_where(robot, from, |_| true)
    }

    /// The solution nearest `from` among those `keep` accepts.
    pub fn nearest_where(
        &self,
        robot: &Robot,
        from: &Joints,
        keep: impl Fn(&IkSolution) -> bool,
    ) -> Option<IkSolution> {
        let mut best: Option<(f64, &IkSolution)> = None;
        for s in self.items.iter().filter(|s| keep(s)) {
            let key = distance_key(robot, from, s);
            if best.is_none_or(|(k, _)| key < k) {
                best = Some((key, s));
            }
        }
        best.map(|(_, s)| *s)
    }
}

/// Sort key: the time of the largest single-joint move, then (scaled far below it) the summed
/// squared move as a tie-break between solutions that differ only in joints that are not
/// the slowest.
fn distance_key(robot: &Robot, from: &Joints, s: &IkSolution) -> f64 {
    robot.joint_move_time(from, &s.joints) + 1e-9 * (s.joints - from).norm_squared()
}

/// Why the wrist centre cannot be placed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ReachFailure {
    /// Beyond the stretched arm (`a2 + a3` from the shoulder).
    TooFar,
    /// Closer to the shoulder than the folded arm reaches (`|a2 - a3|`).
    TooClose,
    /// Closer to joint 1's axis than the wrist-plane offset `|d2 + d3 + d4|`.
    NearBaseAxis,
    /// Farther than [`MAX_TARGET_DISTANCE_MM`] from the shoulder: out of reach whatever the
    /// orientation, and not solved, so that no coordinate, however large, can overflow the
    /// arithmetic. `by_mm` is how much farther than the arm's links laid end to end reach
    /// ([`Robot::reach_ball`]).
    Beyond,
}

/// Poses whose tool point is farther than this from the shoulder (1 km, the extent a scene may
/// have) are out of reach before any IK arithmetic: the closed form squares coordinates, which
/// would overflow to infinity (and on to NaN) for values near the largest `f64`, and a desktop
/// arm's target a kilometre away is a unit slip.
pub const MAX_TARGET_DISTANCE_MM: f64 = 1e6;

/// Why one branch has no solution within limits.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum BranchMiss {
    /// The branch cannot place the wrist centre.
    OutOfReach {
        /// Which distance fails.
        failure: ReachFailure,
        /// By how much, mm.
        by_mm: f64,
    },
    /// The branch needs a joint beyond its limit (the joint that exceeds it most).
    JointLimit {
        /// 1-based joint number.
        joint: usize,
        /// The value it would need, rad.
        needed: f64,
        /// The limit it exceeds, rad.
        limit: f64,
    },
}

/// A pose has no solution (or none on the requested branch).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// No branch can place the wrist centre.
    #[error("{}", reach_message(*.failure, *.by_mm))]
    OutOfReach {
        /// Which distance fails (on the branch that misses least).
        failure: ReachFailure,
        /// By how much, mm.
        by_mm: f64,
    },
    /// The pose can be reached geometrically, but every solution needs a joint beyond its
    /// limit; this is the branch that misses least.
    #[error(
        "joint {joint} would need {:.1} deg; its limit is {:.0} deg (on branch {branch}, the \
         closest to feasible)",
        rad_to_deg(*.needed),
        rad_to_deg(*.limit)
    )]
    JointLimit {
        /// 1-based joint number.
        joint: usize,
        /// The value it would need, rad.
        needed: f64,
        /// The limit it exceeds, rad.
        limit: f64,
        /// The branch that comes closest.
        branch: Branch,
    },
    /// The pose is reachable, but not on the requested branch.
    #[error("{}", branch_message(*.wanted, .miss, .available))]
    BranchUnavailable {
        /// The branch asked for.
        wanted: Branch,
        /// Why it has no solution.
        miss: BranchMiss,
        /// The branches that do have one.
        available: Vec<Branch>,
    },
    /// The pose contains NaN or infinity.
    #[error("the pose is not finite")]
    NotFinite,
}

fn reach_message(failure: ReachFailure, by_mm: f64) -> String {
    let by = mm_text(by_mm);
    match failure {
        ReachFailure::TooFar => {
            format!("out of reach: the arm would have to stretch {by} mm further")
        }
        ReachFailure::TooClose => {
            format!("out of reach: the arm would have to fold {by} mm tighter than it can")
        }
        ReachFailure::NearBaseAxis => {
            format!("out of reach: the wrist centre would be {by} mm too close to joint 1's axis")
        }
        ReachFailure::Beyond => format!(
            "out of reach: {by} mm farther from the shoulder than the arm's links laid end to end"
        ),
    }
}

/// A distance in mm for a message: one decimal, or in exponent form when it is too large to
/// read as digits (`1.00e308`); a distance saturated at the largest `f64` (or infinite) is
/// `over 1.79e308`.
pub fn mm_text(mm: f64) -> String {
    if mm.abs() < 1e7 {
        format!("{mm:.1}")
    } else if mm.abs() < f64::MAX {
        format!("{mm:.2e}")
    } else {
        format!("{}over 1.79e308", if mm < 0.0 { "-" } else { "" })
    }
}

impl std::fmt::Display for BranchMiss {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            BranchMiss::OutOfReach { failure, by_mm } => {
                f.write_str(&reach_message(failure, by_mm))
            }
            BranchMiss::JointLimit {
                joint,
                needed,
                limit,
            } => write!(
                f,
                "joint {joint} would need {:.1} deg; its limit is {:.0} deg",
                rad_to_deg(needed),
                rad_to_deg(limit)
            ),
        }
    }
}

fn branch_message(wanted: Branch, miss: &BranchMiss, available: &[Branch]) -> String {
    let list: Vec<String> = available.iter().map(ToString::to_string).collect();
    format!(
        "branch {wanted} has no solution: {miss}; reachable branches: {}",
        list.join(", ")
    )
}

/// Every branch of a pose: the solutions within limits, and the branches that have none with
/// the reason (for explaining why a `conf(...)` cannot be met).
#[derive(Clone, Debug, Default)]
pub struct IkReport {
    /// Solutions within the joint limits, in branch order.
    pub solutions: IkSolutions,
    /// Branches without a solution, and why.
    pub misses: ArrayVec<(Branch, BranchMiss), 8>,
    /// While solving: only this branch is wanted, the others are skipped.
    restrict: Option<Branch>,
}

impl IkReport {
    /// The error for the whole pose when no branch has a solution within limits: a joint
    /// limit if any branch is geometrically fine (the one that misses least), else the smallest
    /// miss in reach.
    pub fn error(&self) -> Option<IkError> {
        self.solutions
            .is_empty()
            .then(|| whole_pose_error(&self.misses))
    }
}

impl Robot {
    /// Every solution of the tool pose within the joint limits, in branch order.
    ///
    /// On the wrist singularity joint 6 is free; it is set to 0 here (use
    /// [`Robot::ik_nearest`] to keep it where it is).
    pub fn ik(&self, pose: &Isometry3<f64>) -> Result<IkSolutions, IkError> {
        self.ik_hinted(pose, &Joints::zeros())
    }

    /// Every solution within limits; on the wrist singularity joint 6 takes `hint[5]`.
    pub fn ik_hinted(&self, pose: &Isometry3<f64>, hint: &Joints) -> Result<IkSolutions, IkError> {
        let mut report = IkReport::default();
        self.fill_report(pose, hint, &mut report)?;
        match report.error() {
            Some(e) => Err(e),
            None => Ok(report.solutions),
        }
    }

    /// The solution nearest the joint state `from` (largest single-joint move, in time).
    pub fn ik_nearest(&self, pose: &Isometry3<f64>, from: &Joints) -> Result<IkSolution, IkError> {
        let mut solved = IkReport::default();
        self.fill_report(pose, from, &mut solved)?;
        solved
            .solutions
            .nearest(self, from)
            .ok_or_else(|| whole_pose_error(&solved.misses))
    }

    /// The solution on `branch` nearest `from` (on a singularity a solution belongs to both
    /// labels of the singular part).
    pub fn ik_on_branch(
        &self,
        pose: &Isometry3<f64>,
        branch: Branch,
        from: &Joints,
    ) -> Result<IkSolution, IkError> {
        // Solving only the branch asked for is several times faster; the full solve is only
        // needed to explain why it has no solution.
        let mut only = IkReport {
            restrict: Some(branch),
            ..IkReport::default()
        };
        self.fill_report(pose, from, &mut only)?;
        if let Some(found) = only.solutions.nearest(self, from) {
            return Ok(found);
        }
        let solved = self.ik_report(pose, from)?;
        let on_branch = solved
            .solutions
            .nearest_where(self, from, |s| s.branch.matches(branch, s.singular));
        if let Some(found) = on_branch {
            return Ok(found);
        }
        if solved.solutions.is_empty() {
            return Err(whole_pose_error(&solved.misses));
        }
        let mut available: Vec<Branch> = Vec::new();
        for s in solved.solutions.iter() {
            if !available.contains(&s.branch) {
                available.push(s.branch);
            }
        }
        let miss = solved
            .misses
            .iter()
            .find(|(b, _)| *b == branch)
            .map(|(_, m)| *m);
        match miss {
            Some(miss) => Err(IkError::BranchUnavailable {
                wanted: branch,
                miss,
                available,
            }),
            // Every branch either solved or missed; one that did neither was merged into a
            // singular twin, which `matches` accepts, so this arm is not reached.
            None => Err(whole_pose_error(&solved.misses)),
        }
    }

    /// Solves every branch of the tool pose; on the wrist singularity joint 6 takes `hint[5]`.
    /// Fails only for a pose that is not finite.
    pub fn ik_report(&self, pose: &Isometry3<f64>, hint: &Joints) -> Result<IkReport, IkError> {
        let mut report = IkReport::default();
        self.fill_report(pose, hint, &mut report)?;
        Ok(report)
    }

    /// [`Robot::ik_report`] into a report the caller owns (no copy of the solution set).
    fn fill_report(
        &self,
        pose: &Isometry3<f64>,
        hint: &Joints,
        report: &mut IkReport,
    ) -> Result<(), IkError> {
        let t = pose.translation.vector;
        let q = pose.rotation.coords;
        if !(t.iter().all(|v| v.is_finite()) && q.iter().all(|v| v.is_finite())) {
            return Err(IkError::NotFinite);
        }
        // Measured scaled, so that no coordinate, however large, overflows.
        let ball = self.reach_ball();
        let distance = super::reach::length(&(t - ball.centre));
        if distance > MAX_TARGET_DISTANCE_MM {
            let miss = BranchMiss::OutOfReach {
                failure: ReachFailure::Beyond,
                by_mm: distance - ball.radius,
            };
            for branch in Branch::ALL {
                // A fresh report has room for every branch; a full one has its reasons already.
                let _ = report.misses.try_push((branch, miss));
            }
            return Ok(());
        }
        let flange = if self.tool_is_identity {
            *pose
        } else {
            pose * self.tool().inverse()
        };
        self.solve_branches(&flange, hint, report);
        Ok(())
    }
}

/// The error for a pose none of whose branches gave a solution: a limit problem if any branch
/// was geometrically fine (the one that misses its limit least), otherwise the smallest miss
/// in reach.
fn whole_pose_error(misses: &[(Branch, BranchMiss)]) -> IkError {
    let excess = |needed: f64, limit: f64| (needed - limit).abs();
    let limit_miss = misses
        .iter()
        .filter_map(|(b, m)| match *m {
            BranchMiss::JointLimit {
                joint,
                needed,
                limit,
            } => Some((*b, joint, needed, limit)),
            BranchMiss::OutOfReach { .. } => None,
        })
        .min_by(|x, y| excess(x.2, x.3).total_cmp(&excess(y.2, y.3)));
    if let Some((branch, joint, needed, limit)) = limit_miss {
        return IkError::JointLimit {
            joint,
            needed,
            limit,
            branch,
        };
    }
    let reach_miss = misses
        .iter()
        .filter_map(|(_, m)| match *m {
            BranchMiss::OutOfReach { failure, by_mm } => Some((failure, by_mm)),
            BranchMiss::JointLimit { .. } => None,
        })
        .min_by(|x, y| x.1.total_cmp(&y.1));
    match reach_miss {
        Some((failure, by_mm)) => IkError::OutOfReach { failure, by_mm },
        None => IkError::NotFinite,
    }
}
