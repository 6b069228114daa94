//! The 1-D jerk-limited motion profile ("double S"): from position 0 to a distance `D >= 0`,
//! from speed `v0` to speed `v1` (both `>= 0`, acceleration 0 at both ends), under a speed,
//! acceleration and jerk limit, in the shortest time.
//!
//! Up to seven phases of constant jerk: accelerate from `v0` to a peak speed `vp` (jerk up,
//! constant acceleration, jerk down), cruise at `vp`, decelerate to `v1` (mirror image). A speed
//! change of `dv` takes `dv / A + A / J` when it reaches the acceleration limit `A`
//! (`dv >= A^2 / J`), else `2 sqrt(dv / J)`, and covers `(v_from + v_to) / 2` times that. The
//! peak speed is the limit when the distance allows, else the root of `d(vp) = D`, found by
//! bisection (`d` increases with `vp`). This is the time-optimal profile for these boundary
//! conditions (Biagiotti & Melchiorri, *Trajectory Planning for Automatic Machines and Robots*,
//! 3.4).

/// Speed, acceleration and jerk limits of a profile (all positive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileLimits {
    /// Largest speed.
    pub v: f64,
    /// Largest acceleration (absolute).
    pub a: f64,
    /// Largest jerk (absolute).
    pub j: f64,
}

/// Position, speed, acceleration and jerk at one time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct State {
    /// Position.
    pub s: f64,
    /// Speed.
    pub v: f64,
    /// Acceleration.
    pub a: f64,
    /// Jerk.
    pub j: f64,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Phase {
    start: f64,
    duration: f64,
    jerk: f64,
    at_start: State,
}

/// A planned profile, possibly stretched in time (see [`SCurve::stretched`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SCurve {
    phases: [Phase; 7],
    /// Duration before stretching.
    base_duration: f64,
    distance: f64,
    /// Time stretch factor (1 for the time-optimal profile).
    stretch: f64,
    end: State,
}

/// Bisection steps for the peak speed and for boundary speeds: enough for 1e-15 relative.
const BISECTION_STEPS: usize = 80;

/// Time and the jerk and constant-acceleration phase durations of a speed change of `dv`
/// (acceleration 0 before and after): `(total, jerk phase, constant phase)`.
pub(crate) fn change(dv: f64, limits: &ProfileLimits) -> (f64, f64, f64) {
    if dv <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    let (a, j) = (limits.a, limits.j);
    if dv * j >= a * a {
        let tj = a / j;
        let tc = dv / a - tj;
        (2.0 * tj + tc, tj, tc)
    } else {
        let tj = (dv / j).sqrt();
        (2.0 * tj, tj, 0.0)
    }
}

/// Distance covered while changing speed between `from` and `to` (either direction).
pub(crate) fn change_distance(from: f64, to: f64, limits: &ProfileLimits) -> f64 {
    0.5 * (from + to) * change((to - from).abs(), limits).0
}

