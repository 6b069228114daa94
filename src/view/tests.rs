//! The data a view is written with, checked against the robot model, the planner and the
//! dense check computed apart from it.

use std::time::Duration;

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

use super::data::{BlockSpan, POSE_LEN, POSES_PER_FRAME, Source, View};
use super::run::of_run;
use super::{RATE_HZ, Script, of_plan, page};
use crate::diagnostic::Diagnostic;
use crate::exec::Failure;
use crate::exec::stream::{Applied, Setpoints, Streamed};
use crate::lang::{Loaded, MemoryLoader};
use crate::pipeline::{self, Outcome};
use crate::plan::trajectory::Trajectory;
use crate::robot::{Joints, Robot};
use crate::state::ArmState;

const LAB: &str = include_str!("../../scripts/lab5_stack.arm");
const SCENE: &str = include_str!("../../scripts/lab5_scene.arm");

/// A script with the lab task's scene beside it, checked and planned from the zero position.
fn planned(text: &str) -> (Loaded, Outcome, ArmState) {
    let robot = Robot::zju1();
    let loader = MemoryLoader::new()
        .with("lab5_scene.arm", SCENE)
        .with("main.arm", text);
    let loaded = crate::lang::load("main.arm".as_ref(), &loader, &robot).expect("in memory");
    let start = ArmState::new(&loaded.mission.scene, Joints::zeros());
    let outcome = pipeline::run_loaded(&loaded, &robot, &start);
    (loaded, outcome, start)
}

/// The view of `text`'s plan.
fn plan_view(text: &str) -> (View, Outcome) {
    let robot = Robot::zju1();
    let (loaded, outcome, start) = planned(text);
    let diagnostics: Vec<&Diagnostic> = outcome.diagnostics.sorted();
    let script = Script {
        title: "main.arm".to_string(),
        robot: &robot,
        mission: &loaded.mission,
        sources: &loaded.sources,
        diagnostics: &diagnostics,
        start: &start,
    };
    let trajectory = outcome.trajectory.as_ref().expect("a plan");
    let view = of_plan(&script, trajectory);
    (view, outcome.clone())
}

/// Pose `pose` of frame `k` of `view`.
fn pose_of(view: &View, k: usize, pose: usize) -> Isometry3<f64> {
    let at = (k * POSES_PER_FRAME + pose) * POSE_LEN;
    from_numbers(&view.frames.poses[at..at + POSE_LEN])
}

fn from_numbers(v: &[f64]) -> Isometry3<f64> {
    let q = Quaternion::new(v[6], v[3], v[4], v[5]);
    Isometry3::from_parts(
        Translation3::new(v[0], v[1], v[2]),
        UnitQuaternion::from_quaternion(q),
    )
}

/// The span of a block's states in effect at `t`.
fn span_at(states: &[BlockSpan], t: f64) -> &BlockSpan {
    states.iter().rev().find(|s| s.t <= t).unwrap_or(&states[0])
}

#[test]
fn frames_are_the_robot_model_at_fifty_hertz() {
    let (view, outcome) = plan_view(LAB);
    let trajectory = outcome.trajectory.as_ref().expect("a plan");
    let robot = Robot::zju1();
    let n = view.frames.t.len();
    // Every 20 ms from 0 to the end, and the end itself.
    let d = trajectory.duration();
    assert_eq!(n, (d * RATE_HZ).floor() as usize + 2, "{d}");
    assert_eq!(view.frames.poses.len(), n * POSES_PER_FRAME * POSE_LEN);
    assert!((view.frames.t[n - 1] - d).abs() < 1e-6);
    for (k, t) in view.frames.t.iter().enumerate().take(n - 1) {
        assert!((t - k as f64 / RATE_HZ).abs() < 1e-9, "{k}: {t}");
    }
    for k in (0..n).step_by(37) {
        let q = trajectory.sample(view.frames.t[k]).state.q;
        let frames = robot.link_frames(&q).frames;
        for (i, expected) in frames[1..].iter().chain([&robot.fk(&q)]).enumerate() {
            let got = pose_of(&view, k, i);
            let mm = (got.translation.vector - expected.translation.vector).norm();
            let rad = got.rotation.angle_to(&expected.rotation);
            assert!(
                mm < 0.01 && rad < 1e-4,
                "frame {k}, pose {i}: {mm} mm, {rad} rad"
            );
        }
    }
}

