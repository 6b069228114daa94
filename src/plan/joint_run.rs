//! Runs of joint moves: consecutive `moveJ`s of a chain (with their `via` points), timed
//! between the lines next to them or from rest to rest. A lone rest-to-rest move without
//! `via` is one synchronized S-curve; any other run flies through every point, each piece
//! timed jerk-limited per joint with passing velocities chosen for the shortest run
//! (`fly/`). A motion with an `in D` is timed on its own, from rest to rest (or from a line's
//! state): its fly run through its `via` points slowed down uniformly to exactly `D`, the
//! motions between such motions flying as fast as the search finds.

use std::ops::Range;
use std::sync::Arc;

use super::Planner;
use super::chain::ChainMotion;
use super::fly::{self, PieceRun, RunEnds};
use super::joint_state::Boundary;
use super::limits::{DURATION_TOLERANCE, MAX_MOTION_DURATION, joint_limits, tightest};
use super::messages;
use super::scurve::{ProfileLimits, SCurve};
use super::trajectory::{Motion, SegmentKind};
use crate::diagnostic::short;
use crate::diagnostic::{Code, Diagnostic};
use crate::robot::{DOF, Joints, LIMIT_TOLERANCE, Robot};
use crate::source::Span;

impl Planner<'_> {
    /// A run of joint moves: one synchronized S-curve, or pieces flying through every point.
    pub(super) fn joint_run(
        &mut self,
        motions: &[ChainMotion<'_>],
        run: &[usize],
        before: Option<Boundary>,
        after: Option<Boundary>,
    ) -> bool {
        let limits = tightest(run.iter().map(|&m| joint_limits(self.robot, motions[m].mv)));
        let at_rest = before.is_none() && after.is_none();
        if at_rest && run.len() == 1 && motions[run[0]].resolved.via.is_empty() {
            return self.synchronized(&motions[run[0]], &limits);
        }
        // Points, and which motion each piece belongs to.
        let mut points = vec![self.q];
        let mut owner = Vec::new();
        for &m in run {
            let r = motions[m].resolved;
            for p in r.via.iter().chain(std::iter::once(&r.end)) {
                points.push(*p);
                owner.push(m);
            }
        }
        let ends = RunEnds {
            start: before.unwrap_or_else(Boundary::rest),
            end: after.unwrap_or_else(Boundary::rest),
            start_is_line: before.is_some(),
            end_is_line: after.is_some(),
        };
        let fixed = |k: usize| {
            motions[owner[k]]
                .mv
                .duration
                .map(|(d, span)| (owner[k], d, span))
        };
        let stretches = stretches(owner.len(), fixed);
        let several = stretches.len() > 1;
        let mut timed = Vec::with_capacity(stretches.len());
        for (pieces, fixed) in stretches {
            let (first, last) = (pieces.start, pieces.end);
            let ends = RunEnds {
                start: if first == 0 {
                    ends.start
                } else {
                    Boundary::rest()
                },
                end: if last == owner.len() {
                    ends.end
                } else {
                    Boundary::rest()
                },
                start_is_line: first == 0 && ends.start_is_line,
                end_is_line: last == owner.len() && ends.end_is_line,
            };
            let here = &points[first..=last];
            let motion = &motions[owner[first]];
            let result = match fixed {
                None => fly::plan_run(here, &ends, &limits, self.robot)
                    .ok_or_else(|| messages::cannot_be_timed(motion.mv.target.span)),
                Some((_, d, span)) => fixed_stretch(here, &ends, &limits, self.robot, d, span)
                    .map_err(|e| e.unwrap_or_else(|| messages::cannot_be_timed(span))),
            };
            match result {
                Ok(run) => timed.push(run),
                Err(d) => {
                    self.report(&self.mission.instructions[motion.index], d);
                    return false;
                }
            }
        }
        let mut timed = PieceRun::joined(timed);
        if several {
            // Stopped where a motion with `in D` starts and ends: search the passing velocities
            // again from there, every piece of those motions keeping its duration.
            let pinned: Vec<Option<f64>> = timed
                .piece_durations()
                .enumerate()
                .map(|(k, d)| fixed(k).map(|_| d))
                .collect();
            if let Some(faster) =
                fly::improve_run(&points, &ends, &limits, self.robot, &timed, &pinned)
                && faster.duration() < timed.duration()
            {
                timed = faster;
            }
        }
        self.push_pieces(motions, run, timed)
    }

    /// One `moveJ` segment per motion of the run, each as long as its pieces (one per `via`
    /// point and one to its target), `motion(offset)` its motion from `offset` into the run.
    fn push_run(
        &mut self,
        motions: &[ChainMotion<'_>],
        run: &[usize],
        durations: &[f64],
        motion_at: impl Fn(f64) -> Motion,
    ) {
        let mut offset = 0.0;
        let mut piece = 0;
        for &m in run {
            let motion = &motions[m];
            let pieces = motion.resolved.via.len() + 1;
            let duration: f64 = durations[piece..piece + pieces].iter().sum();
            self.push(
                motion.index,
                SegmentKind::MoveJ,
                duration,
                motion_at(offset),
            );
            offset += duration;
            piece += pieces;
            self.q = motion.resolved.end;
            self.after(motion);
        }
    }

    /// The timed run's motions, one segment each, unless it swings a joint past its range
    /// (which the fly timing's windows rule out: a last check).
    fn push_pieces(&mut self, motions: &[ChainMotion<'_>], run: &[usize], timed: PieceRun) -> bool {
        let durations: Vec<f64> = timed.piece_durations().collect();
        if let Some(found) = overshoot(&timed.position_range(), self.robot) {
            self.report_overshoot(motions, run, &durations, found);
            return false;
        }
        let timed = Arc::new(timed);
        self.push_run(motions, run, &durations, |offset| Motion::Pieces {
            run: Arc::clone(&timed),
            offset,
        });
        true
    }

    /// Reports a run through via points that swings `joint` to `value` past its limit at
    /// time `t`, at the motion running then.
    fn report_overshoot(
        &mut self,
        motions: &[ChainMotion<'_>],
        run: &[usize],
        durations: &[f64],
        (joint, value, t): (usize, f64, f64),
    ) {
        // Which motion is running at `t`.
        let mut elapsed = 0.0;
        let mut piece = 0;
        let Some(&(mut at)) = run.last() else {
            return;
        };
        for &m in run {
            let pieces = motions[m].resolved.via.len() + 1;
            elapsed += durations[piece..piece + pieces].iter().sum::<f64>();
            piece += pieces;
            if t <= elapsed {
                at = m;
                break;
            }
        }
        let instruction = &self.mission.instructions[motions[at].index];
        let limit = self.robot.limits()[joint].nearest_limit(value);
        let d = messages::swings_past_limit(instruction.span, joint, value, limit);
        self.report(instruction, d);
    }

    /// A rest-to-rest joint move: one normalized S-curve for all joints.
    fn synchronized(&mut self, m: &ChainMotion<'_>, limits: &[ProfileLimits; DOF]) -> bool {
        let from = m.resolved.start;
        let delta = m.resolved.end - from;
        let mut normalized = ProfileLimits {
            v: f64::INFINITY,
            a: f64::INFINITY,
            j: f64::INFINITY,
        };
        for (i, l) in limits.iter().enumerate() {
            let d = delta[i].abs();
            if d > 0.0 {
                normalized.v = normalized.v.min(l.v / d);
                normalized.a = normalized.a.min(l.a / d);
                normalized.j = normalized.j.min(l.j / d);
            }
        }
        let mut profile = if normalized.v.is_finite() {
            SCurve::rest_to_rest(1.0, &normalized)
        } else {
            SCurve::still()
        };
        if !profile.duration().is_finite() {
            let instruction = &self.mission.instructions[m.index];
            let span = m.mv.duration.map_or(instruction.span, |(_, s)| s);
            self.report(
                instruction,
                messages::too_short(span, f64::NAN, f64::INFINITY),
            );
            return false;
        }
        if let Some((d, span)) = m.mv.duration {
            let natural = profile.duration();
            if d + DURATION_TOLERANCE < natural {
                let instruction = &self.mission.instructions[m.index];
                self.report(instruction, messages::too_short(span, d, natural));
                return false;
            }
            if natural > 0.0 {
                profile = profile.stretched(d / natural);
            } else {
                // Nowhere to go, and `in D` asked for: hold for D.
                self.push(m.index, SegmentKind::MoveJ, d, Motion::Hold(from));
                self.q = m.resolved.end;
                self.after(m);
                return true;
            }
        }
        self.push(
            m.index,
            SegmentKind::MoveJ,
            profile.duration(),
            Motion::Synchronized {
                from,
                delta,
                profile: Box::new(profile),
            },
        );
        self.q = m.resolved.end;
        self.after(m);
        true
    }
}

/// A motion's `in D`: which motion of the chain, `D`, the span of its `in`.
type Fixed = (usize, f64, Span);

/// The pieces of a run (`0..count`) cut into stretches timed on their own: each motion with
/// an `in D` alone (`fixed(piece)` says which motion a piece belongs to, its `D` and the span
/// of its `in`), the motions between them together. The arm is at rest where two stretches
/// meet.
fn stretches(
    count: usize,
    fixed: impl Fn(usize) -> Option<Fixed>,
) -> Vec<(Range<usize>, Option<Fixed>)> {
    let mut out: Vec<(Range<usize>, Option<Fixed>)> = Vec::new();
    for k in 0..count {
        let here = fixed(k);
        match out.last_mut() {
            Some((pieces, last)) if last.map(|f| f.0) == here.map(|f| f.0) => pieces.end = k + 1,
            _ => out.push((k..k + 1, here)),
        }
    }
    out
}

/// The stretch of a motion with `in d` (its span `span`) through `points`, timed to take
/// exactly `d`.
///
/// From rest to rest it flies through its `via` points as fast as the search finds, and that
/// run is slowed down uniformly to `d` (the same path, every rate lower: any longer duration
/// is feasible, and the shortest is the run's own). Next to a line, the piece that takes over
/// from it (or hands over to it) stops at its other point, at its shortest time, and the rest
/// is timed from rest to rest as before; a motion whose only pieces are next to lines has its
/// pieces given exact durations, which a joint with speeds at both ends cannot always take.
///
/// `Err(Some(_))` is the diagnostic (a `d` too short says the shortest feasible); `Err(None)`
/// a stretch that cannot be timed at all (a line's velocity beyond a joint's limit).
fn fixed_stretch(
    points: &[Joints],
    ends: &RunEnds,
    limits: &[ProfileLimits; DOF],
    robot: &Robot,
    d: f64,
    span: Span,
) -> Result<PieceRun, Option<Diagnostic>> {
    let n = points.len() - 1;
    let head = usize::from(ends.start_is_line);
    let tail = usize::from(ends.end_is_line);
    if head + tail >= n {
        // Only pieces next to lines: one, or two meeting at rest at the via point.
        let run = fly::stop_and_go(points, ends, limits, robot).ok_or(None)?;
        let least: f64 = run.shortest().iter().sum();
        let accepts = |d: f64| exactly(&run, d).is_some();
        let lowest = least - DURATION_TOLERANCE;
        if d + DURATION_TOLERANCE < least {
            let write = nearest_written(&accepts, lowest);
            return Err(Some(messages::too_short_writing(span, d, least, write)));
        }
        if d > MAX_MOTION_DURATION {
            return Err(Some(messages::too_long(span, d, false)));
        }
        return exactly(&run, d).ok_or_else(|| {
            let least = nearest_written(&accepts, lowest).filter(|&t| t < d);
            let above = nearest_written(&accepts, d);
            Some(not_exactly(span, d, least, above))
        });
    }
    let rest = |start_line: bool, end_line: bool| RunEnds {
        start: if start_line {
            ends.start
        } else {
            Boundary::rest()
        },
        end: if end_line { ends.end } else { Boundary::rest() },
        start_is_line: start_line,
        end_is_line: end_line,
    };
    let at_shortest = |from: usize, ends: &RunEnds| {
        let run = fly::stop_and_go(&points[from..=from + 1], ends, limits, robot)?;
        run.timed(run.shortest())
    };
    let first = if head == 1 {
        Some(at_shortest(0, &rest(true, false)).ok_or(None)?)
    } else {
        None
    };
    let last = if tail == 1 {
        Some(at_shortest(n - 1, &rest(false, true)).ok_or(None)?)
    } else {
        None
    };
    let middle =
        fly::plan_run(&points[head..=n - tail], &rest(false, false), limits, robot).ok_or(None)?;
    let ends_take: f64 = first.iter().chain(&last).map(PieceRun::duration).sum();
    let least = ends_take + middle.duration();
    if d + DURATION_TOLERANCE < least {
        return Err(Some(messages::too_short(span, d, least)));
    }
    let middle = middle.stretched_to(d - ends_take);
    Ok(PieceRun::joined(
        first.into_iter().chain([middle]).chain(last),
    ))
}

/// The pieces next to lines timed to take `d` together: in proportion to their shortest
/// durations, or (two pieces) one at its shortest and the other taking the rest.
fn exactly(run: &fly::StopAndGo, d: f64) -> Option<PieceRun> {
    let shortest = run.shortest();
    let least: f64 = shortest.iter().sum();
    let mut tries = vec![shortest.iter().map(|s| s * d / least).collect::<Vec<_>>()];
    if let [first, second] = *shortest {
        tries.push(vec![first, d - first]);
        tries.push(vec![d - second, second]);
    }
    tries.iter().find_map(|durations| run.timed(durations))
}

/// The least duration at or above `from` that a user can write in whole milliseconds, that
/// `accepts` and that a motion may take (at most [`MAX_MOTION_DURATION`]), if any.
///
/// Steps that double from 1 ms find an accepted duration, and a bisection between it and the
/// last refused one brings it back to the edge of the durations accepted (the least one when
/// the refused ones below it are all together).
fn nearest_written(accepts: &dyn Fn(f64) -> bool, from: f64) -> Option<f64> {
    let seconds = |ms: f64| ms / 1000.0;
    let limit = MAX_MOTION_DURATION * 1000.0;
    let start = (from.max(0.0) * 1000.0).ceil();
    if start.is_nan() || start > limit {
        // Beyond what a motion may take, or not a number.
        return None;
    }
    let mut refused = start - 1.0;
    let mut at = start;
    let mut step = 1.0;
    while !accepts(seconds(at)) {
        if at >= limit {
            return None;
        }
        refused = at;
        at = (at + step).min(limit);
        step *= 2.0;
    }
    let mut good = at;
    while good - refused > 1.0 {
        let mid = f64::midpoint(good, refused).floor();
        if accepts(seconds(mid)) {
            good = mid;
        } else {
            refused = mid;
        }
    }
    Some(seconds(good))
}

/// A motion next to a line that cannot take exactly `d` (long enough, but its joints with
/// speeds at both ends cannot all be stretched to it), with the least duration it can take
/// when that is below `d`, and the nearest above `d`, if found.
fn not_exactly(span: Span, d: f64, least: Option<f64>, above: Option<f64>) -> Diagnostic {
    let durations = match (least, above) {
        (Some(l), Some(a)) => format!(
            "it can take `in {}s` (the least) and `in {}s` (the nearest above); ",
            short(l),
            short(a)
        ),
        (Some(l), None) => format!("the least it can take is `in {}s`; ", short(l)),
        (None, Some(a)) => format!("the nearest it can take is `in {}s`; ", short(a)),
        (None, None) => "no duration it can take exactly was found; ".to_string(),
    };
    Diagnostic::error(
        Code::Duration,
        span,
        format!(
            "this motion cannot take exactly {} s flying from or into the line next to it",
            short(d)
        ),
    )
    .label("not a duration its joints can all take")
    .help(format!(
        "a joint that keeps moving through a point cannot be slowed to every duration: \
         {durations}or leave `in` out, or add a `via` point, whose stop takes up the time"
    ))
}

/// Where a run swings furthest past a joint's position limit, from each joint's lowest and
/// highest position and their times: `(joint, value, time)`.
fn overshoot(range: &[(f64, f64, f64, f64); DOF], robot: &Robot) -> Option<(usize, f64, f64)> {
    let mut worst: Option<(f64, usize, f64, f64)> = None;
    for (joint, &(low, t_low, high, t_high)) in range.iter().enumerate() {
        let limits = &robot.limits()[joint];
        for (value, t) in [(low, t_low), (high, t_high)] {
            let excess = limits.excess(value);
            if excess > LIMIT_TOLERANCE && worst.is_none_or(|w| excess > w.0) {
                worst = Some((excess, joint, value, t));
            }
        }
    }
    worst.map(|(_, joint, value, t)| (joint, value, t))
}
