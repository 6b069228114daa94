//! How a run of joint moves flying through its points is timed: consecutive `moveJ`s of a
//! `fly` chain and their `via` points, from rest or a line's state to rest or a line's state.
//!
//! - `pass_velocities.rs` chooses the velocity each joint passes each point at (acceleration
//!   0 there): in the direction the joint moves on both sides, no faster than it could stop
//!   in either piece; by a derivative-free search over the run's total time that starts from
//!   rest at every point, so the run is never slower than stopping at each point; the same
//!   search can start from a given timing with some pieces pinned to exact durations (the
//!   pieces of a motion with `in D`, `improve_run`);
//! - `piece.rs` times one piece between two points: as long as its slowest joint needs alone,
//!   every other joint stretched to that duration;
//! - `one_joint.rs` times one joint over one piece: the shortest jerk-limited profile between
//!   its two states, or one of exactly a given duration; it keeps the joint between the two
//!   points (next to a line, a joint the line hands over moving away may have to turn back);
//! - `profile.rs` is one joint's profile over a piece (phases of constant jerk), `run.rs` the
//!   timed run the trajectory samples; a run from rest to rest can be slowed down uniformly to
//!   any longer duration (`PieceRun::stretched_to`, for `in D`).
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

use super::joint_state::Boundary;
use super::scurve::ProfileLimits;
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
/// its range on `robot`, or `None` when no timing of it keeps the limits (only possible next
/// to a line: stopping at every point is always possible from rest).
pub(super) fn plan_run(
    points: &[Joints],
    ends: &RunEnds,
    limits: &[ProfileLimits; DOF],
    robot: &Robot,
) -> Option<PieceRun> {
    let problem = problem(points, ends, limits, robot);
    let chosen = pass_velocities::choose(&problem)?;
    timed(&chosen, &chosen.durations)
}

/// The run through `points` between `ends` with the passing velocities searched again from
/// those of `start` (a timing of the same run), every piece `k` with `pinned[k]` taking
/// exactly that long; `None` if that search cannot start from `start` or its result cannot
/// be timed. (Used to fly into and out of motions with `in D`, which `start` stops at.)
pub(super) fn improve_run(
    points: &[Joints],
    ends: &RunEnds,
    limits: &[ProfileLimits; DOF],
    robot: &Robot,
    start: &PieceRun,
    pinned: &[Option<f64>],
) -> Option<PieceRun> {
    let problem = problem(points, ends, limits, robot);
    let chosen = pass_velocities::improve(&problem, &start.point_velocities(), pinned)?;
    timed(&chosen, &chosen.durations)
}

/// A run through `points` stopping at every point between its ends, each piece ready to be
/// timed to a duration of its own (see [`StopAndGo::timed`]).
pub(super) struct StopAndGo {
    chosen: pass_velocities::Chosen,
}

impl StopAndGo {
    /// Each piece's shortest duration.
    pub(super) fn shortest(&self) -> &[f64] {
        &self.chosen.durations
    }

    /// The run with these piece durations (one per piece), or `None` if a joint cannot take
    /// one of them exactly (a piece with speeds at both ends cannot take every longer
    /// duration; a piece from rest, or to rest from a line's state, mostly can).
    pub(super) fn timed(&self, durations: &[f64]) -> Option<PieceRun> {
        (durations.len() == self.chosen.pieces.len())
            .then(|| timed(&self.chosen, durations))
            .flatten()
    }
}

/// The run through `points` between `ends` stopping at every point between them, or `None`
/// as for [`plan_run`].
pub(super) fn stop_and_go(
    points: &[Joints],
    ends: &RunEnds,
    limits: &[ProfileLimits; DOF],
    robot: &Robot,
) -> Option<StopAndGo> {
    let problem = problem(points, ends, limits, robot);
    Some(StopAndGo {
        chosen: pass_velocities::stop_and_go(&problem)?,
    })
}

/// The problem of timing a run.
fn problem<'a>(
    points: &'a [Joints],
    ends: &RunEnds,
    limits: &'a [ProfileLimits; DOF],
    robot: &Robot,
) -> RunProblem<'a> {
    let ranges = std::array::from_fn(|i| {
        let l = &robot.limits()[i];
        (l.min, l.max)
    });
    RunProblem {
        ranges,
        points,
        start: ends.start,
        end: ends.end,
        start_loose: ends.start_is_line,
        end_loose: ends.end_is_line,
        limits,
    }
}

/// The chosen pieces over `durations`.
fn timed(chosen: &pass_velocities::Chosen, durations: &[f64]) -> Option<PieceRun> {
    let mut pieces = Vec::with_capacity(chosen.pieces.len());
    for (piece, &duration) in chosen.pieces.iter().zip(durations) {
        pieces.push((duration, piece.profiles(duration)?));
    }
    Some(PieceRun::new(pieces))
}
