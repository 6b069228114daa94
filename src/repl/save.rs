//! `save FILE.arm`: the taught points as a script of `let` lines that `arm check` accepts, and
//! that `import` or `load` bring back. Pure: the points in, the text out.

use std::fmt::Write as _;

use nalgebra::Isometry3;

use crate::geometry::Pose;
use crate::robot::{Branch, Joints, Robot};

/// A point taught in the session.
#[derive(Clone, Debug, PartialEq)]
pub struct Taught {
    /// Its name.
    pub name: String,
    /// The tool point's pose, base frame.
    pub pose: Pose,
    /// The joints it was taught at.
    pub joints: Joints,
    /// Their IK branch.
    pub branch: Branch,
    /// The `tool` setting in effect (flange to tool point).
    pub tool: Isometry3<f64>,
}

/// The script for `points`: a header, then one `let` per point, in the order taught. A point
/// that another branch also reaches within the limits says, in a comment, the `conf(...)`
/// that reaches it as taught; one taught with a `tool` setting says which.
pub fn script(points: &[Taught], robot: &Robot) -> String {
    let mut out = format!("{HEADER}: each is the tool point's pose,\n");
    out.push_str("# p(x, y, z in mm, rx, ry, rz in deg, X-Y'-Z').\n");
    for t in points {
        let mut notes = Vec::new();
        if t.tool != Isometry3::identity() {
            notes.push(format!("taught with `tool {}`", pose_text(&t.tool)));
        }
        if branches(t, robot) > 1 {
            notes.push(format!(
                "another branch reaches this pose too: `moveJ {1} {0}` goes to it as taught",
                conf(t.branch),
                t.name
            ));
        }
        let comment = if notes.is_empty() {
            String::new()
        } else {
            format!("  # {}", notes.join("; "))
        };
        let _ = writeln!(out, "let {} = {}{comment}", t.name, pose_text(&t.pose));
    }
    out
}

/// How a file of taught points begins: `load` knows such a file by it, and `save` writes over
/// no other file that it did not write or load.
pub const HEADER: &str = "# Points taught with `arm repl`";

/// What the comments of a file of taught points say about each: the name, the branch it was
/// taught on (where another also reaches it) and the `tool` it was taught with.
#[derive(Clone, Debug, PartialEq)]
pub struct Note {
    /// The point's name.
    pub name: String,
    /// The branch, when the comment names one.
    pub branch: Option<Branch>,
    /// The tool, when the comment names one (its `p(...)` text).
    pub tool: Option<String>,
}

/// The notes of a file `script` wrote; `None` for any other file.
pub fn notes(text: &str) -> Option<Vec<Note>> {
    if !text.starts_with(HEADER) {
        return None;
    }
    let notes = text
        .lines()
        .filter_map(|line| {
            let rest = line.strip_prefix("let ")?;
            let (name, rest) = rest.split_once(" = ")?;
            let comment = rest.split_once('#').map_or("", |(_, c)| c);
            let branch = comment
                .split_once("conf(")
                .and_then(|(_, c)| c.split_once(')'))
                .and_then(|(labels, _)| branch_from(labels));
            let tool = comment
                .split_once("`tool ")
                .and_then(|(_, t)| t.split_once('`'))
                .map(|(t, _)| t.to_string());
            Some(Note {
                name: name.trim().to_string(),
                branch,
                tool,
            })
        })
        .collect();
    Some(notes)
}

/// `right, up, noflip` as a branch.
fn branch_from(labels: &str) -> Option<Branch> {
    use crate::robot::{Elbow, Shoulder, Wrist};
    let words: Vec<&str> = labels.split(',').map(str::trim).collect();
    let [shoulder, elbow, wrist] = words[..] else {
        return None;
    };
    Some(Branch {
        shoulder: match shoulder {
            "left" => Shoulder::Left,
            "right" => Shoulder::Right,
            _ => return None,
        },
        elbow: match elbow {
            "up" => Elbow::Up,
            "down" => Elbow::Down,
            _ => return None,
        },
        wrist: match wrist {
            "noflip" => Wrist::NoFlip,
            "flip" => Wrist::Flip,
            _ => return None,
        },
    })
}

