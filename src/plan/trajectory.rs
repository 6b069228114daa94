//! A planned trajectory: segments back to back in time, each sampled for joint positions,
//! velocities and accelerations at any `t`, and the suction and log events on the way;
//! [`Trajectory::ticks`] samples it at a fixed period, with the events due at each tick (what
//! the CSV, the plot, the executor and the simulator all use).

use std::sync::Arc;

use nalgebra::Isometry3;

use super::fly::PieceRun;
use super::joint_state::JointState;
use super::line::LineProfile;
use super::scurve::SCurve;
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
    /// A straight tool line.
    Line(Arc<LineProfile>),
    /// A window `[offset, offset + duration]` of a fly run of joint moves (which may span
    /// several segments): each joint on its own jerk-limited profile between the points.
    Pieces {
        /// The run.
        run: Arc<PieceRun>,
        /// Run time at the segment's start.
        offset: f64,
    },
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
    /// The tool point relative to the flange while it runs (the `tool` setting of its motion,
    /// or of the last motion before it).
    pub tool: Isometry3<f64>,
    /// For a suction or log segment, its event (an index into [`Trajectory::events`]).
    pub event: Option<usize>,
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
            Motion::Pieces { run, offset } => run.sample(offset + t),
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
    /// Whether the suction is on at the start.
    pub start_suction: bool,
    /// The tool in use before the first segment.
    pub start_tool: Isometry3<f64>,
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

    /// The trajectory sampled every `period` seconds: at `k * period` up to the duration,
    /// and at the end itself unless it is within a microsecond of the last of those.
    pub fn ticks(&self, period: f64) -> Ticks<'_> {
        let duration = self.duration();
        let steps = if period > 0.0 && duration.is_finite() {
            (duration / period + 1e-9).floor().max(0.0) as usize
        } else {
            0
        };
        let end = (duration - steps as f64 * period >= 1e-6).then_some(duration);
        Ticks {
            trajectory: self,
            period,
            steps,
            end,
            k: 0,
            next_event: 0,
            suction: self.start_suction,
        }
    }
}

/// The trajectory at one tick of a fixed-period sampling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tick<'t> {
    /// Which tick: its time is `index * period` (or the end, for the last one).
    pub index: usize,
    /// Time, s.
    pub t: f64,
    /// Joint state.
    pub state: JointState,
    /// The segment running (`None` for a trajectory with no segments).
    pub segment: Option<usize>,
    /// The tool in use.
    pub tool: Isometry3<f64>,
    /// Whether the suction is on, once `events` have happened.
    pub suction: bool,
    /// The events due since the previous tick (at or before `t`), in order.
    pub events: &'t [Event],
}

/// The iterator of [`Trajectory::ticks`].
#[derive(Clone, Debug)]
pub struct Ticks<'t> {
    trajectory: &'t Trajectory,
    period: f64,
    /// Ticks on the grid after the first.
    steps: usize,
    /// The end, when it is off the grid.
    end: Option<f64>,
    k: usize,
    next_event: usize,
    suction: bool,
}

impl<'t> Iterator for Ticks<'t> {
    type Item = Tick<'t>;

    fn next(&mut self) -> Option<Tick<'t>> {
        let t = if self.k <= self.steps {
            self.k as f64 * self.period
        } else if self.k == self.steps + 1 {
            self.end?
        } else {
            return None;
        };
        let trajectory = self.trajectory;
        let events = &trajectory.events;
        let first = self.next_event;
        // The last tick takes every event left, also one less than a microsecond before the
        // end (which has no tick of its own then).
        let last = self.k == self.steps + usize::from(self.end.is_some());
        while events
            .get(self.next_event)
            .is_some_and(|e| e.time <= t || last)
        {
            if let EventKind::Suction(on) = events[self.next_event].kind {
                self.suction = on;
            }
            self.next_event += 1;
        }
        let sample = trajectory.sample(t);
        let segment = (!trajectory.segments.is_empty()).then_some(sample.segment);
        let tool = segment
            .and_then(|s| trajectory.segments.get(s))
            .map_or(trajectory.start_tool, |s| s.tool);
        let tick = Tick {
            index: self.k,
            t: sample.t,
            state: sample.state,
            segment,
            tool,
            suction: self.suction,
            events: &events[first..self.next_event],
        };
        self.k += 1;
        Some(tick)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let total = self.steps + 1 + usize::from(self.end.is_some());
        let left = total.saturating_sub(self.k);
        (left, Some(left))
    }
}

