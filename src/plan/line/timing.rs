//! The line's timing: how fast the tool goes along its path ([`super::path`]) so that neither
//! the linear settings nor any joint's speed, acceleration or jerk limit is exceeded anywhere.
//!
//! Two ways, the first that holds:
//!
//! - **The linear settings' S-curve.** One jerk-limited [`SCurve`] over the whole line under
//!   the linear speed, acceleration and path jerk: the time optimum under the linear settings
//!   alone, so the optimum outright whenever the joints keep their limits along it (checked
//!   by sampling). A line held to its written speed runs exactly at it.
//! - **The phase plane, averaged.** Where the joints bind: the time-optimal profile on the
//!   grid under every joint's speed and acceleration and the linear caps
//!   ([`super::phase_plane`]), averaged over a window of `tau` seconds ([`super::jerk`]) so that
//!   the path acceleration ramps and the joints' jerk is bounded; every peak and dip of the
//!   speed is held constant for `tau` first (a ceiling, [`plateau_ceilings`]), so that the
//!   window never sees full acceleration straight to full deceleration. `tau` starts at the
//!   ramp time the jerk setting gives a joint's full acceleration (`a / j`); sampling checks every
//!   joint's speed, acceleration and jerk (`q' u-dddot + 3 q'' u-dot u-ddot + q''' u-dot^3`),
//!   widens the window where the ramps make the jerk too high, and slows the profile down
//!   locally (its limits scaled at the grid points the window saw) where the average crosses
//!   the curvature of the limit curve. What still exceeds after the last round is stretched
//!   in time by the factor that brings it within. It is planned at a few shares of the joints'
//!   acceleration (the window narrowed with it) and a few ways of meeting the jerk
//!   ([`SLOWINGS`]: a wider window, a lower speed or less acceleration where it is too high),
//!   and the fastest is kept. Where the term `3 q'' u-dot u-ddot` is much of a jerk too high,
//!   the phase plane itself bounds it there ([`ACCEL_JERK`]; along the whole line from the
//!   start, in the way of less acceleration).

use std::sync::Arc;

use super::jerk::{Averaged, Progress};
use super::path::{LinePath, LineSample};
use super::phase_plane::{self, Knot, PlaneLimits, Rates};
use crate::plan::joint_state::JointState;
use crate::plan::scurve::{ProfileLimits, SCurve};
use crate::robot::{DOF, Joints};

/// The share of each joint speed and acceleration limit the sampled check allows: the rest
/// covers the grid's interpolation of `q'` and `q''` and the time between samples.
const USE: f64 = 0.998;

/// The share of each joint's jerk limit the sampled check allows (`q'''` is a difference of
/// grid values, rougher than `q'` and `q''`).
const USE_JERK: f64 = 0.98;

/// The share of each joint's jerk limit the phase plane lets the speed's own term
/// `q''' u-dot^3` take: the rest is left for the terms of the path's acceleration and jerk.
const SPEED_JERK: f64 = 0.5;

/// The share of each joint's jerk limit the phase plane lets the term `3 q'' u-dot u-ddot`
/// (the path's acceleration at speed where the path curves in the joints) take, where the
/// check found that term to be a large part of a jerk too high: bounding it there in the plane
/// lowers the path acceleration only where and as fast as the path goes, which costs less
/// than slowing the window's whole span down (twice the jerk limit was seen where the path
/// acceleration turns at speed on fast lines).
const ACCEL_JERK: f64 = 0.8;

/// A joint jerk too high, not widened for, of which the term `3 q'' u-dot u-ddot` is at least
/// this share, is met by bounding that term in the phase plane ([`ACCEL_JERK`]) there.
const ACCEL_JERK_SHARE: f64 = 0.3;

/// A joint jerk too high, not widened for, whose speed term (`q''' u-dot^3`) is less than this
/// share of it is lowered by less acceleration where it is (when the candidate says so; else
/// by a lower speed there).
const SLOW_SPEED_SHARE: f64 = 0.5;

/// The most the window widens by in one round.
const WIDEN_STEP: f64 = 1.08;

/// A sample is over its share when it exceeds it by more than this ratio (rounding: the phase
/// plane itself is planned to the shares exactly).
const SLACK: f64 = 1e-6;

/// Time between the check's samples, s.
const CHECK_PERIOD: f64 = 2.5e-4;

/// The most samples one check takes (a long line is checked more sparsely).
const MAX_CHECK_SAMPLES: usize = 40_000;

/// Rounds of checking and tightening before the remaining excess is stretched out.
const TIGHTEN_ROUNDS: usize = 24;

/// The shortest averaging window, s: a jerk so high that it never binds.
const MIN_WINDOW: f64 = 1e-6;

/// Fewest grid intervals of the phase plane.
const MIN_PLANE_GRID: usize = 32;

/// At most this share of the line is spent in the constant-speed phases at its ends.
const END_ROOM: f64 = 0.5;

/// The limits a line is timed under.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineLimits {
    /// Tool speed along the line, mm/s.
    pub speed: f64,
    /// Tool acceleration along the line, mm/s^2.
    pub accel: f64,
    /// Per joint: speed, acceleration and jerk limits.
    pub joints: [ProfileLimits; DOF],
    /// Path jerk per unit of path acceleration (1/s): the ramp the joints' jerk setting implies,
    /// and with the linear acceleration the tool's jerk along the line.
    pub jerk_per_accel: f64,
}