impl SCurve {
    /// The time-optimal profile over `distance` from speed `v0` to `v1`, or `None` when the
    /// speeds cannot be changed within the distance (the caller must lower one of them; see
    /// [`SCurve::max_speed_change`]). Speeds above the limit are clamped to it.
    pub fn plan(distance: f64, v0: f64, v1: f64, limits: &ProfileLimits) -> Option<SCurve> {
        let distance = distance.max(0.0);
        let v0 = v0.clamp(0.0, limits.v);
        let v1 = v1.clamp(0.0, limits.v);
        let through = |vp: f64| change_distance(v0, vp, limits) + change_distance(vp, v1, limits);
        let low = v0.max(v1);
        let slack = 1e-9 * distance.max(1.0);
        if through(low) > distance + slack {
            return None;
        }
        let (peak, cruise) = if through(limits.v) <= distance {
            (limits.v, (distance - through(limits.v)) / limits.v)
        } else {
            let (mut lo, mut hi) = (low, limits.v);
            for _ in 0..BISECTION_STEPS {
                let mid = 0.5 * (lo + hi);
                if through(mid) > distance {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            (lo, 0.0)
        };
        let (_, tj1, tc1) = change(peak - v0, limits);
        let (_, tj2, tc2) = change(peak - v1, limits);
        let j = limits.j;
        let spec = [
            (tj1, j),
            (tc1, 0.0),
            (tj1, -j),
            (cruise.max(0.0), 0.0),
            (tj2, -j),
            (tc2, 0.0),
            (tj2, j),
        ];
        let mut phases = [Phase::default(); 7];
        let mut state = State {
            s: 0.0,
            v: v0,
            a: 0.0,
            j: 0.0,
        };
        let mut t = 0.0;
        for (phase, (duration, jerk)) in phases.iter_mut().zip(spec) {
            *phase = Phase {
                start: t,
                duration,
                jerk,
                at_start: State { j: jerk, ..state },
            };
            state = advance(&phase.at_start, duration);
            t += duration;
        }
        // Limits too small for floating point (1e-50 deg/s^2) make the phases vanish: a
        // profile that does not cover its distance is no profile.
        if !t.is_finite() || (state.s - distance).abs() > 1e-6 * distance.max(1.0) {
            return None;
        }
        Some(SCurve {
            phases,
            base_duration: t,
            distance,
            stretch: 1.0,
            end: State {
                s: distance,
                v: v1,
                a: 0.0,
                j: 0.0,
            },
        })
    }

    /// The time-optimal rest-to-rest profile over `distance` (always feasible).
    pub fn rest_to_rest(distance: f64, limits: &ProfileLimits) -> SCurve {
        match SCurve::plan(distance, 0.0, 0.0, limits) {
            Some(p) => p,
            // From rest to rest the lowest peak speed is 0, which covers no distance, so the
            // bisection finds the peak whenever the limits are numbers that can be worked with.
            None if distance <= 0.0 => SCurve::still(),
            // Limits so small that the arithmetic gives up (1e-50 deg/s^2): a profile that
            // never arrives, which the planner refuses as too long.
            None => SCurve {
                base_duration: f64::INFINITY,
                distance,
                ..SCurve::still()
            },
        }
    }

    /// A profile that does not move and takes no time.
    pub fn still() -> SCurve {
        SCurve {
            phases: [Phase::default(); 7],
            base_duration: 0.0,
            distance: 0.0,
            stretch: 1.0,
            end: State::default(),
        }
    }

    /// The highest speed `v` such that a profile over `distance` can change between `v` and
    /// `other` (decelerating to it, or accelerating from it), capped at the limit.
    pub fn max_speed_change(distance: f64, other: f64, limits: &ProfileLimits) -> f64 {
        let other = other.clamp(0.0, limits.v);
        if change_distance(other, limits.v, limits) <= distance {
            return limits.v;
        }
        let (mut lo, mut hi) = (other, limits.v);
        for _ in 0..BISECTION_STEPS {
            let mid = 0.5 * (lo + hi);
            if change_distance(other, mid, limits) > distance {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        lo
    }

    /// The same motion `factor` (>= 1) times slower: speed, acceleration and jerk scale by
    /// `1/factor`, `1/factor^2` and `1/factor^3`, so every limit still holds.
    #[must_use]
    pub fn stretched(mut self, factor: f64) -> SCurve {
        self.stretch *= factor.max(1.0);
        self.end.v /= factor.max(1.0);
        self
    }

    /// Duration, s.
    pub fn duration(&self) -> f64 {
        self.base_duration * self.stretch
    }

    /// Distance covered.
    pub fn distance(&self) -> f64 {
        self.distance
    }

    /// Speed at the start.
    pub fn start_speed(&self) -> f64 {
        self.phases[0].at_start.v / self.stretch
    }

    /// Speed at the end.
    pub fn end_speed(&self) -> f64 {
        self.end.v
    }

    /// Position, speed, acceleration and jerk at time `t` (clamped to the profile).
    pub fn sample(&self, t: f64) -> State {
        let k = self.stretch;
        let tau = (t / k).clamp(0.0, self.base_duration);
        if tau >= self.base_duration {
            return self.end;
        }
        let phase = self
            .phases
            .iter()
            .rev()
            .find(|p| p.duration > 0.0 && tau >= p.start)
            .unwrap_or(&self.phases[0]);
        let s = advance(&phase.at_start, tau - phase.start);
        State {
            s: s.s,
            v: s.v / k,
            a: s.a / (k * k),
            j: phase.jerk / (k * k * k),
        }
    }
}

/// The state `dt` after `from`, under constant jerk `from.j`.
fn advance(from: &State, dt: f64) -> State {
    let j = from.j;
    State {
        s: from.s + from.v * dt + 0.5 * from.a * dt * dt + j * dt * dt * dt / 6.0,
        v: from.v + from.a * dt + 0.5 * j * dt * dt,
        a: from.a + j * dt,
        j,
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

    fn check_profile(p: &SCurve, limits: &ProfileLimits) {
        let n = 4000;
        for k in 0..=n {
            let st = p.sample(p.duration() * f64::from(k) / f64::from(n));
            assert!(st.v <= limits.v * (1.0 + 1e-9) && st.v >= -1e-9, "{st:?}");
            assert!(st.a.abs() <= limits.a * (1.0 + 1e-9), "{st:?}");
            assert!(st.j.abs() <= limits.j * (1.0 + 1e-9), "{st:?}");
        }
        let end = p.sample(p.duration());
        assert!((end.s - p.distance()).abs() < 1e-9);
    }

    #[test]
    fn ends_where_it_should_within_every_limit() {
        for &d in &[0.0, 1e-6, 0.01, 0.3, 1.0, 5.0, 40.0] {
            for &(v0, v1) in &[(0.0, 0.0), (1.0, 0.0), (0.0, 1.5), (2.0, 2.0), (0.5, 1.9)] {
                if let Some(p) = SCurve::plan(d, v0, v1, &L) {
                    check_profile(&p, &L);
                    assert!((p.start_speed() - v0).abs() < 1e-12);
                    assert!((p.sample(p.duration()).v - v1).abs() < 1e-12);
                    // Every position is reached in order.
                    let mid = p.sample(0.5 * p.duration()).s;
                    assert!((-1e-12..=d + 1e-12).contains(&mid));
                } else {
                    // Infeasible only when the speed change needs more room than there is.
                    assert!(change_distance(v0, v1, &L) > d);
                }
            }
        }
    }

    #[test]
    fn positions_are_continuous_between_phases() {
        let p = SCurve::plan(3.0, 0.3, 0.8, &L).expect("feasible");
        let mut last = p.sample(0.0);
        let n = 100_000;
        for k in 1..=n {
            let st = p.sample(p.duration() * f64::from(k) / f64::from(n));
            let dt = p.duration() / f64::from(n);
            assert!((st.s - last.s - last.v * dt).abs() < 10.0 * dt * dt * L.a);
            assert!((st.v - last.v).abs() < 2.0 * dt * L.a);
            assert!((st.a - last.a).abs() < 2.0 * dt * L.j);
            last = st;
        }
    }

    #[test]
    fn limits_too_small_to_compute_give_no_profile() {
        let tiny = ProfileLimits {
            v: 1.0,
            a: 1e-52,
            j: 30.0,
        };
        assert!(SCurve::plan(1.0, 0.0, 0.0, &tiny).is_none());
        assert!(SCurve::rest_to_rest(1.0, &tiny).duration().is_infinite());
        assert!(SCurve::rest_to_rest(0.0, &tiny).duration().abs() < 1e-300);
    }

    #[test]
    fn max_speed_change_is_the_feasibility_boundary() {
        let v = SCurve::max_speed_change(0.2, 0.0, &L);
        assert!(SCurve::plan(0.2, v, 0.0, &L).is_some());
        assert!(SCurve::plan(0.2, v * 1.001, 0.0, &L).is_none());
    }

    #[test]
    fn stretching_keeps_the_path_and_lowers_the_rates() {
        let p = SCurve::rest_to_rest(5.0, &L);
        let q = p.stretched(2.0);
        assert!((q.duration() - 2.0 * p.duration()).abs() < 1e-12);
        let (a, b) = (p.sample(0.3 * p.duration()), q.sample(0.6 * p.duration()));
        assert!((a.s - b.s).abs() < 1e-12 && (a.v - 2.0 * b.v).abs() < 1e-12);
        assert!((a.a - 4.0 * b.a).abs() < 1e-12);
    }
}
