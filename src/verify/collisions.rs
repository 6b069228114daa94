//! The collision pass of the dense checks: conservative advancement, all the way down.
//!
//! After a probe finds the arm `m` mm from any hit, no point of it can close that before it
//! has travelled `m`; the next probe is where the fastest point of the arm could first have
//! done so. The speed of any point is bounded by `sum over joints of |qd_j| * L_j`, `L_j` the
//! farthest any part beyond joint `j` (links, the tool stick, a carried block) can be from
//! joint `j`'s axis ([`lever_arms`]), and over the step each joint's speed by its speed at the
//! probe plus its peak acceleration times the time since (or by its peak speed in the
//! segment, whichever lets the step go further). Two moving parts close at up to twice that.
//! The steps shrink as the arm nears a hit, down to a floor: the step in which no point moves
//! more than [`RESOLUTION`] (at least [`MIN_PROBE_STEP`]), so an overlap deeper than that
//! cannot pass between two probes. Inside a hit probes come every sample period, and around
//! the deepest probe of a motion a golden-section search finds how deep it really goes.

use nalgebra::Isometry3;

use super::{Clearance, MAX_WORK, NEAR_TRAVEL, Report, SAMPLE_PERIOD, at, too_much_work};
use crate::collision::{Against, Collider, Contact, Nearest, Presses, Probe};
use crate::diagnostic::Code;
use crate::lang::mission::{InstructionKind, Mission, MoveKind};
use crate::plan::trajectory::{EventKind, Segment, Trajectory};
use crate::robot::{DOF, Joints, Robot};
use crate::source::Span;
use crate::state::ArmState;
use crate::world::World;

/// The farthest any point of the arm may move between two probes near a hit, mm: the depth of
/// an overlap that could pass unseen between them.
pub const RESOLUTION: f64 = 0.01;

/// The shortest step between two probes, s, however fast the arm moves.
pub const MIN_PROBE_STEP: f64 = 1e-6;

/// Golden-section steps refining the deepest overlap of a motion: the bracket shrinks to
/// 0.618^40, under a nanosecond of a millisecond bracket.
const REFINE_STEPS: usize = 40;

/// Each segment's peak joint speeds and accelerations (with what may lie between samples).
pub(super) struct Peak<'p> {
    /// Per segment, rad/s.
    pub(super) speeds: &'p [Joints],
    /// Per segment, rad/s^2.
    pub(super) accelerations: &'p [Joints],
}

/// The first contact of a motion and when it happened (s).
#[derive(Clone, Debug)]
struct Hit {
    contact: Contact,
    time: f64,
}

/// How fast the points of the arm can move in one segment.
struct Speeds {
    /// Lever arm of each joint, mm.
    arms: [f64; DOF],
    /// Peak speed of each joint in the segment, rad/s.
    peak: Joints,
    /// Peak acceleration of each joint in the segment, rad/s^2.
    acceleration: Joints,
}

impl Speeds {
    /// The fastest any point moves anywhere in the segment, mm/s.
    fn peak(&self) -> f64 {
        (0..DOF).map(|j| self.peak[j] * self.arms[j]).sum()
    }

    /// How long from a probe with joint velocities `qd` until a point of the arm can have
    /// moved `margin` (`factor` times as fast for two moving parts closing on each other), s:
    /// the next probe. At least the floor, the time to move [`RESOLUTION`].
    fn step(&self, qd: &Joints, margin: f64, factor: f64) -> f64 {
        let m = margin.max(RESOLUTION);
        let mut speed = 0.0;
        let mut gain = 0.0;
        for j in 0..DOF {
            speed += qd[j].abs().min(self.peak[j]) * self.arms[j];
            gain += self.acceleration[j] * self.arms[j];
        }
        let (speed, gain, peak) = (factor * speed, factor * gain, factor * self.peak());
        // A point's speed `s` after the probe is at most `speed + gain * s`: it travels
        // `speed * h + gain * h^2 / 2` in `h`.
        let local = if gain > 0.0 {
            2.0 * m / (speed + (speed * speed + 2.0 * gain * m).sqrt())
        } else if speed > 0.0 {
            m / speed
        } else {
            f64::INFINITY
        };
        let whole = if peak > 0.0 { m / peak } else { f64::INFINITY };
        local.max(whole).max(MIN_PROBE_STEP)
    }
}