/// How the line is timed.
#[derive(Clone, Debug)]
enum Timing {
    /// Does not move.
    Still,
    /// One S-curve in `u` (distance 1) under the linear settings.
    Curve(Box<SCurve>),
    /// The averaged phase-plane profile.
    Averaged(Averaged),
}

/// A timed line.
#[derive(Clone, Debug)]
pub struct LineProfile {
    /// Shared: a line planned again (other entry or exit speeds) keeps its path.
    path: Arc<LinePath>,
    timing: Timing,
}

/// How much of its limits a joint uses at one sample (the worst joint for each).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Usage {
    speed: f64,
    accel: f64,
    jerk: f64,
    /// The share of the worst jerk that is the path's own (`q' u-dddot`), which a wider
    /// window lowers.
    path_jerk_share: f64,
    /// The share of the worst jerk that is the speed's own term (`q''' u-dot^3`), which only a
    /// lower speed lowers.
    speed_jerk_share: f64,
    /// The share of the worst jerk that is the term `3 q'' u-dot u-ddot`, which less path
    /// acceleration at that speed lowers.
    accel_jerk_share: f64,
    /// Every joint's acceleration, rad/s^2 (signed): for the mean jerk between two samples.
    qdd: Joints,
}

impl Usage {
    /// Joint usage at `p` under `limits`.
    fn at(path: &LinePath, limits: &LineLimits, p: &Progress) -> Usage {
        let (dq, ddq, dddq) = path.rates_at(p.u);
        let mut out = Usage::default();
        for (i, l) in limits.joints.iter().enumerate() {
            let v = (dq[i] * p.ud).abs() / l.v;
            out.qdd[i] = ddq[i] * p.ud * p.ud + dq[i] * p.udd;
            let a = out.qdd[i].abs() / l.a;
            let own = dq[i] * p.uddd;
            let cubed = dddq[i] * p.ud * p.ud * p.ud;
            let turning = 3.0 * ddq[i] * p.ud * p.udd;
            let jerk = own + turning + cubed;
            let j = jerk.abs() / l.j;
            out.speed = out.speed.max(v);
            out.accel = out.accel.max(a);
            if j > out.jerk {
                out.jerk = j;
                out.path_jerk_share = own.abs() / jerk.abs().max(1e-300);
                out.speed_jerk_share = cubed.abs() / jerk.abs().max(1e-300);
                out.accel_jerk_share = turning.abs() / jerk.abs().max(1e-300);
            }
        }
        out
    }

    /// The highest mean jerk of a joint from `before`, `dt` seconds earlier, to this sample, as
    /// a share of its limit: the jerk between samples, which a narrow change of acceleration
    /// between them can raise above both samples' own (and a mean never exceeds the largest
    /// value, so this never finds what is not there).
    fn mean_jerk(&self, before: &Usage, dt: f64, limits: &LineLimits) -> f64 {
        if dt <= 0.0 {
            return 0.0;
        }
        (0..DOF)
            .map(|i| (self.qdd[i] - before.qdd[i]).abs() / dt / limits.joints[i].j)
            .fold(0.0, f64::max)
    }

    /// The factor the motion would have to be slowed down by (in time) for this sample to be
    /// within the shares the check allows.
    fn stretch(&self) -> f64 {
        (self.speed / USE)
            .max((self.accel / USE).sqrt())
            .max((self.jerk / USE_JERK).cbrt())
    }
}

/// The times the check samples a motion of `duration` at.
fn check_times(duration: f64) -> impl Iterator<Item = f64> {
    let n = ((duration / CHECK_PERIOD).ceil() as usize).clamp(16, MAX_CHECK_SAMPLES);
    (0..=n).map(move |k| duration * k as f64 / n as f64)
}

impl LineProfile {
    /// Times `path` under `limits`, entering at most at `entry` and leaving at most at `exit`
    /// (path speeds, see [`LinePath::extent`]; 0 for rest). The speeds it uses may be lower;
    /// read them back with [`LineProfile::entry_speed`] and [`LineProfile::exit_speed`].
    pub fn plan(path: Arc<LinePath>, limits: &LineLimits, entry: f64, exit: f64) -> LineProfile {
        if path.is_still() {
            return LineProfile {
                path,
                timing: Timing::Still,
            };
        }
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
        let (entry, exit) = (per_mm(entry), per_mm(exit));
        let timing = if let Some(curve) = linear_curve(&path, limits, entry, exit) {
            Timing::Curve(Box::new(curve))
        } else {
            let averaged = fastest_averaged(&path, limits, entry, exit);
            match one_zone(&path, limits, entry, exit) {
                Some(curve) if curve.duration() < averaged.duration() => {
                    Timing::Curve(Box::new(curve))
                }
                _ => Timing::Averaged(averaged),
            }
        };
        LineProfile { path, timing }
    }

    /// The same line `factor` (>= 1) times slower (for `in D`).
    #[must_use]
    pub fn stretched(mut self, factor: f64) -> LineProfile {
        match &mut self.timing {
            Timing::Still => {}
            Timing::Curve(c) => **c = c.stretched(factor),
            Timing::Averaged(a) => a.stretch(factor),
        }
        self
    }

    /// Duration, s.
    pub fn duration(&self) -> f64 {
        match &self.timing {
            Timing::Still => 0.0,
            Timing::Curve(c) => c.duration(),
            Timing::Averaged(a) => a.duration(),
        }
    }

