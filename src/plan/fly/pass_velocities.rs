//! The velocity each joint passes each point of a fly run at (at acceleration 0), chosen to
//! make the run short.
//!
//! Any velocity within the speed limit, as long as every joint stays within
//! [`PASS_OVERSHOOT`] of the box between each piece's two points (a joint that turns back at a
//! point may pass it and turn beyond it, at full acceleration, instead of stopping on it). A
//! derivative-free search (coordinate descent by pattern steps: each velocity in turn tried a
//! step up and a step down, a change kept only if the two pieces next to it get shorter, the
//! step halved when no change helps) starts from rest at every point, stop and go, and from a
//! guess (a joint moving the same way on both sides at one and a half times the slower of its
//! mean speeds there, one turning back at rest); the shorter result is taken. Since a change
//! is kept only when it shortens the run, the result is never slower than stopping at every
//! point. A piece may be *pinned* to an exact duration (a piece of a motion with `in D`,
//! [`improve`]): then a change is kept only if every joint can still take exactly that, and
//! only the pieces that are not pinned count as getting shorter.

use super::one_joint::OneJoint;
use super::piece::{Piece, one_joint};
use crate::plan::joint_state::Boundary;
use crate::plan::limits::PASS_OVERSHOOT;
use crate::plan::scurve::{ProfileLimits, State};
use crate::robot::{DOF, Joints};

/// Halvings of the search step (1/2 to 1/256 of each velocity's range).
const LEVELS: i32 = 8;
/// Sweeps over every velocity at one step size, at most.
const SWEEPS: usize = 3;
/// The guess: this times the slower of a joint's mean speeds on the two sides of a point.
const GUESS_SHARE: f64 = 1.5;

/// A run of joint moves to time: its points, its ends, its limits.
pub(super) struct RunProblem<'a> {
    /// Every point, the first where the run starts.
    pub(super) points: &'a [Joints],
    /// The velocity and acceleration at the first point.
    pub(super) start: Boundary,
    /// ... and at the last.
    pub(super) end: Boundary,
    /// Whether the start is a line's (a joint may have to leave the first piece's points).
    pub(super) start_loose: bool,
    /// Whether the end is a line's.
    pub(super) end_loose: bool,
    /// The run's limits.
    pub(super) limits: &'a [ProfileLimits; DOF],
    /// Each joint's range of positions, `(lowest, highest)`.
    pub(super) ranges: [(f64, f64); DOF],
}

/// The chosen passing velocities, the pieces timed with them and their durations.
pub(super) struct Chosen {
    /// A piece per pair of consecutive points.
    pub(super) pieces: Vec<Piece>,
    /// Their durations.
    pub(super) durations: Vec<f64>,
}

/// The search's state: the share of its cap each velocity is at, the pieces and their times.
#[derive(Clone)]
struct Search<'p> {
    problem: &'p RunProblem<'p>,
    /// Per point and joint, the velocity's limit (0 at the run's ends, which are given).
    caps: Vec<[f64; DOF]>,
    /// Per point and joint, the velocity as a share of its limit, -1 to 1.
    share: Vec<[f64; DOF]>,
    /// Per piece and joint, the positions it may take: the box between the piece's two points
    /// widened by the overshoot allowed, within the joint's range.
    windows: Vec<[(f64, f64); DOF]>,
    pieces: Vec<Piece>,
    durations: Vec<f64>,
    /// Per piece, the exact duration it must take (a piece of a motion with `in D`), if any.
    pinned: Vec<Option<f64>>,
}

