//! Help for a target the arm cannot take: the nearest pose with the same orientation that it
//! reaches within its limits (searched by [`Robot::nearest_reachable`], which solves the pose it
//! names again), and which way to move the target; and the note for a target reached only by
//! swinging joint 1 round behind the arm.

use std::collections::HashMap;
use std::fmt::Write as _;

use nalgebra::Vector3;

use crate::collision::{Against, Collider};
use crate::diagnostic::short;
use crate::diagnostic::{Code, Diagnostic, MAX_PER_PLACE};
use crate::geometry::{Pose, rad_to_deg};
use crate::lang::mission::{Scene, Waypoint};
use crate::lang::value::Value;
use crate::robot::{IkSolutions, Joints, Nearest, Robot, Wanted, mm_text};
use crate::source::Span;

/// At most this many nearest-pose searches in one check (each takes a few milliseconds): a
/// script with more unreachable targets than this gets the plain help for the rest.
const MAX_SEARCHES: usize = 32;

/// A component of a move shorter than this (mm) is left out of the words saying which way to
/// move: the pose named is given in whole mm, so less could be its rounding. Every longer
/// component is named, however small next to the largest (12 mm up beside 271 mm towards the
/// base is still 12 mm to climb).
const MINOR_MM: f64 = 1.0;
/// A component smaller than this share of the largest is left out too: at that scale it is
/// the rounding of the arithmetic (targets near the largest `f64`), not a way to move.
const MINOR_SHARE: f64 = 1e-9;

/// What a nearest-pose search gave.
enum Searched {
    /// The budget for the check or for this place is spent: not searched.
    Spent,
    /// No position has a solution.
    Nowhere,
    /// The nearest pose.
    Found(Nearest),
}

/// A pose suggested with the arm in the table or in itself is searched again with the tool
/// point this much higher than the depth of that contact, mm, at most [`FLOOR_RAISES`] times.
const FLOOR_CLEARANCE_MM: f64 = 1.0;
/// See [`FLOOR_CLEARANCE_MM`].
const FLOOR_RAISES: usize = 3;

/// The searches one check may still spend, and where it spent them.
pub(super) struct Advisor {
    /// The table's height, if the scene has one: poses suggested stay above it.
    floor: Option<f64>,
    /// The table alone (if the scene has one) and the arm, to keep every part of the arm of a
    /// suggested pose out of the table and out of itself, not only the tool point.
    collider: Collider,
    /// Searches left.
    left: usize,
    /// Searches made per target span (a target in a loop is reported at most
    /// [`MAX_PER_PLACE`] times, so more searches for it would be thrown away).
    per_place: HashMap<(u32, u32, u32), usize>,
}

impl Advisor {
    /// An advisor for `robot` (its collision model) in `scene`.
    pub(super) fn new(robot: &Robot, scene: &Scene) -> Advisor {
        let floor = scene.table.map(|(z, _)| z);
        let table_only = Scene {
            table: scene.table,
            ..Scene::default()
        };
        Advisor {
            floor,
            collider: Collider::new(robot, &table_only),
            left: MAX_SEARCHES,
            per_place: HashMap::new(),
        }
    }

    /// The nearest pose to `pose` with its orientation that `robot` reaches within its limits
    /// (facing it, if `facing`), coming from `from`, unless the search budget for the check or
    /// for this place is spent.
    fn nearest(
        &mut self,
        robot: &Robot,
        pose: &Pose,
        from: &Joints,
        facing: bool,
        span: Span,
    ) -> Searched {
        let place = self
            .per_place
            .entry((span.file.0, span.start, span.end))
            .or_insert(0);
        if self.left == 0 || *place >= MAX_PER_PLACE {
            return Searched::Spent;
        }
        *place += 1;
        self.left -= 1;
        let mut wanted = Wanted {
            from: *from,
            // The tool point on the table is the cup pressed on it: a little above.
            floor: self.floor.map(|z| z + FLOOR_CLEARANCE_MM),
            facing,
        };
        let Some(nearest) = robot.nearest_reachable(pose, &wanted) else {
            return Searched::Nowhere;
        };
        let mut found = nearest;
        for _ in 0..FLOOR_RAISES {
            // The tool point is above the table, but some part of the arm is in it or in
            // itself: look again with the tool point that much higher.
            let Some(depth) = self.touching(robot, &found) else {
                return Searched::Found(found);
            };
            wanted.floor = Some(found.pose.translation.z + depth + FLOOR_CLEARANCE_MM);
            match robot.nearest_reachable(pose, &wanted) {
                Some(n) => found = n,
                None => break,
            }
        }
        if self.touching(robot, &found).is_none() {
            return Searched::Found(found);
        }
        // No clear pose found by raising: the nearest the arm reaches within its limits, as
        // the help says.
        Searched::Found(nearest)
    }

