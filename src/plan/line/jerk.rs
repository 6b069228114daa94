//! The jerk-limited motion along a line: the phase-plane profile ([`super::phase_plane`])
//! averaged over a moving window of `tau` seconds.
//!
//! The phase-plane profile `u(t)` has a constant path acceleration between grid points, so
//! its acceleration jumps. Its moving average `w(t) = (1/tau) int_{t-tau/2}^{t+tau/2} u` has
//! `w-dot = (u(t+h) - u(t-h)) / tau`, `w-ddot = (u-dot(t+h) - u-dot(t-h)) / tau` and
//! `w-dddot = (u-ddot(t+h) - u-ddot(t-h)) / tau` (`h = tau/2`): continuous acceleration,
//! and a path jerk bounded by the largest change of acceleration over the window divided by
//! `tau`. An average of speeds under a constant cap stays under it, so the linear speed and
//! acceleration hold exactly, and a line cruising at its written speed still cruises at it;
//! the joints' limits, which vary along the path, hold up to the curvature of the limit
//! curve over the window, which [`super::timing`] checks by sampling and tightens where
//! needed. The average takes `tau` longer than the profile it smooths.
//!
//! The profile is given a phase of constant speed `h` long at each end (the entry and exit
//! speed, or rest), so that the window at either end sees only constant speed: the averaged
//! motion starts and ends exactly at `u = 0` and `u = 1`, at the entry and exit speeds, with
//! zero path acceleration, which is what joins with other motions read.

use super::phase_plane::Knot;

/// One phase of the profile being averaged: constant path acceleration from `t`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Phase {
    /// Start time, s.
    t: f64,
    /// `u`, `u-dot`, `u-ddot` at the start.
    u: f64,
    ud: f64,
    udd: f64,
    /// `int_0^t u` at the start.
    area: f64,
}

impl Phase {
    /// `u`, `u-dot`, `u-ddot` and `int u` at `dt` after the phase's start.
    fn at(&self, dt: f64) -> (f64, f64, f64, f64) {
        let u = self.u + dt * (self.ud + 0.5 * self.udd * dt);
        let ud = self.ud + self.udd * dt;
        let area = self.area + dt * (self.u + dt * (0.5 * self.ud + self.udd * dt / 6.0));
        (u, ud, self.udd, area)
    }
}

/// The averaged motion: `u`, its rate, acceleration and jerk at any time.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Averaged {
    phases: Vec<Phase>,
    /// The end of the last phase (the profile's duration before stretching), s.
    end: f64,
    /// Window, s.
    tau: f64,
    /// Time stretch (1 as planned; `in D` stretches).
    stretch: f64,
}

/// Path parameter, rate, acceleration and jerk at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Progress {
    /// `u`.
    pub(super) u: f64,
    /// `u-dot`.
    pub(super) ud: f64,
    /// `u-ddot`.
    pub(super) udd: f64,
    /// `u-dddot`.
    pub(super) uddd: f64,
}

