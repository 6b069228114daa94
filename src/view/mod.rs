//! The 3D view of a plan or a run (`arm plan --view`, `arm run --view`): one self-contained
//! HTML page that shows the arm, the table, the obstacles and the blocks moving.
//!
//! Everything the page draws is computed here, in Rust: the link frames by the robot model's
//! forward kinematics at every frame, the collision model's capsules (so what is seen is what
//! was checked), the blocks as the dense check's world follows them, the segments with their
//! script lines, and the findings placed in time and space ([`data`] says the format). The page
//! ([`page`]) only places shapes in the frames it is given and interpolates between frames.
//!
//! Pure: the CLI writes the page where it is asked to.

pub mod blocks;
pub mod data;
mod findings;
pub mod page;
pub mod run;
#[cfg(test)]
mod tests;

use nalgebra::{Isometry3, Point3, Vector3};

use crate::diagnostic::{Diagnostic, Site};
use crate::lang::mission::Mission;
use crate::plan::trajectory::{EventKind, Trajectory};
use crate::robot::{DOF, Joints, Robot};
use crate::source::SourceMap;
use crate::state::ArmState;
use blocks::{Switch, Timeline};
use data::{
    BoxShape, Capsule, FORMAT, Finding, Frames, POSE_LEN, POSES_PER_FRAME, RobotShape, SegmentInfo,
    Source, Suction, Table, View,
};

/// Frames per second of a plan's view: smooth playback, and a page that stays small.
pub const RATE_HZ: f64 = 50.0;

/// The arm at one moment: its joints and the `tool` setting in use.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moment {
    /// Time, s.
    pub t: f64,
    /// Joint positions, rad.
    pub q: Joints,
    /// The tool point relative to the flange.
    pub tool: Isometry3<f64>,
}

/// The script a view shows, and what the check said about it.
pub struct Script<'a> {
    /// Its name, for the page's title.
    pub title: String,
    /// The robot.
    pub robot: &'a Robot,
    /// The mission (its scene and statements).
    pub mission: &'a Mission,
    /// Its sources, for lines and statements.
    pub sources: &'a SourceMap,
    /// The findings of its check.
    pub diagnostics: &'a [&'a Diagnostic],
    /// The state the plan starts from.
    pub start: &'a ArmState,
}

/// The view of a plan: `trajectory` every 1/[`RATE_HZ`] s.
pub fn of_plan(script: &Script<'_>, trajectory: &Trajectory) -> View {
    let robot = script.robot;
    let moments: Vec<Moment> = (trajectory.ticks(1.0 / RATE_HZ))
        .map(|tick| Moment {
            t: tick.t,
            q: tick.state.q,
            tool: tick.tool,
        })
        .collect();
    // Each switch where the dense check makes it: at its segment's start, the cup at the
    // flange there.
    let switches: Vec<Switch> = (trajectory.segments.iter())
        .filter_map(|seg| {
            let event = trajectory.events.get(seg.event?)?;
            let EventKind::Suction(on) = event.kind else {
                return None;
            };
            Some(Switch {
                t: seg.start,
                on,
                flange: robot.flange(&seg.sample(0.0).q),
            })
        })
        .collect();
    let exact = |t: f64| {
        let sample = trajectory.sample(t);
        let tool =
            (trajectory.segments.get(sample.segment)).map_or(trajectory.start_tool, |s| s.tool);
        Moment {
            t,
            q: sample.state.q,
            tool,
        }
    };
    let timeline = Timeline::new(&script.start.world, 0.0, &switches, robot.suction());
    let mut view = build(script, trajectory, &moments, &timeline, &switches);
    view.findings = findings::of_check(script, trajectory, &timeline, &exact);
    view
}

/// The view of a plan's moments (a plan's, or those a run measured), with its blocks and
/// switches; no findings yet.
fn build(
    script: &Script<'_>,
    trajectory: &Trajectory,
    moments: &[Moment],
    timeline: &Timeline,
    switches: &[Switch],
) -> View {
    let robot = script.robot;
    let scene = &script.mission.scene;
    View {
        format: FORMAT,
        source: Source::Plan,
        title: script.title.clone(),
        duration_s: data::time(moments.last().map_or(0.0, |m| m.t)),
        robot: RobotShape {
            name: robot.name().to_string(),
            reach_mm: data::mm(robot.span()),
            links: (robot.collision().links.iter())
                .map(|l| Capsule {
                    name: l.name.to_string(),
                    frame: l.frame.min(DOF),
                    a: l.a,
                    b: l.b,
                    radius: l.radius,
                    flat: l.kind == crate::robot::LinkKind::Cylinder,
                })
                .collect(),
        },
        table: scene.table.map(|(z, _)| Table {
            z: data::mm(z),
            half_size: data::mm(table_half_size(script)),
        }),
        obstacles: (scene.obstacles.iter())
            .map(|o| BoxShape {
                name: o.name.clone(),
                centre: data::point(&o.centre),
                size: data::point(&o.size),
            })
            .collect(),
        blocks: timeline.tracks(),
        frames: frames(robot, moments),
        suction: Suction {
            start: script.start.suction,
            switches: (switches.iter()).map(|s| (data::time(s.t), s.on)).collect(),
        },
        segments: segments(script, trajectory),
        findings: Vec::new(),
    }
}

