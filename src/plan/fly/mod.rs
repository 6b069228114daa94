//! How a run of joint moves flying through its points is timed: consecutive `moveJ`s of a
//! `fly` chain and their `via` points, from rest or a line's state to rest or a line's state.
//!
//! - `pass_velocities.rs` chooses the velocity each joint passes each point at (acceleration
//!   0 there): in the direction the joint moves on both sides, no faster than it could stop
//!   in either piece; by a derivative-free search over the run's total time that starts from
//!   rest at every point, so the run is never slower than stopping at each point;
//! - `piece.rs` times one piece between two points: as long as its slowest joint needs alone,
//!   every other joint stretched to that duration;
//! - `one_joint.rs` times one joint over one piece: the shortest jerk-limited profile between
//!   its two states, or one of exactly a given duration; it keeps the joint between the two
//!   points (next to a line, a joint the line hands over moving away may have to turn back);
//! - `profile.rs` is one joint's profile over a piece (phases of constant jerk), `run.rs` the
//!   timed run the trajectory samples.
//!
//! Pure and deterministic; the cost is bounded by the number of points (a fixed number of
//! search steps per passing velocity).

mod one_joint;
mod pass_velocities;
mod piece;
mod profile;
mod run;

pub use profile::JointProfile;
pub use run::PieceRun;

use pass_velocities::RunProblem;

use super::scurve::ProfileLimits;
use super::spline::Boundary;
use crate::robot::{DOF, Joints, Robot};

/// The ends of a run: at rest, or a line's joint velocity and acceleration.
#[derive(Clone, Copy, Debug)]
pub(super) struct RunEnds {
    /// At the first point.
    pub(super) start: Boundary,
    /// At the last point.
    pub(super) end: Boundary,
    /// Whether the start is a line's state (not at rest).
    pub(super) start_is_line: bool,
    /// Whether the end is.
    pub(super) end_is_line: bool,
}

/// The run through `points` (at least two) between `ends` under `limits`, every joint within
/// its range on `robot`, or `None` when no timing of it keeps the limits (only possible next to a line: stopping at every point is
/// always possible from rest).
pub(super) fn plan_run(
    points: &[Joints],
    ends: &RunEnds,
    limits: &[ProfileLimits; DOF],
    robot: &Robot,
) -> Option<PieceRun> {
    let ranges = std::array::from_fn(|i| {
        let l = &robot.limits()[i];
        (l.min, l.max)
    });
    let problem = RunProblem {
        ranges,
        points,
        start: ends.start,
        end: ends.end,
        start_loose: ends.start_is_line,
        end_loose: ends.end_is_line,
        limits,
    };
    let chosen = pass_velocities::choose(&problem)?;
    let mut pieces = Vec::with_capacity(chosen.pieces.len());
    for (piece, &duration) in chosen.pieces.iter().zip(&chosen.durations) {
        pieces.push((duration, piece.profiles(duration)?));
    }
    Some(PieceRun::new(pieces))
}