    /// How deep the arm at `n` (with `robot`'s tool, carrying nothing) goes into the table or
    /// into itself, if it does.
    fn touching(&self, robot: &Robot, n: &Nearest) -> Option<f64> {
        let probe = self
            .collider
            .probe(&n.solution.joints, robot.tool(), &[], None);
        probe
            .hits
            .iter()
            .filter(|h| matches!(h.against, Against::Table | Against::Arm))
            .map(|h| h.depth)
            .reduce(f64::max)
    }

    /// The clause of a help that names the nearest pose the arm reaches within its limits and
    /// which way to move, e.g. `the nearest pose with this orientation that the arm reaches
    /// within its limits is p(238, 0, 250, 180, 0, -90): move it 38.0 mm away from the base`;
    /// `None` once the budget is spent.
    pub(super) fn suggestion(
        &mut self,
        robot: &Robot,
        pose: &Pose,
        from: &Joints,
        span: Span,
    ) -> Option<String> {
        let found = match self.nearest(robot, pose, from, false, span) {
            Searched::Spent => return None,
            Searched::Nowhere => None,
            Searched::Found(n) => Some(n),
        };
        let above = if self.floor.is_some() {
            ", above the table,"
        } else {
            ""
        };
        Some(match found {
            Some(n) => {
                let reaches_back = robot.reaches_back(n.solution.branch, n.solution.singular);
                let back = if reaches_back {
                    format!(
                        " (reaching back over the shoulder, on branch {})",
                        n.solution.branch
                    )
                } else {
                    String::new()
                };
                let mut text = format!(
                    "the nearest pose with this orientation{above} that the arm reaches within \
                     its limits is {}{back}: move it {}",
                    Value::Pose(n.pose),
                    way(&pose.translation.vector, &n.pose.translation.vector)
                );
                // A pose reached only by swinging joint 1 round behind the arm draws a warning
                // of its own when the arm comes facing its targets: the nearest facing it too.
                let (start, start_singular) = robot.branch_of(from);
                if reaches_back
                    && !robot.reaches_back(start, start_singular)
                    && let Searched::Found(f) = self.nearest(robot, pose, from, true, span)
                {
                    let _ = write!(
                        text,
                        "; facing it, the nearest is {}: move it {}",
                        Value::Pose(f.pose),
                        way(&pose.translation.vector, &f.pose.translation.vector)
                    );
                }
                text
            }
            None => format!(
                "no position{above} is within the arm's reach and limits with this \
                 orientation: change the orientation"
            ),
        })
    }

    /// The warning for a joint-move target whose only solutions within the limits reach back
    /// over the shoulder, when the arm comes from a state facing its targets: joint 1 swings
    /// round behind the arm, and a line from there stays on that branch. `None` when that is
    /// not the case.
    pub(super) fn swing_behind(
        &mut self,
        robot: &Robot,
        point: &Waypoint,
        pose: &Pose,
        from: &Joints,
        solutions: &IkSolutions,
        what: &str,
    ) -> Option<Diagnostic> {
        let (start, start_singular) = robot.branch_of(from);
        let behind = solutions
            .iter()
            .all(|s| robot.reaches_back(s.branch, s.singular));
        if !behind || robot.reaches_back(start, start_singular) {
            return None;
        }
        let chosen = solutions.nearest(robot, from)?;
        let branch = chosen.branch;
        let d = Diagnostic::warning(
            Code::Branch,
            point.span,
            format!("the arm reaches this {what} only by swinging joint 1 round behind it"),
        )
        .label(format!(
            "joint 1 turns from {} to {} deg: on branch {branch}, reaching back over the shoulder",
            short(rad_to_deg(from[0]).round()),
            short(rad_to_deg(chosen.joints[0]).round())
        ));
        let conf = format!("conf({})", branch.to_string().replace('/', ", "));
        let facing = match self.nearest(robot, pose, from, true, point.span) {
            Searched::Found(n) => format!(
                "facing it, the nearest pose with this orientation is {}: move it {}",
                Value::Pose(n.pose),
                way(&pose.translation.vector, &n.pose.translation.vector)
            ),
            Searched::Nowhere | Searched::Spent => String::new(),
        };
        let help = if what == "target" {
            let facing = if facing.is_empty() {
                facing
            } else {
                format!("; {facing}")
            };
            format!(
                "a line from here stays on this branch, and what is near the target may be out \
                 of its reach{facing}; if this is meant, say so with `{conf}`"
            )
        } else if facing.is_empty() {
            format!("the joint move swings round behind the arm to pass this {what}")
        } else {
            format!("the joint move swings round behind the arm to pass this {what}; {facing}")
        };
        Some(d.help(help))
    }
}