/// How far from joint `i`'s axis any part of the arm beyond it can be (mm), counting the
/// links, a tool offset and a carried block: the lever arm for bounding point speeds.
fn lever_arms(robot: &Robot, tool: &Isometry3<f64>, block: f64) -> [f64; DOF] {
    let dh = robot.dh();
    let model = robot.collision();
    let widest = model.links.iter().map(|l| l.radius).fold(0.0, f64::max);
    let extra = tool.translation.vector.norm() + block + widest.max(model.tool_radius);
    std::array::from_fn(|i| {
        dh[i].a.abs() + dh[i + 1..].iter().map(|l| l.a.hypot(l.d)).sum::<f64>() + extra
    })
}

/// A bound on how fast any point of the arm (with this tool and a block of this diagonal) can
/// move when each joint moves at most at `qd_peak`, mm/s: the bound conservative advancement
/// relies on.
pub fn point_speed_bound(
    robot: &Robot,
    qd_peak: &Joints,
    tool: &Isometry3<f64>,
    block: f64,
) -> f64 {
    let arms = lever_arms(robot, tool, block);
    (0..DOF).map(|j| qd_peak[j].abs() * arms[j]).sum::<f64>()
}

/// What one probe found: the margins to a hit, the nearest distance, whether it is the lowest
/// clearance so far, and how deep its deepest hit goes.
#[derive(Clone, Copy, Debug)]
struct Found {
    margin: f64,
    self_margin: f64,
    nearest: f64,
    lowest: bool,
}

impl Found {
    /// How far past the nearest hit the arm is (positive inside a hit), mm.
    fn overshoot(&self) -> f64 {
        -self.margin.min(self.self_margin)
    }
}

/// The state the collision pass carries along the trajectory.
struct Pass<'a> {
    robot: &'a Robot,
    collider: Collider,
    world: World,
    presses: Presses,
    first_hit: Vec<Option<(f64, Hit)>>,
    /// The most probes the pass may make ([`MAX_WORK`] less the limit pass's samples).
    budget: usize,
}

