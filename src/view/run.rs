//! The view of a run: the joints the arm measured at the setpoints it applied (at most
//! [`RATE_HZ`] frames a second), the suction as it reported it, and the fault that stopped
//! it, if one did.

use super::blocks::{Switch, Timeline};
use super::data::{Source, View};
use super::{Moment, RATE_HZ, Script, build, findings};
use crate::exec::stream::{Setpoints, Streamed};
use crate::plan::trajectory::Trajectory;
use crate::robot::Joints;

/// The view of a run of `trajectory` (the plan that was streamed) as `streamed` says it went.
pub fn of_run(
    script: &Script<'_>,
    trajectory: &Trajectory,
    setpoints: &Setpoints,
    streamed: &Streamed,
) -> View {
    let robot = script.robot;
    let measured = measured(trajectory, setpoints, streamed);
    let switches = switches(script, setpoints, streamed);
    // Every setpoint is a frame up to the view's rate; a shorter period keeps every n-th.
    let frame_period = 1.0 / RATE_HZ;
    let stride = (frame_period / setpoints.period.as_secs_f64())
        .round()
        .max(1.0) as usize;
    let last = measured.len().saturating_sub(1);
    let mut moments: Vec<Moment> = (measured.iter().enumerate())
        .filter(|(k, (index, _))| *index as usize % stride == 0 || *k == last)
        .map(|(_, (_, m))| *m)
        .collect();
    if moments.is_empty() {
        // Nothing was measured: the arm where the run found it.
        moments.push(Moment {
            t: 0.0,
            q: script.start.joints,
            tool: script.start.tool,
        });
    }
    let all: Vec<Moment> = measured.iter().map(|(_, m)| *m).collect();
    let nearest = |t: f64| nearest(if all.is_empty() { &moments } else { &all }, t);
    let t0 = moments.first().map_or(0.0, |m| m.t);
    let timeline = Timeline::new(&script.start.world, t0, &switches, robot.suction());
    let mut view = build(script, trajectory, &moments, &timeline, &switches);
    view.source = Source::Run;
    view.findings = findings::of_check(script, trajectory, &timeline, &nearest);
    if let Some((failure, index)) = &streamed.failure {
        let t = index.map_or(view.duration_s, |i| setpoints.time(i).as_secs_f64());
        let moment = nearest(t);
        let line = (index.and_then(|i| setpoints.instructions.get(i as usize)))
            .copied()
            .flatten()
            .and_then(|i| script.mission.instructions.get(i))
            .map_or(0, |i| script.sources.location(i.span).line);
        let place = super::place_of(robot, &moment, None, None);
        view.findings.push(super::finding(
            moment.t,
            "run",
            &failure.describe(),
            line,
            place,
        ));
        view.findings.sort_by(|a, b| a.t.total_cmp(&b.t));
    }
    view
}

/// Every applied setpoint with a measurement: its index and the arm then.
fn measured(
    trajectory: &Trajectory,
    setpoints: &Setpoints,
    streamed: &Streamed,
) -> Vec<(u32, Moment)> {
    (streamed.applied.iter())
        .filter_map(|a| {
            let t = setpoints.time(a.index).as_secs_f64();
            let tool = (trajectory.segment_at(t))
                .and_then(|k| trajectory.segments.get(k))
                .map_or(trajectory.start_tool, |s| s.tool);
            Some((
                a.index,
                Moment {
                    t,
                    q: a.measured?,
                    tool,
                },
            ))
        })
        .collect()
}

/// The suction switches as the arm reported them (as sent where it did not say), each where
/// the arm was.
fn switches(script: &Script<'_>, setpoints: &Setpoints, streamed: &Streamed) -> Vec<Switch> {
    let mut on = script.start.suction;
    let mut found = Vec::new();
    for a in &streamed.applied {
        let sent = setpoints.setpoints.get(a.index as usize).map(|s| s.suction);
        let Some(now) = a.suction.or(sent) else {
            continue;
        };
        if now != on {
            on = now;
            let q: Joints = a.measured.unwrap_or(a.commanded);
            found.push(Switch {
                t: setpoints.time(a.index).as_secs_f64(),
                on,
                flange: script.robot.flange(&q),
            });
        }
    }
    found
}

/// The moment of `moments` (in time order, not empty) nearest `t`.
fn nearest(moments: &[Moment], t: f64) -> Moment {
    let after = moments.partition_point(|m| m.t < t);
    let candidates = [after.checked_sub(1), Some(after)];
    (candidates.into_iter().flatten())
        .filter_map(|k| moments.get(k))
        .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
        .copied()
        .unwrap_or(Moment {
            t,
            q: Joints::zeros(),
            tool: nalgebra::Isometry3::identity(),
        })
}
