//! One joint's motion over one piece of a fly chain: phases of constant jerk, back to back,
//! from a start state, ending exactly on the state the piece ends in.

use arrayvec::ArrayVec;

use crate::plan::scurve::State;

/// The most phases a profile has: a ramp of the acceleration to 0, the seven phases of the
/// move itself and a ramp to the end acceleration.
pub(super) const MAX_PHASES: usize = 9;

/// One phase: from `start` (s into the piece) for `duration`, at constant jerk.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Phase {
    start: f64,
    duration: f64,
    /// The state at its start, with its jerk.
    at_start: State,
}

/// A joint's profile over a piece.
#[derive(Clone, Debug, PartialEq)]
pub struct JointProfile {
    phases: ArrayVec<Phase, MAX_PHASES>,
    duration: f64,
    /// Where the piece ends, exactly (the integrated phases come within rounding of it).
    end: State,
}

impl JointProfile {
    /// The profile from `start` through the phases `(duration, jerk)`, ending at `end`.
    /// Phases beyond [`MAX_PHASES`] are dropped (the builders never make more).
    pub(super) fn new(start: State, spec: &[(f64, f64)], end: State) -> JointProfile {
        let mut phases = ArrayVec::new();
        let mut state = start;
        let mut t = 0.0;
        for &(duration, jerk) in spec.iter().filter(|(d, _)| *d > 0.0) {
            let at_start = State { j: jerk, ..state };
            if phases
                .try_push(Phase {
                    start: t,
                    duration,
                    at_start,
                })
                .is_err()
            {
                break;
            }
            state = advance(&at_start, duration);
            t += duration;
        }
        JointProfile {
            phases,
            duration: t,
            end: State { j: 0.0, ..end },
        }
    }

    /// The same motion `factor` times slower (at least 1 in use: the velocities divided by
    /// it, the accelerations by its square, the jerks by its cube, so every limit the profile
    /// kept is kept; the positions, the path, are the same). A profile without phases, a joint
    /// that does not move, holds for `factor` times its duration.
    pub(super) fn slowed(&self, factor: f64) -> JointProfile {
        let scale = |s: &State| State {
            s: s.s,
            v: s.v / factor,
            a: s.a / (factor * factor),
            j: s.j / (factor * factor * factor),
        };
        JointProfile {
            phases: self
                .phases
                .iter()
                .map(|p| Phase {
                    start: p.start * factor,
                    duration: p.duration * factor,
                    at_start: scale(&p.at_start),
                })
                .collect(),
            duration: self.duration * factor,
            end: scale(&self.end),
        }
    }

    /// The same joint still at the end of this profile for `duration` (a piece of a run whose
    /// points are all the same, given a time of its own).
    pub(super) fn held_for(&self, duration: f64) -> JointProfile {
        JointProfile {
            phases: ArrayVec::new(),
            duration,
            end: State {
                v: 0.0,
                a: 0.0,
                j: 0.0,
                ..self.end
            },
        }
    }

    /// Duration, s.
    pub(super) fn duration(&self) -> f64 {
        self.duration
    }

    /// Where the integrated phases end (the builders check it against the target).
    pub(super) fn integrated_end(&self) -> State {
        self.phases
            .last()
            .map_or(self.end, |p| advance(&p.at_start, p.duration))
    }

    /// Position, velocity, acceleration and jerk `t` into the piece (clamped to it).
    pub fn sample(&self, t: f64) -> State {
        if t >= self.duration {
            return self.end;
        }
        let index = self.phases.partition_point(|p| p.start <= t);
        let Some(phase) = index.checked_sub(1).and_then(|k| self.phases.get(k)) else {
            return self.phases.first().map_or(self.end, |p| p.at_start);
        };
        advance(&phase.at_start, t - phase.start)
    }
}

/// The state `dt` after `from`, under constant jerk `from.j`.
pub(super) fn advance(from: &State, dt: f64) -> State {
    let j = from.j;
    State {
        s: from.s + dt * (from.v + dt * (0.5 * from.a + dt * j / 6.0)),
        v: from.v + dt * (from.a + 0.5 * j * dt),
        a: from.a + j * dt,
        j,
    }
}

impl JointProfile {
    /// The lowest and highest positions and when: `(min, at, max, at)`. Within a phase the
    /// position is a cubic, so its extremes are at the phase's ends or where the velocity is 0.
    pub(super) fn extremes(&self) -> (f64, f64, f64, f64) {
        let mut out = (self.end.s, self.duration, self.end.s, self.duration);
        let mut consider = |t: f64| {
            let s = self.sample(t).s;
            if s < out.0 {
                (out.0, out.1) = (s, t);
            }
            if s > out.2 {
                (out.2, out.3) = (s, t);
            }
        };
        for phase in &self.phases {
            let (v, a, j) = (phase.at_start.v, phase.at_start.a, phase.at_start.j);
            consider(phase.start);
            // v + a t + j t^2 / 2 = 0 within the phase.
            let roots: [Option<f64>; 2] = if j.abs() > 0.0 {
                let disc = a * a - 2.0 * j * v;
                if disc >= 0.0 {
                    let r = disc.sqrt();
                    [Some((-a + r) / j), Some((-a - r) / j)]
                } else {
                    [None, None]
                }
            } else if a.abs() > 0.0 {
                [Some(-v / a), None]
            } else {
                [None, None]
            };
            for t in roots.into_iter().flatten() {
                if t > 0.0 && t < phase.duration {
                    consider(phase.start + t);
                }
            }
        }
        out
    }
}