impl Pass<'_> {
    /// Probes `seg` at `t` (into the segment), with the presses in `presses`.
    fn probe(
        &mut self,
        seg: &Segment,
        t: f64,
        presses: &mut Presses,
        report: &mut Report,
    ) -> (Found, Joints) {
        let state = seg.sample(t);
        let q = state.q;
        self.world.carry(&self.robot.flange(&q));
        let held = self.world.held.map(|h| h.block);
        let probe: Probe =
            self.collider
                .probe_pressing(&q, &seg.tool, &self.world.blocks, held, presses);
        report.probes += 1;
        let time = seg.start + t;
        let mut lowest = false;
        let mut nearest = f64::INFINITY;
        if let Some(Nearest { distance, between }) = probe.nearest {
            nearest = distance;
            if report
                .min_clearance
                .as_ref()
                .is_none_or(|c| distance < c.mm)
            {
                lowest = true;
                report.min_clearance = Some(Clearance {
                    mm: distance,
                    between,
                    time,
                    instruction: seg.instruction,
                });
            }
        }
        if let Some(contact) = probe.hits.into_iter().next() {
            // The first contact says where; the deepest says how bad.
            match &mut self.first_hit[seg.instruction] {
                Some((deepest, _)) => *deepest = deepest.max(contact.depth),
                none => *none = Some((contact.depth, Hit { contact, time })),
            }
        }
        let found = Found {
            margin: probe.margin,
            self_margin: probe.self_margin,
            nearest,
            lowest,
        };
        (found, state.qd)
    }

    /// Probes one segment from its start to its end: false when the budget ran out first.
    fn segment(&mut self, seg: &Segment, speeds: &Speeds, report: &mut Report) -> bool {
        let mut t = 0.0;
        // Every probe's time, the presses before it, and how far past a hit it was.
        let mut times: Vec<(f64, Presses, f64)> = Vec::new();
        // Which of `times` found the lowest clearance so far, if one in this segment did.
        let mut lowest = None;
        loop {
            let before = self.presses.clone();
            let mut presses = std::mem::take(&mut self.presses);
            let (found, qd) = self.probe(seg, t, &mut presses, report);
            self.presses = presses;
            if found.lowest {
                lowest = Some(times.len());
            }
            times.push((t, before, found.overshoot()));
            if t >= seg.duration {
                break;
            }
            if report.probes > self.budget {
                return false;
            }
            let step = if found.overshoot() >= 0.0 {
                // In a hit already: how deep it goes is refined afterwards.
                SAMPLE_PERIOD
            } else {
                speeds
                    .step(&qd, found.margin, 1.0)
                    .min(speeds.step(&qd, found.self_margin, 2.0))
            };
            t = (t + step).min(seg.duration);
        }
        if seg.duration <= 0.0 || times.len() < 2 {
            return true;
        }
        let bracket = |i: usize| {
            (
                times[i.saturating_sub(1)].0,
                times[(i + 1).min(times.len() - 1)].0,
                times[i.saturating_sub(1)].1.clone(),
            )
        };
        // The deepest overlap: a golden-section search between the neighbours of the deepest
        // probe, so that the depth reported is the one the arm comes to.
        let deepest = (0..times.len())
            .filter(|&i| times[i].2 > 0.0)
            .max_by(|&x, &y| times[x].2.total_cmp(&times[y].2));
        if let Some(i) = deepest {
            let (from, to, presses) = bracket(i);
            self.refine(seg, from, to, &presses, report);
        }
        // Probes far from everything are sparse; between the neighbours of the one with the
        // lowest clearance, look again densely, so that the reported minimum is the one the
        // arm really comes to. Where the clearance is well above the lowest, no point can close
        // the difference before the next probe.
        let bound = 2.0 * speeds.peak();
        if let (Some(i), true) = (lowest, bound > 0.0) {
            let near_step = (NEAR_TRAVEL / bound).max(SAMPLE_PERIOD);
            let (from, to, mut presses) = bracket(i);
            let mut t = from + near_step;
            while t < to {
                let (found, _) = self.probe(seg, t, &mut presses, report);
                let best = report
                    .min_clearance
                    .as_ref()
                    .map_or(found.nearest, |c| c.mm);
                t += ((found.nearest - best) / bound).max(near_step);
            }
        }
        true
    }

    /// The deepest point of a hit between `from` and `to`: a golden-section search for the
    /// largest overshoot, each probe counting towards the motion's deepest.
    fn refine(
        &mut self,
        seg: &Segment,
        from: f64,
        to: f64,
        presses: &Presses,
        report: &mut Report,
    ) {
        let ratio = (5.0_f64.sqrt() - 1.0) / 2.0;
        let (mut lo, mut hi) = (from, to);
        let depth_at = |pass: &mut Self, t: f64, report: &mut Report| {
            let mut presses = presses.clone();
            pass.probe(seg, t, &mut presses, report).0.overshoot()
        };
        let mut x1 = hi - ratio * (hi - lo);
        let mut x2 = lo + ratio * (hi - lo);
        let mut f1 = depth_at(self, x1, report);
        let mut f2 = depth_at(self, x2, report);
        for _ in 0..REFINE_STEPS {
            if f1 >= f2 {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - ratio * (hi - lo);
                f1 = depth_at(self, x1, report);
            } else {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + ratio * (hi - lo);
                f2 = depth_at(self, x2, report);
            }
        }
    }
}

/// The collision pass.
pub(super) fn collisions(
    trajectory: &Trajectory,
    mission: &Mission,
    robot: &Robot,
    start: &ArmState,
    peak: &Peak<'_>,
    work: usize,
    report: &mut Report,
) {
    // Without a collision model there is nothing to probe, but the world still follows the
    // suction: the plan's end state comes from here.
    let mut probing = !robot.collision().links.is_empty();
    let mut pass = Pass {
        robot,
        collider: Collider::new(robot, &mission.scene),
        world: start.world.clone(),
        presses: Presses::default(),
        first_hit: vec![None; mission.instructions.len()],
        budget: MAX_WORK.saturating_sub(work),
    };
    // Whether the world has changed since the last probe (nothing probed yet counts as changed).
    let mut changed = true;
    let largest_block = mission
        .scene
        .blocks
        .iter()
        .map(|b| b.size.norm())
        .fold(0.0, f64::max);
    for (k, seg) in trajectory.segments.iter().enumerate() {
        if probing && work + report.probes > MAX_WORK {
            // The world is still followed to the end; the arm is no longer probed.
            report
                .diagnostics
                .push(too_much_work(mission, seg.instruction));
            probing = false;
        }
        let speeds = Speeds {
            arms: lever_arms(robot, &seg.tool, largest_block),
            peak: peak.speeds.get(k).copied().unwrap_or_default(),
            acceleration: peak.accelerations.get(k).copied().unwrap_or_default(),
        };
        // A statement that takes no time leaves the arm where the last probe saw it: it needs a
        // probe of its own only when a switch of the suction has changed the world since.
        let seen = seg.duration <= 0.0 && !changed;
        if probing && !seen {
            changed = false;
            if !pass.segment(seg, &speeds, report) {
                report
                    .diagnostics
                    .push(too_much_work(mission, seg.instruction));
                probing = false;
            }
        }
        // An event happens after the arm has been probed where it is (which also probes the
        // start of a mission that begins with one).
        changed |= switch(trajectory, seg, robot, &mut pass.world);
    }
    let end = trajectory.sample(trajectory.duration()).state.q;
    pass.world.carry(&robot.flange(&end));
    report.world = Some(pass.world);
    report_hits(pass.first_hit, mission, report);
}