#[test]
fn a_carried_block_hangs_from_the_cup_and_ends_where_the_dense_check_leaves_it() {
    let (view, outcome) = plan_view(LAB);
    let robot = Robot::zju1();
    let cup = robot.suction();
    let world = (outcome.report.as_ref())
        .and_then(|r| r.world.as_ref())
        .expect("the dense check's world");
    assert_eq!(view.blocks.len(), 2);
    for (track, end) in view.blocks.iter().zip(&world.blocks) {
        // Picked once and set down once: standing, held, standing.
        let held: Vec<bool> = track.states.iter().map(|s| s.held).collect();
        assert_eq!(held, [false, true, false], "{}", track.name);
        let (taken, let_go) = (track.states[1].t, track.states[2].t);
        // While held, its top face is on the cup's tip, whatever the arm does.
        for (k, &t) in view.frames.t.iter().enumerate() {
            let span = span_at(&track.states, t);
            let flange = pose_of(&view, k, POSES_PER_FRAME - 2);
            let tip = pose_of(&view, k, POSES_PER_FRAME - 1).translation.vector;
            if t > taken && t < let_go {
                assert!(span.held);
                let pose = flange * from_numbers(&span.pose);
                let top = pose * Point3::new(0.0, 0.0, track.size[2]);
                let gap = (top.coords - tip).norm();
                assert!(gap <= cup.max_gap + 0.01, "{} at {t}: {gap} mm", track.name);
            } else {
                assert!(!span.held, "{} at {t}", track.name);
            }
        }
        let last = from_numbers(&track.states[2].pose);
        let off = (last.translation.vector - end.pose.translation.vector).norm();
        assert!(
            off < 0.01,
            "{} ends {off} mm from the check's world",
            track.name
        );
    }
    // The suction switches are the ones the plan makes, and the blocks change hands there.
    let switches: Vec<bool> = view.suction.switches.iter().map(|s| s.1).collect();
    assert_eq!(switches, [true, false, true, false]);
    assert!((view.blocks[0].states[1].t - view.suction.switches[0].0).abs() < 1e-9);
}

#[test]
fn segments_carry_their_times_lines_and_statements() {
    let (view, outcome) = plan_view(LAB);
    let trajectory = outcome.trajectory.as_ref().expect("a plan");
    assert_eq!(view.segments.len(), trajectory.segments.len());
    let robot = Robot::zju1();
    for (info, seg) in view.segments.iter().zip(&trajectory.segments) {
        assert!((info.start - seg.start).abs() < 1e-6);
        assert!((info.end - seg.start - seg.duration).abs() < 1e-6);
        let tool = robot.fk(&seg.sample(0.0).q).translation.vector;
        assert!((Vector3::from(info.tool_start) - tool).norm() < 0.01);
        assert!(info.stick.is_none(), "the lab task sets no tool");
    }
    // `moveL at speed 30mm/s` in `pick`, called from `carry` at line 16 via line 26.
    let line_8 = (view.segments.iter())
        .find(|s| s.line == 8)
        .expect("line 8");
    assert_eq!(line_8.statement, "moveL at speed 30mm/s");
    assert_eq!(line_8.kind, "moveL");
    assert_eq!(line_8.called_from, Some(26));
    assert!(view.findings.is_empty(), "{:?}", view.findings);
    assert_eq!((view.obstacles.len(), view.robot.links.len()), (1, 8));
    assert_eq!(view.source, Source::Plan);
}