    /// The path.
    pub fn path(&self) -> &LinePath {
        &self.path
    }

    /// Rate of the path parameter `u` at the start, 1/s.
    pub fn entry_rate(&self) -> f64 {
        match &self.timing {
            Timing::Still => 0.0,
            Timing::Curve(c) => c.start_speed(),
            Timing::Averaged(a) => a.entry_rate(),
        }
    }

    /// Rate of the path parameter `u` at the end, 1/s.
    pub fn exit_rate(&self) -> f64 {
        match &self.timing {
            Timing::Still => 0.0,
            Timing::Curve(c) => c.end_speed(),
            Timing::Averaged(a) => a.exit_rate(),
        }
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
        let p = self.progress_with_jerk(t);
        (p.u, p.ud, p.udd)
    }

    /// Path parameter, rate, acceleration and jerk at time `t`.
    fn progress_with_jerk(&self, t: f64) -> Progress {
        match &self.timing {
            Timing::Still => Progress {
                u: 1.0,
                ud: 0.0,
                udd: 0.0,
                uddd: 0.0,
            },
            Timing::Curve(c) => curve_progress(c, t),
            Timing::Averaged(a) => a.at(t),
        }
    }

    /// Joint state at time `t`.
    pub fn sample(&self, t: f64) -> JointState {
        if matches!(self.timing, Timing::Still) {
            let q = self.path.grid()[0].q;
            return JointState {
                q,
                qd: Joints::zeros(),
                qdd: Joints::zeros(),
                qddd: Joints::zeros(),
            };
        }
        let p = self.progress_with_jerk(t);
        self.path.state_at(p.u, p.ud, p.udd, p.uddd)
    }

    /// [`LineProfile::sample`], with the place along the line and the link frames there.
    pub fn sample_with_frames(&self, t: f64) -> LineSample {
        let p = self.progress_with_jerk(t);
        if matches!(self.timing, Timing::Still) {
            let q = self.path.grid()[0].q;
            return LineSample {
                state: JointState {
                    q,
                    qd: Joints::zeros(),
                    qdd: Joints::zeros(),
                    qddd: Joints::zeros(),
                },
                u: p.u,
                frames: self.path.robot().link_frames(&q),
            };
        }
        self.path.sample_at(p.u, p.ud, p.udd, p.uddd)
    }
}

/// An S-curve's state as path progress.
fn curve_progress(c: &SCurve, t: f64) -> Progress {
    let s = c.sample(t);
    Progress {
        u: s.s.clamp(0.0, 1.0),
        ud: s.v,
        udd: s.a,
        uddd: s.j,
    }
}

/// The linear settings in `u` units: speed, acceleration, jerk (infinite for a line that
/// only turns the tool).
fn linear_caps(path: &LinePath, limits: &LineLimits) -> (f64, f64, f64) {
    let length = path.length();
    if length > 0.0 {
        let accel = limits.accel / length;
        (limits.speed / length, accel, accel * limits.jerk_per_accel)
    } else {
        (f64::INFINITY, f64::INFINITY, f64::INFINITY)
    }
}

/// The one S-curve under the linear settings, when every joint keeps its limits along it.
fn linear_curve(path: &LinePath, limits: &LineLimits, entry: f64, exit: f64) -> Option<SCurve> {
    let (v, a, j) = linear_caps(path, limits);
    if !(v.is_finite() && a.is_finite() && j.is_finite()) {
        return None;
    }
    let caps = ProfileLimits { v, a, j };
    let v0 = entry.min(v);
    let v1 = exit
        .min(v)
        .min(SCurve::max_speed_change(1.0, v0, &caps) * (1.0 - 1e-9));
    let curve = SCurve::plan(1.0, v0, v1, &caps)?;
    if within_everywhere(path, limits, &caps)
        || check_times(curve.duration())
            .all(|t| Usage::at(path, limits, &curve_progress(&curve, t)).stretch() <= 1.0)
    {
        Some(curve)
    } else {
        None
    }
}

/// Whether any motion along the path with `|u-dot|`, `|u-ddot|` and `|u-dddot|` within `caps`
/// keeps every joint within the shares the check allows, bounded term by term at every grid
/// interval's ends (`q'` and `q''` are linear between them, `q'''` constant): a line the linear
/// settings hold well inside the joints' limits needs no sampling.
fn within_everywhere(path: &LinePath, limits: &LineLimits, caps: &ProfileLimits) -> bool {
    let n = path.grid().len() - 1;
    let (v, a, j) = (caps.v, caps.a, caps.j);
    path.grid().windows(2).all(|pair| {
        let mean = (pair[1].ddq - pair[0].ddq) * n as f64;
        let dddq = mean.abs().sup(&pair[0].dddq.abs()).sup(&pair[1].dddq.abs());
        pair.iter().all(|p| {
            limits.joints.iter().enumerate().all(|(i, l)| {
                let (d, dd, ddd) = (p.dq[i].abs(), p.ddq[i].abs(), dddq[i].abs());
                d * v <= USE * l.v
                    && dd * v * v + d * a <= USE * l.a
                    && d * j + 3.0 * dd * v * a + ddd * v * v * v <= USE_JERK * l.j
            })
        })
    })
}

/// Rounds of the one-zone S-curve's caps lowered by what its check found.
const ONE_ZONE_ROUNDS: usize = 4;

