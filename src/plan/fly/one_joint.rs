//! The timing of one joint over one piece: from a state (position, velocity, acceleration) to
//! another, jerk-limited, in the shortest time or in exactly a given time.
//!
//! A non-zero acceleration at either end (only where a line hands over) is first ramped to 0
//! at the full jerk (a *head*), or ramped up from 0 at the end (a *tail*). Between them the
//! joint goes from `(x, v0, 0)` to `(y, v1, 0)` by a *core*: a speed change from `v0` to a
//! cruise velocity `vc`, a cruise at `vc`, a speed change to `v1` (each change the
//! jerk-limited one of `scurve.rs`, acceleration 0 before and after; velocities of any sign,
//! so a joint arriving at a point it turns back at can turn at full acceleration beyond it).
//! The shortest core has the cruise velocity where the two changes alone cover the distance,
//! or the speed limit; a longer one a lower cruise velocity, found by a scan and a bisection
//! over `vc`. A joint with speeds at its ends cannot take every duration within its bound
//! (a duration too long to keep moving, too short to stop and go again): then the piece
//! tries a longer duration (`piece.rs`).
//!
//! Every profile keeps the joint within a *window* of positions (the box between the piece's
//! two positions widened by the overshoot allowed, within the joint's range); a profile that
//! would swing further out is not taken.

use std::cell::Cell;

use arrayvec::ArrayVec;

use super::profile::{JointProfile, advance};
use crate::plan::scurve::{ProfileLimits, State, change};

/// Bisection steps: a cruise velocity to 1e-14 of the speed limit.
const BISECTION_STEPS: usize = 44;

/// Relative rounding accepted where a distance or a duration is met exactly.
const ROUNDING: f64 = 1e-12;

/// How many cruise velocities are scanned: 16 shares of the limit from 1 down by 1/16, 40
/// halvings from there towards 0 (where long durations are), 0, and the same below 0.
const GRID: usize = 2 * (16 + 40) + 1;

/// The cruise velocities scanned, from the speed limit `limit` down to minus it.
fn cruise_grid(limit: f64) -> ArrayVec<f64, GRID> {
    let shares: ArrayVec<f64, 56> = (0..16)
        .map(|k| 1.0 - f64::from(k) / 16.0)
        .chain((1..=40).map(|m| 0.5_f64.powi(m) / 16.0))
        .collect();
    shares
        .iter()
        .copied()
        .chain(std::iter::once(0.0))
        .chain(shares.iter().rev().map(|u| -u))
        .map(|u| u * limit)
        .collect()
}

/// The middle of a piece: from `(x, v0, 0)` to `(y, v1, 0)`, velocities signed.
#[derive(Clone, Copy, Debug)]
struct Core {
    distance: f64,
    v0: f64,
    v1: f64,
    /// The shortest duration's cruise velocity, and the duration.
    best: f64,
    shortest: f64,
    limits: ProfileLimits,
}

impl Core {
    fn slack(&self) -> f64 {
        ROUNDING * self.distance.abs().max(1.0)
    }

    /// The distance the two speed changes through `vc` cover.
    fn through(&self, vc: f64) -> f64 {
        let l = &self.limits;
        0.5 * (self.v0 + vc) * change((vc - self.v0).abs(), l).0
            + 0.5 * (vc + self.v1) * change((self.v1 - vc).abs(), l).0
    }

    /// The time of the two speed changes through `vc`.
    fn changes(&self, vc: f64) -> f64 {
        let l = &self.limits;
        change((vc - self.v0).abs(), l).0 + change((self.v1 - vc).abs(), l).0
    }

    /// The cruise time at `vc` for the rest of the distance, or `None` when the rest is the
    /// other way.
    fn cruise(&self, vc: f64) -> Option<f64> {
        let rest = self.distance - self.through(vc);
        if rest.abs() <= self.slack() {
            Some(0.0)
        } else if vc != 0.0 && rest / vc > 0.0 {
            Some(rest / vc)
        } else {
            None
        }
    }

    /// The duration with cruise velocity `vc`.
    fn time_at(&self, vc: f64) -> Option<f64> {
        Some(self.changes(vc) + self.cruise(vc)?)
    }

