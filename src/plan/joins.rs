//! Joins between lines: the speed where a line meets the line it flies into, agreed by a
//! backward pass (the most each can enter at) and a forward pass (what each leaves at); where
//! a line meets a joint move, at most what the joint move can take over (a share of each
//! joint's limits, [`super::limits::HANDOVER`]); at rest at the ends of a chain. Lines with
//! `in D` are stretched, and the lines next to them meet their stretched speeds.

use std::sync::Arc;

use super::Planner;
use super::chain::{ChainMotion, Part};
use super::joint_state::Boundary;
use super::limits::{DURATION_TOLERANCE, line_limits};
use super::line::LineProfile;
use super::messages;
use crate::robot::DOF;

impl Planner<'_> {
    /// Times every line of the chain: the speed where a line meets another is agreed by a
    /// backward pass (the most each can enter at) and a forward pass (what each leaves at).
    pub(super) fn time_lines(&mut self, motions: &[ChainMotion<'_>], parts: &mut [Part]) {
        let count = parts.len();
        let kinds: Vec<bool> = parts
            .iter()
            .map(|p| matches!(p, Part::Line { .. }))
            .collect();
        let (entry_caps, exit_caps) = self.boundary_caps(motions, parts);
        let entry_cap = |k: usize| entry_caps[k];
        let exit_cap = |k: usize| exit_caps[k];
        // Backward: each line's exit is capped by the entry the next line can take.
        for k in (0..count).rev().filter(|&k| kinds[k]) {
            let exit = if k + 1 < count && kinds[k + 1] {
                line_speed(parts, k + 1, false)
            } else {
                exit_cap(k)
            };
            self.replan_line(motions, parts, k, entry_cap(k), exit);
        }
        // Forward: each line enters at what the previous one leaves at.
        for k in (1..count).filter(|&k| kinds[k] && kinds[k - 1]) {
            let entry = line_speed(parts, k - 1, true);
            let exit = if k + 1 < count && kinds[k + 1] {
                line_speed(parts, k + 1, false)
            } else {
                exit_cap(k)
            };
            self.replan_line(motions, parts, k, entry, exit);
        }
        self.stretch_lines(motions, parts);
    }

    /// The most each line part may enter and leave at, as far as its other neighbours go: at
    /// rest at the ends of the chain; next to a joint move, no faster than the joint move can
    /// take over or hand over (each joint within [`HANDOVER`] of its speed and acceleration
    /// limits); next to another line, unbounded here (the lines agree between them).
    pub(super) fn boundary_caps(
        &self,
        motions: &[ChainMotion<'_>],
        parts: &[Part],
    ) -> (Vec<f64>, Vec<f64>) {
        let count = parts.len();
        let joints_at = |k: Option<usize>| {
            k.and_then(|k| parts.get(k))
                .is_some_and(|p| matches!(p, Part::Joints { .. }))
        };
        let cap = |k: usize, at_end: bool| -> f64 {
            let Part::Line { motion, path, .. } = &parts[k] else {
                return f64::INFINITY;
            };
            let limits = line_limits(self.robot, motions[*motion].mv);
            let (dq, ddq) = path.rates_at_end(at_end);
            let rate = (0..DOF)
                .map(|j| {
                    let l = &limits.joints[j];
                    let by_speed = self.handover * l.v / dq[j].abs();
                    let by_accel = (self.handover * l.a / ddq[j].abs()).sqrt();
                    by_speed.min(by_accel)
                })
                .fold(f64::INFINITY, f64::min);
            rate * path.extent()
        };
        let entry = (0..count)
            .map(|k| {
                if k == 0 {
                    0.0
                } else if joints_at(k.checked_sub(1)) {
                    cap(k, false)
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        let exit = (0..count)
            .map(|k| {
                if k + 1 == count {
                    0.0
                } else if joints_at(Some(k + 1)) {
                    cap(k, true)
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        (entry, exit)
    }

    /// `in D` on lines: stretch them, then let neighbouring lines meet the stretched speeds.
    fn stretch_lines(&mut self, motions: &[ChainMotion<'_>], parts: &mut [Part]) {
        let count = parts.len();
        let kinds: Vec<bool> = parts
            .iter()
            .map(|p| matches!(p, Part::Line { .. }))
            .collect();
        let (entry_caps, exit_caps) = self.boundary_caps(motions, parts);
        let rest_cap = |k: usize, exit: bool| if exit { exit_caps[k] } else { entry_caps[k] };
        let mut stretched = vec![false; count];
        for (k, part) in parts.iter_mut().enumerate() {
            let Part::Line {
                motion,
                profile: Some(profile),
                ..
            } = part
            else {
                continue;
            };
            let m = &motions[*motion];
            if let Some((d, span)) = m.mv.duration {
                let natural = profile.duration();
                if d + DURATION_TOLERANCE < natural {
                    let instruction = &self.mission.instructions[m.index];
                    self.diagnostics.push(
                        messages::too_short(span, d, natural).called_from(&instruction.calls),
                    );
                    continue;
                }
                if natural > 0.0 {
                    **profile = profile.as_ref().clone().stretched(d / natural);
                }
                stretched[k] = true;
            }
        }
        if !stretched.iter().any(|s| *s) {
            return;
        }
        for k in (0..count).rev().chain(1..count) {
            let meets_next = k + 1 < count && kinds[k + 1];
            let meets_previous = k > 0 && kinds[k - 1];
            if !kinds[k] || stretched[k] || !(meets_next || meets_previous) {
                continue;
            }
            let entry = if meets_previous {
                line_speed(parts, k - 1, true)
            } else {
                rest_cap(k, false)
            };
            let exit = if meets_next {
                line_speed(parts, k + 1, false)
            } else {
                rest_cap(k, true)
            };
            self.replan_line(motions, parts, k, entry, exit);
        }
        self.check_stretched_joins(motions, parts, &stretched);
    }

    /// Where lines fly into each other, the speeds must agree. A stretched line's own speeds are
    /// set by its duration; two stretched lines meeting, or a line between them too short to
    /// change speed, cannot agree, and saying so beats a jump in speed.
    fn check_stretched_joins(
        &mut self,
        motions: &[ChainMotion<'_>],
        parts: &[Part],
        stretched: &[bool],
    ) {
        for k in 1..parts.len() {
            let (Some(exit), Some(entry)) = (line_exit(&parts[k - 1]), line_entry(&parts[k]))
            else {
                continue;
            };
            if (exit - entry).abs() <= 1e-6 * exit.max(entry).max(1.0) {
                continue;
            }
            // Blame the stretched line: the later one if both are.
            let blamed = if stretched[k] { k } else { k - 1 };
            let Part::Line { motion, .. } = &parts[blamed] else {
                continue;
            };
            let m = &motions[*motion];
            let span = m.mv.duration.map_or(m.mv.target.span, |(_, s)| s);
            let instruction = &self.mission.instructions[m.index];
            let (
                Part::Line {
                    profile: Some(before),
                    ..
                },
                Part::Line {
                    profile: Some(after),
                    ..
                },
            ) = (&parts[k - 1], &parts[k])
            else {
                continue;
            };
            let d = messages::speeds_disagree(span, before, after);
            self.report(instruction, d);
            return;
        }
    }

    /// Plans line part `k` again with these entry and exit caps.
    fn replan_line(
        &self,
        motions: &[ChainMotion<'_>],
        parts: &mut [Part],
        k: usize,
        entry: f64,
        exit: f64,
    ) {
        if let Part::Line {
            motion,
            path,
            profile,
        } = &mut parts[k]
        {
            let limits = line_limits(self.robot, motions[*motion].mv);
            *profile = Some(Box::new(LineProfile::plan(
                Arc::clone(path),
                &limits,
                entry,
                exit,
            )));
        }
    }
}

/// The path speed where a line part ends (`None` for a joint part).
fn line_exit(part: &Part) -> Option<f64> {
    match part {
        Part::Line {
            profile: Some(p), ..
        } => Some(p.exit_speed()),
        _ => None,
    }
}

/// The path speed where a line part starts (`None` for a joint part).
fn line_entry(part: &Part) -> Option<f64> {
    match part {
        Part::Line {
            profile: Some(p), ..
        } => Some(p.entry_speed()),
        _ => None,
    }
}

/// The path speed where line part `k` ends (`exit`) or starts; unbounded for a joint part.
fn line_speed(parts: &[Part], k: usize, exit: bool) -> f64 {
    match &parts[k] {
        Part::Line {
            profile: Some(p), ..
        } => {
            if exit {
                p.exit_speed()
            } else {
                p.entry_speed()
            }
        }
        _ => f64::INFINITY,
    }
}

/// The joint velocity and acceleration where a line part starts (`at_end` false) or ends.
pub(super) fn line_end(part: &Part, at_end: bool) -> Option<Boundary> {
    let Part::Line {
        profile: Some(profile),
        ..
    } = part
    else {
        return None;
    };
    // The path's own rate, not the tool speed: a line that only turns the tool has no speed
    // in mm/s, but its joints move.
    let ud = if at_end {
        profile.exit_rate()
    } else {
        profile.entry_rate()
    };
    let (dq, ddq) = profile.path().rates_at_end(at_end);
    Some(Boundary {
        velocity: dq * ud,
        acceleration: ddq * (ud * ud),
    })
}
