//! The trajectory compiler: a checked mission into timed, limit-respecting segments.
//!
//! Motions joined by `fly` form a *chain* that starts and ends at rest. Within a chain:
//!
//! - each `moveL` is a [`line::LineProfile`] (its path in [`line::path`], its timing in
//!   [`line::timing`]), timed first; lines that fly into each other agree on the speed where
//!   they meet (`joins.rs`), and must be collinear (a corner cannot be passed without stopping);
//! - consecutive `moveJ`s (with their `via` points) form one run (`joint_run.rs`), flying
//!   through every point ([`fly`]: each piece between two points timed jerk-limited per
//!   joint, the passing velocities searched for the shortest run, never slower than stopping
//!   at each point), starting and ending with the velocity and acceleration of the line next
//!   to them (the line's speed mapped through the inverse Jacobian) or at rest; a motion
//!   with an `in D` stops at its start and its target (where no line flies into or out of
//!   it) and its own run is slowed down to exactly `D`;
//! - a lone rest-to-rest `moveJ` without `via` is instead the time-optimal synchronized
//!   S-curve ([`scurve::SCurve`]): every joint on one straight joint-space line, one profile,
//!   as fast as the joint that needs longest allows.
//!
//! `chain.rs` cuts a chain into those parts and plans it, again with the lines handing over
//! slower when a joint move cannot take over from them; `limits.rs` holds the limits and
//! margins, `messages.rs` every diagnostic.
//!
//! `wait` holds; `suction` and `log` are events at the time the arm gets there (inside a chain,
//! as it passes the target). `in D` stretches a motion to exactly `D`, or is an error whose help
//! gives the shortest feasible duration. Pure: no clocks, no I/O.

mod chain;
pub mod fly;
mod joins;
mod joint_run;
pub mod joint_state;
mod limits;
pub mod line;
mod messages;
pub mod scurve;
pub mod trajectory;

use nalgebra::Isometry3;

use trajectory::{Event, EventKind, Motion, Segment, SegmentKind, Trajectory};

use crate::check::Step;
use crate::diagnostic::{Diagnostic, Diagnostics};
use crate::lang::mission::{Instruction, InstructionKind, Mission};
use crate::robot::{Joints, Robot};
use crate::state::ArmState;

pub use limits::{HANDOVER, MAX_MOTION_DURATION, MAX_WAIT_DURATION, PASS_OVERSHOOT, joint_limits};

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

/// The planner's state while it walks the mission: what it has planned, and where.
struct Planner<'a> {
    mission: &'a Mission,
    robot: &'a Robot,
    diagnostics: Diagnostics,
    trajectory: Trajectory,
    /// The end of the trajectory so far, s.
    time: f64,
    /// Where the arm is at that time.
    q: Joints,
    /// The tool of the last motion planned (the start state's before any).
    tool: Isometry3<f64>,
    /// The share of the joint limits a line hands over at to a joint move (see [`HANDOVER`]).
    handover: f64,
}

impl Planner<'_> {
    /// Appends a segment of a statement and moves the clock on.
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
        let wait = kind == SegmentKind::Wait;
        let most = if wait {
            MAX_WAIT_DURATION
        } else {
            MAX_MOTION_DURATION
        };
        // The tolerance: pieces summed to exactly `in 3600s` may round a little above it.
        if duration.is_nan() || duration > most + limits::DURATION_TOLERANCE {
            let i = &self.mission.instructions[instruction];
            self.report(i, messages::too_long(i.span, duration, wait));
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

    /// Appends a suction switch or a log line where the arm is now.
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

    /// Reports a finding at a statement, with the calls it was reached through.
    fn report(&mut self, instruction: &Instruction, d: Diagnostic) {
        self.diagnostics.push(d.called_from(&instruction.calls));
    }
}
