//! The line's timing: how fast the tool goes along its path ([`super::path`]) so that neither
//! the linear settings nor any joint's velocity or acceleration limit is exceeded anywhere.
//!
//! The path is cut into zones; each zone has a speed cap (the linear speed, every joint's
//! speed limit through `q'`, and a cap from `q''` that leaves half of each joint's acceleration
//! for speeding up) and an acceleration cap (what the joints have left), taken over the zone and
//! its neighbours' grid points. Zone boundary speeds are chosen by a backward and a forward pass
//! (each zone can change between them), and each zone is a jerk-limited [`SCurve`], so the line
//! slows down exactly where the joints need it. The result is then sampled and any zone that
//! still overshoots is tightened and re-planned.

use std::sync::Arc;

use super::path::LinePath;
use crate::plan::scurve::{ProfileLimits, SCurve};
use crate::plan::spline::JointState;
use crate::robot::{DOF, Joints};

/// Fraction of the limits the zone caps use, against variation between grid points.
const ZONE_SAFETY: f64 = 0.97;

/// Grid points per zone (before merging zones with equal caps).
const GRID_PER_ZONE: usize = 10;

/// Re-planning rounds when sampling finds a zone over its limits.
const TIGHTEN_ROUNDS: usize = 12;

/// The limits a line is timed under.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineLimits {
    /// Tool speed along the line, mm/s.
    pub speed: f64,
    /// Tool acceleration along the line, mm/s^2.
    pub accel: f64,
    /// Per joint: speed and acceleration limits (jerk unused).
    pub joints: [ProfileLimits; DOF],
    /// Path jerk per unit of path acceleration (1/s): the ramp the joints' jerk setting implies.
    pub jerk_per_accel: f64,
}

/// One zone of the line, from `u0`, timed by one profile.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Zone {
    u0: f64,
    start: f64,
    profile: SCurve,
}

/// Speed and acceleration caps of a zone, in `u` units.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Caps {
    speed: f64,
    accel: f64,
}

/// A timed line.
#[derive(Clone, Debug)]
pub struct LineProfile {
    /// Shared: a line planned again (other entry or exit speeds) keeps its path.
    path: Arc<LinePath>,
    zones: Vec<Zone>,
    duration: f64,
}

impl LineProfile {
    /// Times `path` under `limits`, entering at most at `entry` and leaving at most at `exit`
    /// (path speeds, see [`LinePath::extent`]; 0 for rest). The speeds it uses may be lower;
    /// read them back with [`LineProfile::entry_speed`] and [`LineProfile::exit_speed`].
    pub fn plan(path: Arc<LinePath>, limits: &LineLimits, entry: f64, exit: f64) -> LineProfile {
        if path.is_still() {
            return LineProfile {
                path,
                zones: Vec::new(),
                duration: 0.0,
            };
        }
        let fine = zone_bounds(path.grid().len() - 1);
        let (bounds, mut caps) = merged(&fine, &zone_caps(&path, limits, &fine));
        // Path speeds to path-parameter speeds.
        let extent = path.extent();
        let per_mm = |speed: f64| {
            if extent > 0.0 {
                speed / extent
            } else if speed > 0.0 {
                f64::INFINITY
            } else {
                0.0
            }
        };
        let mut zones = Vec::new();
        for _ in 0..TIGHTEN_ROUNDS {
            zones = schedule(
                &bounds,
                &caps,
                limits.jerk_per_accel,
                per_mm(entry),
                per_mm(exit),
            );
            let over = overshoot(&path, &zones, limits);
            if over.iter().all(|(v, a)| *v <= 1.0 && *a <= 1.0) {
                break;
            }
            for (cap, (v, a)) in caps.iter_mut().zip(over) {
                if v > 1.0 {
                    cap.speed /= v * 1.01;
                }
                if a > 1.0 {
                    cap.accel /= a * 1.01;
                    cap.speed /= (a * 1.01).sqrt();
                }
            }
        }
        let duration = zones.last().map_or(0.0, |z| z.start + z.profile.duration());
        LineProfile {
            path,
            zones,
            duration,
        }
    }

