//! The limits a motion is planned under, and the margins the planner keeps: the arm's own
//! limits (from the robot model) scaled by the script's settings, less a share for rounding;
//! how long a motion or a wait may be; how close to the shortest an `in D` may be.

use super::line::LineLimits;
use super::scurve::ProfileLimits;
use crate::lang::mission::Move;
use crate::robot::{DOF, Robot};

/// Where a line flies into or out of a joint move, the share of each joint's speed and
/// acceleration limits the line may hand over at: the joint move needs room to take it over.
pub const HANDOVER: f64 = 0.9;

/// The hand-over shares tried in turn when a joint move cannot take over at the one before.
pub(super) const HANDOVER_TRIES: [f64; 4] = [HANDOVER, 0.5, 0.2, 0.05];

/// In a fly run of joint moves, how far a joint may swing past the box between a piece's two
/// points (where it turns back, it may pass the point and turn beyond it), as a share of its
/// largest move over that piece and the pieces on either side.
pub const PASS_OVERSHOOT: f64 = 0.1;

/// The longest motion the planner accepts, s: the dense check samples every millisecond of it.
pub const MAX_MOTION_DURATION: f64 = 3600.0;
/// The longest `wait`, s.
pub const MAX_WAIT_DURATION: f64 = 86_400.0;

/// The share of a limit the planner leaves unused so that floating-point rounding in the
/// sampled profiles can never carry a sample past the limit itself (a time cost of 1e-12).
const ROUNDING_MARGIN: f64 = 1e-12;

/// How much shorter than the shortest feasible duration an `in D` may be and still be taken
/// (as the shortest), s: durations that differ only by rounding are the same duration.
pub(super) const DURATION_TOLERANCE: f64 = 1e-9;

/// The joint limits a motion runs under: the arm's limits scaled by the `speed` and `accel`
/// ratios, capped by absolute caps, with the jerk setting, less the [`ROUNDING_MARGIN`].
pub fn joint_limits(robot: &Robot, mv: &Move) -> [ProfileLimits; DOF] {
    let l = &mv.limits;
    let keep = 1.0 - ROUNDING_MARGIN;
    std::array::from_fn(|i| {
        let arm = &robot.limits()[i];
        ProfileLimits {
            v: keep
                * (arm.max_velocity * l.joint_speed)
                    .min(l.joint_speed_cap.unwrap_or(f64::INFINITY)),
            a: keep
                * (arm.max_acceleration * l.joint_accel)
                    .min(l.joint_accel_cap.unwrap_or(f64::INFINITY)),
            j: keep * l.joint_jerk,
        }
    })
}

/// Per joint, the tightest of several motions' limits (a run of joint moves is timed under
/// the limits every one of its motions keeps).
pub(super) fn tightest(
    limits: impl IntoIterator<Item = [ProfileLimits; DOF]>,
) -> [ProfileLimits; DOF] {
    limits.into_iter().fold(
        [ProfileLimits {
            v: f64::INFINITY,
            a: f64::INFINITY,
            j: f64::INFINITY,
        }; DOF],
        |acc, l| {
            std::array::from_fn(|i| ProfileLimits {
                v: acc[i].v.min(l[i].v),
                a: acc[i].a.min(l[i].a),
                j: acc[i].j.min(l[i].j),
            })
        },
    )
}

/// The limits a line runs under.
pub(super) fn line_limits(robot: &Robot, mv: &Move) -> LineLimits {
    let joints = joint_limits(robot, mv);
    let top_accel = joints.iter().map(|l| l.a).fold(0.0, f64::max);
    LineLimits {
        speed: mv.limits.linear_speed,
        accel: mv.limits.linear_accel,
        joints,
        jerk_per_accel: mv.limits.joint_jerk / top_accel.max(1e-12),
    }
}
