//! Every motion's targets resolved to joint states, in order, from the start state: reach,
//! joint limits, `conf(...)` branches, and lines that must stay on the branch they start on.
//! The suction cup is followed along so that `suction on` with nothing to take is reported.

use super::reach::Advisor;
use super::{ResolvedMove, Step};
use crate::diagnostic::short;
use crate::diagnostic::{Code, Diagnostic, Diagnostics};
use crate::geometry::{Pose, rad_to_deg};
use crate::lang::mission::{
    Instruction, InstructionKind, Mission, Move, MoveKind, Target, Waypoint,
};
use crate::robot::{Branch, IkError, Joints, ReachFailure, Robot, Singularities, mm_text};
use crate::state::ArmState;
use crate::world::{Capture, World};

/// A block released higher than this above what it lands on gets a warning (mm).
const DROP_WARNING_MM: f64 = 5.0;

/// Walks the mission and resolves every motion. Returns one step per instruction that could be
/// resolved (`None` for one that could not).
pub(super) fn resolve(
    mission: &Mission,
    robot: &Robot,
    start: &ArmState,
    diagnostics: &mut Diagnostics,
) -> Vec<Option<Step>> {
    let mut q = start.joints;
    let mut world = start.world.clone();
    let mut tooled = robot.clone().with_tool(start.tool);
    let mut steps = Vec::with_capacity(mission.instructions.len());
    let mut advisor = Advisor::new(robot, &mission.scene);
    for instruction in &mission.instructions {
        let step = match &instruction.kind {
            InstructionKind::Move(mv) => {
                if *tooled.tool() != mv.tool {
                    tooled = robot.clone().with_tool(mv.tool);
                }
                let mut notes = Vec::new();
                let resolved = resolve_move(&tooled, mv, &q, instruction, &mut advisor, &mut notes);
                for note in notes {
                    diagnostics.push(note.called_from(&instruction.calls));
                }
                match resolved {
                    Ok(resolved) => {
                        q = resolved.end;
                        // The cup is the flange's suction tip, whatever the `tool` setting.
                        world.carry(&robot.flange(&q));
                        Some(Step::Move(resolved))
                    }
                    Err(d) => {
                        diagnostics.push(d);
                        None
                    }
                }
            }
            InstructionKind::Suction(on) => {
                let tool = robot.flange(&q);
                if *on {
                    let found = match world.suction_on(&tool, robot.suction()) {
                        Capture::Took(block) => riding(&world, block, instruction),
                        Capture::Nothing(miss) => {
                            let mut d = nothing_to_take(robot, &world, miss.as_ref(), instruction);
                            if *tooled.tool() != nalgebra::Isometry3::identity() {
                                if let Some(help) = d.help.as_mut() {
                                    help.push_str(
                                        " (a `tool` setting is in effect: targets place the \
                                         tool point, and the cup sits behind it)",
                                    );
                                }
                            }
                            Some(d)
                        }
                    };
                    diagnostics.extend_from(found);
                } else if let Some((block, fall)) = world.suction_off(&tool) {
                    if world.tips(block) {
                        let name = &world.blocks[block].name;
                        let d = Diagnostic::warning(
                            Code::Suction,
                            instruction.span,
                            format!("`{name}` is set down with its centre over nothing that holds it"),
                        )
                        .label("it would tip off here")
                        .help("set the block down with its centre over the block or obstacle it rests on")
                        .called_from(&instruction.calls);
                        diagnostics.push(d);
                    } else if fall > DROP_WARNING_MM {
                        let name = &world.blocks[block].name;
                        let d = Diagnostic::warning(
                            Code::Suction,
                            instruction.span,
                            format!(
                                "`{name}` is released {} mm above what it lands on",
                                short(fall)
                            ),
                        )
                        .label("the block falls from here")
                        .help("lower the cup onto the place before `suction off`")
                        .called_from(&instruction.calls);
                        diagnostics.push(d);
                    }
                }
                Some(Step::Suction(*on))
            }
            InstructionKind::Wait(t) => Some(Step::Wait(*t)),
            InstructionKind::Log(text) => Some(Step::Log(text.clone())),
        };
        steps.push(step);
    }
    steps
}

/// Taking `block` with another block resting on it: an error, since that block would ride
/// along unchecked or fall.
fn riding(world: &World, block: usize, instruction: &Instruction) -> Option<Diagnostic> {
    let on = world.resting_on(block)?;
    let (taken, top) = (&world.blocks[block].name, &world.blocks[on].name);
    let d = Diagnostic::error(
        Code::Suction,
        instruction.span,
        format!("`{top}` rests on `{taken}`: taking `{taken}` would carry it along or drop it"),
    )
    .label(format!("takes `{taken}`"))
    .help(format!("take `{top}` off first"))
    .called_from(&instruction.calls);
    Some(d)
}