/// One S-curve under constant caps, the worst over the whole line (each joint's speed
/// through `q'`, half its acceleration for the `q'' u-dot^2` term and the rest for speeding
/// up, the jerk the setting gives that acceleration), lowered until the check passes; only
/// when it enters and leaves at the rates asked (so that joins get what they asked for).
/// Short lines whose joints swing from speeding up to slowing down are sometimes faster so
/// than averaged.
fn one_zone(path: &LinePath, limits: &LineLimits, entry: f64, exit: f64) -> Option<SCurve> {
    let (speed, accel, jerk) = linear_caps(path, limits);
    let mut v = speed;
    for p in path.grid() {
        for (i, l) in limits.joints.iter().enumerate() {
            v = v
                .min(USE * l.v / p.dq[i].abs())
                .min((0.5 * USE * l.a / p.ddq[i].abs()).sqrt());
        }
    }
    let mut a = accel;
    for p in path.grid() {
        for (i, l) in limits.joints.iter().enumerate() {
            a = a.min((USE * l.a - p.ddq[i].abs() * v * v) / p.dq[i].abs());
        }
    }
    let mut caps = ProfileLimits {
        v,
        a,
        j: jerk.min(a * limits.jerk_per_accel),
    };
    for _ in 0..ONE_ZONE_ROUNDS {
        if !(caps.v > 0.0 && caps.a > 0.0 && caps.j > 0.0) || entry > caps.v || exit > caps.v {
            return None;
        }
        let curve = SCurve::plan(1.0, entry, exit, &caps)?;
        let factor = check_times(curve.duration())
            .map(|t| Usage::at(path, limits, &curve_progress(&curve, t)).stretch())
            .fold(0.0, f64::max);
        if factor <= 1.0 {
            return Some(curve);
        }
        let f = factor * 1.001;
        caps = ProfileLimits {
            v: caps.v / f,
            a: caps.a / (f * f),
            j: caps.j / (f * f * f),
        };
    }
    None
}

/// How an excess of the joints' jerk is met, each planned (with each of [`ACCEL_SHARES`]) and
/// the fastest kept: the share of the worst joint jerk that is the path's own term
/// (`q' u-dddot`) from which the window widens, whether the rest is met by less
/// acceleration where it is (keeping the speed) rather than by a lower speed there, and
/// whether the term `3 q'' u-dot u-ddot` is bounded ([`ACCEL_JERK`]) along the whole line from
/// the start rather than where the check finds it (the way of less acceleration: bounded from
/// the start, it is the fastest on some lines and slows others whose jerk it never raised). The first
/// suits lines whose excess is mostly the window's; the others lines where a few places need
/// it and slowing those down is cheaper than a wider window (which costs its width on the
/// whole line), near the peak speed (where much of the jerk is the speed's own terms) or where
/// the path's acceleration and its changes are.
const SLOWINGS: [(f64, bool, bool); 3] = [
    (0.5, false, false),
    (f64::INFINITY, false, false),
    (f64::INFINITY, true, true),
];

/// The shares of each joint's acceleration limit the averaged profile is planned to, its
/// window `a / j` narrowed with it: a short line, or one whose joints swing from speeding up to
/// slowing down, loses less to a narrower window than to the lower acceleration (as a
/// jerk-limited optimum that never reaches its full acceleration). All are planned where the
/// jerk binds; the fastest is kept.
const ACCEL_SHARES: [f64; 3] = [1.0, 0.8, 0.6];

/// One way of planning the averaged profile, see [`averaged`].
#[derive(Clone, Copy, Debug, PartialEq)]
struct Candidate {
    /// An excess of the joints' jerk whose path share is at least this widens the window.
    widen: f64,
    /// Whether the rest is met by less acceleration where it is (when the speed's own term
    /// is less than [`SLOW_SPEED_SHARE`] of it), rather than by a lower speed.
    slow_accel: bool,
    /// The share of each joint's acceleration planned to (the window its ramp at the jerk).
    accel: f64,
    /// Whether the term `3 q'' u-dot u-ddot` is bounded ([`ACCEL_JERK`]) along the whole line
    /// from the start.
    turning: bool,
}

/// The first candidate: the full acceleration, the window widened at half the jerk's path
/// share.
const FIRST: Candidate = Candidate {
    widen: SLOWINGS[0].0,
    slow_accel: SLOWINGS[0].1,
    accel: 1.0,
    turning: SLOWINGS[0].2,
};

/// The fastest of the averaged profiles over [`SLOWINGS`] and [`ACCEL_SHARES`] (only the
/// full acceleration when the jerk is so high that the window is negligible).
fn fastest_averaged(path: &LinePath, limits: &LineLimits, entry: f64, exit: f64) -> Averaged {
    let binds = limits.joints.iter().any(|l| l.a / l.j > 10.0 * MIN_WINDOW);
    let accel_shares = if binds {
        &ACCEL_SHARES[..]
    } else {
        &ACCEL_SHARES[..1]
    };
    let mut best = averaged(path, limits, entry, exit, FIRST);
    for &accel in accel_shares {
        for &(widen, slow_accel, turning) in &SLOWINGS {
            let candidate = Candidate {
                widen,
                slow_accel,
                accel,
                turning,
            };
            if candidate == FIRST {
                continue;
            }
            let next = averaged(path, limits, entry, exit, candidate);
            if next.duration() < best.duration() {
                best = next;
            }
        }
    }
    best
}

