//! The time-optimal speed along a line without a jerk limit, in the phase plane: `x = u-dot^2`
//! on an even grid of the path parameter `u`, the path acceleration `u-ddot` constant between
//! grid points (so `x` is linear there, `x' = 2 u-ddot`).
//!
//! At every grid point each joint `i` must keep `|q'_i| u-dot <= v_i` and
//! `|q''_i x + q'_i u-ddot| <= a_i` (the constraint is checked at the start of each interval
//! with the interval's acceleration, as TOPP-RA does), the tool its linear speed and
//! acceleration, `|q'''_i| u-dot^3` at most a share of the joint's jerk (half: the rest is
//! left for the other terms of the joint jerk, see [`super::jerk`]), and `|3 q''_i u-dot
//! u-ddot|` at most another share (which bounds `u-ddot` the more, the faster the path goes). For a given `x` the
//! feasible `u-ddot` is an interval; the largest `x` for which it is not empty is the maximum
//! velocity curve.
//! A backward pass finds the largest `x` at each point from which the end can still be
//! reached (the controllable set, an interval from 0 because the lower bound of `u-ddot` is
//! convex in `x`), and a forward pass accelerates at the most the joints allow within it.
//! This is the time-optimal profile on the grid (Pham, *A new approach to time-optimal path
//! parameterization based on reachability analysis*, 2018).

use crate::robot::{DOF, Joints};

/// Bisection steps for the largest feasible `x` at a grid point: 1e-15 relative.
const BISECTION_STEPS: usize = 56;

/// Below this `|q'_i|` a joint does not move along the path at this point: only its
/// centripetal term `q''_i x` is bounded.
const STILL_JOINT: f64 = 1e-12;

/// The path's derivatives at one grid point of the profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Rates {
    /// `q'` per unit `u`.
    pub(super) dq: Joints,
    /// `q''`.
    pub(super) ddq: Joints,
    /// `q'''`.
    pub(super) dddq: Joints,
}

/// The limits the phase plane is built under, in `u` units (1/s, 1/s^2) for the tool and in
/// joint units for the joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct PlaneLimits {
    /// Largest `u-dot` from the linear speed.
    pub(super) speed: f64,
    /// Largest `|u-ddot|` from the linear acceleration.
    pub(super) accel: f64,
    /// Per joint: speed, acceleration and jerk.
    pub(super) v: [f64; DOF],
    /// Joint accelerations.
    pub(super) a: [f64; DOF],
    /// Joint jerks.
    pub(super) j: [f64; DOF],
    /// The share of each joint's jerk that the speed's own term `q''' u-dot^3` may take (the
    /// rest is left for the terms of the path's acceleration and jerk).
    pub(super) speed_jerk: f64,
}

/// A grid point of the profile: where, how fast, and the acceleration to the next point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Knot {
    /// Path parameter.
    pub(super) u: f64,
    /// `u-dot^2`.
    pub(super) x: f64,
    /// `u-ddot` from here to the next knot (0 at the last).
    pub(super) udd: f64,
}

/// The feasible range of `u-ddot` at a point moving at `x`, and its maximum velocity.
struct Point<'r> {
    rates: &'r Rates,
    /// Limits at this point, after the local scale.
    v: [f64; DOF],
    a: [f64; DOF],
    speed: f64,
    accel: f64,
    jerk_speed: f64,
    /// Per joint: the jerk its term `3 q'' u-dot u-ddot` may take (after the local scale).
    jerk_accel: [f64; DOF],
    /// The highest `x` allowed here by other means (a plateau the jerk needs).
    ceiling: f64,
}

