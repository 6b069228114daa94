//! Dense checks of a planned trajectory, part of `arm check`: the promise that a mission that
//! passes will not hit a limit or a wall.
//!
//! 1. Every segment is sampled every [`SAMPLE_PERIOD`] and at its ends (a hold at its ends
//!    only): each joint's position, velocity and acceleration against the arm's own limits, and
//!    their continuity (no jump where segments meet, no velocity change between samples faster
//!    than the acceleration limit allows), and the mean jerk of each joint between two samples
//!    against the motion's `jerk joint` setting (within [`JERK_SLACK`]; across a join, the
//!    higher of the two motions' settings); the worst finding per statement is reported, with
//!    the time. Every `moveL` sample is checked against its ideal pose (deviation and
//!    orientation error) and its IK branch.
//! 2. Collisions are probed by conservative advancement (`collisions.rs`): after a probe finds
//!    the arm `m` mm from any hit, the next probe is where the fastest point of the arm could
//!    first have moved `m`, down to steps in which no point moves more than [`RESOLUTION`];
//!    the deepest overlap of a motion is refined by a golden-section search. Blocks are picked
//!    up and set down as the course simulator
//!    does ([`crate::world`]).

use crate::diagnostic::short;
use crate::diagnostic::{Code, Diagnostic, Diagnostics};
use crate::geometry::rad_to_deg;
use crate::lang::mission::{InstructionKind, Mission};
use crate::plan::joint_state::JointState;
use crate::plan::line::LineProfile;
use crate::plan::trajectory::{Motion, Trajectory};
use crate::robot::{Joints, LinkFrames, Robot, Singularities};
use crate::state::ArmState;
use crate::world::World;

mod collisions;
mod sampling;

pub use collisions::{MIN_PROBE_STEP, RESOLUTION, point_speed_bound};
use collisions::{Peak, collisions};
pub use sampling::MAX_STEP;
use sampling::{Allowance, Samples};

/// Sampling period of the dense checks, s.
pub const SAMPLE_PERIOD: f64 = 1e-3;

/// Around the lowest clearance found, the farthest any point of the arm moves between two of
/// the probes that look for it again, mm, unless that is closer than one [`SAMPLE_PERIOD`].
pub const NEAR_TRAVEL: f64 = 0.05;

/// The least share of a joint's acceleration limit by which its acceleration may exceed the
/// largest sampled one between samples: far more than the default jerk adds within half a
/// sample period (a higher jerk setting widens it).
const ACCELERATION_SLACK: f64 = 0.05;

/// The most samples and probes the dense checks take for one mission: about 10 s of work on
/// one core. A mission that would need more is refused (`arm::too-large`).
pub const MAX_WORK: usize = 15_000_000;

/// Largest deviation of a `moveL` sample from its ideal pose, mm.
pub const LINE_DEVIATION_MM: f64 = 0.01;
/// Largest orientation error of a `moveL` sample, deg.
pub const LINE_ORIENTATION_DEG: f64 = 0.01;

/// Ratios above 1 by less than this are rounding, not an excess.
const RATIO_SLACK: f64 = 1e-6;

/// How far above a motion's jerk setting the mean joint jerk between two samples may go, as a
/// share of the setting. A joint move keeps its setting exactly; a line's timing bounds its
/// joints' jerk by the third derivative of the joints on the path's grid, while its samples
/// are IK at the pose itself, whose acceleration differs from the grid's by the grid's error
/// (the planner's own tests allow 2% on lines).
pub const JERK_SLACK: f64 = 0.02;

/// Peak joint velocity and acceleration of one segment, as fractions of the arm's limits.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Peaks {
    /// Highest `|qd| / limit` over the joints and samples.
    pub velocity: f64,
    /// Highest `|qdd| / limit`.
    pub acceleration: f64,
}

/// The nearest the arm came to anything.
#[derive(Clone, Debug, PartialEq)]
pub struct Clearance {
    /// Distance, mm.
    pub mm: f64,
    /// What came near what.
    pub between: (String, String),
    /// When, s.
    pub time: f64,
    /// The instruction running then.
    pub instruction: usize,
}

