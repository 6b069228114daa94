//! Joint limits on closed-form solutions: wrapped copies, filtering, and the joint to blame.

use std::f64::consts::TAU;

use super::solver::Candidate;
use super::{BranchMiss, IkReport, IkSolution};
use crate::geometry::wrap_to_pi;
use crate::robot::model::{DOF, Joints, Robot};

/// Joint states closer than this (rad, every joint) are the same solution.
const SAME_SOLUTION: f64 = 1e-9;

impl Robot {
    /// Files one branch in the report: every wrapped copy of its solution that lies within the
    /// joint limits, or the reason it has none.
    pub(super) fn accept(&self, report: &mut IkReport, candidate: Candidate) {
        if report
            .restrict
            .is_some_and(|b| b.elbow != candidate.branch.elbow)
        {
            return;
        }
        let theta = match candidate.theta {
            Ok(theta) => theta,
            Err((failure, by_mm)) => {
                report
                    .misses
                    .push((candidate.branch, BranchMiss::OutOfReach { failure, by_mm }));
                return;
            }
        };
        let dh = self.dh();
        let limits = self.limits();
        // Per joint, the values (q, q ± 2π) within limits: at most two, as ranges are < 4π.
        let mut options = [[0.0_f64; 2]; DOF];
        let mut counts = [0_usize; DOF];
        // The joint that misses its limit by the most: (joint, value, limit, excess).
        let mut worst: Option<(usize, f64, f64, f64)> = None;
        for i in 0..DOF {
            let q = wrap_to_pi(theta[i] - dh[i].theta_offset);
            let limit = &limits[i];
            if limit.contains(q) {
                options[i][0] = q;
                counts[i] = 1;
            }
            // Only a joint whose range passes ±π can hold a copy of q ∈ [-π, π) a turn away.
            if self.wraps[i] {
                for value in [q + TAU, q - TAU] {
                    if limit.contains(value) && counts[i] < 2 {
                        options[i][counts[i]] = value;
                        counts[i] += 1;
                    }
                }
            }
            if counts[i] == 0 {
                let (excess, value) = [q, q + TAU, q - TAU]
                    .into_iter()
                    .map(|v| (limit.excess(v), v))
                    .fold((f64::INFINITY, q), |a, b| if b.0 < a.0 { b } else { a });
                if worst.is_none_or(|(.., e)| excess > e) {
                    worst = Some((i, value, limit.nearest_limit(value), excess));
                }
            }
        }
        if let Some((i, needed, limit, _)) = worst {
            let miss = BranchMiss::JointLimit {
                joint: i + 1,
                needed,
                limit,
            };
            report.misses.push((candidate.branch, miss));
            return;
        }
        let combinations: usize = counts.iter().product();
        for k in 0..combinations {
            let mut joints = Joints::zeros();
            let mut rest = k;
            for i in 0..DOF {
                joints[i] = options[i][rest % counts[i]];
                rest /= counts[i];
            }
            // Branches meet on a singularity: keep one copy of a shared solution.
            let duplicate = candidate.singular.any()
                && report
                    .solutions
                    .iter()
                    .any(|s| (s.joints - joints).amax() < SAME_SOLUTION);
            if !duplicate {
                report.solutions.items.push(IkSolution {
                    joints,
                    branch: candidate.branch,
                    singular: candidate.singular,
                });
            }
        }
    }

    /// Whether every joint of `theta` (DH angles) has a wrapped copy within its limits.
    pub(super) fn fits_limits(&self, theta: &[f64; DOF]) -> bool {
        self.dh()
            .iter()
            .zip(self.limits())
            .zip(theta)
            .all(|((link, limit), t)| {
                let q = wrap_to_pi(t - link.theta_offset);
                [q, q + TAU, q - TAU].iter().any(|&v| limit.contains(v))
            })
    }
}