    /// The seven phases `(duration, jerk)` with cruise velocity `vc` for `cruise` s.
    fn phases(&self, vc: f64, cruise: f64) -> [(f64, f64); 7] {
        let [u1, u2, u3] = speed_change(self.v0, vc, &self.limits);
        let [d1, d2, d3] = speed_change(vc, self.v1, &self.limits);
        [u1, u2, u3, (cruise, 0.0), d1, d2, d3]
    }

    /// Whether the joint moves one way only with cruise velocity `vc` (then it stays between
    /// its ends).
    fn monotone(&self, vc: f64) -> bool {
        let s = if self.distance == 0.0 {
            vc.signum()
        } else {
            self.distance.signum()
        };
        self.v0 * s >= 0.0 && self.v1 * s >= 0.0 && vc * s >= 0.0
    }
}

/// The three phases `(duration, jerk)` of a velocity change from `from` to `to`
/// (acceleration 0 before and after).
fn speed_change(from: f64, to: f64, limits: &ProfileLimits) -> [(f64, f64); 3] {
    let (_, tj, tc) = change((to - from).abs(), limits);
    let jerk = (to - from).signum() * limits.j;
    [(tj, jerk), (tc, 0.0), (tj, -jerk)]
}

/// A joint over one piece, ready to be timed.
#[derive(Clone, Debug)]
pub(super) struct OneJoint {
    from: State,
    to: State,
    limits: ProfileLimits,
    /// The positions the joint may take, `(lowest, highest)`.
    window: (f64, f64),
    /// The ramp of the start acceleration to 0, `(duration, jerk)`.
    head: (f64, f64),
    /// The ramp from 0 to the end acceleration.
    tail: (f64, f64),
    core: Core,
    /// The scanned cruise velocities with the core's duration at each (`None` where the rest
    /// of the distance is the other way).
    scan: ArrayVec<(f64, Option<f64>), GRID>,
    /// The last duration [`OneJoint::fits`] was asked about, and its answer: a piece asks its
    /// joints about the same duration again and again while another joint is re-timed.
    asked: Cell<Option<(f64, bool)>>,
}

impl OneJoint {
    /// The joint from `from` to `to` (positions, velocities, accelerations) under `limits`,
    /// within the positions of `window`. `None` when it cannot.
    pub(super) fn new(
        from: &State,
        to: &State,
        limits: &ProfileLimits,
        window: (f64, f64),
    ) -> Option<OneJoint> {
        let top = limits.v * (1.0 + ROUNDING);
        let top_a = limits.a * (1.0 + ROUNDING);
        if from.v.abs() > top || to.v.abs() > top || from.a.abs() > top_a || to.a.abs() > top_a {
            return None;
        }
        let j = limits.j;
        let head = (from.a.abs() / j, -from.a.signum() * j);
        let after_head = advance(&State { j: head.1, ..*from }, head.0);
        let tail = (to.a.abs() / j, to.a.signum() * j);
        let (tau, jerk) = tail;
        let v = to.v - to.a * to.a.abs() / (2.0 * j);
        let y = to.s - v * tau - jerk * tau * tau * tau / 6.0;
        if after_head.v.abs() > top || v.abs() > top {
            return None;
        }
        let mut joint = OneJoint {
            from: *from,
            to: *to,
            limits: *limits,
            window,
            head,
            tail,
            core: Core {
                distance: y - after_head.s,
                v0: after_head.v.clamp(-limits.v, limits.v),
                v1: v.clamp(-limits.v, limits.v),
                best: 0.0,
                shortest: f64::INFINITY,
                limits: *limits,
            },
            scan: ArrayVec::new(),
            asked: Cell::new(None),
        };
        let core = joint.core;
        joint.scan = cruise_grid(limits.v)
            .into_iter()
            .map(|vc| (vc, core.time_at(vc)))
            .collect();
        let (best, shortest) = joint.fastest()?;
        (joint.core.best, joint.core.shortest) = (best, shortest);
        Some(joint)
    }

