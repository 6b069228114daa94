//! The trajectory compiler: a checked mission into timed, limit-respecting segments.
//!
//! Motions joined by `fly` form a *chain* that starts and ends at rest. Within a chain:
//!
//! - each `moveL` is a [`line::LineProfile`], timed first; lines that fly into each other
//!   agree on the speed where they meet (a backward then a forward pass), and must be collinear
//!   (a corner cannot be passed without stopping);
//! - consecutive `moveJ`s (with their `via` points) form one [`spline::Spline`] through every
//!   point, starting and ending with the velocity and acceleration of the line next to them
//!   (the line's speed mapped through the inverse Jacobian) or at rest;
//! - a lone rest-to-rest `moveJ` without `via` is instead the time-optimal synchronized
//!   S-curve ([`scurve::SCurve`]): every joint on one straight joint-space line, one profile,
//!   as fast as the joint that needs longest allows.
//!
//! `wait` holds; `suction` and `log` are events at the time the arm gets there (inside a chain,
//! as it passes the target). `in D` stretches a motion to exactly `D`, or is an error whose help
//! gives the shortest feasible duration. Pure: no clocks, no I/O.

pub mod line;
pub mod scurve;
pub mod spline;
pub mod trajectory;

use std::sync::Arc;

use nalgebra::Isometry3;

use line::{Along, LineError, LineLimits, LinePath, LineProfile};
use scurve::{ProfileLimits, SCurve};
use spline::{Boundary, Spline};
use trajectory::{Event, EventKind, Motion, Segment, SegmentKind, Trajectory};

use crate::check::{ResolvedMove, Step};
use crate::diagnostic::short;
use crate::diagnostic::{Code, Diagnostic, Diagnostics};
use crate::geometry::{Pose, rad_to_deg};
use crate::lang::mission::{Instruction, InstructionKind, Mission, Move, MoveKind, Target};
use crate::robot::{DOF, IkError, Joints, Robot};
use crate::state::ArmState;

/// Where a line flies into or out of a joint move, the share of each joint's speed and
/// acceleration limits the line may hand over at: the joint move's spline needs room to take
/// it over.
pub const HANDOVER: f64 = 0.9;

/// The hand-over shares tried in turn when a joint move cannot take over at the one before.
const HANDOVER_TRIES: [f64; 4] = [HANDOVER, 0.5, 0.2, 0.05];

/// The longest motion the planner accepts, s: the dense check samples every millisecond of it.
pub const MAX_MOTION_DURATION: f64 = 3600.0;
/// The longest `wait`, s.
pub const MAX_WAIT_DURATION: f64 = 86_400.0;

/// Plans `mission` (whose instructions `steps` resolved, one each) for `robot`, starting from
/// `start` (the state the steps were resolved from).
pub fn plan(
    mission: &Mission,
    steps: &[&Step],
    robot: &Robot,
    start: &ArmState,
) -> Result<Trajectory, Diagnostics> {
    let mut planner = Planner {
        mission,
        robot,
        diagnostics: Diagnostics::new(),
        trajectory: Trajectory {
            segments: Vec::new(),
            events: Vec::new(),
            start: start.joints,
            start_suction: start.suction,
            start_tool: start.tool,
        },
        time: 0.0,
        q: start.joints,
        tool: start.tool,
        handover: HANDOVER,
    };
    let n = mission.instructions.len().min(steps.len());
    let mut i = 0;
    while i < n {
        let instruction = &mission.instructions[i];
        match &instruction.kind {
            InstructionKind::Move(_) => {
                let end = chain_end(mission, i);
                planner.chain(i, end, steps);
                i = end + 1;
            }
            InstructionKind::Wait(d) => {
                planner.push(i, SegmentKind::Wait, *d, Motion::Hold(planner.q));
                i += 1;
            }
            InstructionKind::Suction(on) => {
                planner.event(i, EventKind::Suction(*on));
                i += 1;
            }
            InstructionKind::Log(text) => {
                planner.event(i, EventKind::Log(text.clone()));
                i += 1;
            }
        }
    }
    if planner.diagnostics.has_errors() {
        Err(planner.diagnostics)
    } else {
        Ok(planner.trajectory)
    }
}