    /// The same line `factor` (>= 1) times slower (for `in D`).
    #[must_use]
    pub fn stretched(mut self, factor: f64) -> LineProfile {
        let mut t = 0.0;
        for z in &mut self.zones {
            z.profile = z.profile.stretched(factor);
            z.start = t;
            t += z.profile.duration();
        }
        self.duration = t;
        self
    }

    /// Duration, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The path.
    pub fn path(&self) -> &LinePath {
        &self.path
    }

    /// Rate of the path parameter `u` at the start, 1/s.
    pub fn entry_rate(&self) -> f64 {
        self.zones.first().map_or(0.0, |z| z.profile.start_speed())
    }

    /// Rate of the path parameter `u` at the end, 1/s.
    pub fn exit_rate(&self) -> f64 {
        self.zones.last().map_or(0.0, |z| z.profile.end_speed())
    }

    /// Path speed at the start ([`LinePath::extent`] per second): what lines flying into each
    /// other agree on.
    pub fn entry_speed(&self) -> f64 {
        self.entry_rate() * self.path.extent()
    }

    /// Path speed at the end.
    pub fn exit_speed(&self) -> f64 {
        self.exit_rate() * self.path.extent()
    }

    /// Path parameter `u`, its rate and acceleration at time `t`.
    pub fn progress(&self, t: f64) -> (f64, f64, f64) {
        let Some(last) = self.zones.last() else {
            return (1.0, 0.0, 0.0);
        };
        let index = self
            .zones
            .partition_point(|z| z.start <= t)
            .saturating_sub(1);
        let z = self.zones.get(index).unwrap_or(last);
        let s = z.profile.sample(t - z.start);
        (z.u0 + s.s, s.v, s.a)
    }

    /// Joint state at time `t`.
    pub fn sample(&self, t: f64) -> JointState {
        let (u, ud, udd) = self.progress(t);
        if self.zones.is_empty() {
            let q = self.path.grid()[0].q;
            return JointState {
                q,
                qd: Joints::zeros(),
                qdd: Joints::zeros(),
                qddd: Joints::zeros(),
            };
        }
        self.path.state_at(u, ud, udd)
    }
}

/// Grid index ranges of the zones, before merging.
fn zone_bounds(steps: usize) -> Vec<(usize, usize)> {
    let count = (steps / GRID_PER_ZONE).max(1);
    (0..count)
        .map(|z| (z * steps / count, (z + 1) * steps / count))
        .collect()
}

/// Neighbouring zones whose caps agree within this ratio are merged (taking the lower caps), so
/// that speeding up is not interrupted at every zone boundary.
const MERGE_RATIO: f64 = 0.95;

/// Zones merged where their caps agree.
fn merged(bounds: &[(usize, usize)], caps: &[Caps]) -> (Vec<(usize, usize)>, Vec<Caps>) {
    let mut out_bounds: Vec<(usize, usize)> = Vec::new();
    let mut out_caps: Vec<Caps> = Vec::new();
    for (b, c) in bounds.iter().zip(caps) {
        let close = |x: f64, y: f64| x.min(y) >= MERGE_RATIO * x.max(y);
        match (out_bounds.last_mut(), out_caps.last_mut()) {
            (Some(last_b), Some(last_c))
                if close(last_c.speed, c.speed) && close(last_c.accel, c.accel) =>
            {
                last_b.1 = b.1;
                last_c.speed = last_c.speed.min(c.speed);
                last_c.accel = last_c.accel.min(c.accel);
            }
            _ => {
                out_bounds.push(*b);
                out_caps.push(*c);
            }
        }
    }
    (out_bounds, out_caps)
}