fn nothing_to_take(
    robot: &Robot,
    world: &World,
    miss: Option<&crate::world::CaptureMiss>,
    instruction: &Instruction,
) -> Diagnostic {
    let cup = robot.suction();
    let d = Diagnostic::warning(
        Code::Suction,
        instruction.span,
        "`suction on` with no block in reach of the cup",
    )
    .label("nothing to take here")
    .called_from(&instruction.calls);
    let Some(m) = miss else {
        return d.help(
            "the scene declares no free block; declare one with `block NAME at ... size ...`",
        );
    };
    let name = &world.blocks[m.block].name;
    let mut reasons = Vec::new();
    if m.offset >= cup.max_offset {
        reasons.push(format!(
            "{} mm from its centre (at most {})",
            short(m.offset),
            short(cup.max_offset)
        ));
    }
    if m.gap.abs() > cup.max_gap {
        reasons.push(format!(
            "{} mm {} its top (at most {})",
            short(m.gap.abs()),
            if m.gap >= 0.0 { "above" } else { "below" },
            short(cup.max_gap)
        ));
    }
    if m.tilt >= cup.max_tilt {
        reasons.push(format!(
            "tilted {} deg from its axis (at most {})",
            short(rad_to_deg(m.tilt)),
            short(rad_to_deg(cup.max_tilt))
        ));
    }
    d.help(format!(
        "the nearest block, `{name}`, is out of capture range: the cup is {}; move onto `top({name})` first",
        reasons.join(", ")
    ))
}

/// One motion's joint states; warnings about targets it can reach are added to `notes`.
fn resolve_move(
    robot: &Robot,
    mv: &Move,
    from: &Joints,
    instruction: &Instruction,
    advisor: &mut Advisor,
    notes: &mut Vec<Diagnostic>,
) -> Result<ResolvedMove, Diagnostic> {
    let calls = &instruction.calls;
    match mv.kind {
        MoveKind::Joint => {
            let mut at = *from;
            let mut via = Vec::with_capacity(mv.via.len());
            for point in &mv.via {
                at = joint_target(robot, point, None, &at, "via point", advisor, notes)
                    .map_err(|d| d.called_from(calls))?;
                via.push(at);
            }
            let conf = mv.conf.map(|(b, _)| b);
            let end = joint_target(robot, &mv.target, conf, &at, "target", advisor, notes)
                .map_err(|d| d.called_from(calls))?;
            if let (Some((wanted, span)), Target::Joints(q)) = (mv.conf, mv.target.target) {
                let (branch, singular) = robot.branch_of(&q);
                if !wanted.compatible(Singularities::default(), branch, singular) {
                    return Err(Diagnostic::error(
                        Code::Branch,
                        span,
                        format!("these joints are on branch {branch}, not {wanted}"),
                    )
                    .label("contradicts the joints target")
                    .with_secondary(mv.target.span, format!("on {branch}"))
                    .help("a joints target has its own branch: remove `conf`, or give a pose")
                    .called_from(calls));
                }
            }
            Ok(ResolvedMove {
                start: *from,
                via,
                end,
                branch: None,
            })
        }
        MoveKind::Linear => {
            let (branch, singular) = robot.branch_of(from);
            let (pose, wanted) = match mv.target.target {
                Target::Pose(p) => (p, None),
                Target::Joints(q) => {
                    limits_of(robot, &q, &mv.target, "target").map_err(|d| d.called_from(calls))?;
                    (robot.fk(&q), Some(q))
                }
            };
            let start = LineStart {
                branch,
                singular,
                from,
            };
            let end = line_end(robot, &pose, &start, &mv.target, advisor)
                .map_err(|d| d.called_from(calls))?;
            if let Some(q) = wanted {
                if (end - q).amax() > 1e-6 {
                    let d = Diagnostic::error(
                        Code::Branch,
                        mv.target.span,
                        "the line reaches this pose in another joint configuration",
                    )
                    .label(format!("the line ends at {}", joints_text(&end)))
                    .help("a line ends on the branch it starts on; reach these joints with `moveJ`")
                    .called_from(calls);
                    return Err(d);
                }
            }
            Ok(ResolvedMove {
                start: *from,
                via: Vec::new(),
                end,
                branch: Some(branch),
            })
        }
    }
}