/// The last motion of the chain starting at motion `first`: follow `fly` through the
/// suction and log statements between motions.
fn chain_end(mission: &Mission, first: usize) -> usize {
    let list = &mission.instructions;
    let mut last = first;
    loop {
        let InstructionKind::Move(mv) = &list[last].kind else {
            return last;
        };
        if mv.fly.is_none() {
            return last;
        }
        let next = (last + 1..list.len()).find(|&k| {
            !matches!(
                list[k].kind,
                InstructionKind::Suction(_) | InstructionKind::Log(_)
            )
        });
        match next {
            Some(k) if matches!(list[k].kind, InstructionKind::Move(_)) => last = k,
            _ => return last,
        }
    }
}

/// The share of a limit the planner leaves unused so that floating-point rounding in the
/// sampled profiles can never carry a sample past the limit itself (a time cost of 1e-12).
const ROUNDING_MARGIN: f64 = 1e-12;

/// How much shorter than the shortest feasible duration an `in D` may be and still be taken
/// (as the shortest), s: durations that differ only by rounding are the same duration.
const DURATION_TOLERANCE: f64 = 1e-9;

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

/// The limits a line runs under.
fn line_limits(robot: &Robot, mv: &Move) -> LineLimits {
    let joints = joint_limits(robot, mv);
    let top_accel = joints.iter().map(|l| l.a).fold(0.0, f64::max);
    LineLimits {
        speed: mv.limits.linear_speed,
        accel: mv.limits.linear_accel,
        joints,
        jerk_per_accel: mv.limits.joint_jerk / top_accel.max(1e-12),
    }
}

/// One motion of a chain.
struct ChainMotion<'m> {
    index: usize,
    mv: &'m Move,
    resolved: &'m ResolvedMove,
    /// Suction and log statements right after it (they happen as it ends).
    after: Vec<(usize, EventKind)>,
}

/// A chain in parts: lines, and runs of joint moves between them.
enum Part {
    Line {
        motion: usize,
        path: Option<Box<LinePath>>,
        profile: Option<Box<LineProfile>>,
    },
    Joints {
        motions: Vec<usize>,
    },
}

struct Planner<'a> {
    mission: &'a Mission,
    robot: &'a Robot,
    diagnostics: Diagnostics,
    trajectory: Trajectory,
    time: f64,
    q: Joints,
    /// The tool of the last motion planned (the start state's before any).
    tool: Isometry3<f64>,
    /// The share of the joint limits a line hands over at to a joint move (see [`HANDOVER`]).
    handover: f64,
}