#[test]
fn a_collision_is_placed_on_the_part_that_hits_at_its_time() {
    let script = "import \"lab5_scene.arm\"\n\
                  moveJ p(330, -150, 115, 180, 0, -90)\n\
                  moveL p(330, -150, 40, 180, 0, -90)\n";
    let (view, _) = plan_view(script);
    assert_eq!(view.findings.len(), 1, "{:?}", view.findings);
    let f = &view.findings[0];
    assert_eq!((f.code.as_str(), f.line), ("arm::collision", 3));
    assert_eq!(f.part.as_deref(), Some("suction cup"));
    assert!(f.message.contains(&format!("t = {:.3} s", f.t)), "{f:?}");
    // The cup is over the pond (centre (329, -189), 110 x 230), at its top (50 mm).
    let [x, y, z] = f.place;
    assert!(
        (x - 329.0).abs() < 55.0 && (y + 189.0).abs() < 115.0,
        "{f:?}"
    );
    assert!((z - 50.0).abs() < 30.0, "{f:?}");
}

#[test]
fn a_tool_setting_is_drawn_as_the_stick_the_check_uses() {
    let script = "import \"lab5_scene.arm\"\n\
                  tool p(0, 0, 40, 0, 0, 0)\n\
                  moveJ j(0, 10, 20, 0, 30, 0)\n";
    let (view, outcome) = plan_view(script);
    assert!(outcome.ok(), "{:?}", outcome.diagnostics.sorted());
    let stick = (view.segments.iter().rev())
        .find_map(|s| s.stick.clone())
        .expect("a stick");
    let radius = Robot::zju1().collision().tool_radius;
    assert_eq!(stick.frame, 6);
    assert!((stick.radius - radius).abs() < 1e-12);
    // Its cap ends at the tool point.
    assert!((stick.b[2] + stick.radius - 40.0).abs() < 0.01, "{stick:?}");
    // The tool pose in the frames is the flange with the tool's offset.
    let last = view.frames.t.len() - 1;
    let flange = pose_of(&view, last, POSES_PER_FRAME - 2);
    let tool = pose_of(&view, last, POSES_PER_FRAME - 1);
    let reach = (flange.inverse() * tool).translation.vector;
    assert!(
        (reach - Vector3::new(0.0, 0.0, 40.0)).norm() < 0.02,
        "{reach}"
    );
}

/// A run of the lab task's plan, streamed every `period`, as a device that applied the first
/// `applied` setpoints and lost the feedback of every `lost`-th would report it.
fn ran(period: Duration, applied: usize, lost: usize) -> (View, Trajectory, Setpoints) {
    let robot = Robot::zju1();
    let (loaded, outcome, start) = planned(LAB);
    let trajectory = outcome.trajectory.clone().expect("a plan");
    let setpoints = Setpoints::new(&trajectory, period);
    let mut streamed = Streamed::failed(Failure::Interrupted);
    streamed.failure =
        (applied < setpoints.setpoints.len()).then(|| (Failure::Interrupted, Some(applied as u32)));
    streamed.applied = (setpoints.setpoints.iter().take(applied))
        .map(|s| Applied {
            index: s.index,
            commanded: Joints::from(s.joints),
            measured: (s.index as usize % lost != lost - 1).then(|| Joints::from(s.joints)),
            suction: Some(s.suction),
        })
        .collect();
    let diagnostics: Vec<&Diagnostic> = outcome.diagnostics.sorted();
    let script = Script {
        title: "main.arm".to_string(),
        robot: &robot,
        mission: &loaded.mission,
        sources: &loaded.sources,
        diagnostics: &diagnostics,
        start: &start,
    };
    let view = of_run(&script, &trajectory, &setpoints, &streamed);
    (view, trajectory, setpoints)
}