/// Carries out a suction switch at the start of `seg`, if it has one: whether it had.
fn switch(trajectory: &Trajectory, seg: &Segment, robot: &Robot, world: &mut World) -> bool {
    let event = seg.event.and_then(|e| trajectory.events.get(e));
    let Some(EventKind::Suction(on)) = event.map(|e| &e.kind) else {
        return false;
    };
    let flange = robot.flange(&seg.sample(0.0).q);
    world.switch_suction(*on, &flange, robot.suction());
    true
}

/// One collision error per instruction: where it first touched, and how deep it went.
fn report_hits(first_hit: Vec<Option<(f64, Hit)>>, mission: &Mission, report: &mut Report) {
    for (i, hit) in first_hit.into_iter().enumerate() {
        let Some((deepest, Hit { contact, time })) = hit else {
            continue;
        };
        let (a, b) = &contact.between;
        let how = if deepest >= 0.05 {
            format!(", up to {deepest:.2} mm deep")
        } else {
            String::new()
        };
        let help = if time <= 0.0 {
            // Found before anything moved: the state the mission starts from is at fault, not
            // a target or a path.
            let tool = if a == "tool" || b == "tool" {
                ", or change the `tool`"
            } else {
                ""
            };
            format!(
                "the mission starts with the {a} in the {b}: start it from joints clear of it \
                 (`--from`, or jog the arm clear before the run){tool}"
            )
        } else {
            hit_help(contact.against, b, mission, i)
        };
        let label = match mission.instructions[i].kind {
            _ if time <= 0.0 => "where the mission starts",
            InstructionKind::Move(_) => "during this motion",
            InstructionKind::Wait(_) => "while the arm waits here",
            _ => "here",
        };
        let mut diagnostic = at(
            mission,
            i,
            Code::Collision,
            format!("the {a} hits the {b} at t = {time:.3} s{how}"),
            label.to_string(),
            help,
        );
        if time > 0.0 {
            for fly in flown(mission, i).into_iter().flatten() {
                diagnostic = diagnostic
                    .with_secondary(fly, "`fly` changes the path into and out of this point");
            }
        }
        report.diagnostics.push(diagnostic);
    }
}

/// The `fly`s that shape the path of instruction `i`, a joint move: its own (it flies out of
/// its target) and the one of the motion before it (it flies into this one's start). A line
/// goes straight whether it flies or not: none.
fn flown(mission: &Mission, i: usize) -> [Option<Span>; 2] {
    let motion = |k: usize| match &mission.instructions[k].kind {
        InstructionKind::Move(m) => Some(m),
        _ => None,
    };
    let Some(this) = motion(i) else {
        return [None, None];
    };
    if this.kind == MoveKind::Linear {
        return [None, None];
    }
    let before = (0..i).rev().find_map(motion).and_then(|m| m.fly);
    [this.fly, before]
}