impl Averaged {
    /// The average over `tau` of the phase-plane profile through `knots`, which run from
    /// `u = entry * tau / 2` to `1 - exit * tau / 2` (`entry`, `exit`: the rates at the ends;
    /// the constant-speed phases before and after are added here).
    pub(super) fn new(knots: &[Knot], tau: f64) -> Averaged {
        let h = 0.5 * tau;
        let mut phases = Vec::with_capacity(knots.len() + 2);
        let entry = knots.first().map_or(0.0, |k| k.x.max(0.0).sqrt());
        let exit = knots.last().map_or(0.0, |k| k.x.max(0.0).sqrt());
        phases.push(Phase {
            t: 0.0,
            u: 0.0,
            ud: entry,
            udd: 0.0,
            area: 0.0,
        });
        let mut t = h;
        let mut area = 0.5 * entry * h * h;
        for pair in knots.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            let (va, vb) = (a.x.max(0.0).sqrt(), b.x.max(0.0).sqrt());
            let phase = Phase {
                t,
                u: a.u,
                ud: va,
                udd: a.udd,
                area,
            };
            let dt = 2.0 * (b.u - a.u) / (va + vb).max(1e-300);
            area = phase.at(dt).3;
            phases.push(phase);
            t += dt;
        }
        let last_u = knots.last().map_or(0.0, |k| k.u);
        phases.push(Phase {
            t,
            u: last_u,
            ud: exit,
            udd: 0.0,
            area,
        });
        Averaged {
            phases,
            end: t + h,
            tau,
            stretch: 1.0,
        }
    }

    /// The profile being averaged at `t` (any time: constant speed before and after).
    fn raw(&self, t: f64) -> (f64, f64, f64, f64) {
        let index = self.phases.partition_point(|p| p.t <= t).saturating_sub(1);
        let p = &self.phases[index];
        if t < p.t {
            // Before the first phase: the entry speed, backwards.
            let dt = t - p.t;
            return (
                p.u + p.ud * dt,
                p.ud,
                0.0,
                p.area + dt * (p.u + 0.5 * p.ud * dt),
            );
        }
        p.at(t - p.t)
    }

    /// Duration, s.
    pub(super) fn duration(&self) -> f64 {
        self.end * self.stretch
    }

    /// The same motion `factor` (>= 1) times slower.
    pub(super) fn stretch(&mut self, factor: f64) {
        self.stretch *= factor.max(1.0);
    }

    /// Rate at the start.
    pub(super) fn entry_rate(&self) -> f64 {
        self.phases.first().map_or(0.0, |p| p.ud) / self.stretch
    }

    /// Rate at the end.
    pub(super) fn exit_rate(&self) -> f64 {
        self.phases.last().map_or(0.0, |p| p.ud) / self.stretch
    }

    /// Where the averaged profile's window at (stretched) time `t` starts and ends, in `u`.
    pub(super) fn span_at(&self, t: f64) -> (f64, f64) {
        let tau = t / self.stretch;
        let h = 0.5 * self.tau;
        (self.raw(tau - h).0, self.raw(tau + h).0)
    }

    /// `u`, its rate, acceleration and jerk at time `t` (clamped to the motion).
    pub(super) fn at(&self, t: f64) -> Progress {
        let k = self.stretch;
        let tau = t / k;
        if tau <= 0.0 {
            return Progress {
                u: 0.0,
                ud: self.entry_rate(),
                udd: 0.0,
                uddd: 0.0,
            };
        }
        if tau >= self.end {
            return Progress {
                u: 1.0,
                ud: self.exit_rate(),
                udd: 0.0,
                uddd: 0.0,
            };
        }
        let h = 0.5 * self.tau;
        let (u0, v0, a0, i0) = self.raw(tau - h);
        let (u1, v1, a1, i1) = self.raw(tau + h);
        let w = self.tau;
        Progress {
            u: ((i1 - i0) / w).clamp(0.0, 1.0),
            ud: (u1 - u0) / w / k,
            udd: (v1 - v0) / w / (k * k),
            uddd: (a1 - a0) / w / (k * k * k),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// From rest at constant acceleration to a constant speed: the average is the
    /// jerk-limited ramp, `tau` longer, reaching the same speed.
    #[test]
    fn the_average_of_a_ramp_is_the_jerk_limited_ramp() {
        // u-dot from 0 to 1 at u-ddot 2 over u in [0, 0.25], then at 1 up to u = 0.95: the
        // last constant-speed phase covers h = 0.05 at speed 1.
        let tau = 0.1;
        let mut knots: Vec<Knot> = (0..=95)
            .map(|k| {
                let u = f64::from(k) / 100.0;
                Knot {
                    u,
                    x: (4.0 * u).min(1.0),
                    udd: 0.0,
                }
            })
            .collect();
        for k in 0..95 {
            knots[k].udd = (knots[k + 1].x - knots[k].x) / (2.0 * 0.01);
        }
        let avg = Averaged::new(&knots, tau);
        let start = avg.at(0.0);
        assert!(start.u == 0.0 && start.ud == 0.0);
        let end = avg.at(avg.duration());
        assert!((end.u - 1.0).abs() < 1e-12 && (end.ud - 1.0).abs() < 1e-9);
        // Just before the end: the average of constant speed 1.
        let late = avg.at(avg.duration() - 1e-6);
        assert!(
            (late.u - 1.0).abs() < 2e-6 && (late.ud - 1.0).abs() < 1e-9,
            "{late:?}"
        );
        assert!(late.udd.abs() < 1e-9);
        let n = 10_000;
        let mut last = avg.at(0.0);
        for s in 1..=n {
            let t = avg.duration() * f64::from(s) / f64::from(n);
            let p = avg.at(t);
            assert!(p.ud <= 1.0 + 1e-9 && p.udd.abs() <= 2.0 + 1e-9);
            // Jerk at most the acceleration step over the window.
            assert!(p.uddd.abs() <= 2.0 / tau * 1.0001 + 1e-9, "{p:?}");
            assert!(p.u >= last.u - 1e-12);
            last = p;
        }
    }
}