/// The phase-plane profile averaged, checked and tightened until every joint keeps its limits,
/// planned as `candidate` says: to a share of each joint's acceleration (its window the ramp
/// of that acceleration at the joint's jerk), the window widened for an excess whose path
/// share is at least its `widen`, the rest slowed down where it is.
fn averaged(
    path: &LinePath,
    limits: &LineLimits,
    entry: f64,
    exit: f64,
    candidate: Candidate,
) -> Averaged {
    let n = path.grid().len() - 1;
    let (speed, accel, linear_jerk) = linear_caps(path, limits);
    // The joints' limits at the shares the check allows, so that the profile where it runs at
    // a joint's limit passes.
    let plane = PlaneLimits {
        speed,
        accel,
        v: limits.joints.map(|l| l.v * USE),
        a: limits.joints.map(|l| l.a * USE * candidate.accel),
        j: limits.joints.map(|l| l.j * USE_JERK),
        speed_jerk: SPEED_JERK,
    };
    // The ramp time of the acceleration planned to at the joint's jerk (at the shares planned
    // to).
    let tau = limits
        .joints
        .iter()
        .map(|l| l.a * USE * candidate.accel / (l.j * USE_JERK))
        .fold(MIN_WINDOW, f64::max);
    let mut shape = Shape {
        scale: vec![1.0; n + 1],
        accel: vec![1.0; n + 1],
        ceiling: vec![f64::INFINITY; n + 1],
        accel_jerk: vec![
            if candidate.turning {
                ACCEL_JERK
            } else {
                f64::INFINITY
            };
            n + 1
        ],
        tau,
    };
    let (mut v0, mut v1) = (entry, exit);
    let mut profile = build(path, &plane, &shape, &mut v0, &mut v1);
    for _ in 0..TIGHTEN_ROUNDS {
        let mut next = shape.clone();
        let mut over = false;
        // Slowing down for the jerk's own terms waits while the window widens: a wider window
        // changes the profile everywhere.
        let mut jerk_slow = Vec::new();
        let mut before: Option<(f64, Usage)> = None;
        for t in check_times(profile.duration()) {
            let p = profile.at(t);
            let usage = Usage::at(path, limits, &p);
            let mean = before.map_or(0.0, |(t0, u0)| usage.mean_jerk(&u0, t - t0, limits));
            before = Some((t, usage));
            let jerk_over = usage.jerk.max(mean) / USE_JERK / (1.0 + SLACK);
            let linear_over = p.uddd.abs() / linear_jerk / (1.0 + SLACK);
            let local = (usage.speed / USE).max((usage.accel / USE).sqrt()) / (1.0 + SLACK);
            let (a, b) = profile.span_at(t);
            let lo = ((a.min(p.u) * n as f64).floor() as usize).saturating_sub(1);
            let hi = ((b.max(p.u) * n as f64).ceil() as usize + 1).min(n);
            if linear_over > 1.0 || (jerk_over > 1.0 && usage.path_jerk_share >= candidate.widen) {
                // A change of acceleration too large for the window: a wider one, by steps
                // (only the path's own term falls with it).
                let by = jerk_over.max(linear_over).min(WIDEN_STEP);
                next.tau = next.tau.max(shape.tau * by * 1.002);
            } else if jerk_over > 1.0 {
                jerk_slow.push((lo, hi, jerk_over, usage));
            }
            if local > 1.0 {
                for k in lo..=hi {
                    next.scale[k] = next.scale[k].min(shape.scale[k] / (local * 1.002));
                }
            }
            over |= local > 1.0 || jerk_over > 1.0 || linear_over > 1.0;
        }
        if next.tau <= shape.tau {
            for (lo, hi, by, usage) in jerk_slow {
                for k in lo..=hi {
                    if usage.accel_jerk_share >= ACCEL_JERK_SHARE {
                        // Mostly the path's acceleration at speed: that term bounded in the
                        // plane, lower each round it is still too high.
                        next.accel_jerk[k] = next.accel_jerk[k]
                            .min(ACCEL_JERK)
                            .min(shape.accel_jerk[k] / (by * 1.002));
                    } else if candidate.slow_accel && usage.speed_jerk_share < SLOW_SPEED_SHARE {
                        // Mostly the terms of the path's acceleration and jerk: less
                        // acceleration there lowers both, keeping the speed.
                        next.accel[k] = next.accel[k].min(shape.accel[k] / (by * 1.002));
                    } else {
                        next.scale[k] = next.scale[k].min(shape.scale[k] / (by.cbrt() * 1.002));
                    }
                }
            }
        }
        if !over {
            return profile;
        }
        shape = next;
        (v0, v1) = (entry, exit);
        profile = build(path, &plane, &shape, &mut v0, &mut v1);
    }
    // What still exceeds: slowed down in time as a whole.
    let mut before: Option<(f64, Usage)> = None;
    let factor = check_times(profile.duration())
        .map(|t| {
            let p = profile.at(t);
            let usage = Usage::at(path, limits, &p);
            let mean = before.map_or(0.0, |(t0, u0)| usage.mean_jerk(&u0, t - t0, limits));
            before = Some((t, usage));
            usage
                .stretch()
                .max((mean / USE_JERK).cbrt())
                .max((p.uddd.abs() / linear_jerk).cbrt())
        })
        .fold(1.0, f64::max);
    if factor > 1.0 {
        profile.stretch(factor * 1.001);
    }
    profile
}