impl Search<'_> {
    /// The state of joint `i` at point `k` with the current velocities.
    fn state(&self, k: usize, i: usize) -> State {
        let p = self.problem;
        let last = p.points.len() - 1;
        let (v, a) = if k == 0 {
            (p.start.velocity[i], p.start.acceleration[i])
        } else if k == last {
            (p.end.velocity[i], p.end.acceleration[i])
        } else {
            (self.caps[k][i] * self.share[k][i], 0.0)
        };
        State {
            s: p.points[k][i],
            v,
            a,
            j: 0.0,
        }
    }

    /// The window of a piece next to a line, whose state is given: the joint's whole range.
    fn loose(&self, piece: usize) -> Option<&[(f64, f64); DOF]> {
        let p = self.problem;
        ((piece == 0 && p.start_loose) || (piece + 2 == p.points.len() && p.end_loose))
            .then_some(&p.ranges)
    }

    /// Piece `k` (from point `k`) with the current velocities.
    fn piece(&self, k: usize) -> Option<Piece> {
        let from: [State; DOF] = std::array::from_fn(|i| self.state(k, i));
        let to: [State; DOF] = std::array::from_fn(|i| self.state(k + 1, i));
        Piece::new(
            &from,
            &to,
            self.problem.limits,
            &self.windows[k],
            self.loose(k),
        )
    }

    /// Joint `i` of piece `k` re-timed for the current velocities, and the piece's duration
    /// with it.
    fn retimed(&self, k: usize, i: usize) -> Option<(OneJoint, f64)> {
        let joint = one_joint(
            &self.state(k, i),
            &self.state(k + 1, i),
            &self.problem.limits[i],
            self.windows[k][i],
            self.loose(k).map(|w| w[i]),
        )?;
        let duration = match self.pinned[k] {
            Some(d) => joint.fits(d).then_some(d)?,
            None => self.pieces[k].duration_with(i, &joint)?,
        };
        Some((joint, duration))
    }

    /// Times every piece; `None` if one cannot be timed.
    fn time_all(&mut self) -> Option<()> {
        let count = self.problem.points.len() - 1;
        self.pieces = (0..count).map(|k| self.piece(k)).collect::<Option<_>>()?;
        self.durations = self
            .pieces
            .iter()
            .zip(&self.pinned)
            .map(|(piece, pinned)| match pinned {
                Some(d) => piece.joints.iter().all(|j| j.fits(*d)).then_some(*d),
                None => piece.duration(),
            })
            .collect::<Option<_>>()?;
        Some(())
    }

    fn total(&self) -> f64 {
        self.durations.iter().sum()
    }

    /// Tries velocity `(k, i)` at `share`: kept if the pieces on both sides get shorter.
    fn try_share(&mut self, k: usize, i: usize, share: f64) -> bool {
        let old = self.share[k][i];
        self.share[k][i] = share;
        let before = self.retimed(k - 1, i);
        let after = self.retimed(k, i);
        if let (Some((pa, ta)), Some((pb, tb))) = (before, after) {
            let now = self.durations[k - 1] + self.durations[k];
            if ta + tb < now * (1.0 - 1e-12) {
                (self.pieces[k - 1].joints[i], self.durations[k - 1]) = (pa, ta);
                (self.pieces[k].joints[i], self.durations[k]) = (pb, tb);
                return true;
            }
        }
        self.share[k][i] = old;
        false
    }

    /// Whether joint `i` sets the duration of piece `k` (it is the slowest, or the piece had to
    /// be longer than its slowest joint for the others): only then can its velocities at the
    /// piece's ends shorten the piece.
    fn binds(&self, k: usize, i: usize) -> bool {
        if self.pinned[k].is_some() {
            return false;
        }
        let piece = &self.pieces[k];
        let duration = self.durations[k];
        let slowest = piece
            .joints
            .iter()
            .map(OneJoint::shortest)
            .fold(0.0, f64::max);
        duration > slowest * (1.0 + 1e-9) || piece.joints[i].shortest() >= duration * (1.0 - 1e-9)
    }

    /// Coordinate descent by pattern steps over every free velocity.
    fn descend(&mut self) {
        let last = self.problem.points.len() - 1;
        for level in 1..=LEVELS {
            let step = 0.5_f64.powi(level);
            for _ in 0..SWEEPS {
                let mut improved = false;
                for k in 1..last {
                    for i in 0..DOF {
                        if self.caps[k][i] == 0.0 || !(self.binds(k - 1, i) || self.binds(k, i)) {
                            continue;
                        }
                        let here = self.share[k][i];
                        let up = (here + step).min(1.0);
                        let down = (here - step).max(-1.0);
                        if (up > here && self.try_share(k, i, up))
                            || (down < here && self.try_share(k, i, down))
                        {
                            improved = true;
                        }
                    }
                }
                if !improved {
                    break;
                }
            }
        }
    }
}

