//! Where the limit pass samples a segment: every [`SAMPLE_PERIOD`] while the arm moves at more
//! than a tenth of its limits, and further apart while it moves slowly, so that the check's
//! cost follows what moves and not how long it takes.
//!
//! The rule is what a sample period sees at a tenth of the limits: between two samples no
//! joint's position, velocity or acceleration may change by more than a tenth of what one
//! period at the limit speed, acceleration and the default jerk would change it. A step is
//! predicted from the joints' rates where the last sample was taken and then confirmed: a step
//! that changed more than that is halved, down to one sample period, which is always taken.
//! A hold is sampled at its ends only: nothing changes in it.

use super::SAMPLE_PERIOD;
use crate::lang::mission::DEFAULT_JOINT_JERK_DEG;
use crate::plan::joint_state::JointState;
use crate::plan::trajectory::{Motion, Segment};
use crate::robot::{DOF, LinkFrames, Robot};

/// The share of one sample period's change at the limits that a longer step may see.
const SHARE: f64 = 0.1;

/// The longest step between two samples, s, however slowly the arm moves.
pub const MAX_STEP: f64 = 1.0;

/// How much each joint may change between two samples.
#[derive(Clone, Copy, Debug)]
pub(super) struct Allowance {
    /// Position, velocity and acceleration change per joint (rad, rad/s, rad/s^2).
    change: [(f64, f64, f64); DOF],
    /// The rates those changes come from: the limit speed, acceleration and the default jerk.
    rates: [(f64, f64, f64); DOF],
}

impl Allowance {
    /// For the arm's limits.
    pub(super) fn new(robot: &Robot) -> Allowance {
        let jerk = DEFAULT_JOINT_JERK_DEG.to_radians();
        let limits = robot.limits();
        let rates = std::array::from_fn(|j| {
            let l = &limits[j];
            (l.max_velocity, l.max_acceleration, jerk)
        });
        let change = rates.map(|(v, a, j)| {
            (
                v * SAMPLE_PERIOD * SHARE,
                a * SAMPLE_PERIOD * SHARE,
                j * SAMPLE_PERIOD * SHARE,
            )
        });
        Allowance { change, rates }
    }

    /// By how much a joint's velocity may exceed the largest sampled one between samples,
    /// rad/s: the velocity change a step may see.
    pub(super) fn velocity_slack(&self, joint: usize) -> f64 {
        self.change[joint].1
    }

    /// The step the rates at `state` allow, s (at least one sample period).
    fn predicted(&self, state: &JointState) -> f64 {
        let mut rate = 0.0_f64;
        for j in 0..DOF {
            let (v, a, jerk) = self.rates[j];
            rate = rate
                .max(state.qd[j].abs() / v)
                .max(state.qdd[j].abs() / a)
                .max(state.qddd[j].abs() / jerk);
        }
        if rate <= 0.0 {
            return MAX_STEP;
        }
        (SAMPLE_PERIOD * SHARE / rate).clamp(SAMPLE_PERIOD, MAX_STEP)
    }

    /// How much of the allowed change going from `a` to `b` uses (at most 1 when allowed).
    fn usage(&self, a: &JointState, b: &JointState) -> f64 {
        (0..DOF)
            .map(|j| {
                let (dq, dv, da) = self.change[j];
                ((b.q[j] - a.q[j]).abs() / dq)
                    .max((b.qd[j] - a.qd[j]).abs() / dv)
                    .max((b.qdd[j] - a.qdd[j]).abs() / da)
            })
            .fold(0.0, f64::max)
    }

    /// Whether going from `a` to `b` changes no joint by more than allowed.
    #[cfg(test)]
    fn admits(&self, a: &JointState, b: &JointState) -> bool {
        self.usage(a, b) <= 1.0
    }
}

/// The samples of one segment, in time order, from its start to its end (both included).
pub(super) struct Samples<'s> {
    segment: &'s Segment,
    allowance: Allowance,
    /// The last sample given: its time in the segment and state.
    last: Option<(f64, JointState)>,
    /// The step the next one is tried at first, from how much of the allowance the last used.
    step: f64,
    done: bool,
    /// Samples computed, those of rejected steps included: the pass's work.
    pub(super) taken: usize,
}

