//! The check's findings placed in time and space, so that the view can take one to where it
//! happens: a dense-check finding at the time its message states (`at t = 1.981 s`), any
//! other at the end of the motion it is about; a collision on the part that hits, re-probed
//! there with the collision check, anything else at the tool point.

use super::blocks::Timeline;
use super::data::Finding;
use super::{Moment, Script, place_of};
use crate::collision::Collider;
use crate::diagnostic::{Code, Diagnostic};
use crate::plan::trajectory::Trajectory;

/// Every finding of `script`'s check that happens at a time of `trajectory`, in time order;
/// `moment_at` gives the arm at a time.
pub(super) fn of_check(
    script: &Script<'_>,
    trajectory: &Trajectory,
    timeline: &Timeline,
    moment_at: &dyn Fn(f64) -> Moment,
) -> Vec<Finding> {
    let robot = script.robot;
    let collider = Collider::new(robot, &script.mission.scene);
    let mut found: Vec<Finding> = (script.diagnostics.iter())
        .filter_map(|d| {
            let t = stated_time(&d.message).or_else(|| motion_end(script, trajectory, d))?;
            let moment = moment_at(t.clamp(0.0, trajectory.duration()));
            let (blocks, held) = timeline.at(moment.t, &robot.flange(&moment.q));
            let part = (d.code == Code::Collision)
                .then(|| {
                    let probe = collider.probe(&moment.q, &moment.tool, &blocks, held);
                    let hit = probe.hits.into_iter().next().map(|h| h.between.0);
                    hit.or(probe.nearest.map(|n| n.between.0))
                })
                .flatten();
            let held_block = held.and_then(|k| blocks.get(k));
            let place = place_of(robot, &moment, part.as_deref(), held_block);
            let line = script.sources.location(d.primary.span).line;
            let mut f = super::finding(moment.t, d.code.as_str(), &d.message, line, place);
            f.severity = d.severity.as_str().to_string();
            f.part = part;
            Some(f)
        })
        .collect();
    found.sort_by(|a, b| a.t.total_cmp(&b.t));
    found
}

/// The time a message states, `... at t = 1.981 s ...`.
fn stated_time(message: &str) -> Option<f64> {
    let rest = message.split("t = ").nth(1)?;
    let number: String = (rest.chars())
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    number.parse().ok()
}

/// The end of the first segment of the statement (reached the same way) a finding is about.
fn motion_end(script: &Script<'_>, trajectory: &Trajectory, d: &Diagnostic) -> Option<f64> {
    let instructions = &script.mission.instructions;
    (trajectory.segments.iter())
        .find(|seg| {
            instructions
                .get(seg.instruction)
                .is_some_and(|i| i.span == d.primary.span && i.calls == d.call_sites)
        })
        .map(|seg| seg.start + seg.duration)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_time_is_read_where_the_message_states_it() {
        let said = "the suction cup hits the obstacle `pond` at t = 1.981 s, up to 10.0 mm deep";
        assert_eq!(stated_time(said), Some(1.981));
        assert_eq!(
            stated_time("joint 2 reaches 91 deg at t = 12 s"),
            Some(12.0)
        );
        assert_eq!(stated_time("no joint solution for this target"), None);
    }
}
