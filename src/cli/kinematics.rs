//! `arm fk` and `arm ik`.

use std::fmt::Write as _;

use clap::Args;
use serde_json::json;

use super::output::{OutputFormat, clean, compact, plural, print, print_json, tidy};
use super::{Failure, finite_number};
use crate::geometry::{EulerXyz, Pose, deg, euler_xyz, pose_from_xyz_euler, rad_to_deg};
use crate::robot::{IkSolution, Joints, Robot};

/// Arguments of `arm fk`.
#[derive(Debug, Args)]
pub(crate) struct FkArgs {
    /// Joint 1, deg.
    #[arg(value_parser = finite_number)]
    q1: f64,
    /// Joint 2, deg.
    #[arg(value_parser = finite_number)]
    q2: f64,
    /// Joint 3, deg.
    #[arg(value_parser = finite_number)]
    q3: f64,
    /// Joint 4, deg.
    #[arg(value_parser = finite_number)]
    q4: f64,
    /// Joint 5, deg.
    #[arg(value_parser = finite_number)]
    q5: f64,
    /// Joint 6, deg.
    #[arg(value_parser = finite_number)]
    q6: f64,
    #[command(flatten)]
    output: OutputFormat,
}

/// Arguments of `arm ik`.
#[derive(Debug, Args)]
pub(crate) struct IkArgs {
    /// Tool position x, mm (base frame).
    #[arg(value_parser = finite_number)]
    x: f64,
    /// Tool position y, mm.
    #[arg(value_parser = finite_number)]
    y: f64,
    /// Tool position z, mm.
    #[arg(value_parser = finite_number)]
    z: f64,
    /// Rotation about x, deg (intrinsic X-Y'-Z').
    #[arg(value_parser = finite_number)]
    rx: f64,
    /// Rotation about the new y, deg.
    #[arg(value_parser = finite_number)]
    ry: f64,
    /// Rotation about the new z, deg.
    #[arg(value_parser = finite_number)]
    rz: f64,
    #[command(flatten)]
    output: OutputFormat,
    /// Also list the branches without a solution, and why (out of reach, or which joint limit).
    #[arg(long)]
    all: bool,
}

/// `arm fk`: the tool pose, as numbers, as a `p(...)` target and as a 4x4 matrix.
pub(crate) fn fk(args: &FkArgs) -> Result<(), Failure> {
    let robot = Robot::zju1();
    let degrees = [args.q1, args.q2, args.q3, args.q4, args.q5, args.q6];
    let q = Joints::from_iterator(degrees.iter().map(|&d| deg(d)));
    let pose = robot.fk(&q);
    let euler = euler_xyz(&pose.rotation);
    let position = pose.translation.vector;
    let euler_deg = [euler.rx, euler.ry, euler.rz].map(rad_to_deg);
    let matrix = pose.to_homogeneous();
    let violation = robot.first_limit_violation(&q);
    if let Some((i, value, limit)) = violation {
        eprintln!(
            "warning: joint {} = {} deg is beyond its limit of {} deg; the pose is computed anyway",
            i + 1,
            compact(rad_to_deg(value), 3),
            compact(rad_to_deg(limit), 3),
        );
    }
    if args.output.json() {
        let rows: Vec<Vec<f64>> = (0..4)
            .map(|r| (0..4).map(|c| clean(matrix[(r, c)])).collect())
            .collect();
        return print_json(&json!({
            "position_mm": [clean(position.x), clean(position.y), clean(position.z)],
            "euler_xyz_deg": euler_deg.map(clean),
            "matrix": rows,
            "gimbal_lock": euler.gimbal_lock,
            "within_limits": violation.is_none(),
        }));
    }
    let mut text = String::new();
    let _ = writeln!(text, "tool pose at {}", joints_form(&q));
    let _ = writeln!(
        text,
        "  position     x {:.3}  y {:.3}  z {:.3}  mm",
        tidy(position.x, 3),
        tidy(position.y, 3),
        tidy(position.z, 3)
    );
    let _ = writeln!(
        text,
        "  orientation  rx {:.3}  ry {:.3}  rz {:.3}  deg (X-Y'-Z'){}",
        tidy(euler_deg[0], 3),
        tidy(euler_deg[1], 3),
        tidy(euler_deg[2], 3),
        if euler.gimbal_lock {
            ", gimbal lock: rz set to 0"
        } else {
            ""
        }
    );
    let _ = writeln!(text, "  as a target  {}", pose_form(&pose, &euler));
    let _ = writeln!(text, "  matrix");
    for r in 0..4 {
        let _ = writeln!(
            text,
            "    [ {:>10.6} {:>10.6} {:>10.6} {:>11.4} ]",
            tidy(matrix[(r, 0)], 6),
            tidy(matrix[(r, 1)], 6),
            tidy(matrix[(r, 2)], 6),
            tidy(matrix[(r, 3)], 4),
        );
    }
    print(&text)
}