/// What the dense checks found.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Limit excesses, line errors, collisions.
    pub diagnostics: Diagnostics,
    /// Per segment of the trajectory.
    pub peaks: Vec<Peaks>,
    /// Highest velocity ratio anywhere.
    pub peak_velocity_ratio: f64,
    /// Highest acceleration ratio anywhere.
    pub peak_acceleration_ratio: f64,
    /// Highest ratio of a joint's mean jerk between two samples to the jerk setting of the
    /// motions they belong to.
    pub peak_jerk_ratio: f64,
    /// The nearest approach (none when the scene has nothing to approach).
    pub min_clearance: Option<Clearance>,
    /// Largest deviation of a line sample from its ideal pose, mm.
    pub max_line_deviation_mm: f64,
    /// Largest orientation error of a line sample, deg.
    pub max_line_orientation_error_deg: f64,
    /// Samples taken in the limit pass.
    pub samples: usize,
    /// Collision probes made.
    pub probes: usize,
    /// The world as the plan leaves it: blocks carried, set down and settled.
    pub world: Option<World>,
}

/// The worst of something per instruction: `(amount, message, time)`.
type Worst = Vec<Option<(f64, String, f64)>>;

/// Runs the dense checks on `trajectory`, planned from `mission` for `robot` from `start`.
pub fn verify(
    trajectory: &Trajectory,
    mission: &Mission,
    robot: &Robot,
    start: &ArmState,
) -> Report {
    let n = mission.instructions.len();
    let mut report = Report {
        peaks: vec![Peaks::default(); trajectory.segments.len()],
        ..Report::default()
    };
    let mut worst_limit: Worst = vec![None; n];
    let mut worst_line: Worst = vec![None; n];
    let mut worst_jerk: Worst = vec![None; n];
    let jerk_settings = jerk_settings(mission);
    let mut speeds = vec![Joints::zeros(); trajectory.segments.len()];
    let mut accelerations = vec![Joints::zeros(); trajectory.segments.len()];
    // The last sample of a motion, across segment joins (events between motions are skipped).
    let mut previous: Option<Previous> = None;
    let allowance = Allowance::new(robot);
    let jerk = largest_joint_jerk(mission);
    let mut work = 0;
    for (k, seg) in trajectory.segments.iter().enumerate() {
        if work > MAX_WORK {
            report
                .diagnostics
                .push(too_much_work(mission, seg.instruction));
            return report;
        }
        let mut samples = Samples::new(seg, &allowance);
        for (t, state, on_line) in samples.by_ref() {
            report.samples += 1;
            let time = seg.start + t;
            limits(
                robot,
                &state.q,
                &state.qd,
                &state.qdd,
                &mut report.peaks[k],
                &mut worst_limit[seg.instruction],
                time,
            );
            speeds[k] = speeds[k].zip_map(&state.qd, |peak, qd| peak.max(qd.abs()));
            accelerations[k] = accelerations[k].zip_map(&state.qdd, |peak, a| peak.max(a.abs()));
            if seg.duration > 0.0 {
                if let Some(p) = &previous {
                    // Across a join of two motions the interval is in both: either's setting.
                    let before = trajectory.segments[p.segment].instruction;
                    let setting = jerk_settings[seg.instruction].max(jerk_settings[before]);
                    let ratio = continuity(
                        robot,
                        p.step_to(k, seg.start, t),
                        &state,
                        (setting, time),
                        &mut worst_limit[seg.instruction],
                        &mut worst_jerk[seg.instruction],
                    );
                    report.peak_jerk_ratio = report.peak_jerk_ratio.max(ratio);
                }
                previous = Some(Previous {
                    segment: k,
                    start: seg.start,
                    t,
                    state,
                });
            }
            if let (Motion::Line(line), Some((u, frames))) = (&seg.motion, &on_line) {
                line_sample(
                    robot,
                    line,
                    (*u, frames),
                    time,
                    &state.q,
                    &mut report,
                    &mut worst_line[seg.instruction],
                );
            }
        }
        if !matches!(seg.motion, Motion::Hold(_)) {
            // Between samples a joint may go faster than any sample saw, by at most the
            // velocity change a step may see.
            for (j, peak) in speeds[k].iter_mut().enumerate() {
                *peak += allowance.velocity_slack(j);
            }
            // And its acceleration: by what the jerk adds within half a sample period (twice
            // that, for the jerk a line's joints may have over the setting), at least this
            // share of the limit.
            for (peak, l) in accelerations[k].iter_mut().zip(robot.limits()) {
                *peak += (ACCELERATION_SLACK * l.max_acceleration).max(jerk * SAMPLE_PERIOD);
            }
        }
        work += samples.taken;
        report.peak_velocity_ratio = report.peak_velocity_ratio.max(report.peaks[k].velocity);
        report.peak_acceleration_ratio = report
            .peak_acceleration_ratio
            .max(report.peaks[k].acceleration);
    }
    report_worst(mission, worst_limit, worst_jerk, worst_line, &mut report);
    collisions(
        trajectory,
        mission,
        robot,
        start,
        &Peak {
            speeds: &speeds,
            accelerations: &accelerations,
        },
        work,
        &mut report,
    );
    report
}