#[test]
fn a_run_is_drawn_from_what_the_arm_measured() {
    // Every 5 ms, feedback lost for one setpoint in 7: frames every 20 ms where measured.
    let (view, trajectory, setpoints) = ran(Duration::from_millis(5), usize::MAX, 7);
    assert_eq!(view.source, Source::Run);
    let robot = Robot::zju1();
    // Every fourth setpoint that was measured, and the last one measured.
    let every = setpoints.setpoints.len();
    let measured: Vec<usize> = (0..every).filter(|i| i % 7 != 6).collect();
    let mut expected: Vec<usize> = measured.iter().copied().filter(|i| i % 4 == 0).collect();
    if expected.last() != measured.last() {
        expected.extend(measured.last());
    }
    let indices: Vec<usize> = (view.frames.t.iter())
        .map(|t| (t / 0.005).round() as usize)
        .collect();
    assert_eq!(indices, expected);
    for (k, &t) in view.frames.t.iter().enumerate() {
        let q = trajectory.sample(t).state.q;
        let tip = pose_of(&view, k, POSES_PER_FRAME - 1).translation.vector;
        assert!((tip - robot.fk(&q).translation.vector).norm() < 0.1, "{t}");
    }
    // The blocks follow the suction the arm reported: both stacked at the end.
    let ends: Vec<f64> = (view.blocks.iter())
        .map(|b| b.states.last().map_or(f64::NAN, |s| s.pose[2]))
        .collect();
    assert!(
        (ends[0] - 0.0).abs() < 0.01 && (ends[1] - 30.0).abs() < 0.01,
        "{ends:?}"
    );
    assert!(view.findings.is_empty());
}

#[test]
fn a_run_that_stopped_ends_there_and_says_why_at_that_time() {
    let (view, _, setpoints) = ran(Duration::from_millis(20), 400, usize::MAX);
    let stop = setpoints.time(400).as_secs_f64();
    let last = view.frames.t.last().copied().unwrap_or(0.0);
    assert!((last - setpoints.time(399).as_secs_f64()).abs() < 1e-9);
    assert_eq!(view.findings.len(), 1, "{:?}", view.findings);
    let f = &view.findings[0];
    assert_eq!(f.code, "run");
    assert_eq!(f.message, Failure::Interrupted.describe());
    assert!((f.t - stop).abs() <= 0.02 + 1e-9, "{f:?} vs {stop}");
    assert!(f.line > 0);
}

#[test]
fn the_page_holds_the_data_and_nothing_in_it_can_end_its_element() {
    let (mut view, _) = plan_view(LAB);
    view.title = "</script><b>x</b>".to_string();
    let html = page::html(&view);
    let open = "<script type=\"application/json\" id=\"view-data\">";
    let start = html.find(open).expect("the data element") + open.len();
    let end = start + html[start..].find("</script>").expect("its end");
    let parsed: serde_json::Value = serde_json::from_str(&html[start..end]).expect("JSON");
    assert_eq!(parsed["title"], "</script><b>x</b>");
    assert_eq!(
        parsed["frames"]["t"].as_array().map(Vec::len),
        Some(view.frames.t.len())
    );
    assert!(html.contains("<title>&lt;/script&gt;&lt;b&gt;x&lt;/b&gt;: arm view</title>"));
    assert!(!html.contains("{{"), "every part is filled");
    // The lab task's page stays well under 3 MB.
    assert!(html.len() < 2_500_000, "{} bytes", html.len());
}

#[test]
fn between_two_frames_the_page_s_interpolation_stays_on_the_path() {
    // What the page does between frames: positions linearly. Halfway is the worst.
    let (view, outcome) = plan_view(LAB);
    let trajectory = outcome.trajectory.as_ref().expect("a plan");
    let robot = Robot::zju1();
    let tool = POSES_PER_FRAME - 1;
    let mut worst: f64 = 0.0;
    for k in 0..view.frames.t.len() - 1 {
        let (a, b) = (pose_of(&view, k, tool), pose_of(&view, k + 1, tool));
        let mid = (a.translation.vector + b.translation.vector) / 2.0;
        let t = f64::midpoint(view.frames.t[k], view.frames.t[k + 1]);
        let true_mid = robot.fk(&trajectory.sample(t).state.q).translation.vector;
        worst = worst.max((mid - true_mid).norm());
    }
    eprintln!("interpolated tool point: at most {worst:.4} mm off the path");
    // 0.20 mm for the lab task, on its fastest joint move: well within the 1 mm a view is
    // tested to.
    assert!(worst < 0.5, "{worst} mm");
}