    /// The fastest core within the bound: the cruise velocity and the core's duration. The
    /// candidates are the speed limits either way and the velocities where the two changes
    /// alone cover the distance (bisected between scanned velocities).
    fn fastest(&self) -> Option<(f64, f64)> {
        let core = &self.core;
        let best = Cell::new(None::<(f64, f64)>);
        let consider = |vc: f64| {
            if let Some(t) = core.time_at(vc)
                && best.get().is_none_or(|b| t < b.1)
                && self.within_bound(vc)
            {
                best.set(Some((vc, t)));
            }
        };
        let mut previous: Option<(f64, f64)> = None;
        for &(vc, _) in &self.scan {
            let gap = core.through(vc) - core.distance;
            if let Some((above, gap_above)) = previous
                && gap_above.signum() != gap.signum()
            {
                let (mut hi, mut lo) = (above, vc);
                for _ in 0..BISECTION_STEPS {
                    let mid = 0.5 * (hi + lo);
                    if (core.through(mid) - core.distance).signum() == gap_above.signum() {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                consider(hi);
                consider(lo);
            }
            previous = Some((vc, gap));
        }
        consider(core.limits.v);
        consider(-core.limits.v);
        consider(0.0);
        if best.get().is_none() {
            // Nothing at the candidates within the bound: the fastest scanned velocity that is.
            for &(vc, _) in &self.scan {
                consider(vc);
            }
        }
        best.get()
    }

    /// Whether the profile with cruise velocity `vc` stays within the window.
    fn within_bound(&self, vc: f64) -> bool {
        let plain = self.head.0 == 0.0 && self.tail.0 == 0.0;
        let (lowest, highest) = self.window;
        let inside = |p: f64| p >= lowest && p <= highest;
        let unbounded = lowest == f64::NEG_INFINITY && highest == f64::INFINITY;
        if unbounded
            || (plain && self.core.monotone(vc) && inside(self.from.s) && inside(self.to.s))
        {
            return true;
        }
        let Some(cruise) = self.core.cruise(vc) else {
            return false;
        };
        let profile = self.build(vc, cruise);
        let (low, _, high, _) = profile.extremes();
        let slack = ROUNDING * (self.to.s - self.from.s).abs().max(1.0);
        low >= lowest - slack && high <= highest + slack
    }

    /// The shortest time over the piece.
    pub(super) fn shortest(&self) -> f64 {
        self.head.0 + self.core.shortest + self.tail.0
    }

    /// The cruise velocity and cruise time for exactly `t` over the piece, within the bound.
    fn timed(&self, t: f64) -> Option<(f64, f64)> {
        let core = &self.core;
        let t_core = t - self.head.0 - self.tail.0;
        let tolerance = ROUNDING * t.max(1.0);
        if t_core < core.shortest - tolerance {
            return None;
        }
        if t_core <= core.shortest + tolerance {
            return Some((core.best, core.cruise(core.best)?));
        }
        let cruise_for = |vc: f64| (t_core - core.changes(vc)).max(0.0);
        let mut previous: Option<(f64, f64)> = None;
        for &(vc, here) in &self.scan {
            let Some(here) = here else {
                previous = None;
                continue;
            };
            if let Some((other, there)) = previous
                && (there - t_core).signum() != (here - t_core).signum()
                && let Some(found) = self.bisect(other, vc, there < t_core, t_core)
                && self.within_bound(found)
            {
                return Some((found, cruise_for(found)));
            }
            previous = Some((vc, here));
        }
        // Stop, wait, go: where the two changes through rest cover the distance exactly (a
        // joint that does not move, above all).
        (core.cruise(0.0).is_some()
            && core.changes(0.0) <= t_core + tolerance
            && self.within_bound(0.0))
        .then(|| (0.0, cruise_for(0.0)))
    }

    /// The cruise velocity between `a` and `b` (one faster than `t`: `a` if `a_short`) at
    /// which the core takes `t`.
    fn bisect(&self, mut a: f64, mut b: f64, a_short: bool, t: f64) -> Option<f64> {
        if !a_short {
            std::mem::swap(&mut a, &mut b);
        }
        for _ in 0..BISECTION_STEPS {
            let mid = 0.5 * (a + b);
            if self.core.time_at(mid)? <= t {
                a = mid;
            } else {
                b = mid;
            }
        }
        Some(a)
    }

    /// Durations over the piece the joint can take, as the scan of cruise velocities sees them:
    /// between the durations at neighbouring scanned velocities, from the shortest, and any
    /// longer one where it can stop and wait. A guide for `piece.rs`, which confirms with
    /// [`OneJoint::fits`].
    pub(super) fn durations(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let fixed = self.head.0 + self.tail.0;
        let pairs = self
            .scan
            .windows(2)
            .filter_map(move |w| match (w[0].1, w[1].1) {
                (Some(a), Some(b)) => Some((a.min(b) + fixed, a.max(b) + fixed)),
                _ => None,
            });
        let hold = self
            .core
            .cruise(0.0)
            .map(|_| (self.core.changes(0.0) + fixed, f64::INFINITY));
        std::iter::once((self.shortest(), self.shortest()))
            .chain(hold)
            .chain(pairs)
    }

    /// Whether the joint can take exactly `t` over the piece.
    pub(super) fn fits(&self, t: f64) -> bool {
        if let Some((asked, answer)) = self.asked.get()
            && asked.to_bits() == t.to_bits()
        {
            return answer;
        }
        let answer = self.timed(t).is_some();
        self.asked.set(Some((t, answer)));
        answer
    }

    fn build(&self, vc: f64, cruise: f64) -> JointProfile {
        let mut spec = ArrayVec::<(f64, f64), 9>::new();
        spec.push(self.head);
        spec.extend(self.core.phases(vc, cruise));
        spec.push(self.tail);
        JointProfile::new(self.from, &spec, self.to)
    }

    /// The joint's profile taking exactly `t`, or `None` if it cannot.
    pub(super) fn profile(&self, t: f64) -> Option<JointProfile> {
        let (vc, cruise) = self.timed(t)?;
        let profile = self.build(vc, cruise);
        // The phases must arrive where the piece ends; anything else is no profile.
        let end = profile.integrated_end();
        let l = &self.limits;
        let scale = (self.to.s - self.from.s).abs().max(1.0);
        let arrives = (end.s - self.to.s).abs() <= 1e-9 * scale
            && (end.v - self.to.v).abs() <= 1e-9 * l.v.max(1.0)
            && (end.a - self.to.a).abs() <= 1e-9 * l.a.max(1.0)
            && (profile.duration() - t).abs() <= 1e-9 * t.max(1.0);
        arrives.then_some(profile)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: ProfileLimits = ProfileLimits {
        v: 2.0,
        a: 4.0,
        j: 30.0,
    };

    const ANYWHERE: (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);

    fn boxed(from: &State, to: &State) -> (f64, f64) {
        (from.s.min(to.s), from.s.max(to.s))
    }

    fn state(s: f64, v: f64, a: f64) -> State {
        State { s, v, a, j: 0.0 }
    }

    /// Every sample within the limits, and the profile continuous and on its ends.
    fn check(p: &JointProfile, from: &State, to: &State, low: f64, high: f64) {
        let n = 2000;
        let mut last = p.sample(0.0);
        assert!((last.s - from.s).abs() < 1e-12 && (last.v - from.v).abs() < 1e-12);
        let dt = p.duration() / f64::from(n);
        for k in 1..=n {
            let s = p.sample(dt * f64::from(k));
            assert!(s.v.abs() <= L.v * (1.0 + 1e-9), "{s:?}");
            assert!(s.a.abs() <= L.a * (1.0 + 1e-9), "{s:?}");
            assert!(s.j.abs() <= L.j * (1.0 + 1e-9), "{s:?}");
            assert!(
                s.s >= low - 1e-9 && s.s <= high + 1e-9,
                "{s:?} outside {low}..{high}"
            );
            assert!((s.v - last.v).abs() <= L.a * dt * 1.001 + 1e-12);
            last = s;
        }
        let end = p.sample(p.duration());
        assert!((end.s - to.s).abs() < 1e-12 && (end.v - to.v).abs() < 1e-12);
    }

    #[test]
    fn shortest_from_rest_to_rest_is_the_s_curve() {
        for d in [0.01, 0.3, 1.0, 5.0] {
            let (from, to) = (state(0.0, 0.0, 0.0), state(d, 0.0, 0.0));
            let joint = OneJoint::new(&from, &to, &L, boxed(&from, &to)).expect("feasible");
            let optimal = crate::plan::scurve::SCurve::rest_to_rest(d, &L).duration();
            assert!((joint.shortest() - optimal).abs() < 1e-12 * optimal.max(1.0));
        }
    }

    #[test]
    fn every_longer_duration_fits_from_rest_and_stays_between_the_points() {
        let (from, to) = (state(1.0, 0.0, 0.0), state(-0.5, 0.0, 0.0));
        let joint = OneJoint::new(&from, &to, &L, boxed(&from, &to)).expect("feasible");
        for stretch in [1.0, 1.001, 1.3, 2.0, 10.0, 1000.0] {
            let t = joint.shortest() * stretch;
            let p = joint.profile(t).expect("stretches");
            assert!((p.duration() - t).abs() < 1e-9 * t);
            check(&p, &from, &to, -0.5, 1.0);
        }
    }

    #[test]
    fn a_joint_that_does_not_move_holds_for_any_duration() {
        let here = state(0.4, 0.0, 0.0);
        let joint = OneJoint::new(&here, &here, &L, boxed(&here, &here)).expect("feasible");
        assert!(joint.shortest().abs() < 1e-12);
        for t in [1e-3, 0.5, 30.0] {
            let p = joint.profile(t).expect("holds");
            check(&p, &here, &here, 0.4, 0.4);
        }
    }

    #[test]
    fn a_joint_turning_back_passes_its_point_within_the_window_only() {
        // Arriving at 1.0 moving up, going back down to 0: it turns beyond 1.0.
        let (from, to) = (state(1.0, 1.0, 0.0), state(0.0, 0.0, 0.0));
        assert!(OneJoint::new(&from, &to, &L, boxed(&from, &to)).is_none());
        let joint = OneJoint::new(&from, &to, &L, (0.0, 1.3)).expect("feasible");
        for stretch in [1.0, 1.5, 4.0] {
            let p = joint.profile(joint.shortest() * stretch).expect("profile");
            check(&p, &from, &to, 0.0, 1.3);
            assert!(p.extremes().2 > 1.0);
        }
    }

    #[test]
    fn passing_speeds_are_met_and_stretched() {
        let (from, to) = (state(0.0, 1.0, 0.0), state(2.0, 1.5, 0.0));
        let joint = OneJoint::new(&from, &to, &L, boxed(&from, &to)).expect("feasible");
        let p = joint.profile(joint.shortest()).expect("the shortest");
        check(&p, &from, &to, 0.0, 2.0);
        let longer = joint.profile(joint.shortest() * 1.5).expect("a longer one");
        check(&longer, &from, &to, 0.0, 2.0);
    }

    #[test]
    fn a_handed_over_acceleration_is_ramped_and_a_wrong_way_speed_stopped() {
        // Moving away from the target, accelerating: ramp, stop, come back.
        let (from, to) = (state(0.0, -0.5, 1.0), state(1.0, 0.0, 0.0));
        assert!(OneJoint::new(&from, &to, &L, boxed(&from, &to)).is_none());
        let joint = OneJoint::new(&from, &to, &L, ANYWHERE).expect("feasible");
        let p = joint.profile(joint.shortest() * 1.2).expect("profile");
        check(&p, &from, &to, -1.0, 1.0);
        // Into a line: ending with a speed and an acceleration.
        let to = state(1.0, 0.8, -2.0);
        let joint = OneJoint::new(&state(0.0, 0.0, 0.0), &to, &L, ANYWHERE).expect("feasible");
        let p = joint.profile(joint.shortest()).expect("profile");
        check(&p, &state(0.0, 0.0, 0.0), &to, -0.5, 1.5);
        assert!((p.sample(p.duration()).a - to.a).abs() < 1e-12);
        assert!((p.integrated_end().a - to.a).abs() < 1e-9);
    }
}