/// The worst limit excess (a planner fault), the worst line error and the worst jerk excess (a
/// planner fault too, with the settings that avoid it) of each instruction, in that order.
fn report_worst(
    mission: &Mission,
    worst_limit: Worst,
    worst_jerk: Worst,
    worst_line: Worst,
    report: &mut Report,
) {
    const FAULT: &str = "this is a planner fault the check caught, not a fault of the script: \
                         please report the script";
    let jerk_help = format!(
        "{FAULT}; until it is fixed, a lower speed or acceleration for this motion (`speed \
         joint`, `accel joint`, or on a line `speed linear`, `accel linear`) or a higher `jerk \
         joint` setting avoids it"
    );
    let kinds = [
        (
            worst_limit,
            Code::Planner,
            "within this motion",
            FAULT.to_string(),
        ),
        (
            worst_line,
            Code::Line,
            "along this line",
            "move the line away from singularities and joint limits, or use `moveJ`".to_string(),
        ),
        (worst_jerk, Code::Planner, "within this motion", jerk_help),
    ];
    for (worst, code, label, help) in kinds {
        for (i, worst) in worst.into_iter().enumerate() {
            if let Some((_, message, time)) = worst {
                report.diagnostics.push(at(
                    mission,
                    i,
                    code,
                    format!("{message} at t = {time:.3} s"),
                    label.to_string(),
                    help.clone(),
                ));
            }
        }
    }
}

/// The error for a mission whose dense checks would take more than [`MAX_WORK`] samples and
/// probes, at the instruction they had come to.
fn too_much_work(mission: &Mission, instruction: usize) -> Diagnostic {
    at(
        mission,
        instruction,
        Code::TooLarge,
        format!(
            "the dense check of this mission needs more than {MAX_WORK} samples and probes \
             (about {:.1} h of motion near the limits); it stopped here",
            MAX_WORK as f64 * SAMPLE_PERIOD / 3600.0
        ),
        "checked up to here".to_string(),
        "shorten the mission (fewer or shorter motions, fewer repetitions), or check it in \
         parts with `--from`"
            .to_string(),
    )
}