impl Planner<'_> {
    fn push(&mut self, instruction: usize, kind: SegmentKind, duration: f64, motion: Motion) {
        self.push_segment(instruction, kind, duration, motion, None);
    }

    /// Appends a segment (`event`: the index of the event it stands for) and moves the clock on.
    fn push_segment(
        &mut self,
        instruction: usize,
        kind: SegmentKind,
        duration: f64,
        motion: Motion,
        event: Option<usize>,
    ) {
        let (most, help) = if kind == SegmentKind::Wait {
            (MAX_WAIT_DURATION, "a wait may take at most 24 h")
        } else {
            (
                MAX_MOTION_DURATION,
                "a motion may take at most 1 h; raise its speed or acceleration, or shorten `in`",
            )
        };
        if duration.is_nan() || duration > most {
            let i = &self.mission.instructions[instruction];
            let d = Diagnostic::error(
                Code::Range,
                i.span,
                format!("this would take {} s", short(duration)),
            )
            .label("too long")
            .help(help);
            self.report(i, d);
            // Keep the trajectory finite: nothing after this is planned on a broken time.
            return;
        }
        if let InstructionKind::Move(mv) = &self.mission.instructions[instruction].kind {
            self.tool = mv.tool;
        }
        self.trajectory.segments.push(Segment {
            start: self.time,
            duration,
            instruction,
            kind,
            motion,
            tool: self.tool,
            event,
        });
        self.time += duration;
    }

    fn event(&mut self, instruction: usize, kind: EventKind) {
        let segment_kind = match kind {
            EventKind::Suction(_) => SegmentKind::Suction,
            EventKind::Log(_) => SegmentKind::Log,
        };
        self.trajectory.events.push(Event {
            time: self.time,
            instruction,
            kind,
        });
        let event = self.trajectory.events.len() - 1;
        self.push_segment(
            instruction,
            segment_kind,
            0.0,
            Motion::Hold(self.q),
            Some(event),
        );
    }

    fn report(&mut self, instruction: &Instruction, d: Diagnostic) {
        self.diagnostics.push(d.called_from(&instruction.calls));
    }

    /// Plans the chain of motions from instruction `first` to `last`.
    fn chain(&mut self, first: usize, last: usize, steps: &[&Step]) {
        // A joint move may not manage to take over from a fast line (or hand over to one):
        // then the lines hand over slower, and the chain is planned again.
        let outer = std::mem::take(&mut self.diagnostics);
        let (segments, events, time, q, tool) = (
            self.trajectory.segments.len(),
            self.trajectory.events.len(),
            self.time,
            self.q,
            self.tool,
        );
        for (attempt, handover) in HANDOVER_TRIES.iter().enumerate() {
            self.handover = *handover;
            self.chain_once(first, last, steps);
            let mixed = self.chain_mixes_lines_and_joints(first, last);
            if !self.diagnostics.has_errors() || !mixed || attempt + 1 == HANDOVER_TRIES.len() {
                break;
            }
            self.trajectory.segments.truncate(segments);
            self.trajectory.events.truncate(events);
            (self.time, self.q, self.tool) = (time, q, tool);
            self.diagnostics = Diagnostics::new();
        }
        let found = std::mem::replace(&mut self.diagnostics, outer);
        self.diagnostics.extend(found);
    }

    /// Whether the chain from `first` to `last` has both lines and joint moves.
    fn chain_mixes_lines_and_joints(&self, first: usize, last: usize) -> bool {
        let kinds: Vec<MoveKind> = self.mission.instructions[first..=last]
            .iter()
            .filter_map(|i| match &i.kind {
                InstructionKind::Move(mv) => Some(mv.kind),
                _ => None,
            })
            .collect();
        kinds.contains(&MoveKind::Linear) && kinds.contains(&MoveKind::Joint)
    }

    /// Plans the chain once, lines handing over at `self.handover`.
    fn chain_once(&mut self, first: usize, last: usize, steps: &[&Step]) {
        let mut motions: Vec<ChainMotion<'_>> = Vec::new();
        let instructions = &self.mission.instructions;
        for (k, (instruction, step)) in instructions
            .iter()
            .zip(steps)
            .enumerate()
            .take(last + 1)
            .skip(first)
        {
            match (&instruction.kind, *step) {
                (InstructionKind::Move(mv), Step::Move(resolved)) => motions.push(ChainMotion {
                    index: k,
                    mv,
                    resolved,
                    after: Vec::new(),
                }),
                (InstructionKind::Suction(on), _) => {
                    if let Some(m) = motions.last_mut() {
                        m.after.push((k, EventKind::Suction(*on)));
                    }
                }
                (InstructionKind::Log(text), _) => {
                    if let Some(m) = motions.last_mut() {
                        m.after.push((k, EventKind::Log(text.clone())));
                    }
                }
                _ => {}
            }
        }
        let mut parts: Vec<Part> = Vec::new();
        for (m, motion) in motions.iter().enumerate() {
            if motion.mv.kind == MoveKind::Linear {
                parts.push(Part::Line {
                    motion: m,
                    path: self.analyse_line(motion).map(Box::new),
                    profile: None,
                });
            } else if let Some(Part::Joints { motions }) = parts.last_mut() {
                motions.push(m);
            } else {
                parts.push(Part::Joints { motions: vec![m] });
            }
        }
        if parts
            .iter()
            .any(|p| matches!(p, Part::Line { path: None, .. }))
        {
            return;
        }
        if !self.check_corners(&motions, &parts) {
            return;
        }
        self.time_lines(&motions, &mut parts);
        for (p, part) in parts.iter().enumerate() {
            let before = p.checked_sub(1).and_then(|k| line_end(&parts[k], true));
            let after =
                line_end(parts.get(p + 1).unwrap_or(part), false).filter(|_| p + 1 < parts.len());
            match part {
                Part::Line {
                    motion,
                    profile: Some(profile),
                    ..
                } => {
                    let m = &motions[*motion];
                    match m.mv.duration {
                        // A line of no length with `in D`: hold for D.
                        Some((d, _)) if profile.duration() == 0.0 => {
                            self.push(m.index, SegmentKind::MoveL, d, Motion::Hold(self.q));
                        }
                        _ => self.push(
                            m.index,
                            SegmentKind::MoveL,
                            profile.duration(),
                            Motion::Line(Arc::new(profile.as_ref().clone())),
                        ),
                    }
                    self.q = m.resolved.end;
                    self.after(m);
                }
                Part::Line { .. } => return,
                Part::Joints { motions: run } => {
                    if !self.joint_run(&motions, run, before, after) {
                        return;
                    }
                }
            }
        }
    }

    /// Runs the suction and log statements that follow a motion.
    fn after(&mut self, m: &ChainMotion<'_>) {
        for (index, kind) in m.after.clone() {
            self.event(index, kind);
        }
    }

    fn analyse_line(&mut self, m: &ChainMotion<'_>) -> Option<LinePath> {
        let tooled = self.robot.clone().with_tool(m.mv.tool);
        let end: Pose = match m.mv.target.target {
            Target::Pose(p) => p,
            Target::Joints(q) => tooled.fk(&q),
        };
        let branch = m
            .resolved
            .branch
            .unwrap_or_else(|| tooled.branch_of(&m.resolved.start).0);
        match LinePath::analyse(&tooled, &m.resolved.start, &end, branch) {
            Ok(path) => Some(path),
            Err(e) => {
                let instruction = &self.mission.instructions[m.index];
                let length = (end.translation.vector
                    - tooled.fk(&m.resolved.start).translation.vector)
                    .norm();
                let d = line_error(&e, m.mv.target.span, &branch.to_string(), length);
                self.report(instruction, d);
                None
            }
        }
    }

    /// Lines that fly into each other must be collinear: the tool cannot pass a corner with a
    /// continuous velocity.
    fn check_corners(&mut self, motions: &[ChainMotion<'_>], parts: &[Part]) -> bool {
        for pair in parts.windows(2) {
            if let (
                Part::Line {
                    motion: a,
                    path: Some(pa),
                    ..
                },
                Part::Line {
                    motion: b,
                    path: Some(pb),
                    ..
                },
            ) = (&pair[0], &pair[1])
            {
                let (ta, tb) = (pa.twist(), pb.twist());
                let cos = ta.dot(&tb) / (ta.norm() * tb.norm()).max(1e-300);
                // In line to within 0.002 deg: the velocity change is below what the dense
                // check counts as a jump.
                if pa.is_still() || pb.is_still() || cos > 1.0 - 5e-10 {
                    continue;
                }
                let la = pa.twist().fixed_rows::<3>(0).into_owned();
                let lb = pb.twist().fixed_rows::<3>(0).into_owned();
                let moving = la.norm() > 1e-9 && lb.norm() > 1e-9;
                let angle = if moving {
                    rad_to_deg(la.angle(&lb))
                } else {
                    0.0
                };
                let first = &motions[*a];
                let fly = first.mv.fly.unwrap_or(first.mv.target.span);
                let instruction = &self.mission.instructions[first.index];
                let d = if moving && angle > 1e-3 {
                    Diagnostic::error(
                        Code::Fly,
                        fly,
                        "the tool cannot fly through this corner between two lines",
                    )
                    .label(format!("the lines meet at {} deg", short(angle)))
                    .help(
                        "a corner can only be passed by stopping: remove `fly`, or round the \
                         corner with a `moveJ` between the lines",
                    )
                } else {
                    // In line, but the tool's turning does not carry on: its angular velocity
                    // would jump where they meet.
                    Diagnostic::error(
                        Code::Fly,
                        fly,
                        "the tool cannot fly from this line into the next: they turn it differently",
                    )
                    .label(format!("this line {}", turn_words(pa)))
                    .help(
                        "lines that fly into each other must turn the tool about the same axis, \
                         in proportion to the distance: remove `fly`, or let one line do the \
                         turning",
                    )
                }
                .with_secondary(motions[*b].mv.target.span, format!("the next line {}", turn_words(pb)));
                self.report(instruction, d);
                return false;
            }
        }
        true
    }

    /// Times every line of the chain: the speed where a line meets another is agreed by a
    /// backward pass (the most each can enter at) and a forward pass (what each leaves at).
    fn time_lines(&mut self, motions: &[ChainMotion<'_>], parts: &mut [Part]) {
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
    fn boundary_caps(&self, motions: &[ChainMotion<'_>], parts: &[Part]) -> (Vec<f64>, Vec<f64>) {
        let count = parts.len();
        let joints_at = |k: Option<usize>| {
            k.and_then(|k| parts.get(k))
                .is_some_and(|p| matches!(p, Part::Joints { .. }))
        };
        let cap = |k: usize, at_end: bool| -> f64 {
            let Part::Line {
                motion,
                path: Some(path),
                ..
            } = &parts[k]
            else {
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
                    self.diagnostics
                        .push(too_short(span, d, natural).called_from(&instruction.calls));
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
            let d = Diagnostic::error(
                Code::Duration,
                span,
                "with this duration, the line cannot meet the line it flies with at one speed",
            )
            .label(format!(
                "the lines would meet at {} and {}",
                speed_words(&parts[k - 1], true),
                speed_words(&parts[k], false)
            ))
            .help(
                "in a group of lines that fly into each other, give `in` to one line only, or \
                 stop between the lines (remove `fly`)",
            );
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
            path: Some(path),
            profile,
        } = &mut parts[k]
        {
            let limits = line_limits(self.robot, motions[*motion].mv);
            *profile = Some(Box::new(LineProfile::plan(
                path.as_ref().clone(),
                &limits,
                entry,
                exit,
            )));
        }
    }

    /// A run of joint moves: one synchronized S-curve, or one spline through every point.
    fn joint_run(
        &mut self,
        motions: &[ChainMotion<'_>],
        run: &[usize],
        before: Option<Boundary>,
        after: Option<Boundary>,
    ) -> bool {
        let limits = run
            .iter()
            .map(|&m| joint_limits(self.robot, motions[m].mv))
            .fold(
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
            );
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
        let start = before.unwrap_or_else(Boundary::rest);
        let end = after.unwrap_or_else(Boundary::rest);
        let fixed: Vec<Option<(f64, crate::source::Span)>> =
            owner.iter().map(|&m| motions[m].mv.duration).collect();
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
        let Some(scale) = smallest(|s| fits(s, 1.0)) else {
            let first_fixed = owner.iter().position(|&m| motions[m].mv.duration.is_some());
            let motion = &motions[first_fixed.map_or(run[0], |k| owner[k])];
            let d = untimeable(motion.mv, &fits);
            self.report(&self.mission.instructions[motion.index], d);
            return false;
        };
        let durations = durations_for(scale, 1.0);
        let spline = Arc::new(Spline::through(&points, &durations, &start, &end));
        if let Some(found) = overshoot(&spline, self.robot) {
            self.report_overshoot(motions, run, &durations, found);
            return false;
        }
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
                Motion::Spline {
                    spline: Arc::clone(&spline),
                    offset,
                },
            );
            offset += duration;
            piece += pieces;
            self.q = motion.resolved.end;
            self.after(motion);
        }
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
        let d = Diagnostic::error(
            Code::Limit,
            instruction.span,
            format!(
                "the path through these points swings joint {} to {} deg, past its limit of {} deg",
                joint + 1,
                short(rad_to_deg(value)),
                short(rad_to_deg(limit))
            ),
        )
        .label("on the way to this target")
        .help(
            "the smooth path through the points overshoots between them: move a via point \
             away from the limit, add one where the joint turns back, or split the motion",
        );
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
            self.report(instruction, too_short(span, f64::NAN, f64::INFINITY));
            return false;
        }
        if let Some((d, span)) = m.mv.duration {
            let natural = profile.duration();
            if d + DURATION_TOLERANCE < natural {
                let instruction = &self.mission.instructions[m.index];
                self.report(instruction, too_short(span, d, natural));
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

/// The tool's speed where a line part ends or starts, in words: `80 mm/s`, or `40 deg/s` for
/// a line that only turns the tool.
fn speed_words(part: &Part, at_end: bool) -> String {
    let Part::Line {
        profile: Some(p), ..
    } = part
    else {
        return String::new();
    };
    let rate = if at_end {
        p.exit_rate()
    } else {
        p.entry_rate()
    };
    let path = p.path();
    if path.length() > 0.0 {
        format!("{:.1} mm/s", rate * path.length())
    } else {
        format!(
            "{:.1} deg/s",
            rad_to_deg(rate * path.twist().fixed_rows::<3>(3).norm())
        )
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
fn line_end(part: &Part, at_end: bool) -> Option<Boundary> {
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

/// Why a joint run cannot be timed: a fixed duration too short (with the least that fits), or
/// a boundary velocity beyond the limits. `fits(free scale, fixed scale)`.
fn untimeable(mv: &Move, fits: &dyn Fn(f64, f64) -> bool) -> Diagnostic {
    match mv.duration {
        Some((asked, span)) => {
            // The least stretch of the fixed durations for which some timing of the free
            // motions fits.
            let need = smallest(|f| smallest(|s| fits(s, f)).is_some()).unwrap_or(f64::INFINITY);
            too_short(span, asked, asked * need)
        }
        None => Diagnostic::error(
            Code::Limit,
            mv.target.span,
            "this joint move cannot be timed within the joint limits",
        )
        .label("no duration keeps every joint within its limits")
        .help("the velocity it must start or end with is beyond a joint's limit; slow the line next to it"),
    }
}

/// The smallest positive factor for which `fits` holds, searching up from 1 and down, or
/// `None` if even a million does not fit.
fn smallest(fits: impl Fn(f64) -> bool) -> Option<f64> {
    let (mut low, mut high);
    if fits(1.0) {
        high = 1.0;
        low = 0.7;
        while fits(low) {
            high = low;
            low *= 0.7;
            if low < 1e-6 {
                return Some(high);
            }
        }
    } else {
        low = 1.0;
        high = 1.5;
        while !fits(high) {
            low = high;
            high *= 1.5;
            if high > 1e6 {
                return None;
            }
        }
    }
    for _ in 0..40 {
        let mid = 0.5 * (low + high);
        if fits(mid) {
            high = mid;
        } else {
            low = mid;
        }
    }
    Some(high)
}

/// `in D` shorter than the motion can be.
/// Where a spline swings furthest past a joint's position limit: `(joint, value, time)`.
fn overshoot(spline: &Spline, robot: &Robot) -> Option<(usize, f64, f64)> {
    let range = spline.position_range(256);
    let mut worst: Option<(f64, usize, f64, f64)> = None;
    for (joint, &(low, t_low, high, t_high)) in range.iter().enumerate() {
        let limits = &robot.limits()[joint];
        for (value, t) in [(low, t_low), (high, t_high)] {
            let excess = limits.excess(value);
            if excess > crate::robot::LIMIT_TOLERANCE && worst.is_none_or(|w| excess > w.0) {
                worst = Some((excess, joint, value, t));
            }
        }
    }
    worst.map(|(_, joint, value, t)| (joint, value, t))
}

fn too_short(span: crate::source::Span, asked: f64, shortest: f64) -> Diagnostic {
    if !shortest.is_finite() {
        return Diagnostic::error(
            Code::Range,
            span,
            "this motion cannot be timed within its speed, acceleration and jerk settings",
        )
        .label("no duration fits")
        .help("the settings in effect are too small to work with; raise them");
    }
    Diagnostic::error(
        Code::Duration,
        span,
        format!("this motion cannot be done in {} s", short(asked)),
    )
    .label("too short within the limits")
    .help(format!(
        "the shortest feasible duration is {:.3} s; write `in {}s` or more, or leave `in` out",
        shortest,
        short(((shortest - DURATION_TOLERANCE) * 1000.0).ceil() / 1000.0)
    ))
}

/// The diagnostic for a line that cannot be drawn. `length` is the line's, mm. Whatever
/// happens as a line runs into a singularity (it comes too near, a joint jumps across it, the
/// wrist centre passes inside the shoulder's reach round the base axis) is an
/// `arm::singularity`.
fn line_error(e: &LineError, span: crate::source::Span, branch: &str, length: f64) -> Diagnostic {
    // `12 mm from its start`, or for a line that only turns the tool, `30 deg into its turn`.
    let from_start = |at: &Along| {
        if at.moves {
            format!("{:.0} mm from its start", at.mm)
        } else {
            format!("{:.0} deg into its turn", rad_to_deg(at.rad))
        }
    };
    let place = |at: &Along| {
        if at.moves {
            format!("{:.0} mm along this line", at.mm)
        } else {
            format!("{:.0} deg into the turn", rad_to_deg(at.rad))
        }
    };
    // A place within a grid step or two of the end (1 mm, or 1% of a long line).
    let at_end = |at: &Along| at.moves && length - at.mm <= (0.01 * length).max(1.5);
    match e {
        LineError::Unreachable {
            at,
            error:
                IkError::OutOfReach {
                    failure: crate::robot::ReachFailure::NearBaseAxis,
                    by_mm,
                },
        } => into_the_shoulder(span, &from_start(at), &place(at), *by_mm),
        LineError::Unreachable { at, error } => {
            let (code, what, help) = match error {
                IkError::JointLimit { joint, limit, .. } => (
                    Code::Limit,
                    format!("takes joint {joint} past its limit"),
                    format!(
                        "joint {joint} reaches its limit of {} deg there, on branch {branch}",
                        short(rad_to_deg(*limit))
                    ),
                ),
                IkError::BranchUnavailable { .. } => (
                    Code::Branch,
                    format!("would have to leave branch {branch}"),
                    format!("there, {error}"),
                ),
                _ => (
                    Code::Reach,
                    "leaves the arm's reach".to_string(),
                    format!("there: {error}"),
                ),
            };
            Diagnostic::error(code, span, format!("the line {what} {}", from_start(at)))
                .label(place(at))
                .help(format!("{help}; move the target, or reach it with `moveJ`"))
        }
        LineError::Singular { at, which } => Diagnostic::error(
            Code::Singularity,
            span,
            if at_end(at) {
                format!(
                    "the line runs into the {which} singularity at its end ({})",
                    from_start(at)
                )
            } else {
                format!(
                    "the line passes through the {which} singularity {}",
                    from_start(at)
                )
            },
        )
        .label(place(at))
        .help(format!(
            "joint speeds grow without bound at a singularity; move the line away from it ({}), \
             or use `moveJ`",
            singularity_words(which)
        )),
        LineError::Jump { at, joint, near } => Diagnostic::error(
            Code::Singularity,
            span,
            if at_end(at) {
                format!(
                    "the line runs into the {near} singularity at its end ({}): joint {joint} \
                     would jump there",
                    from_start(at)
                )
            } else {
                format!(
                    "the line passes the {near} singularity {}: joint {joint} would jump there",
                    from_start(at)
                )
            },
        )
        .label(place(at))
        .help(format!(
            "the arm's configuration is not continuous there: the line passes by the {near} \
             singularity ({}); move the line away from it, or reach the target with `moveJ`",
            singularity_words(near)
        )),
    }
}

/// A line whose wrist centre would pass inside what the shoulder reaches round the base axis:
/// it runs into the shoulder singularity on the way.
fn into_the_shoulder(
    span: crate::source::Span,
    from_start: &str,
    place: &str,
    by_mm: f64,
) -> Diagnostic {
    Diagnostic::error(
        Code::Singularity,
        span,
        format!("the line runs into the shoulder singularity {from_start}"),
    )
    .label(place)
    .help(format!(
        "past it the wrist centre would be {by_mm:.1} mm too close to joint 1's axis for any \
         configuration; keep the line farther from the base axis, or reach the target with \
         `moveJ`"
    ))
}

/// `turns the tool 20 deg over 100 mm`.
fn turn_words(p: &LinePath) -> String {
    format!(
        "turns the tool {:.1} deg over {:.1} mm",
        rad_to_deg(p.twist().fixed_rows::<3>(3).norm()),
        p.length()
    )
}

/// Where a singularity is, in words.
fn singularity_words(which: &str) -> &'static str {
    match which {
        "wrist" => "joint 5 at ±90 deg",
        "elbow" => "the elbow stretched straight",
        _ => "the wrist centre over the base axis",
    }
}