/// What the tightening has changed: per grid point of the path a scale of the joints' limits
/// (as a slow-down in time would scale them), a further share of their acceleration, a
/// ceiling on `u-dot^2` (none set by the tightening: the plateaus at the speed's peaks and
/// dips are made by [`build`] for the window it builds with), and the share of each joint's
/// jerk the term `3 q'' u-dot u-ddot` may take ([`ACCEL_JERK`]); and the window.
#[derive(Clone, Debug, PartialEq)]
struct Shape {
    scale: Vec<f64>,
    accel: Vec<f64>,
    ceiling: Vec<f64>,
    accel_jerk: Vec<f64>,
    tau: f64,
}

/// The averaged profile for window `shape.tau`, entering at most at `entry` and leaving at most at
/// `exit` (lowered to what the profile can do: the phases of constant speed at the ends must
/// keep every joint's limits and fit in the line, and the phase plane may not reach them).
fn build(
    path: &LinePath,
    plane: &PlaneLimits,
    shape: &Shape,
    entry: &mut f64,
    exit: &mut f64,
) -> Averaged {
    let n = path.grid().len() - 1;
    let (scale, ceiling, tau) = (&shape.scale, &shape.ceiling, shape.tau);
    let h = 0.5 * tau;
    // The lower of the two grid points' values around `u`.
    let at = |values: &[f64], u: f64| {
        let x = u.clamp(0.0, 1.0) * n as f64;
        let k = (x.floor() as usize).min(n);
        values[k].min(values[(k + 1).min(n)])
    };
    let scale_at = |u: f64| at(scale, u);
    let cruise_cap = |from: f64, to: f64| -> f64 {
        let (ka, kb) = (
            (from * n as f64).floor() as usize,
            ((to * n as f64).ceil() as usize).min(n),
        );
        let mut cap = plane
            .speed
            .min(at(ceiling, from).sqrt())
            .min(at(ceiling, to).sqrt());
        for k in ka..=kb {
            let u = (k as f64 / n as f64).clamp(from, to);
            let (dq, ddq, dddq) = path.rates_at(u);
            let (s, r) = (scale_at(u), at(&shape.accel, u));
            for i in 0..DOF {
                cap = cap
                    .min(plane.v[i] * s / dq[i].abs())
                    .min((plane.a[i] * s * s * r / ddq[i].abs()).sqrt())
                    .min((plane.j[i] * s * s * s / dddq[i].abs()).cbrt());
            }
        }
        cap
    };
    let grid = n.max(MIN_PLANE_GRID);
    for attempt in 0..8 {
        if attempt == 7 {
            (*entry, *exit) = (0.0, 0.0);
        }
        // Unbounded (a line meeting another before they agree): what the end point allows.
        *entry = entry.min(cruise_cap(0.0, 0.0));
        *exit = exit.min(cruise_cap(1.0, 1.0));
        let room = (*entry + *exit) * h;
        if room > END_ROOM {
            *entry *= END_ROOM / room;
            *exit *= END_ROOM / room;
        }
        // The constant-speed ends keep the limits.
        *entry = entry.min(cruise_cap(0.0, *entry * h));
        *exit = exit.min(cruise_cap(1.0 - *exit * h, 1.0));
        let (ua, ub) = (*entry * h, 1.0 - *exit * h);
        let rates: Vec<Rates> = (0..=grid)
            .map(|k| {
                let u = ua + (ub - ua) * k as f64 / grid as f64;
                let (dq, ddq, dddq) = path.rates_at(u);
                Rates { dq, ddq, dddq }
            })
            .collect();
        let place = |k: usize| ua + (ub - ua) * k as f64 / grid as f64;
        let scales: Vec<f64> = (0..=grid).map(|k| scale_at(place(k))).collect();
        let accels: Vec<f64> = (0..=grid).map(|k| at(&shape.accel, place(k))).collect();
        let ceilings: Vec<f64> = (0..=grid).map(|k| at(ceiling, place(k))).collect();
        let accel_jerks: Vec<f64> = (0..=grid)
            .map(|k| at(&shape.accel_jerk, place(k)))
            .collect();
        let mut knots = phase_plane::optimal(
            (ua, ub),
            &rates,
            (&scales, &accels, &ceilings, &accel_jerks),
            plane,
            *entry,
            *exit,
        );
        if let Some(plateaus) = plateau_ceilings(&knots, &ceilings, tau) {
            knots = phase_plane::optimal(
                (ua, ub),
                &rates,
                (&scales, &accels, &plateaus, &accel_jerks),
                plane,
                *entry,
                *exit,
            );
        }
        let got_entry = knots.first().map_or(0.0, |k| k.x.max(0.0).sqrt());
        let got_exit = knots.last().map_or(0.0, |k| k.x.max(0.0).sqrt());
        let short = |got: f64, want: f64| got < want * (1.0 - 1e-9);
        if attempt < 7 && (short(got_entry, *entry) || short(got_exit, *exit)) {
            if short(got_entry, *entry) {
                *entry = got_entry * (1.0 - 1e-6);
            }
            if short(got_exit, *exit) {
                *exit = got_exit * (1.0 - 1e-6);
            }
            continue;
        }
        return Averaged::new(&knots, tau);
    }
    // Not reached: the last attempt returns.
    Averaged::new(&[], tau)
}