/// Checks one `moveL` sample, at `u` along the line with the arm's link frames `frames` at
/// joints `q`, against its ideal pose and branch.
fn line_sample(
    robot: &Robot,
    line: &LineProfile,
    (u, frames): (f64, &LinkFrames),
    time: f64,
    q: &Joints,
    report: &mut Report,
    worst: &mut Option<(f64, String, f64)>,
) {
    let path = line.path();
    let ideal = path.pose_at(u);
    let actual = frames.tool;
    let deviation = (actual.translation.vector - ideal.translation.vector).norm();
    let rel = ideal.rotation.inverse() * actual.rotation;
    let angle = rad_to_deg(2.0 * rel.imag().norm().atan2(rel.scalar().abs()));
    report.max_line_deviation_mm = report.max_line_deviation_mm.max(deviation);
    report.max_line_orientation_error_deg = report.max_line_orientation_error_deg.max(angle);
    let excess = (deviation / LINE_DEVIATION_MM).max(angle / LINE_ORIENTATION_DEG);
    if excess > 1.0 {
        note(worst, excess, time, || {
            format!(
                "the tool leaves the line by {} mm and {} deg",
                short(deviation),
                short(angle)
            )
        });
    }
    let (branch, singular) = robot.branch_of_frames(q, frames);
    if !path
        .branch()
        .compatible(Singularities::default(), branch, singular)
    {
        note(worst, f64::INFINITY, time, || {
            format!(
                "the line changes IK branch to {branch} (it started on {})",
                path.branch()
            )
        });
    }
}

/// The sample before, where it was taken: its segment and the time within it.
struct Previous {
    segment: usize,
    start: f64,
    t: f64,
    state: JointState,
}

impl Previous {
    /// The time from this sample to one at `t` within segment `segment` (starting at `start`),
    /// and this sample's state. Within a segment the step is taken between segment times, which
    /// keep their precision however late the segment runs (`start + t` at 1e8 s has lost all
    /// but 1e-8 s of it, a hundred-thousandth of a sample step); across segments a step within
    /// the rounding of the absolute time is a join, 0.
    fn step_to(&self, segment: usize, start: f64, t: f64) -> (f64, &JointState) {
        if segment == self.segment {
            return (t - self.t, &self.state);
        }
        let (before, now) = (self.start + self.t, start + t);
        let rounding = 4.0 * f64::EPSILON * now.abs().max(1.0);
        let dt = now - before;
        (if dt.abs() <= rounding { 0.0 } else { dt }, &self.state)
    }
}

/// The largest joint jerk any motion of the mission may use, rad/s^3: the setting can be
/// raised far above its default, and with it what the acceleration does between samples.
fn largest_joint_jerk(mission: &Mission) -> f64 {
    mission
        .instructions
        .iter()
        .filter_map(|i| match &i.kind {
            InstructionKind::Move(mv) => Some(mv.limits.joint_jerk),
            _ => None,
        })
        .fold(0.0, f64::max)
}

/// The checks between a sample and the one `dt` before it (`step`): a jump (into
/// `worst_limit`) and the mean jerk against `setting` (rad/s^3, into `worst_jerk`), noted at
/// `time`; returns the highest ratio of a mean jerk to the setting.
fn continuity(
    robot: &Robot,
    (dt, last): (f64, &JointState),
    state: &JointState,
    (setting, time): (f64, f64),
    worst_limit: &mut Option<(f64, String, f64)>,
    worst_jerk: &mut Option<(f64, String, f64)>,
) -> f64 {
    if let Some(jump) = jump(robot, dt, last, state) {
        note(worst_limit, f64::INFINITY, time, || jump);
    }
    mean_jerk(dt, last, state, setting, time, worst_jerk)
}

/// Each instruction's joint jerk setting, rad/s^3 (0 for what is not a motion).
fn jerk_settings(mission: &Mission) -> Vec<f64> {
    mission
        .instructions
        .iter()
        .map(|i| match &i.kind {
            InstructionKind::Move(mv) => mv.limits.joint_jerk,
            _ => 0.0,
        })
        .collect()
}