/// Which way `to` lies from `from`, in words a student can follow at the arm: towards or away
/// from the base (horizontally), up or down, and round the base, with the distances, e.g.
/// `38.0 mm away from the base and 12.5 mm up`. Components under [`MINOR_MM`] are left out.
pub(super) fn way(from: &Vector3<f64>, to: &Vector3<f64>) -> String {
    // Worked out in units of the largest coordinate, so that no product or sum overflows for a
    // target near the largest `f64`; the distances are scaled back (saturating) at the end.
    let scale = from.amax().max(to.amax()).max(1.0);
    let (from, to) = (from / scale, to / scale);
    let d = to - from;
    let horizontal = Vector3::new(d.x, d.y, 0.0);
    let r = from.x.hypot(from.y);
    // Outward from the base axis at the target; on the axis, the way the move goes.
    let out = if r > 1e-9 {
        Vector3::new(from.x / r, from.y / r, 0.0)
    } else {
        horizontal.try_normalize(1e-12).unwrap_or_else(Vector3::x)
    };
    let back = |v: f64| (v * scale).clamp(-f64::MAX, f64::MAX);
    let radial = back(horizontal.dot(&out));
    let round = back(out.x * d.y - out.y * d.x);
    let rise = back(d.z);
    let largest = radial.abs().max(round.abs()).max(rise.abs());
    let matters = |v: f64| v.abs() >= MINOR_MM && v.abs() >= MINOR_SHARE * largest;
    let mut parts = Vec::new();
    if matters(radial) {
        let side = if radial < 0.0 {
            "towards the base"
        } else {
            "away from the base"
        };
        parts.push(format!("{} mm {side}", mm_text(radial.abs())));
    }
    if matters(rise) {
        let side = if rise > 0.0 { "up" } else { "down" };
        parts.push(format!("{} mm {side}", mm_text(rise.abs())));
    }
    if matters(round) {
        let side = if round > 0.0 {
            "anticlockwise"
        } else {
            "clockwise"
        };
        parts.push(format!(
            "{} mm round the base ({side}, seen from above)",
            mm_text(round.abs())
        ));
    }
    match parts.len() {
        0 => "less than a millimetre".to_string(),
        1 => parts.remove(0),
        _ => {
            let last = parts.pop().unwrap_or_default();
            format!("{} and {last}", parts.join(", "))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_way_to_move_names_the_components_that_matter() {
        let at = Vector3::new(200.0, 0.0, 250.0);
        assert_eq!(
            way(&at, &Vector3::new(238.0, 0.0, 250.0)),
            "38.0 mm away from the base"
        );
        assert_eq!(
            way(&at, &Vector3::new(162.0, 0.0, 238.0)),
            "38.0 mm towards the base and 12.0 mm down"
        );
        // Round the base, anticlockwise seen from above, is +y at +x.
        assert_eq!(
            way(&at, &Vector3::new(200.0, 30.0, 280.0)),
            "30.0 mm up and 30.0 mm round the base (anticlockwise, seen from above)"
        );
        // A small part next to a large one is still named; one under a millimetre is not.
        assert_eq!(
            way(&at, &Vector3::new(100.0, 3.0, 250.0)),
            "100.0 mm towards the base and 3.0 mm round the base (anticlockwise, seen from above)"
        );
        assert_eq!(
            way(&at, &Vector3::new(100.0, 0.5, 250.9)),
            "100.0 mm towards the base"
        );
        // The nearest pose to p(700, 0, 100, ...) is p(429, 0, 112, ...): 12 mm up as well.
        assert_eq!(
            way(
                &Vector3::new(700.0, 0.0, 100.0),
                &Vector3::new(429.0, 0.0, 112.0)
            ),
            "271.0 mm towards the base and 12.0 mm up"
        );
        // Behind the base, towards it is +x.
        assert_eq!(
            way(
                &Vector3::new(-300.0, 0.0, 0.0),
                &Vector3::new(-250.0, 0.0, 0.0)
            ),
            "50.0 mm towards the base"
        );
        assert_eq!(way(&at, &at), "less than a millimetre");
        assert_eq!(
            way(
                &Vector3::new(1e308, 0.0, 200.0),
                &Vector3::new(600.0, 0.0, 200.0)
            ),
            "1.00e308 mm towards the base"
        );
        // Near the largest number: no part overflows into nonsense (the horizontal part, 2.4e308,
        // is more than a number holds, and says so).
        let huge = 1.7e308;
        assert_eq!(
            way(
                &Vector3::new(-huge, huge, -huge),
                &Vector3::new(-275.0, 274.0, 30.0)
            ),
            "over 1.79e308 mm towards the base and 1.70e308 mm up"
        );
    }
}
