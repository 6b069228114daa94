//! A planned trajectory: segments back to back in time, each sampled for joint positions,
//! velocities and accelerations at any `t`, and the suction and log events on the way.

use std::sync::Arc;

use super::line::LineProfile;
use super::scurve::SCurve;
use super::spline::{JointState, Spline};
use crate::robot::Joints;

/// What a segment comes from, for tables and tools.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SegmentKind {
    /// A joint move (also `home`).
    MoveJ,
    /// A straight line.
    MoveL,
    /// Holding still.
    Wait,
    /// Switching the suction (no duration).
    Suction,
    /// A log line (no duration).
    Log,
}

impl SegmentKind {
    /// `moveJ`, `moveL`, `wait`, `suction`, `log`.
    pub fn as_str(self) -> &'static str {
        match self {
            SegmentKind::MoveJ => "moveJ",
            SegmentKind::MoveL => "moveL",
            SegmentKind::Wait => "wait",
            SegmentKind::Suction => "suction",
            SegmentKind::Log => "log",
        }
    }
}

/// How a segment moves.
#[derive(Clone, Debug)]
pub enum Motion {
    /// Still at a joint state.
    Hold(Joints),
    /// All joints along a straight joint-space line, `q = from + delta * s(t)`, one
    /// normalized S-curve `s` from 0 to 1 for all of them.
    Synchronized {
        /// Start.
        from: Joints,
        /// Target minus start.
        delta: Joints,
        /// The normalized profile.
        profile: Box<SCurve>,
    },
    /// A window `[offset, offset + duration]` of a spline (which may span several segments).
    Spline {
        /// The spline.
        spline: Arc<Spline>,
        /// Spline time at the segment's start.
        offset: f64,
    },
    /// A straight tool line.
    Line(Arc<LineProfile>),
}

/// One segment: the part of the trajectory that one statement is responsible for.
#[derive(Clone, Debug)]
pub struct Segment {
    /// Start time, s.
    pub start: f64,
    /// Duration, s (0 for suction and log).
    pub duration: f64,
    /// Index of the mission instruction.
    pub instruction: usize,
    /// What kind of statement.
    pub kind: SegmentKind,
    /// How it moves.
    pub motion: Motion,
}

impl Segment {
    /// The joint state `t` seconds into the segment.
    pub fn sample(&self, t: f64) -> JointState {
        let t = t.clamp(0.0, self.duration);
        match &self.motion {
            Motion::Hold(q) => JointState {
                q: *q,
                qd: Joints::zeros(),
                qdd: Joints::zeros(),
                qddd: Joints::zeros(),
            },
            Motion::Synchronized {
                from,
                delta,
                profile,
            } => {
                let s = profile.sample(t);
                JointState {
                    q: from + delta * s.s,
                    qd: delta * s.v,
                    qdd: delta * s.a,
                    qddd: delta * s.j,
                }
            }
            Motion::Spline { spline, offset } => spline.sample(offset + t),
            Motion::Line(line) => line.sample(t),
        }
    }
}

/// A suction switch or a log line, at a time.
#[derive(Clone, Debug, PartialEq)]
pub enum EventKind {
    /// Suction on (`true`) or off.
    Suction(bool),
    /// A log text.
    Log(String),
}

/// An event and when it happens.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Time, s.
    pub time: f64,
    /// Index of the mission instruction.
    pub instruction: usize,
    /// What happens.
    pub kind: EventKind,
}

/// The state at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Joint state.
    pub state: JointState,
    /// Index of the segment being executed.
    pub segment: usize,
}

/// A whole planned mission.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Segments in time order, back to back.
    pub segments: Vec<Segment>,
    /// Events in time order.
    pub events: Vec<Event>,
    /// Where the arm starts.
    pub start: Joints,
}

impl Trajectory {
    /// Total duration, s.
    pub fn duration(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.start + s.duration)
    }

    /// The index of the segment running at `t` (the last one starting at or before it; among
    /// segments starting at the same time, the one with a duration).
    pub fn segment_at(&self, t: f64) -> Option<usize> {
        let after = self.segments.partition_point(|s| s.start <= t);
        let mut index = after.checked_sub(1)?;
        // Zero-duration segments (suction, log) at the same instant do not hide a motion.
        while index > 0
            && self.segments[index].duration == 0.0
            && self.segments[index - 1].start + self.segments[index - 1].duration >= t
        {
            index -= 1;
        }
        Some(index)
    }

    /// The state at `t` (clamped to the trajectory).
    pub fn sample(&self, t: f64) -> Sample {
        let t = t.clamp(0.0, self.duration());
        match self.segment_at(t) {
            Some(index) => {
                let seg = &self.segments[index];
                Sample {
                    t,
                    state: seg.sample(t - seg.start),
                    segment: index,
                }
            }
            None => Sample {
                t,
                state: JointState {
                    q: self.start,
                    qd: Joints::zeros(),
                    qdd: Joints::zeros(),
                    qddd: Joints::zeros(),
                },
                segment: 0,
            },
        }
    }

    /// Whether the suction is on at `t` (events at exactly `t` have happened).
    pub fn suction_at(&self, t: f64) -> bool {
        self.events
            .iter()
            .take_while(|e| e.time <= t)
            .filter_map(|e| match e.kind {
                EventKind::Suction(on) => Some(on),
                EventKind::Log(_) => None,
            })
            .last()
            .unwrap_or(false)
    }
}