impl Point<'_> {
    /// The range of `u-ddot` every constraint allows at `x` (empty when `lo > hi`).
    fn range(&self, x: f64) -> (f64, f64) {
        let (mut lo, mut hi) = (-self.accel, self.accel);
        for i in 0..DOF {
            let (d, dd, a) = (self.rates.dq[i], self.rates.ddq[i], self.a[i]);
            // The term `3 q'' u-dot u-ddot` of the joint's jerk, also of a joint that does not
            // move along the path here.
            let m = 3.0 * dd.abs() * x.sqrt();
            if m > 0.0 && self.jerk_accel[i].is_finite() {
                let b = self.jerk_accel[i] / m;
                lo = lo.max(-b);
                hi = hi.min(b);
            }
            if d.abs() <= STILL_JOINT {
                if dd.abs() * x > a {
                    return (f64::INFINITY, f64::NEG_INFINITY);
                }
                continue;
            }
            let (p, q) = ((-a - dd * x) / d, (a - dd * x) / d);
            lo = lo.max(p.min(q));
            hi = hi.min(p.max(q));
        }
        (lo, hi)
    }

    /// The largest `x` from the speed limits alone.
    fn speed_cap(&self) -> f64 {
        let mut cap = self.speed.min(self.jerk_speed);
        for i in 0..DOF {
            let d = self.rates.dq[i].abs();
            if d > 0.0 {
                cap = cap.min(self.v[i] / d);
            }
        }
        (cap * cap).min(self.ceiling)
    }

    /// The largest `x <= cap` with `ok(x)`, where the `x` that are ok form an interval from 0.
    fn largest(cap: f64, ok: impl Fn(f64) -> bool) -> f64 {
        if ok(cap) {
            return cap;
        }
        let (mut lo, mut hi) = (0.0, cap);
        for _ in 0..BISECTION_STEPS {
            let mid = 0.5 * (lo + hi);
            if ok(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// The time-optimal knots on the grid `u0 + k (u1 - u0) / n` (`rates` has `n + 1` entries),
/// from `u-dot` at most `entry` to at most `exit`, with each point's joint limits scaled by its
/// `scale` (speed by `s`, acceleration by `s^2`, jerk by `s^3`, as a local slow-down in time
/// would), its joint accelerations further by its `accel` share, `x` at most its `ceiling`,
/// and the term `3 q'' u-dot u-ddot` of each joint's jerk at most its `accel_jerk` share of
/// the joint's jerk limit (infinite: unbounded). Returns the knots; the first and last `x` are the
/// entry and exit actually used, which may be lower than asked.
pub(super) fn optimal(
    (u0, u1): (f64, f64),
    rates: &[Rates],
    (scale, accel, ceiling, accel_jerk): (&[f64], &[f64], &[f64], &[f64]),
    limits: &PlaneLimits,
    entry: f64,
    exit: f64,
) -> Vec<Knot> {
    let n = rates.len().saturating_sub(1).max(1);
    let step = (u1 - u0) / n as f64;
    let points: Vec<Point<'_>> = rates
        .iter()
        .zip(scale.iter().zip(accel).zip(ceiling).zip(accel_jerk))
        .map(|(r, (((&s, &share), &ceiling), &accel_jerk))| {
            let mut jerk_speed = f64::INFINITY;
            for i in 0..DOF {
                let d3 = r.dddq[i].abs();
                if d3 > 0.0 {
                    jerk_speed =
                        jerk_speed.min((limits.speed_jerk * limits.j[i] * s * s * s / d3).cbrt());
                }
            }
            Point {
                rates: r,
                v: limits.v.map(|v| v * s),
                a: limits.a.map(|a| a * s * s * share),
                speed: limits.speed,
                accel: limits.accel,
                jerk_speed,
                jerk_accel: limits.j.map(|j| accel_jerk * j * s * s * s),
                ceiling,
            }
        })
        .collect();
    let last = points.len() - 1;
    // The maximum velocity curve.
    let curve: Vec<f64> = points
        .iter()
        .map(|p| {
            Point::largest(p.speed_cap(), |x| {
                let (lo, hi) = p.range(x);
                lo <= hi
            })
        })
        .collect();
    // Backward: the controllable set at each point.
    let mut top = vec![0.0; points.len()];
    top[last] = curve[last].min(exit * exit);
    for k in (0..last).rev() {
        let next = top[k + 1];
        let p = &points[k];
        top[k] = Point::largest(curve[k], |x| {
            let (lo, hi) = p.range(x);
            lo <= hi && x + 2.0 * step * lo <= next
        });
    }
    // Forward: accelerate at the most the point allows, within the controllable set.
    let mut knots = Vec::with_capacity(points.len());
    let mut x = (entry * entry).min(top[0]);
    for k in 0..last {
        let (_, hi) = points[k].range(x);
        let next = (x + 2.0 * step * hi).min(top[k + 1]).max(0.0);
        knots.push(Knot {
            u: u0 + step * k as f64,
            x,
            udd: (next - x) / (2.0 * step),
        });
        x = next;
    }
    knots.push(Knot { u: u1, x, udd: 0.0 });
    knots
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> PlaneLimits {
        PlaneLimits {
            speed: f64::INFINITY,
            accel: f64::INFINITY,
            v: [2.0; DOF],
            a: [4.0; DOF],
            j: [f64::INFINITY; DOF],
            speed_jerk: 0.5,
        }
    }

    /// One joint moving in proportion to `u` (`q = u`): the profile is the bang-coast-bang one
    /// of a double integrator, which has a closed form.
    #[test]
    fn a_straight_joint_path_gives_the_trapezoid() {
        let mut dq = Joints::zeros();
        dq[0] = 1.0;
        let rates = vec![
            Rates {
                dq,
                ddq: Joints::zeros(),
                dddq: Joints::zeros(),
            };
            2001
        ];
        let knots = optimal(
            (0.0, 1.0),
            &rates,
            (
                &[1.0; 2001],
                &[1.0; 2001],
                &[f64::INFINITY; 2001],
                &[f64::INFINITY; 2001],
            ),
            &limits(),
            0.0,
            0.0,
        );
        // The speed limit (2) is reached after 4 / (2 * 4) = 0.5 of the path: never, for
        // a path of 1; the peak is sqrt(a) = 2 at the middle.
        let peak = knots.iter().map(|k| k.x).fold(0.0, f64::max).sqrt();
        assert!((peak - 2.0).abs() < 1e-9, "{peak}");
        assert!(knots.iter().all(|k| k.udd.abs() <= 4.0 + 1e-9));
        assert!(knots[0].x == 0.0 && knots[knots.len() - 1].x.abs() < 1e-12);
    }

    /// A point where a joint's centripetal term `q'' x` alone reaches its acceleration limit
    /// caps the speed there.
    #[test]
    fn the_centripetal_term_caps_the_speed() {
        let mut dq = Joints::zeros();
        dq[0] = 1.0;
        let mut ddq = Joints::zeros();
        ddq[1] = 16.0;
        let rates = vec![
            Rates {
                dq,
                ddq,
                dddq: Joints::zeros(),
            };
            101
        ];
        let knots = optimal(
            (0.0, 1.0),
            &rates,
            (
                &[1.0; 101],
                &[1.0; 101],
                &[f64::INFINITY; 101],
                &[f64::INFINITY; 101],
            ),
            &limits(),
            0.0,
            0.0,
        );
        let peak = knots.iter().map(|k| k.x).fold(0.0, f64::max);
        // Joint 2 does not move along the path: 16 x <= 4.
        assert!((peak - 0.25).abs() < 1e-9, "{peak}");
    }

    /// A joint that curves along the path (`q''`), its term `3 q'' u-dot u-ddot` bounded to a
    /// share of its jerk: every knot keeps it, which the profile without the bound does not.
    #[test]
    fn the_turning_term_of_the_jerk_bounds_the_acceleration_at_speed() {
        let mut dq = Joints::zeros();
        dq[0] = 1.0;
        let mut ddq = Joints::zeros();
        ddq[1] = 1.0;
        let rates = vec![
            Rates {
                dq,
                ddq,
                dddq: Joints::zeros(),
            };
            201
        ];
        let mut limits = limits();
        limits.j[1] = 10.0;
        let turning = |share: f64| {
            let knots = optimal(
                (0.0, 1.0),
                &rates,
                (
                    &[1.0; 201],
                    &[1.0; 201],
                    &[f64::INFINITY; 201],
                    &[share; 201],
                ),
                &limits,
                0.0,
                0.0,
            );
            // The bound holds at the start of each interval, with the interval's acceleration.
            knots
                .iter()
                .map(|k| 3.0 * k.x.max(0.0).sqrt() * k.udd.abs())
                .fold(0.0, f64::max)
        };
        let bounded = turning(0.8);
        assert!(bounded <= 0.8 * 10.0 * (1.0 + 1e-9), "{bounded}");
        assert!(
            bounded > 0.5 * 8.0,
            "{bounded}: the bound is not what limits it"
        );
        let free = turning(f64::INFINITY);
        assert!(free > 2.0 * 8.0, "{free}");
    }
}