/// `arm ik`: every solution within limits, nearest the zero position first.
pub(crate) fn ik(args: &IkArgs) -> Result<(), Failure> {
    let robot = Robot::zju1();
    let pose = pose_from_xyz_euler(
        [args.x, args.y, args.z],
        [deg(args.rx), deg(args.ry), deg(args.rz)],
    );
    let target = format!(
        "p({}, {}, {}, {}, {}, {})",
        compact(args.x, 4),
        compact(args.y, 4),
        compact(args.z, 4),
        compact(args.rx, 4),
        compact(args.ry, 4),
        compact(args.rz, 4)
    );
    let report = robot.ik_report(&pose, &Joints::zeros());
    let failure = match &report {
        Ok(r) => r.error(),
        Err(e) => Some(e.clone()),
    };
    let (Ok(report), None) = (report, failure.clone()) else {
        let reason = failure.map(|e| e.to_string()).unwrap_or_default();
        if args.output.json() {
            print_json(&json!({
                "reachable": false,
                "reason": reason,
                "solutions": [],
            }))?;
        } else {
            eprintln!("error: cannot reach {target}: {reason}");
        }
        return Err(Failure::Negative);
    };
    let mut solutions = report.solutions.clone();
    solutions.sort_by_distance(&robot, &Joints::zeros());
    if args.output.json() {
        let list: Vec<serde_json::Value> = solutions.iter().map(solution_json).collect();
        return print_json(&json!({
            "reachable": true,
            "reason": "",
            "solutions": list,
        }));
    }
    let mut text = String::new();
    let count = solutions.len();
    let _ = writeln!(
        text,
        "{target}: {} within limits, nearest the zero position first",
        plural(count, "solution")
    );
    let _ = write!(text, "  {:<2} {:<18}", "#", "branch");
    for name in ["q1", "q2", "q3", "q4", "q5", "q6"] {
        let _ = write!(text, "{name:>10}");
    }
    let _ = writeln!(text, "  (deg)");
    for (k, s) in solutions.iter().enumerate() {
        let _ = write!(text, "  {:<2} {:<18}", k + 1, s.branch.to_string());
        for v in s.joints.iter() {
            let _ = write!(text, "{:>10.3}", tidy(rad_to_deg(*v), 3));
        }
        let singular: Vec<&str> = s.singular.names().collect();
        if !singular.is_empty() {
            let _ = write!(text, "  on the {} singularity", singular.join(" and "));
        }
        text.push('\n');
    }
    if args.all {
        for (branch, miss) in &report.misses {
            let _ = writeln!(text, "  -  {:<18}{miss}", branch.to_string());
        }
    }
    print(&text)
}

fn solution_json(s: &IkSolution) -> serde_json::Value {
    let joints: Vec<f64> = s.joints.iter().map(|v| clean(rad_to_deg(*v))).collect();
    let singular: Vec<&str> = s.singular.names().collect();
    json!({
        "joints_deg": joints,
        "branch": s.branch.to_string(),
        "singular": singular,
    })
}

/// `j(0, 0, 90, 0, -30, 0)` in degrees.
fn joints_form(q: &Joints) -> String {
    let parts: Vec<String> = q.iter().map(|v| compact(rad_to_deg(*v), 4)).collect();
    format!("j({})", parts.join(", "))
}

/// `p(x, y, z, rx, ry, rz)` in mm and degrees, ready to paste into a script.
fn pose_form(pose: &Pose, euler: &EulerXyz) -> String {
    let t = pose.translation.vector;
    let parts = [
        compact(t.x, 4),
        compact(t.y, 4),
        compact(t.z, 4),
        compact(rad_to_deg(euler.rx), 4),
        compact(rad_to_deg(euler.ry), 4),
        compact(rad_to_deg(euler.rz), 4),
    ];
    format!("p({})", parts.join(", "))
}