/// The run at rest at every point between its ends, each piece at its shortest; `None` if
/// it cannot be timed (only next to a line, whose state is given).
pub(super) fn stop_and_go(problem: &RunProblem<'_>) -> Option<Chosen> {
    let stop = stopped(problem)?;
    Some(Chosen {
        pieces: stop.pieces,
        durations: stop.durations,
    })
}

/// The search at its start: at rest at every point, every piece timed.
fn stopped<'p>(problem: &'p RunProblem<'p>) -> Option<Search<'p>> {
    let points = problem.points;
    let last = points.len().checked_sub(1)?;
    let caps: Vec<[f64; DOF]> = (0..=last)
        .map(|k| {
            std::array::from_fn(|i| {
                if k == 0 || k == last {
                    0.0
                } else {
                    problem.limits[i].v
                }
            })
        })
        .collect();
    let moves = |k: usize, i: usize| {
        k.checked_sub(1)
            .into_iter()
            .chain([k, k + 1])
            .filter(|&m| m < last)
            .map(|m| (points[m + 1][i] - points[m][i]).abs())
            .fold(0.0, f64::max)
    };
    let windows = (0..last)
        .map(|k| {
            std::array::from_fn(|i| {
                let (a, b) = (points[k][i], points[k + 1][i]);
                let out = PASS_OVERSHOOT * moves(k, i);
                let (lowest, highest) = problem.ranges[i];
                // Always holding both points: a target the check accepted may lie a rounding
                // past the range (the check accepts 1e-9 rad), as IK at a limit gives.
                (
                    (a.min(b) - out).max(lowest).min(a.min(b)),
                    (a.max(b) + out).min(highest).max(a.max(b)),
                )
            })
        })
        .collect();
    let mut stop = Search {
        problem,
        caps,
        share: vec![[0.0; DOF]; last + 1],
        windows,
        pieces: Vec::new(),
        durations: Vec::new(),
        pinned: vec![None; last],
    };
    stop.time_all()?;
    Some(stop)
}

/// The passing velocities of a run searched from `velocities` (one per point; the run's ends
/// are the problem's), every piece `k` with `pinned[k]` taking exactly that: the others as
/// short as the search finds. `None` if the start cannot be timed so.
pub(super) fn improve(
    problem: &RunProblem<'_>,
    velocities: &[Joints],
    pinned: &[Option<f64>],
) -> Option<Chosen> {
    let mut search = stopped(problem)?;
    if velocities.len() != search.share.len() || pinned.len() != search.pinned.len() {
        return None;
    }
    for ((share, caps), v) in search.share.iter_mut().zip(&search.caps).zip(velocities) {
        for i in 0..DOF {
            if caps[i] > 0.0 {
                share[i] = (v[i] / caps[i]).clamp(-1.0, 1.0);
            }
        }
    }
    search.pinned = pinned.to_vec();
    search.time_all()?;
    search.descend();
    Some(Chosen {
        pieces: search.pieces,
        durations: search.durations,
    })
}

/// Chooses the passing velocities of a run and times its pieces with them; `None` if even
/// stopping at every point cannot be timed (only next to a line, whose state is given).
pub(super) fn choose(problem: &RunProblem<'_>) -> Option<Chosen> {
    let points = problem.points;
    let last = points.len().checked_sub(1)?;
    let mut stop = stopped(problem)?;
    if last < 2 {
        return Some(Chosen {
            pieces: stop.pieces,
            durations: stop.durations,
        });
    }
    let mut guess = stop.clone();
    let mean = |k: usize, i: usize| (points[k + 1][i] - points[k][i]).abs() / stop.durations[k];
    for (k, (caps, share)) in guess.caps.iter().zip(&mut guess.share).enumerate() {
        if k == 0 || k == last {
            continue;
        }
        for (i, (cap, share)) in caps.iter().zip(share.iter_mut()).enumerate() {
            let before = points[k][i] - points[k - 1][i];
            let after = points[k + 1][i] - points[k][i];
            if *cap > 0.0 && before * after > 0.0 {
                let speed = GUESS_SHARE * mean(k - 1, i).min(mean(k, i));
                *share = before.signum() * (speed / cap).min(1.0);
            }
        }
    }
    stop.descend();
    let mut best = stop;
    if guess.time_all().is_some() {
        guess.descend();
        if guess.total() < best.total() {
            best = guess;
        }
    }
    Some(Chosen {
        pieces: best.pieces,
        durations: best.durations,
    })
}