/// Speed and acceleration caps per zone (in `u` units), from the grid points of the zone and
/// its neighbours.
fn zone_caps(path: &LinePath, limits: &LineLimits, bounds: &[(usize, usize)]) -> Vec<Caps> {
    let length = path.length();
    let last = path.grid().len() - 1;
    bounds
        .iter()
        .map(|&(a, b)| {
            let points = &path.grid()[a.saturating_sub(1)..=(b + 1).min(last)];
            let linear = if length > 0.0 {
                limits.speed / length
            } else {
                f64::INFINITY
            };
            let mut joints = f64::INFINITY;
            for p in points {
                for (i, l) in limits.joints.iter().enumerate() {
                    if p.dq[i].abs() > 0.0 {
                        joints = joints.min(l.v / p.dq[i].abs());
                    }
                    if p.ddq[i].abs() > 0.0 {
                        joints = joints.min((0.5 * l.a / p.ddq[i].abs()).sqrt());
                    }
                }
            }
            // The safety is for what varies between grid points; the linear cap does not.
            let speed = linear.min(joints * ZONE_SAFETY);
            let mut accel = if length > 0.0 {
                limits.accel / length
            } else {
                f64::INFINITY
            };
            for p in points {
                for (i, l) in limits.joints.iter().enumerate() {
                    if p.dq[i].abs() > 0.0 {
                        let left = l.a * ZONE_SAFETY - p.ddq[i].abs() * speed * speed;
                        accel = accel.min(left.max(0.0) / p.dq[i].abs());
                    }
                }
            }
            Caps { speed, accel }
        })
        .collect()
}

/// Boundary speeds by a backward and a forward pass, then one profile per zone.
fn schedule(
    bounds: &[(usize, usize)],
    caps: &[Caps],
    jerk_per_accel: f64,
    entry: f64,
    exit: f64,
) -> Vec<Zone> {
    let steps = bounds.last().map_or(1, |b| b.1) as f64;
    let limits: Vec<ProfileLimits> = caps
        .iter()
        .map(|c| ProfileLimits {
            v: c.speed,
            a: c.accel.max(1e-12),
            j: (c.accel * jerk_per_accel).max(1e-12),
        })
        .collect();
    let n = bounds.len();
    let mut speeds = vec![0.0; n + 1];
    speeds[0] = entry.min(limits[0].v);
    speeds[n] = exit.min(limits[n - 1].v);
    for k in 1..n {
        speeds[k] = limits[k - 1].v.min(limits[k].v);
    }
    let distance = |k: usize| (bounds[k].1 - bounds[k].0) as f64 / steps;
    for k in (0..n).rev() {
        speeds[k] = speeds[k].min(SCurve::max_speed_change(
            distance(k),
            speeds[k + 1],
            &limits[k],
        ));
    }
    for k in 0..n {
        speeds[k + 1] =
            speeds[k + 1].min(SCurve::max_speed_change(distance(k), speeds[k], &limits[k]));
    }
    let mut zones = Vec::with_capacity(n);
    let mut t = 0.0;
    for k in 0..n {
        let d = distance(k);
        let profile = SCurve::plan(d, speeds[k], speeds[k + 1], &limits[k])
            .or_else(|| {
                // Rounding at the feasibility boundary: leave a hair slower.
                let v1 = speeds[k + 1]
                    .min(SCurve::max_speed_change(d, speeds[k], &limits[k]) * (1.0 - 1e-9));
                speeds[k + 1] = v1;
                SCurve::plan(d, speeds[k], v1, &limits[k])
            })
            .unwrap_or_else(|| SCurve::rest_to_rest(d, &limits[k]));
        zones.push(Zone {
            u0: bounds[k].0 as f64 / steps,
            start: t,
            profile,
        });
        t += profile.duration();
    }
    zones
}

/// Per zone, the worst joint velocity and acceleration ratio to the limits, from the grid's
/// `q'` and `q''` (the dense check later samples IK itself).
fn overshoot(path: &LinePath, zones: &[Zone], limits: &LineLimits) -> Vec<(f64, f64)> {
    zones
        .iter()
        .map(|z| {
            let mut worst = (0.0_f64, 0.0_f64);
            let samples = 48;
            for k in 0..=samples {
                let s = z
                    .profile
                    .sample(z.profile.duration() * f64::from(k) / f64::from(samples));
                let (_, dq, ddq) = path.grid_at(z.u0 + s.s);
                for (i, l) in limits.joints.iter().enumerate() {
                    worst.0 = worst.0.max((dq[i] * s.v).abs() / l.v);
                    worst.1 = worst.1.max((ddq[i] * s.v * s.v + dq[i] * s.a).abs() / l.a);
                }
            }
            worst
        })
        .collect()
}