/// A joint-move target: joints checked against the limits, or a pose solved nearest `from`
/// (on the `conf` branch when given). A pose reached, without `conf`, only by swinging joint 1
/// round behind the arm adds a warning to `notes`.
fn joint_target(
    robot: &Robot,
    point: &Waypoint,
    conf: Option<Branch>,
    from: &Joints,
    what: &str,
    advisor: &mut Advisor,
    notes: &mut Vec<Diagnostic>,
) -> Result<Joints, Diagnostic> {
    let unsolved = |e: &IkError, pose: &Pose, advisor: &mut Advisor| {
        let ctx = Unsolved {
            robot,
            point,
            pose,
            from,
            what,
        };
        ik_diagnostic(e, &ctx, advisor)
    };
    match point.target {
        Target::Joints(q) => {
            limits_of(robot, &q, point, what)?;
            Ok(q)
        }
        Target::Pose(pose) => {
            if let Some(b) = conf {
                return robot
                    .ik_on_branch(&pose, b, from)
                    .map(|s| s.joints)
                    .map_err(|e| unsolved(&e, &pose, advisor));
            }
            let report = robot
                .ik_report(&pose, from)
                .map_err(|e| unsolved(&e, &pose, advisor))?;
            let Some(chosen) = report.solutions.nearest(robot, from) else {
                let e = report.error().unwrap_or(IkError::NotFinite);
                return Err(unsolved(&e, &pose, advisor));
            };
            notes.extend(advisor.swing_behind(robot, point, &pose, from, &report.solutions, what));
            Ok(chosen.joints)
        }
    }
}

/// Where a line starts: the branch it must keep, and the joints.
struct LineStart<'a> {
    branch: Branch,
    singular: Singularities,
    from: &'a Joints,
}

/// A line's end on the branch it starts on.
fn line_end(
    robot: &Robot,
    pose: &Pose,
    start: &LineStart<'_>,
    point: &Waypoint,
    advisor: &mut Advisor,
) -> Result<Joints, Diagnostic> {
    let LineStart {
        branch,
        singular,
        from,
    } = *start;
    let ctx = Unsolved {
        robot,
        point,
        pose,
        from,
        what: "target",
    };
    let report = robot
        .ik_report(pose, from)
        .map_err(|e| ik_diagnostic(&e, &ctx, advisor))?;
    if let Some(e) = report.error() {
        return Err(ik_diagnostic(&e, &ctx, advisor));
    }
    let found = report.solutions.nearest_where(robot, from, |s| {
        branch.compatible(singular, s.branch, s.singular)
    });
    if let Some(s) = found {
        return Ok(s.joints);
    }
    let mut others: Vec<String> = Vec::new();
    for s in report.solutions.iter() {
        let b = s.branch.to_string();
        if !others.contains(&b) {
            others.push(b);
        }
    }
    // A target on a singularity, where two branches meet: say so.
    let on: Vec<&str> = report
        .solutions
        .iter()
        .flat_map(|s| s.singular.names())
        .fold(Vec::new(), |mut v, n| {
            if !v.contains(&n) {
                v.push(n);
            }
            v
        });
    let on = if on.is_empty() {
        String::new()
    } else {
        format!(" (the target lies on the {} singularity)", on.join(" and "))
    };
    let why = report
        .misses
        .iter()
        .find(|(b, _)| *b == branch)
        .map_or_else(String::new, |(_, m)| format!(": {m}"));
    Err(Diagnostic::error(
        Code::Branch,
        point.span,
        format!("the line cannot end on the branch it starts on ({branch})"),
    )
    .label(format!("not reachable on {branch}{why}"))
    .help(format!(
        "the pose is reachable only as {}{on}; get there with `moveJ`, or start the line from \
         another configuration",
        others.join(", ")
    )))
}

/// Joints within limits, or the error naming the joint.
fn limits_of(robot: &Robot, q: &Joints, point: &Waypoint, what: &str) -> Result<(), Diagnostic> {
    match robot.first_limit_violation(q) {
        None => Ok(()),
        Some((i, value, limit)) => {
            let l = robot.limits()[i];
            Err(Diagnostic::error(
                Code::Limit,
                point.span,
                format!("this {what} puts joint {} beyond its limit", i + 1),
            )
            .label(format!(
                "joint {} = {} deg; its limit is {} deg",
                i + 1,
                short(rad_to_deg(value)),
                short(rad_to_deg(limit))
            ))
            .help({
                let (nearest, same_pose) = nearest_within(robot, q);
                let what = if same_pose {
                    "the same pose within the limits is"
                } else {
                    "the nearest joints within the limits are"
                };
                format!(
                    "joint {} moves between {} and {} deg{}; {what} `{nearest}`",
                    i + 1,
                    short(rad_to_deg(l.min)),
                    short(rad_to_deg(l.max)),
                    others_beyond(robot, q, i),
                )
            }))
        }
    }
}