impl ExactSizeIterator for Ticks<'_> {}

#[cfg(test)]
mod tests {
    use super::*;

    /// Holds of these durations back to back, a suction switch before each (on, off, ...).
    fn holds(durations: &[f64]) -> Trajectory {
        let mut trajectory = Trajectory {
            segments: Vec::new(),
            events: Vec::new(),
            start: Joints::zeros(),
            start_suction: false,
            start_tool: Isometry3::identity(),
        };
        let mut time = 0.0;
        for (k, &duration) in durations.iter().enumerate() {
            let on = k % 2 == 0;
            trajectory.events.push(Event {
                time,
                instruction: 2 * k,
                kind: EventKind::Suction(on),
            });
            for (kind, duration, event) in [
                (SegmentKind::Suction, 0.0, Some(trajectory.events.len() - 1)),
                (SegmentKind::Wait, duration, None),
            ] {
                trajectory.segments.push(Segment {
                    start: time,
                    duration,
                    instruction: 2 * k + usize::from(event.is_none()),
                    kind,
                    motion: Motion::Hold(Joints::zeros()),
                    tool: Isometry3::translation(0.0, 0.0, k as f64),
                    event,
                });
            }
            time += duration;
        }
        trajectory
    }

    fn times(trajectory: &Trajectory, period: f64) -> Vec<f64> {
        trajectory.ticks(period).map(|t| t.t).collect()
    }

    #[test]
    fn ticks_cover_the_whole_trajectory_once() {
        assert_eq!(
            times(&holds(&[0.0025]), 0.001),
            vec![0.0, 0.001, 0.002, 0.0025]
        );
        assert_eq!(times(&holds(&[0.003]), 0.001).len(), 4);
        assert_eq!(times(&holds(&[]), 0.001), vec![0.0]);
        assert_eq!(holds(&[2.0]).ticks(0.1).len(), 21);
        assert_eq!(holds(&[2.0]).ticks(0.1).count(), 21);
        // An end within a microsecond of the grid is the grid's last tick.
        assert_eq!(times(&holds(&[0.002_000_2]), 0.001).len(), 3);
        assert_eq!(times(&holds(&[2e-7]), 0.001), vec![0.0]);
        let indices: Vec<usize> = holds(&[0.0025]).ticks(0.001).map(|t| t.index).collect();
        assert_eq!(indices, vec![0, 1, 2, 3]);
    }

    #[test]
    fn every_event_is_reported_once_at_the_first_tick_at_or_after_it() {
        // Switches at 0, 0.015, 0.030 and 0.050 s; ticks every 10 ms.
        let trajectory = holds(&[0.015, 0.015, 0.020, 0.005]);
        let ticks: Vec<Tick<'_>> = trajectory.ticks(0.01).collect();
        let reported: Vec<(usize, usize)> = ticks
            .iter()
            .flat_map(|t| t.events.iter().map(move |e| (t.index, e.instruction)))
            .collect();
        assert_eq!(reported, vec![(0, 0), (2, 2), (3, 4), (5, 6)]);
        let suction: Vec<bool> = ticks.iter().map(|t| t.suction).collect();
        assert_eq!(suction, vec![true, true, false, true, true, false, false]);
        // The tool is the one of the segment running at each tick.
        let tools: Vec<f64> = ticks.iter().map(|t| t.tool.translation.z).collect();
        assert_eq!(tools, vec![0.0, 0.0, 1.0, 2.0, 2.0, 3.0, 3.0]);
        // An event within a microsecond of the end, after the last tick on the grid, comes with
        // that tick: the last.
        let mut late = holds(&[0.02, 0.020_000_5]);
        let switch = late.events.len() - 1;
        late.events[switch].time = 0.040_000_5;
        let ticks: Vec<Tick<'_>> = late.ticks(0.01).collect();
        assert_eq!(
            ticks.last().map(|t| (t.t, t.events.len(), t.suction)),
            Some((0.04, 1, false))
        );
        // A trajectory that starts with the suction on says so before any event.
        let mut on = holds(&[]);
        on.start_suction = true;
        on.events.clear();
        assert!(on.ticks(0.01).all(|t| t.suction && t.segment.is_none()));
    }
}
