//! Runs of joint moves: consecutive `moveJ`s of a chain (with their `via` points), timed
//! between the lines next to them or from rest to rest. A lone rest-to-rest move without
//! `via` is one synchronized S-curve; any other run flies through every point, each piece
//! timed jerk-limited per joint with passing velocities chosen for the shortest run
//! (`fly/`). A run with an `in D` is one spline through every point instead, its piece
//! durations first guesses scaled by the smallest factor that keeps every joint within its
//! limits, the fixed ones to exactly `D`.

use std::sync::Arc;

use super::Planner;
use super::chain::ChainMotion;
use super::fly::{self, RunEnds};
use super::limits::{DURATION_TOLERANCE, joint_limits, tightest};
use super::messages;
use super::scurve::{ProfileLimits, SCurve};
use super::search;
use super::spline::{self, Boundary, Spline};
use super::trajectory::{Motion, SegmentKind};
use crate::diagnostic::Diagnostic;
use crate::lang::mission::Move;
use crate::robot::{DOF, Joints, LIMIT_TOLERANCE, Robot};
use crate::source::Span;

impl Planner<'_> {
    /// A run of joint moves: one synchronized S-curve, or one spline through every point.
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
        let guesses: Vec<f64> = points
            .windows(2)
            .map(|w| spline::guess_duration(&w[0], &w[1], &limits))
            .collect();
        let fixed: Vec<Option<(f64, Span)>> =
            owner.iter().map(|&m| motions[m].mv.duration).collect();
        let ends = RunEnds {
            start: before.unwrap_or_else(Boundary::rest),
            end: after.unwrap_or_else(Boundary::rest),
            start_is_line: before.is_some(),
            end_is_line: after.is_some(),
        };
        if fixed.iter().all(Option::is_none) {
            return self.fly_run(motions, run, &points, &ends, &limits);
        }
        let (start, end) = (ends.start, ends.end);
        let durations_for = |scale: f64, fixed_scale: f64| -> Vec<f64> {
            guesses
                .iter()
                .enumerate()
                .map(|(k, g)| match fixed[k] {
                    Some((d, _)) => {
                        let total: f64 = (0..guesses.len())
                            .filter(|&j| owner[j] == owner[k])
                            .map(|j| guesses[j])
                            .sum();
                        d * fixed_scale * g / total.max(1e-12)
                    }
                    None => g * scale,
                })
                .collect()
        };
        let fits = |scale: f64, fixed_scale: f64| {
            Spline::through(&points, &durations_for(scale, fixed_scale), &start, &end)
                .peak_ratio(&limits, 64)
                <= spline::LIMIT_USE
        };
        let Some(scale) = search::smallest(|s| fits(s, 1.0)) else {
            let first_fixed = owner.iter().position(|&m| motions[m].mv.duration.is_some());
            let motion = &motions[first_fixed.map_or(run[0], |k| owner[k])];
            let d = untimeable(motion.mv, &fits);
            self.report(&self.mission.instructions[motion.index], d);
            return false;
        };
        let durations = durations_for(scale, 1.0);
        let spline = Arc::new(Spline::through(&points, &durations, &start, &end));
        if let Some(found) = overshoot(&spline.position_range(256), self.robot) {
            self.report_overshoot(motions, run, &durations, found);
            return false;
        }
        self.push_run(motions, run, &durations, |offset| Motion::Spline {
            spline: Arc::clone(&spline),
            offset,
        });
        true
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

    /// A run without `in D` flying through its points (`fly/`).
    fn fly_run(
        &mut self,
        motions: &[ChainMotion<'_>],
        run: &[usize],
        points: &[Joints],
        ends: &RunEnds,
        limits: &[ProfileLimits; DOF],
    ) -> bool {
        let Some(timed) = fly::plan_run(points, ends, limits, self.robot) else {
            let motion = &motions[run[0]];
            let d = messages::cannot_be_timed(motion.mv.target.span);
            self.report(&self.mission.instructions[motion.index], d);
            return false;
        };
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

    /// Reports a spline through via points that swings `joint` to `value` past its limit at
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

/// Why a joint run cannot be timed: a fixed duration too short (with the least that fits), or
/// a boundary velocity beyond the limits. `fits(free scale, fixed scale)`.
fn untimeable(mv: &Move, fits: &dyn Fn(f64, f64) -> bool) -> Diagnostic {
    match mv.duration {
        Some((asked, span)) => {
            // The least stretch of the fixed durations for which some timing of the free
            // motions fits.
            let need = search::smallest(|f| search::smallest(|s| fits(s, f)).is_some())
                .unwrap_or(f64::INFINITY);
            messages::too_short(span, asked, asked * need)
        }
        None => messages::cannot_be_timed(mv.target.span),
    }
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