/// How to clear a hit during instruction `i` found after the mission has started, by what was
/// hit (`b`) and the motion: a line takes neither `via` nor `conf`, and a `fly` into or out of
/// the motion changes its path into and out of the point it flies through.
fn hit_help(against: Against, b: &str, mission: &Mission, i: usize) -> String {
    let line = matches!(
        &mission.instructions[i].kind,
        InstructionKind::Move(m) if m.kind == MoveKind::Linear
    );
    let mut help = match (against, line) {
        (Against::Table, _) => "raise the target or the path over the table".to_string(),
        (Against::Obstacle | Against::Block, false) => {
            format!("pass round the {b} with `via` points or higher, or move the target")
        }
        (Against::Obstacle | Against::Block, true) => format!(
            "a line goes straight: split it into lines that pass round the {b} or over it, \
             or go round it with a `moveJ ... via` before the line or in its place, or move \
             the target"
        ),
        (Against::Arm, false) => "reach the target in another configuration (`conf`), or pass \
                                  through joint positions clear of each other with `via`"
            .to_string(),
        (Against::Arm, true) => "a line keeps the configuration it starts in: reach its start \
                                 in another one (`conf` on the `moveJ` before it), or reach the \
                                 target with a `moveJ` instead"
            .to_string(),
    };
    let [own, before] = flown(mission, i);
    let leave_out = match (own.is_some(), before.is_some()) {
        (true, true) => Some("on this motion and on the one before it"),
        (true, false) => Some("on this motion"),
        (false, true) => Some("on the motion before it"),
        (false, false) => None,
    };
    if let Some(place) = leave_out {
        help.push_str(
            "; flying through a point changes the path into and out of it: if the hit is near \
             the point flown through, leave `fly` out ",
        );
        help.push_str(place);
        help.push_str(" (marked)");
    }
    help
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::lang::{MemoryLoader, load_source};

    fn mission(text: &str) -> Mission {
        load_source(
            Path::new("t.arm"),
            text,
            &MemoryLoader::new(),
            &Robot::zju1(),
        )
        .mission
    }

    #[test]
    fn a_line_is_not_told_to_take_via_or_conf() {
        let m = mission("home\nmoveL p(300, 0, 200, 180, 0, 0)\n");
        for against in [Against::Obstacle, Against::Block, Against::Arm] {
            let help = hit_help(against, "obstacle `pond`", &m, 1);
            assert!(!help.contains("with `via`"), "{help}");
            assert!(!help.contains("configuration (`conf`)"), "{help}");
            assert!(help.contains("moveJ"), "{help}");
        }
        // A joint move may take both.
        let m = mission("home\nmoveJ p(300, 0, 200, 180, 0, 0)\n");
        assert!(hit_help(Against::Obstacle, "obstacle `pond`", &m, 1).contains("`via` points"));
        assert!(hit_help(Against::Arm, "base", &m, 1).contains("(`conf`)"));
    }

    #[test]
    fn a_fly_into_or_out_of_the_motion_is_named() {
        let text = "moveJ j(10, 0, 0, 0, 0, 0) fly\nsuction on\nmoveJ j(20, 0, 0, 0, 0, 0) fly\n\
                    moveJ j(30, 0, 0, 0, 0, 0)\nmoveJ j(40, 0, 0, 0, 0, 0)\n";
        let m = mission(text);
        let help = |i| hit_help(Against::Table, "table", &m, i);
        assert!(
            help(0).ends_with("leave `fly` out on this motion (marked)"),
            "{}",
            help(0)
        );
        assert!(
            help(2).contains("on this motion and on the one before it"),
            "{}",
            help(2)
        );
        assert!(
            help(3).ends_with("on the motion before it (marked)"),
            "{}",
            help(3)
        );
        assert_eq!(help(4), "raise the target or the path over the table");
        assert_eq!(flown(&m, 1), [None, None]);
    }

    #[test]
    fn no_step_lets_a_point_travel_further_than_the_margin() {
        let robot = Robot::zju1();
        let arms = lever_arms(&robot, &Isometry3::identity(), 52.0);
        // A fixed pseudo-random walk over speeds, accelerations and margins.
        let mut seed = 11_u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..5000 {
            let peak = Joints::from_fn(|_, _| next() * 1.8);
            let qd = Joints::from_fn(|j, _| peak[j] * (2.0 * next() - 1.0));
            let acceleration = Joints::from_fn(|_, _| next() * 9.0);
            let speeds = Speeds {
                arms,
                peak,
                acceleration,
            };
            let margin = 10.0_f64.powf(4.0 * next() - 3.0);
            for factor in [1.0, 2.0] {
                let h = speeds.step(&qd, margin, factor);
                assert!(h >= MIN_PROBE_STEP);
                let m = margin.max(RESOLUTION);
                let mut speed = 0.0;
                let mut gain = 0.0;
                for j in 0..DOF {
                    speed += qd[j].abs() * arms[j] * factor;
                    gain += acceleration[j] * arms[j] * factor;
                }
                // Whichever bound the step came from holds: the travel at the probe's speed
                // growing with the peak acceleration, or at the segment's peak speed.
                let local = speed * h + gain * h * h / 2.0;
                let whole = factor * speeds.peak() * h;
                assert!(
                    local.min(whole) <= m * (1.0 + 1e-9) || h <= MIN_PROBE_STEP,
                    "{h} s travels {local} and {whole} mm for a margin of {m} mm"
                );
            }
        }
    }
}