/// Half the side of the table square drawn: the arm's reach, and every object of the scene
/// with room round it.
fn table_half_size(script: &Script<'_>) -> f64 {
    let scene = &script.mission.scene;
    let far = |v: &Vector3<f64>, size: &Vector3<f64>| v.x.abs().max(v.y.abs()) + size.amax();
    let objects = (scene.obstacles.iter().map(|o| far(&o.centre, &o.size)))
        .chain((scene.blocks.iter()).map(|b| far(&b.pose.translation.vector, &b.size)))
        .fold(0.0, f64::max);
    (0.75 * script.robot.span()).max(objects + 50.0)
}

/// Every frame of the arm at each moment, flat.
fn frames(robot: &Robot, moments: &[Moment]) -> Frames {
    let mut poses = Vec::with_capacity(moments.len() * POSES_PER_FRAME * POSE_LEN);
    for m in moments {
        let frames = robot.link_frames(&m.q).frames;
        let tool = frames[DOF] * m.tool;
        for pose in frames[1..].iter().chain(std::iter::once(&tool)) {
            poses.extend_from_slice(&data::pose(pose));
        }
    }
    Frames {
        poses_per_frame: POSES_PER_FRAME,
        t: moments.iter().map(|m| data::time(m.t)).collect(),
        poses,
    }
}

/// The plan's segments with their statements.
fn segments(script: &Script<'_>, trajectory: &Trajectory) -> Vec<SegmentInfo> {
    let robot = script.robot;
    let sources = script.sources;
    (trajectory.segments.iter())
        .map(|seg| {
            let instruction = script.mission.instructions.get(seg.instruction);
            let (file, line, statement, called_from) = instruction.map_or_else(
                || (String::new(), 0, String::new(), None),
                |i| {
                    let at = sources.location(i.span);
                    let text = sources.snippet(i.span).lines().next().unwrap_or("");
                    let call = i.calls.iter().find_map(Site::call);
                    let called = call.map(|c| sources.location(c).line);
                    (at.file.clone(), at.line, text.trim().to_string(), called)
                },
            );
            let tool = robot.flange(&seg.sample(0.0).q) * seg.tool;
            SegmentInfo {
                start: data::time(seg.start),
                end: data::time(seg.start + seg.duration),
                kind: seg.kind.as_str().to_string(),
                file,
                line,
                statement,
                called_from,
                tool_start: data::point(&tool.translation.vector),
                stick: stick(robot, &seg.tool),
            }
        })
        .collect()
}

/// The stick from the flange to a `tool` point, as the collision check places it: its cap
/// ends at the tool point, and a tool shorter than the stick is thick is a ball reaching just
/// to it (the rule of `collision::Collider`'s tool part).
fn stick(robot: &Robot, tool: &Isometry3<f64>) -> Option<Capsule> {
    let reach = tool.translation.vector;
    let length = reach.norm();
    let radius = robot.collision().tool_radius;
    if length <= 1e-9 || radius <= 0.0 {
        return None;
    }
    let radius = radius.min(length / 2.0);
    let end = Point3::from(reach * (1.0 - radius / length));
    Some(Capsule {
        name: "tool".to_string(),
        frame: DOF,
        a: [0.0; 3],
        b: data::point(&end.coords),
        radius,
        flat: false,
    })
}

/// Where a finding is: a point of `part` (a link's name, `tool`, or a block), or the tool point.
fn place_of(
    robot: &Robot,
    moment: &Moment,
    part: Option<&str>,
    held: Option<&crate::world::BlockState>,
) -> [f64; 3] {
    let frames = robot.link_frames(&moment.q).frames;
    let tool = frames[DOF] * moment.tool;
    let link = (robot.collision().links.iter()).find(|l| Some(l.name) == part);
    let point = match (link, part) {
        (Some(l), _) => {
            let frame = frames[l.frame.min(DOF)];
            let mid = (Point3::from(l.a).coords + Point3::from(l.b).coords) / 2.0;
            (frame * Point3::from(mid)).coords
        }
        (None, Some(p)) if p.starts_with("block") => held.map_or(tool.translation.vector, |b| {
            (b.pose * Point3::new(0.0, 0.0, b.size.z / 2.0)).coords
        }),
        _ => tool.translation.vector,
    };
    data::point(&point)
}

/// `finding`'s text at `line`, placed.
fn finding(t: f64, code: &str, message: &str, line: usize, place: [f64; 3]) -> Finding {
    Finding {
        t: data::time(t),
        severity: "error".to_string(),
        code: code.to_string(),
        message: message.to_string(),
        line,
        place,
        part: None,
    }
}
