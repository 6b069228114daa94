//! One piece of a fly chain: every joint from its state at one point to its state at the
//! next, all taking the same time. The piece takes what its slowest joint needs alone; the
//! others are stretched to that (`one_joint.rs`). A joint with speeds at both ends cannot
//! take every longer duration: then the piece takes the least longer time all can take.

use super::one_joint::OneJoint;
use super::profile::JointProfile;
use crate::plan::scurve::{ProfileLimits, State};
use crate::robot::DOF;

/// Growth steps when the slowest joint's time does not suit the others: up to 2^24 times a
/// thousandth of it longer.
const GROWTH_STEPS: i32 = 24;
/// Bisection steps back from the first duration that suits every joint.
const BISECTION_STEPS: usize = 30;

/// The joints of a piece, ready to be timed together.
#[derive(Clone, Debug)]
pub(super) struct Piece {
    pub(super) joints: [OneJoint; DOF],
}

impl Piece {
    /// The piece from states `from` to `to` (per joint), each joint within its window of
    /// positions (`windows`; or if it cannot, next to a line whose state is given, within
    /// `loose`). `None` if some joint cannot make it.
    pub(super) fn new(
        from: &[State; DOF],
        to: &[State; DOF],
        limits: &[ProfileLimits; DOF],
        windows: &[(f64, f64); DOF],
        loose: Option<&[(f64, f64); DOF]>,
    ) -> Option<Piece> {
        let joints: Vec<OneJoint> = (0..DOF)
            .map(|i| {
                one_joint(
                    &from[i],
                    &to[i],
                    &limits[i],
                    windows[i],
                    loose.map(|l| l[i]),
                )
            })
            .collect::<Option<_>>()?;
        Some(Piece {
            joints: joints.try_into().ok()?,
        })
    }

    /// The shortest time every joint can take together, or `None`.
    pub(super) fn duration(&self) -> Option<f64> {
        duration_of(&self.joints.each_ref())
    }

    /// The same with joint `i` replaced by `joint` (a trial of the passing velocities).
    pub(super) fn duration_with(&self, i: usize, joint: &OneJoint) -> Option<f64> {
        let mut joints = self.joints.each_ref();
        joints[i] = joint;
        duration_of(&joints)
    }

    /// Every joint's profile over exactly `t`, or `None` if one cannot take it.
    pub(super) fn profiles(&self, t: f64) -> Option<[JointProfile; DOF]> {
        let profiles: Vec<JointProfile> = self
            .joints
            .iter()
            .map(|j| j.profile(t))
            .collect::<Option<_>>()?;
        profiles.try_into().ok()
    }
}

/// The shortest time these joints can take together, or `None`.
fn duration_of(joints: &[&OneJoint; DOF]) -> Option<f64> {
    let slowest = joints
        .iter()
        .copied()
        .map(OneJoint::shortest)
        .fold(0.0, f64::max);
    if !slowest.is_finite() {
        return None;
    }
    let all_fit = |t: f64| joints.iter().all(|j| j.fits(t));
    if all_fit(slowest) {
        return Some(slowest);
    }
    if let Some(t) = guided(joints, slowest, &all_fit) {
        return Some(t);
    }
    let step = slowest.max(1e-3) * 1e-3;
    let mut low = slowest;
    let mut high = None;
    for k in 0..GROWTH_STEPS {
        let t = slowest + step * 2.0_f64.powi(k);
        if all_fit(t) {
            high = Some(t);
            break;
        }
        low = t;
    }
    let mut high = high?;
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (low + high);
        if all_fit(mid) {
            high = mid;
        } else {
            low = mid;
        }
    }
    Some(high)
}

/// The shortest duration above `slowest` that every joint's scanned durations contain and
/// `all_fit` confirms, if any.
fn guided(joints: &[&OneJoint; DOF], slowest: f64, all_fit: &dyn Fn(f64) -> bool) -> Option<f64> {
    let sets: Vec<Vec<(f64, f64)>> = joints.iter().map(|j| j.durations().collect()).collect();
    let mut candidates: Vec<f64> = sets
        .iter()
        .flatten()
        .map(|&(low, _)| low)
        .filter(|&low| low > slowest)
        .collect();
    candidates.sort_by(f64::total_cmp);
    candidates.dedup();
    let contains = |set: &[(f64, f64)], t: f64| {
        let tolerance = 1e-12 * t.max(1.0);
        set.iter()
            .any(|&(low, high)| low - tolerance <= t && t <= high + tolerance)
    };
    candidates
        .into_iter()
        .filter(|&t| sets.iter().all(|set| contains(set, t)))
        .find(|&t| all_fit(t))
}

/// One joint within `window`, or if it cannot, within `loose`.
pub(super) fn one_joint(
    from: &State,
    to: &State,
    limits: &ProfileLimits,
    window: (f64, f64),
    loose: Option<(f64, f64)>,
) -> Option<OneJoint> {
    OneJoint::new(from, to, limits, window)
        .or_else(|| loose.and_then(|w| OneJoint::new(from, to, limits, w)))
}