/// `, and joints 4 and 5 are beyond theirs`: the joints other than `first` outside their limits.
fn others_beyond(robot: &Robot, q: &Joints, first: usize) -> String {
    let others: Vec<String> = (robot.limits().iter().zip(q.iter()).enumerate())
        .filter(|(i, (l, v))| *i != first && !l.contains(**v))
        .map(|(i, _)| (i + 1).to_string())
        .collect();
    match others.as_slice() {
        [] => String::new(),
        [one] => format!(", and joint {one} is beyond its limit too"),
        [rest @ .., last] => format!(
            ", and joints {} and {last} are beyond theirs too",
            rest.join(", ")
        ),
    }
}

/// `j(0, 0, 120, 0, 0, 0)`: the joints within the limits nearest `q`, as a script writes them
/// (degrees), and whether they are the same pose (each joint outside its limits only turned by
/// whole turns, `400deg` as `40`) rather than the nearest pose within the limits.
fn nearest_within(robot: &Robot, q: &Joints) -> (String, bool) {
    let turn = std::f64::consts::TAU;
    let mut same_pose = true;
    let values: Vec<String> = (robot.limits().iter().zip(q.iter()))
        .map(|(l, &v)| {
            if l.contains(v) {
                return v;
            }
            let turns = [v - turn, v + turn, v - 2.0 * turn, v + 2.0 * turn];
            turns
                .into_iter()
                .find(|w| l.contains(*w))
                .unwrap_or_else(|| {
                    same_pose = false;
                    v.clamp(l.min, l.max)
                })
        })
        .map(|v| short(rad_to_deg(v)))
        .collect();
    (format!("j({})", values.join(", ")), same_pose)
}

/// A pose IK cannot solve, with what its diagnostic says about it.
struct Unsolved<'a> {
    robot: &'a Robot,
    point: &'a Waypoint,
    pose: &'a Pose,
    /// Where the arm comes from.
    from: &'a Joints,
    /// `target` or `via point`.
    what: &'a str,
}

/// The diagnostic for a pose IK cannot solve. Out of reach or beyond the limits, its help
/// names the nearest pose with the same orientation that the arm reaches within its limits.
fn ik_diagnostic(e: &IkError, ctx: &Unsolved<'_>, advisor: &mut Advisor) -> Diagnostic {
    let Unsolved {
        robot,
        point,
        pose,
        from,
        what,
    } = *ctx;
    let shown = crate::lang::value::Value::Pose(*pose).to_string();
    let mut suggest = || advisor.suggestion(robot, pose, from, point.span);
    match e {
        IkError::OutOfReach { failure, by_mm } => {
            let by = mm_text(*by_mm);
            let (what_is, otherwise) = match failure {
                ReachFailure::TooFar => (
                    format!("{shown} is {by} mm out of reach"),
                    "bring it closer to the shoulder, or change its orientation",
                ),
                ReachFailure::TooClose => (
                    format!("{shown} is {by} mm too close to the shoulder"),
                    "move it away, or change its orientation",
                ),
                ReachFailure::Beyond => (
                    format!(
                        "{shown} is {by} mm farther from the shoulder than the arm reaches \
                         (lengths are in mm)"
                    ),
                    "bring it within reach",
                ),
                _ => (
                    format!("{shown} puts the wrist centre {by} mm too close to joint 1's axis"),
                    "move it sideways, or change its orientation",
                ),
            };
            let how = suggest().unwrap_or_else(|| otherwise.to_string());
            Diagnostic::error(
                Code::Reach,
                point.span,
                format!("the arm cannot reach this {what}"),
            )
            .label(e.to_string())
            .help(format!("{what_is}; {how}"))
        }
        IkError::NotFinite => Diagnostic::error(
            Code::Reach,
            point.span,
            format!("this {what} is not a finite pose"),
        )
        .label("not a number somewhere in it")
        .help("check the arithmetic that computes it"),
        IkError::JointLimit {
            joint,
            needed,
            limit,
            branch,
        } => Diagnostic::error(
            Code::Limit,
            point.span,
            format!("no joint solution for this {what} within the limits"),
        )
        .label(format!("closest is branch {branch}"))
        .help({
            let need = format!(
                "joint {joint} would need {:.1} deg; its limit is {} deg",
                rad_to_deg(*needed),
                short(rad_to_deg(*limit))
            );
            match suggest() {
                Some(how) => format!("{need}; {how}"),
                None => need,
            }
        }),
        IkError::BranchUnavailable {
            wanted,
            miss,
            available,
        } => {
            let list: Vec<String> = available.iter().map(ToString::to_string).collect();
            let why = miss.to_string();
            Diagnostic::error(
                Code::Branch,
                point.span,
                format!("this {what} has no solution on branch {wanted}"),
            )
            .label(why)
            .help(format!(
                "reachable branches: {}; pick one with `conf(...)`, or leave `conf` out",
                list.join(", ")
            ))
        }
    }
}

fn joints_text(q: &Joints) -> String {
    crate::lang::value::Value::Joints(*q).to_string()
}