impl<'s> Samples<'s> {
    /// The samples of `segment` under `allowance`.
    pub(super) fn new(segment: &'s Segment, allowance: &Allowance) -> Samples<'s> {
        Samples {
            segment,
            allowance: *allowance,
            last: None,
            step: SAMPLE_PERIOD,
            done: false,
            taken: 0,
        }
    }
}

/// A sample's joint state, and on a line the place along it and the link frames (which the
/// line's rates were computed from, and its pose check uses).
pub(super) fn sample(segment: &Segment, t: f64) -> (JointState, Option<(f64, LinkFrames)>) {
    match &segment.motion {
        Motion::Line(line) => {
            let s = line.sample_with_frames(t.clamp(0.0, segment.duration));
            (s.state, Some((s.u, s.frames)))
        }
        _ => (segment.sample(t), None),
    }
}

impl Iterator for Samples<'_> {
    /// Time into the segment, s, the joint state there, and on a line the place along it and
    /// the link frames.
    type Item = (f64, JointState, Option<(f64, LinkFrames)>);

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let duration = self.segment.duration;
        let Some((t0, last)) = &self.last else {
            let (first, line) = sample(self.segment, 0.0);
            self.taken += 1;
            self.done = duration <= 0.0;
            self.last = Some((0.0, first));
            return Some((0.0, first, line));
        };
        let t0 = *t0;
        let mut step = if matches!(self.segment.motion, Motion::Hold(_)) {
            duration
        } else {
            self.allowance.predicted(last).min(self.step)
        };
        let (t, state, line, used) = loop {
            let t = (t0 + step).min(duration);
            let (state, line) = sample(self.segment, t);
            self.taken += 1;
            let hold = matches!(self.segment.motion, Motion::Hold(_));
            let used = self.allowance.usage(last, &state);
            if hold || step <= SAMPLE_PERIOD || used <= 1.0 {
                break (t, state, line, used);
            }
            // The changes grow at least linearly with the step: aim below the allowance.
            step = (step * 0.8 / used).min(step / 2.0).max(SAMPLE_PERIOD);
        };
        // The next step: as far as the last one's use of the allowance says (changes grow at
        // least in proportion to the step), at most twice as far.
        self.step = (step * 0.8 / used.max(0.4)).clamp(SAMPLE_PERIOD, MAX_STEP);
        self.done = t >= duration;
        self.last = Some((t, state));
        Some((t, state, line))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::scurve::{ProfileLimits, SCurve};
    use crate::plan::trajectory::SegmentKind;
    use crate::robot::Joints;
    use nalgebra::Isometry3;

    /// Joint 1 from 0 to `degrees` on a rest-to-rest S-curve that takes at least `seconds`.
    fn motion(degrees: f64, seconds: f64) -> Segment {
        let limits = ProfileLimits {
            v: 1.0,
            a: 1.0,
            j: 1.0,
        };
        let profile = SCurve::rest_to_rest(1.0, &limits);
        let factor = (seconds / profile.duration()).max(1.0);
        let profile = profile.stretched(factor);
        let mut delta = Joints::zeros();
        delta[0] = degrees.to_radians();
        Segment {
            start: 0.0,
            duration: profile.duration(),
            instruction: 0,
            kind: SegmentKind::MoveJ,
            motion: Motion::Synchronized {
                from: Joints::zeros(),
                delta,
                profile: Box::new(profile),
            },
            tool: Isometry3::identity(),
            event: None,
        }
    }

    #[test]
    fn a_slow_motion_takes_few_samples_and_a_fast_one_every_period() {
        let robot = Robot::zju1();
        let allowance = Allowance::new(&robot);
        let slow = motion(10.0, 3600.0);
        let mut samples = Samples::new(&slow, &allowance);
        let times: Vec<f64> = samples.by_ref().map(|(t, _, _)| t).collect();
        assert_eq!(times.first(), Some(&0.0));
        assert_eq!(times.last(), Some(&slow.duration));
        // A millisecond grid would take 3.6 million.
        assert!(times.len() < 20_000, "{}", times.len());
        assert!(samples.taken < 2 * times.len(), "{}", samples.taken);
        // Fast: wherever a joint moves at a tenth of a limit or more, every period.
        let fast = motion(60.0, 0.0);
        let samples: Vec<_> = Samples::new(&fast, &allowance).collect();
        let mut busy = 0;
        for pair in samples.windows(2) {
            let ((ta, a, _), (tb, _, _)) = (&pair[0], &pair[1]);
            let rate = (a.qd[0].abs() / robot.limits()[0].max_velocity)
                .max(a.qdd[0].abs() / robot.limits()[0].max_acceleration);
            if rate >= SHARE {
                busy += 1;
                assert!(tb - ta <= SAMPLE_PERIOD + 1e-12, "{ta} to {tb} at {rate}");
            }
        }
        assert!(busy > samples.len() / 2, "{busy} of {}", samples.len());
    }

    #[test]
    fn no_step_changes_a_joint_by_more_than_allowed() {
        let robot = Robot::zju1();
        let allowance = Allowance::new(&robot);
        for (degrees, seconds) in [(10.0, 3600.0), (90.0, 60.0), (1.0, 5.0), (120.0, 0.0)] {
            let seg = motion(degrees, seconds);
            let samples: Vec<_> = Samples::new(&seg, &allowance).collect();
            for pair in samples.windows(2) {
                let ((ta, a, _), (tb, b, _)) = (&pair[0], &pair[1]);
                assert!(tb > ta);
                assert!(
                    tb - ta <= SAMPLE_PERIOD + 1e-12 || allowance.admits(a, b),
                    "{degrees} deg in {seconds} s: a step from {ta} to {tb} changes too much"
                );
                assert!(tb - ta <= MAX_STEP + 1e-12);
            }
        }
    }

    #[test]
    fn a_hold_is_sampled_at_its_ends() {
        let robot = Robot::zju1();
        let hold = Segment {
            start: 0.0,
            duration: 86_400.0,
            instruction: 0,
            kind: SegmentKind::Wait,
            motion: Motion::Hold(Joints::zeros()),
            tool: Isometry3::identity(),
            event: None,
        };
        let times: Vec<f64> = Samples::new(&hold, &Allowance::new(&robot))
            .map(|(t, _, _)| t)
            .collect();
        assert_eq!(times, vec![0.0, 86_400.0]);
    }
}
