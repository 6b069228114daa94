//! A timed fly run: its pieces back to back, every joint on its own profile within each, all
//! joints passing every point together.

use super::profile::JointProfile;
use crate::plan::joint_state::JointState;
use crate::robot::{DOF, Joints};

/// One timed piece.
#[derive(Clone, Debug, PartialEq)]
struct TimedPiece {
    /// Run time at its start, s.
    start: f64,
    duration: f64,
    joints: [JointProfile; DOF],
}

/// A timed run of joint moves through its points.
#[derive(Clone, Debug, PartialEq)]
pub struct PieceRun {
    pieces: Vec<TimedPiece>,
}

impl PieceRun {
    /// The run of these pieces, each `(duration, profiles)`, back to back.
    pub(super) fn new(pieces: impl IntoIterator<Item = (f64, [JointProfile; DOF])>) -> PieceRun {
        let mut start = 0.0;
        let pieces = pieces
            .into_iter()
            .map(|(duration, joints)| {
                let piece = TimedPiece {
                    start,
                    duration,
                    joints,
                };
                start += duration;
                piece
            })
            .collect();
        PieceRun { pieces }
    }

    /// This run (which must start and end at rest, for the joins to stay continuous) slowed
    /// down uniformly to take exactly `duration`: the same path, every velocity, acceleration
    /// and jerk lower, so any duration not shorter than the run's is feasible. A run that does
    /// not move (every point the same) holds its pieces for equal shares of `duration`.
    pub(crate) fn stretched_to(&self, duration: f64) -> PieceRun {
        let own = self.duration();
        if own > 0.0 {
            let factor = duration / own;
            PieceRun::new(self.pieces.iter().map(|p| {
                (
                    p.duration * factor,
                    p.joints.each_ref().map(|j| j.slowed(factor)),
                )
            }))
        } else {
            let share = duration / self.pieces.len().max(1) as f64;
            PieceRun::new(
                self.pieces
                    .iter()
                    .map(|p| (share, p.joints.each_ref().map(|j| j.held_for(share)))),
            )
        }
    }

    /// These runs back to back, as one (each starting where the one before ends).
    pub(crate) fn joined(runs: impl IntoIterator<Item = PieceRun>) -> PieceRun {
        PieceRun::new(
            runs.into_iter()
                .flat_map(|r| r.pieces)
                .map(|p| (p.duration, p.joints)),
        )
    }

    /// The velocity at every point: where the run starts, and at the end of each piece.
    pub(super) fn point_velocities(&self) -> Vec<Joints> {
        let start = self
            .pieces
            .first()
            .map(|p| Joints::from_fn(|i, _| p.joints[i].sample(0.0).v));
        start
            .into_iter()
            .chain(
                self.pieces
                    .iter()
                    .map(|p| Joints::from_fn(|i, _| p.joints[i].sample(p.duration).v)),
            )
            .collect()
    }

    /// Total duration, s.
    pub fn duration(&self) -> f64 {
        self.pieces.last().map_or(0.0, |p| p.start + p.duration)
    }

    /// Each piece's duration, in order.
    pub fn piece_durations(&self) -> impl Iterator<Item = f64> + '_ {
        self.pieces.iter().map(|p| p.duration)
    }

    /// The state at run time `t` (clamped to the run).
    pub fn sample(&self, t: f64) -> JointState {
        let index = self
            .pieces
            .partition_point(|p| p.start + p.duration <= t)
            .min(self.pieces.len().saturating_sub(1));
        let mut out = JointState {
            q: Joints::zeros(),
            qd: Joints::zeros(),
            qdd: Joints::zeros(),
            qddd: Joints::zeros(),
        };
        let Some(piece) = self.pieces.get(index) else {
            return out;
        };
        let tau = (t - piece.start).clamp(0.0, piece.duration);
        for (i, joint) in piece.joints.iter().enumerate() {
            let s = joint.sample(tau);
            (out.q[i], out.qd[i], out.qdd[i], out.qddd[i]) = (s.s, s.v, s.a, s.j);
        }
        out
    }

    /// Each joint's lowest and highest position over the run, with their times:
    /// `(min, at, max, at)` (exact: at phase ends and where a joint turns).
    pub fn position_range(&self) -> [(f64, f64, f64, f64); DOF] {
        let mut range = [(f64::INFINITY, 0.0, f64::NEG_INFINITY, 0.0); DOF];
        for piece in &self.pieces {
            for (i, joint) in piece.joints.iter().enumerate() {
                let (low, at_low, high, at_high) = joint.extremes();
                let r = &mut range[i];
                if low < r.0 {
                    (r.0, r.1) = (low, piece.start + at_low);
                }
                if high > r.2 {
                    (r.2, r.3) = (high, piece.start + at_high);
                }
            }
        }
        range
    }
}

#[cfg(test)]
mod tests {
    use super::super::{RunEnds, plan_run};
    use crate::plan::joint_state::Boundary;
    use crate::plan::scurve::ProfileLimits;
    use crate::robot::{DOF, Joints, Robot};

    const L: ProfileLimits = ProfileLimits {
        v: 2.0,
        a: 4.0,
        j: 30.0,
    };

    #[test]
    fn a_run_stretched_is_the_same_path_slower_and_exactly_as_long() {
        let robot = Robot::zju1();
        let points = [
            Joints::from([0.0, 0.1, 0.2, 0.0, 0.3, 0.0]),
            Joints::from([0.6, -0.2, 0.5, 0.4, 0.1, -0.3]),
            Joints::from([0.9, 0.3, 0.1, 0.2, 0.6, 0.2]),
        ];
        let ends = RunEnds {
            start: Boundary::rest(),
            end: Boundary::rest(),
            start_is_line: false,
            end_is_line: false,
        };
        let run = plan_run(&points, &ends, &[L; DOF], &robot).expect("from rest");
        let t = run.duration();
        for factor in [1.0, 1.7, 40.0] {
            let slow = run.stretched_to(t * factor);
            assert!((slow.duration() - t * factor).abs() <= 1e-12 * t * factor);
            for k in 0..=200 {
                let tau = t * f64::from(k) / 200.0;
                let (a, b) = (run.sample(tau), slow.sample(tau * factor));
                assert!((a.q - b.q).amax() < 1e-12);
                assert!((a.qd / factor - b.qd).amax() < 1e-12);
                assert!((a.qdd / (factor * factor) - b.qdd).amax() < 1e-12);
                assert!((a.qddd / factor.powi(3) - b.qddd).amax() < 1e-9);
            }
            let end = slow.sample(slow.duration());
            assert!((end.q - points[2]).amax() < 1e-12 && end.qd.amax() < 1e-12);
        }
        // A run that does not move holds for the time asked.
        let still = plan_run(&[points[0], points[0]], &ends, &[L; DOF], &robot).expect("still");
        let held = still.stretched_to(2.0);
        assert!((held.duration() - 2.0).abs() < 1e-12);
        assert!((held.sample(1.0).q - points[0]).amax() < 1e-12);
    }
}