/// A pose as `p(...)` with 3 decimals, rounding noise shown as 0 (`p(250, 0, 200, 180, 0, 0)`,
/// not `4.97e-14`), so that it reads as taught and pastes into a script.
pub fn pose_text(pose: &Pose) -> String {
    let t = pose.translation.vector;
    let e = crate::geometry::euler_xyz(&pose.rotation);
    let parts = [
        t.x,
        t.y,
        t.z,
        e.rx.to_degrees(),
        e.ry.to_degrees(),
        e.rz.to_degrees(),
    ];
    let parts: Vec<String> = parts.iter().map(|v| number(*v)).collect();
    format!("p({})", parts.join(", "))
}

/// Joints as `j(...)` in degrees, like [`pose_text`].
pub fn joints_text(q: &Joints) -> String {
    let parts: Vec<String> = q.iter().map(|v| number(v.to_degrees())).collect();
    format!("j({})", parts.join(", "))
}

/// A number with at most 3 decimals; what rounds to zero is `0`.
fn number(v: f64) -> String {
    if v.abs() < 5e-4 {
        "0".to_string()
    } else {
        crate::diagnostic::short(v)
    }
}

/// `conf(right, up, noflip)`.
pub fn conf(branch: Branch) -> String {
    format!(
        "conf({}, {}, {})",
        branch.shoulder, branch.elbow, branch.wrist
    )
}

/// How many branches reach the point's pose within the limits.
fn branches(t: &Taught, robot: &Robot) -> usize {
    let tooled = robot.clone().with_tool(t.tool);
    let Ok(solutions) = tooled.ik(&t.pose) else {
        return 0;
    };
    let mut found: Vec<Branch> = Vec::new();
    for s in solutions.iter() {
        if !found.contains(&s.branch) {
            found.push(s.branch);
        }
    }
    found.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::value::Value;

    #[test]
    fn poses_read_as_taught() {
        let robot = Robot::zju1();
        let q = Joints::from([0.0, 0.3, 1.2, -0.2, 0.0, 0.1]);
        let pose = robot.fk(&q);
        let text = pose_text(&pose);
        assert!(!text.contains('e'), "{text}");
        let value = crate::lang::evaluate(&text, &robot);
        let Ok(Value::Pose(back)) = value else {
            panic!("{text}: {value:?}");
        };
        assert!((back.translation.vector - pose.translation.vector).norm() < 1e-3);
        assert_eq!(pose_text(&Pose::identity()), "p(0, 0, 0, 0, 0, 0)");
        assert_eq!(
            joints_text(&Joints::from([0.5f64.to_radians(); 6])),
            "j(0.5, 0.5, 0.5, 0.5, 0.5, 0.5)"
        );
    }
    use crate::lang::MemoryLoader;

    #[test]
    fn the_script_binds_every_point_and_names_its_branch_when_it_matters() {
        let robot = Robot::zju1();
        let q = Joints::from([0.2, -0.3, 1.1, 0.1, 0.9, 0.4]);
        let (branch, _) = robot.branch_of(&q);
        let tool = Isometry3::translation(0.0, 0.0, 20.0);
        let points = vec![
            Taught {
                name: "A".into(),
                pose: robot.fk(&q),
                joints: q,
                branch,
                tool: Isometry3::identity(),
            },
            Taught {
                name: "B".into(),
                pose: robot.clone().with_tool(tool).fk(&q),
                joints: q,
                branch,
                tool,
            },
        ];
        let text = script(&points, &robot);
        assert!(
            text.contains(&format!("moveJ A {}", conf(branch))),
            "{text}"
        );
        assert!(
            text.contains("taught with `tool p(0, 0, 20, 0, 0, 0)`"),
            "{text}"
        );
        // It elaborates with no finding, and binds the poses taught (to the 3 decimals written).
        let loader = MemoryLoader::new().with("points.arm", text.clone());
        let loaded = crate::lang::load("points.arm".as_ref(), &loader, &robot);
        let loaded = loaded.unwrap_or_else(|e| panic!("{e}"));
        assert!(loaded.diagnostics.iter().next().is_none(), "{text}");
        let mut session = crate::lang::Session::new(&robot, &loader);
        let span = session.command("load points.arm");
        assert!(!session.load("points.arm", span).has_errors());
        for t in &points {
            let Some(Value::Pose(p)) = session.value(&t.name) else {
                panic!("{} is not bound to a pose", t.name);
            };
            let off = (p.translation.vector - t.pose.translation.vector).norm();
            assert!(off < 1e-3, "{}: {off} mm", t.name);
            assert!(p.rotation.angle_to(&t.pose.rotation) < 1e-4);
        }
    }
}