/// Checks the mean jerk of each joint between a sample and the one `dt` before it,
/// `(qdd - qdd_last) / dt`, against `setting` (rad/s^3) with [`JERK_SLACK`]: a mean never
/// exceeds the largest value, so a mean above the setting is a jerk above it. The worst excess
/// is noted at `time`; returns the highest ratio to the setting (0 where segments meet, whose
/// accelerations [`jump`] compares).
fn mean_jerk(
    dt: f64,
    last: &JointState,
    state: &JointState,
    setting: f64,
    time: f64,
    worst: &mut Option<(f64, String, f64)>,
) -> f64 {
    if dt <= 1e-12 {
        return 0.0;
    }
    let mut highest = 0.0_f64;
    for j in 0..state.qdd.len() {
        let change = (state.qdd[j] - last.qdd[j]).abs();
        // A change within rounding of the accelerations is no jerk, however short the step.
        if change <= 1e-9 {
            continue;
        }
        let jerk = change / dt;
        let ratio = if setting > 0.0 {
            jerk / setting
        } else {
            f64::INFINITY
        };
        highest = highest.max(ratio);
        if ratio > 1.0 + JERK_SLACK {
            note(worst, ratio, time, || {
                format!(
                    "joint {}'s jerk reaches {} deg/s^3 between samples {} ms apart, {}% over \
                     the motion's `jerk joint` setting of {} deg/s^3",
                    j + 1,
                    short(rad_to_deg(jerk)),
                    short(dt * 1e3),
                    short((ratio - 1.0) * 100.0),
                    short(rad_to_deg(setting))
                )
            });
        }
    }
    highest
}

/// A jump in velocity or acceleration between a sample and the one `dt` before: where two
/// segments meet (the same time) any difference is one; between samples, a velocity change
/// faster than the acceleration limit allows. What continuity promises, checked.
fn jump(robot: &Robot, dt: f64, last: &JointState, state: &JointState) -> Option<String> {
    for (j, l) in robot.limits().iter().enumerate() {
        let dq = (state.q[j] - last.q[j]).abs();
        let position_jumps = if dt <= 1e-12 {
            dq > 1e-9
        } else {
            dq > l.max_velocity * dt * (1.0 + RATIO_SLACK) + 1e-9
        };
        if position_jumps {
            return Some(format!(
                "joint {} jumps from {} to {} deg",
                j + 1,
                short(rad_to_deg(last.q[j])),
                short(rad_to_deg(state.q[j]))
            ));
        }
        let dv = (state.qd[j] - last.qd[j]).abs();
        let da = (state.qdd[j] - last.qdd[j]).abs();
        // Where segments meet, a change the limit would allow within a hundredth of a sample
        // period is rounding (lines meeting at under 0.002 deg, as typed coordinates give).
        let velocity_jumps = if dt <= 1e-12 {
            dv > 0.01 * l.max_acceleration * SAMPLE_PERIOD
        } else {
            dv > l.max_acceleration * dt * (1.0 + RATIO_SLACK) + 1e-9
        };
        if velocity_jumps {
            return Some(format!(
                "joint {}'s velocity jumps from {} to {} deg/s",
                j + 1,
                short(rad_to_deg(last.qd[j])),
                short(rad_to_deg(state.qd[j]))
            ));
        }
        if dt <= 1e-12 && da > 1e-4 * l.max_acceleration {
            return Some(format!(
                "joint {}'s acceleration jumps from {} to {} deg/s^2",
                j + 1,
                short(rad_to_deg(last.qdd[j])),
                short(rad_to_deg(state.qdd[j]))
            ));
        }
    }
    None
}

/// Checks one sample against the arm's hard limits.
fn limits(
    robot: &Robot,
    q: &Joints,
    qd: &Joints,
    qdd: &Joints,
    peaks: &mut Peaks,
    worst: &mut Option<(f64, String, f64)>,
    time: f64,
) {
    for (j, l) in robot.limits().iter().enumerate() {
        let v = qd[j].abs() / l.max_velocity;
        let a = qdd[j].abs() / l.max_acceleration;
        peaks.velocity = peaks.velocity.max(v);
        peaks.acceleration = peaks.acceleration.max(a);
        let excess = l.excess(q[j]);
        if excess > crate::robot::LIMIT_TOLERANCE {
            note(worst, 1.0 + excess, time, || {
                format!(
                    "joint {} reaches {} deg; its limit is {} deg",
                    j + 1,
                    short(rad_to_deg(q[j])),
                    short(rad_to_deg(l.nearest_limit(q[j])))
                )
            });
        }
        if v > 1.0 + RATIO_SLACK {
            note(worst, v, time, || {
                format!(
                    "joint {} reaches {} deg/s; its limit is {} deg/s",
                    j + 1,
                    short(rad_to_deg(qd[j].abs())),
                    short(rad_to_deg(l.max_velocity))
                )
            });
        }
        if a > 1.0 + RATIO_SLACK {
            note(worst, a, time, || {
                format!(
                    "joint {} reaches {} deg/s^2; its limit is {} deg/s^2",
                    j + 1,
                    short(rad_to_deg(qdd[j].abs())),
                    short(rad_to_deg(l.max_acceleration))
                )
            });
        }
    }
}