/// Bisection steps for the level of a plateau.
const PLATEAU_STEPS: usize = 40;

/// The ceilings on `x = u-dot^2` that give every peak of the speed of `knots` (where the path
/// swings from speeding up to slowing down) a phase of constant speed at least `tau` long,
/// combined with `ceilings` (per knot); `None` when there is no peak. The window then sees
/// the path acceleration step to 0 and from 0, never from full acceleration straight to full
/// deceleration, so the window `a / j` holds the jerk there; lowering a peak that much costs
/// little (the speed is flat at a peak, to first order).
fn plateau_ceilings(knots: &[Knot], ceilings: &[f64], tau: f64) -> Option<Vec<f64>> {
    let last = knots.len().checked_sub(1)?;
    if last < 2 || tau <= 10.0 * MIN_WINDOW {
        return None;
    }
    let mut out = ceilings.to_vec();
    let mut any = false;
    // Every knot from `from` to `to` (in `u`) at most `level`.
    let mut cap = |from: f64, to: f64, level: f64| {
        let start = knots.partition_point(|k| k.u < from);
        for (k, knot) in knots.iter().enumerate().skip(start) {
            if knot.u > to {
                break;
            }
            if out[k] > level {
                out[k] = level;
                any = true;
            }
        }
    };
    // Where `x` falls below `level` from knot `m` on, forward or backward: the `u` of the
    // crossing (linear between knots), or the end.
    let crossing = |m: usize, level: f64, forward: bool| -> f64 {
        let mut k = m;
        loop {
            let next = if forward {
                if k == last {
                    return knots[last].u;
                }
                k + 1
            } else {
                if k == 0 {
                    return knots[0].u;
                }
                k - 1
            };
            let (a, b) = (&knots[k], &knots[next]);
            if b.x < level {
                let f = ((a.x - level) / (a.x - b.x).max(1e-300)).clamp(0.0, 1.0);
                return a.u + (b.u - a.u) * f;
            }
            k = next;
        }
    };
    for m in 1..last {
        let (before, here, after) = (knots[m - 1].x, knots[m].x, knots[m + 1].x);
        if here <= before && here < after && here > 0.0 {
            // A dip (slowing down, then speeding up): constant at its speed `tau` long
            // around it.
            let half = 0.5 * tau * here.sqrt();
            cap(knots[m].u - half, knots[m].u + half, here);
            continue;
        }
        if !(here >= before && here > after && here > 0.0) {
            continue;
        }
        // The constant-speed phase at speed `c`: from where the speed first falls below it on
        // each side; its time shortens as `c` rises.
        let length = |c: f64| (crossing(m, c * c, true) - crossing(m, c * c, false)) / c;
        let peak = here.sqrt();
        if length(peak * (1.0 - 1e-12)) >= tau {
            continue;
        }
        let (mut lo, mut hi) = (0.0, peak);
        for _ in 0..PLATEAU_STEPS {
            let mid = 0.5 * (lo + hi);
            if length(mid) >= tau {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        if lo <= 0.0 {
            continue;
        }
        let level = lo * lo;
        cap(crossing(m, level, false), crossing(m, level, true), level);
    }
    any.then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose_from_xyz_euler;
    use crate::lang::mission::DEFAULT_JOINT_JERK_DEG;
    use crate::robot::Robot;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The arm's own limits with the linear caps lifted, so that the joints bind, and jerk
    /// `jerk` (rad/s^3) per joint.
    fn fast(robot: &Robot, jerk: f64) -> LineLimits {
        let joints = robot.limits().map(|l| ProfileLimits {
            v: l.max_velocity,
            a: l.max_acceleration,
            j: jerk,
        });
        let top = joints.iter().map(|l| l.a).fold(0.0, f64::max);
        LineLimits {
            speed: 1e6,
            accel: 1e8,
            joints,
            jerk_per_accel: jerk / top,
        }
    }

    /// Random lines with the tool pointing down, between reachable points of the workspace.
    fn random_paths(seed: u64, count: usize) -> Vec<Arc<LinePath>> {
        let robot = Robot::zju1();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = Vec::new();
        while out.len() < count {
            let mut point = || {
                [
                    rng.random_range(200.0..380.0),
                    rng.random_range(-200.0..200.0),
                    rng.random_range(80.0..300.0),
                ]
            };
            let (a, b) = (point(), point());
            let down = [std::f64::consts::PI, 0.0, 0.0];
            let Ok(start) = robot.ik_nearest(&pose_from_xyz_euler(a, down), &Joints::zeros())
            else {
                continue;
            };
            let branch = robot.branch_of(&start.joints).0;
            if let Ok(path) =
                LinePath::analyse(&robot, &start.joints, &pose_from_xyz_euler(b, down), branch)
            {
                if path.length() > 50.0 {
                    out.push(Arc::new(path));
                }
            }
        }
        out
    }

    /// The worst ratio to each limit, sampled every 0.2 ms with IK at the pose (not the
    /// grid), the jerk as the change of the sampled acceleration over 0.02 ms.
    fn peaks(profile: &LineProfile, limits: &LineLimits) -> (f64, f64, f64) {
        let dt = 2e-4;
        let h = 2e-5;
        let n = (profile.duration() / dt).ceil() as usize;
        let mut worst = (0.0_f64, 0.0_f64, 0.0_f64);
        for k in 0..=n {
            let t = (k as f64 * dt).min(profile.duration());
            let s = profile.sample(t);
            let later = profile.sample((t + h).min(profile.duration()));
            let dt_j = (t + h).min(profile.duration()) - t;
            for (i, l) in limits.joints.iter().enumerate() {
                worst.0 = worst.0.max(s.qd[i].abs() / l.v);
                worst.1 = worst.1.max(s.qdd[i].abs() / l.a);
                if dt_j > 0.0 {
                    worst.2 = worst.2.max((later.qdd[i] - s.qdd[i]).abs() / dt_j / l.j);
                }
            }
        }
        worst
    }

    /// The simplest safe timing: one S-curve at the worst caps over the whole line (each
    /// joint's speed through `q'`, half its acceleration for `q'' u-dot^2`, the rest for
    /// speeding up): what the zone timing did with a single zone.
    fn one_zone_reference(path: &LinePath, limits: &LineLimits) -> f64 {
        let mut v = f64::INFINITY;
        for p in path.grid() {
            for (i, l) in limits.joints.iter().enumerate() {
                v = v
                    .min(l.v / p.dq[i].abs())
                    .min((0.5 * l.a / p.ddq[i].abs()).sqrt());
            }
        }
        let mut a = f64::INFINITY;
        for p in path.grid() {
            for (i, l) in limits.joints.iter().enumerate() {
                a = a.min((l.a - p.ddq[i].abs() * v * v) / p.dq[i].abs());
            }
        }
        let caps = ProfileLimits {
            v,
            a,
            j: a * limits.jerk_per_accel,
        };
        SCurve::rest_to_rest(1.0, &caps).duration()
    }

    #[test]
    fn random_fast_lines_keep_every_joint_limit_and_near_one_zone() {
        let robot = Robot::zju1();
        for (jerk, seed) in [(DEFAULT_JOINT_JERK_DEG.to_radians(), 7), (1e7, 8)] {
            let limits = fast(&robot, jerk);
            for path in random_paths(seed, 12) {
                let profile = LineProfile::plan(Arc::clone(&path), &limits, 0.0, 0.0);
                let (v, a, j) = peaks(&profile, &limits);
                assert!(v <= 1.0 && a <= 1.0, "speed {v}, acceleration {a}");
                // The jerk is planned from the grid's q''' (a difference of q'' between grid
                // points) and measured here from IK itself.
                assert!(j <= 1.02, "jerk {j}");
                let reference = one_zone_reference(&path, &limits);
                // Without a jerk limit the phase plane beats one zone outright (the planner
                // keeps a share of each limit, `USE`, the reference does not). With one, the
                // reference bounds only the path's share of the joints' jerk (`q' u-dddot`),
                // not the terms of the speed (`3 q'' u-dot u-ddot + q''' u-dot^3`), so it may
                // itself be over, and the averaging costs up to `2 a / j` where the joints
                // swing from speeding up to slowing down: a looser bound.
                let bound = if jerk > 1e6 { 1.0 } else { 1.1 };
                assert!(
                    profile.duration() <= bound * reference / USE,
                    "{} s against one zone's {reference} s",
                    profile.duration()
                );
                assert!(profile.progress(0.0) == (0.0, 0.0, 0.0));
                assert!(profile.progress(profile.duration()) == (1.0, 0.0, 0.0));
            }
        }
    }

    /// Entered and left moving, a line starts and ends exactly at those rates with no path
    /// acceleration, which is what joins read.
    #[test]
    #[allow(clippy::float_cmp)] // The ends are exact by construction.
    fn a_line_entered_moving_starts_at_that_rate_without_acceleration() {
        let robot = Robot::zju1();
        let limits = fast(&robot, DEFAULT_JOINT_JERK_DEG.to_radians());
        for path in random_paths(9, 6) {
            let rest = LineProfile::plan(Arc::clone(&path), &limits, 0.0, 0.0);
            // Half the peak path speed of the line from rest, in and out.
            let peak = (0..=200)
                .map(|k| rest.progress(rest.duration() * f64::from(k) / 200.0).1)
                .fold(0.0, f64::max);
            let speed = 0.5 * peak * path.extent();
            let moving = LineProfile::plan(Arc::clone(&path), &limits, speed, speed);
            let (u0, ud0, udd0) = moving.progress(0.0);
            let (u1, ud1, udd1) = moving.progress(moving.duration());
            assert!(u0 == 0.0 && udd0 == 0.0 && u1 == 1.0 && udd1 == 0.0);
            assert!((ud0 - moving.entry_rate()).abs() < 1e-12);
            assert!((ud1 - moving.exit_rate()).abs() < 1e-12);
            assert!(moving.entry_speed() <= speed * (1.0 + 1e-12));
            assert!(
                moving.entry_speed() >= 0.5 * speed,
                "{}",
                moving.entry_speed()
            );
            // Just inside the ends, the motion carries on at the same rate.
            let (u, ud, _) = moving.progress(1e-6);
            assert!((u - ud0 * 1e-6).abs() < 1e-9 && (ud - ud0).abs() < 1e-6);
            let (v, a, j) = peaks(&moving, &limits);
            assert!(v <= 1.0 && a <= 1.0 && j <= 1.02, "{v} {a} {j}");
            assert!(moving.duration() < rest.duration());
        }
    }
}