/// Keeps the worst finding.
fn note(
    worst: &mut Option<(f64, String, f64)>,
    amount: f64,
    time: f64,
    message: impl FnOnce() -> String,
) {
    if worst.as_ref().is_none_or(|(w, _, _)| amount > *w) {
        *worst = Some((amount, message(), time));
    }
}

/// A diagnostic at instruction `i`'s statement.
fn at(
    mission: &Mission,
    i: usize,
    code: Code,
    message: String,
    label: String,
    help: String,
) -> Diagnostic {
    let instruction = &mission.instructions[i];
    Diagnostic::error(code, instruction.span, message)
        .label(label)
        .help(help)
        .called_from(&instruction.calls)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use nalgebra::Isometry3;

    use super::*;
    use crate::lang::{MemoryLoader, load_source};
    use crate::plan::scurve::{ProfileLimits, SCurve};
    use crate::plan::trajectory::{Segment, SegmentKind};

    /// A segment moving joint 1 by 10 deg on `profile` (normalized), from `start`, for
    /// instruction `instruction`.
    fn joint1_move(start: f64, instruction: usize, profile: Box<SCurve>) -> Segment {
        let mut delta = Joints::zeros();
        delta[0] = 10.0_f64.to_radians();
        Segment {
            start,
            duration: profile.duration(),
            instruction,
            kind: SegmentKind::MoveJ,
            motion: Motion::Synchronized {
                from: Joints::zeros(),
                delta,
                profile,
            },
            tool: Isometry3::identity(),
            event: None,
        }
    }

    /// A trajectory of `segments` from the zero position, without events.
    fn trajectory_of(segments: Vec<Segment>) -> Trajectory {
        Trajectory {
            segments,
            events: Vec::new(),
            start: Joints::zeros(),
            start_suction: false,
            start_tool: Isometry3::identity(),
        }
    }

    /// A wait of `wait` seconds, then a joint move of joint 1 by 10 deg starting with
    /// `velocity` (rad/s): a jump unless 0.
    fn wait_then_move(wait: f64, velocity: f64) -> (Mission, Trajectory) {
        let robot = Robot::zju1();
        let text = "wait 1s\nmoveJ j(10, 0, 0, 0, 0, 0)\n";
        let loaded = load_source(Path::new("t.arm"), text, &MemoryLoader::new(), &robot);
        let delta = 10.0_f64.to_radians();
        // Well inside joint 1's limits and the default jerk, in units of the move.
        let limits = ProfileLimits {
            v: 1.0 / delta,
            a: 5.0 / delta,
            j: 2000.0_f64.to_radians() / delta,
        };
        let profile = SCurve::plan(1.0, velocity / delta, 0.0, &limits).expect("a profile");
        let hold = Segment {
            start: 0.0,
            duration: wait,
            instruction: 0,
            kind: SegmentKind::Wait,
            motion: Motion::Hold(Joints::zeros()),
            tool: Isometry3::identity(),
            event: None,
        };
        let trajectory = trajectory_of(vec![hold, joint1_move(wait, 1, Box::new(profile))]);
        (loaded.mission, trajectory)
    }

    /// A joint move of joint 1 by 10 deg on an S-curve with joint jerk `jerk_deg` (deg/s^3),
    /// under speed and acceleration limits, for a mission whose `jerk joint` setting is
    /// `setting_deg`.
    fn move_with_jerk(jerk_deg: f64, setting_deg: f64) -> (Mission, Trajectory) {
        let robot = Robot::zju1();
        let text = format!("jerk joint {setting_deg}deg/s^3\nmoveJ j(10, 0, 0, 0, 0, 0)\n");
        let loaded = load_source(Path::new("t.arm"), &text, &MemoryLoader::new(), &robot);
        let delta = 10.0_f64.to_radians();
        let limits = ProfileLimits {
            v: 1.0 / delta,
            a: 5.0 / delta,
            j: jerk_deg.to_radians() / delta,
        };
        let profile = SCurve::rest_to_rest(1.0, &limits);
        (
            loaded.mission,
            trajectory_of(vec![joint1_move(0.0, 0, Box::new(profile))]),
        )
    }

    #[test]
    fn a_jerk_over_the_setting_is_caught() {
        let robot = Robot::zju1();
        // Within the setting, to the rounding of the profile: no finding.
        let (mission, within) = move_with_jerk(2500.0, 2500.0);
        let start = ArmState::new(&mission.scene, Joints::zeros());
        let report = verify(&within, &mission, &robot, &start);
        assert!(report.diagnostics.is_empty(), "{:?}", report.diagnostics);
        assert!(
            (report.peak_jerk_ratio - 1.0).abs() < 1e-6,
            "{}",
            report.peak_jerk_ratio
        );
        // Ten times the setting, speed and acceleration still within the arm's limits.
        let (mission, spiking) = move_with_jerk(25_000.0, 2500.0);
        let report = verify(&spiking, &mission, &robot, &start);
        let found: Vec<_> = report.diagnostics.iter().collect();
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].code, Code::Planner);
        assert!(
            found[0]
                .message
                .contains("joint 1's jerk reaches 25000 deg/s^3")
                && found[0].message.contains("900% over")
                && found[0].message.contains("setting of 2500 deg/s^3"),
            "{}",
            found[0].message
        );
        assert!(
            found[0]
                .help
                .as_deref()
                .is_some_and(|h| h.contains("`jerk joint`")),
            "{:?}",
            found[0].help
        );
        // The same motion under a setting that allows it: no finding.
        let (mission, allowed) = move_with_jerk(25_000.0, 30_000.0);
        let report = verify(&allowed, &mission, &robot, &start);
        assert!(report.diagnostics.is_empty(), "{:?}", report.diagnostics);
    }

    #[test]
    fn a_velocity_jump_between_segments_is_caught() {
        let robot = Robot::zju1();
        let (mission, smooth) = wait_then_move(1.0, 0.0);
        let start = ArmState::new(&mission.scene, Joints::zeros());
        let report = verify(&smooth, &mission, &robot, &start);
        assert!(report.diagnostics.is_empty(), "{:?}", report.diagnostics);
        let (mission, jumping) = wait_then_move(1.0, 0.3);
        let report = verify(&jumping, &mission, &robot, &start);
        let found: Vec<_> = report.diagnostics.iter().collect();
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].code, Code::Planner);
        assert!(
            found[0]
                .message
                .contains("joint 1's velocity jumps from 0 to 17.189 deg/s"),
            "{}",
            found[0].message
        );
    }

    /// A move that starts a thousand days in: its samples' absolute times have lost all but
    /// 1e-8 s of precision, which must not read as a jump (it did, from a student's script),
    /// while a true jump there is still caught.
    #[test]
    fn a_late_motion_is_smooth_and_a_late_jump_is_caught() {
        let robot = Robot::zju1();
        let late = 1000.0 * 86400.0;
        let (mission, smooth) = wait_then_move(late, 0.0);
        let start = ArmState::new(&mission.scene, Joints::zeros());
        let report = verify(&smooth, &mission, &robot, &start);
        assert!(report.diagnostics.is_empty(), "{:?}", report.diagnostics);
        let (mission, jumping) = wait_then_move(late, 0.3);
        let report = verify(&jumping, &mission, &robot, &start);
        let found: Vec<_> = report.diagnostics.iter().collect();
        assert_eq!(found.len(), 1, "{found:?}");
        assert!(
            found[0].message.contains("velocity jumps"),
            "{}",
            found[0].message
        );
    }
}
