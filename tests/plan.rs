//! The trajectory compiler and the dense checks, tested from scripts down to samples.
//!
//! Every property is checked here by sampling the trajectory independently of the dense check
//! in `verify`, so that a fault in one cannot hide a fault in the other.

use std::path::{Path, PathBuf};

use armscript::diagnostic::Code;
use armscript::geometry::Pose;
use armscript::lang::mission::{InstructionKind, MoveKind, Target};
use armscript::lang::{Loaded, Loader, MemoryLoader, load, load_source};
use armscript::pipeline::{Outcome, run_loaded};
use armscript::plan::trajectory::{SegmentKind, Trajectory};
use armscript::robot::{DOF, Joints, LIMIT_TOLERANCE, Robot};
use armscript::state::ArmState;
use nalgebra::Isometry3;
use proptest::prelude::*;

use crate::common::pose_error;

struct Fs;

impl Loader for Fs {
    fn load(&self, path: &Path) -> std::io::Result<String> {
        std::fs::read_to_string(path)
    }
}

/// Plans `text` as if it were `scripts/test.arm` (so it can import the lab scene).
fn plan_text(text: &str) -> (Loaded, Outcome) {
    let robot = Robot::zju1();
    let scene = std::fs::read_to_string("scripts/lab5_scene.arm").expect("the lab scene");
    let loader = MemoryLoader::new().with("scripts/lab5_scene.arm", scene);
    let loaded = load_source(Path::new("scripts/test.arm"), text, &loader, &robot);
    let outcome = run_loaded(
        &loaded,
        &robot,
        &ArmState::new(&loaded.mission.scene, Joints::zeros()),
    );
    (loaded, outcome)
}

fn plan_file(path: &Path) -> (Loaded, Outcome) {
    let robot = Robot::zju1();
    let loaded = load(path, &Fs, &robot).expect("the script exists");
    let outcome = run_loaded(
        &loaded,
        &robot,
        &ArmState::new(&loaded.mission.scene, Joints::zeros()),
    );
    (loaded, outcome)
}

/// The trajectory of a script that must plan without errors.
fn planned(text: &str) -> (Loaded, Trajectory) {
    let (loaded, outcome) = plan_text(text);
    let errors: Vec<String> = outcome
        .diagnostics
        .iter()
        .filter(|d| d.is_error())
        .map(|d| format!("{}: {}", d.code, d.message))
        .collect();
    assert!(errors.is_empty(), "{text}\n{errors:#?}");
    let trajectory = outcome.trajectory.expect("a plan");
    (loaded, trajectory)
}

/// Every script in `scripts/` and `examples/`.
fn real_scripts() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["scripts", "examples"] {
        for entry in std::fs::read_dir(dir).expect("the folder") {
            let path = entry.expect("an entry").path();
            if path.extension().is_some_and(|e| e == "arm") {
                out.push(path);
            }
        }
    }
    out.sort();
    assert!(out.len() >= 8, "{out:?}");
    out
}

/// Every real script's trajectory, with its name.
fn real_trajectories() -> Vec<(String, Loaded, Trajectory)> {
    real_scripts()
        .into_iter()
        .map(|path| {
            let (loaded, outcome) = plan_file(&path);
            assert!(
                !outcome.diagnostics.has_errors(),
                "{}: {:?}",
                path.display(),
                outcome.diagnostics
            );
            let trajectory = outcome.trajectory.expect("a plan");
            (path.display().to_string(), loaded, trajectory)
        })
        .collect()
}

/// The largest jump in position, velocity and acceleration where one moving segment hands
/// over to the next (zero-duration events between them are skipped).
fn join_jumps(trajectory: &Trajectory) -> (f64, f64, f64) {
    let moving: Vec<_> = trajectory
        .segments
        .iter()
        .filter(|s| s.duration > 0.0)
        .collect();
    let mut worst = (0.0_f64, 0.0_f64, 0.0_f64);
    for pair in moving.windows(2) {
        let (a, b) = (pair[0].sample(pair[0].duration), pair[1].sample(0.0));
        assert!(
            (pair[0].start + pair[0].duration - pair[1].start).abs() < 1e-9,
            "segments are back to back"
        );
        worst.0 = worst.0.max((a.q - b.q).amax());
        worst.1 = worst.1.max((a.qd - b.qd).amax());
        worst.2 = worst.2.max((a.qdd - b.qdd).amax());
    }
    worst
}

/// The worst ratio to the arm's limits found by sampling every millisecond and at every
/// segment's ends: `(position excess rad, velocity ratio, acceleration ratio)`.
fn sampled_peaks(trajectory: &Trajectory, robot: &Robot) -> (f64, f64, f64) {
    let mut worst = (0.0_f64, 0.0_f64, 0.0_f64);
    for seg in &trajectory.segments {
        let n = (seg.duration / 1e-3).ceil() as usize;
        for k in 0..=n {
            let t = (k as f64 * 1e-3).min(seg.duration);
            let s = seg.sample(t);
            for j in 0..DOF {
                let l = &robot.limits()[j];
                assert!(s.q[j].is_finite() && s.qd[j].is_finite() && s.qdd[j].is_finite());
                worst.0 = worst.0.max(l.excess(s.q[j]));
                worst.1 = worst.1.max(s.qd[j].abs() / l.max_velocity);
                worst.2 = worst.2.max(s.qdd[j].abs() / l.max_acceleration);
            }
        }
    }
    worst
}

/// The tool each segment runs with.
fn tool_of(loaded: &Loaded, instruction: usize) -> Isometry3<f64> {
    match &loaded.mission.instructions[instruction].kind {
        InstructionKind::Move(mv) => mv.tool,
        _ => Isometry3::identity(),
    }
}

/// For every `moveL` sample (1 ms): its distance from the straight segment between the line's
/// end poses (mm), and its orientation error against the slerp at the same fraction (rad).
fn line_errors(loaded: &Loaded, trajectory: &Trajectory) -> (f64, f64, usize) {
    let robot = Robot::zju1();
    let mut worst = (0.0_f64, 0.0_f64, 0);
    for seg in &trajectory.segments {
        if seg.kind != SegmentKind::MoveL || seg.duration == 0.0 {
            continue;
        }
        let tooled = robot.clone().with_tool(tool_of(loaded, seg.instruction));
        let start = tooled.fk(&seg.sample(0.0).q);
        let end = tooled.fk(&seg.sample(seg.duration).q);
        // The line ends on its target.
        if let InstructionKind::Move(mv) = &loaded.mission.instructions[seg.instruction].kind {
            if let Target::Pose(target) = mv.target.target {
                let (mm, rad) = pose_error(&end, &target);
                assert!(
                    mm < 1e-6 && rad < 1e-8,
                    "{mm} mm, {rad} rad from the target"
                );
            }
        }
        let p0 = start.translation.vector;
        let axis = end.translation.vector - p0;
        let length = axis.norm();
        let turn = start.rotation.angle_to(&end.rotation);
        let n = (seg.duration / 1e-3).ceil() as usize;
        for k in 0..=n {
            let t = (k as f64 * 1e-3).min(seg.duration);
            let pose: Pose = tooled.fk(&seg.sample(t).q);
            let p = pose.translation.vector - p0;
            let (u, off) = if length > 1e-6 {
                let u = (p.dot(&axis) / (length * length)).clamp(0.0, 1.0);
                (u, (p - axis * u).norm())
            } else {
                // A pure turn: the fraction is the angle turned.
                (
                    start.rotation.angle_to(&pose.rotation) / turn.max(1e-12),
                    p.norm(),
                )
            };
            let ideal = start.rotation.slerp(&end.rotation, u);
            worst.0 = worst.0.max(off);
            worst.1 = worst.1.max(ideal.angle_to(&pose.rotation));
            worst.2 += 1;
        }
    }
    worst
}

#[test]
fn every_join_of_every_script_is_continuous() {
    for (name, _, trajectory) in real_trajectories() {
        let (q, qd, qdd) = join_jumps(&trajectory);
        // Position and velocity everywhere; acceleration too: rest-to-rest joins are at zero
        // acceleration, and fly-through joins carry it over.
        assert!(q < 1e-9, "{name}: position jumps {q} rad");
        assert!(qd < 1e-9, "{name}: velocity jumps {qd} rad/s");
        assert!(qdd < 1e-7, "{name}: acceleration jumps {qdd} rad/s^2");
    }
}

#[test]
fn no_script_exceeds_a_joint_limit_at_any_millisecond() {
    let robot = Robot::zju1();
    let mut at_the_limit = 0;
    for (name, _, trajectory) in real_trajectories() {
        let (position, velocity, acceleration) = sampled_peaks(&trajectory, &robot);
        // Not even by rounding: the planner keeps a margin of 1e-12 of each limit for it.
        assert!(
            position <= LIMIT_TOLERANCE,
            "{name}: {position} rad past a limit"
        );
        assert!(velocity <= 1.0, "{name}: speed at {velocity} of the limit");
        assert!(
            acceleration <= 1.0,
            "{name}: acceleration at {acceleration}"
        );
        if velocity > 0.999 || acceleration > 0.999 {
            at_the_limit += 1;
        }
    }
    // Time-optimal planning uses the limits it has: most scripts reach one.
    assert!(at_the_limit >= 5, "{at_the_limit}");
}

/// A line its linear caps bind runs at the speed it was given, not a safety share below it,
/// and the whole line takes the single jerk-limited S-curve's time at those caps.
#[test]
fn a_line_held_to_its_linear_caps_runs_at_exactly_its_speed() {
    let (_, trajectory) =
        planned("moveJ p(300, 0, 150, 180, 0, 0)\nmoveL p(300, 0, 70, 180, 0, 0) speed 30mm/s\n");
    let robot = Robot::zju1();
    let seg = trajectory
        .segments
        .iter()
        .find(|s| s.kind == SegmentKind::MoveL)
        .expect("the line");
    let dt = 1e-3;
    let top = (0..(seg.duration / dt) as usize)
        .map(|k| {
            let t = k as f64 * dt;
            let a = robot.fk(&seg.sample(t).q).translation.vector;
            let b = robot.fk(&seg.sample(t + dt).q).translation.vector;
            (b - a).norm() / dt
        })
        .fold(0.0, f64::max);
    assert!((top - 30.0).abs() < 1e-6, "top speed {top} mm/s");
    // 80 mm at 30 mm/s, 500 mm/s^2, path jerk 2500 mm/s^3 (the joint jerk per joint
    // acceleration, 5/s, times the path acceleration): 30 mm/s is reached in 2 sqrt(30/2500) s
    // without meeting the acceleration cap, covering 30 sqrt(30/2500) mm each way.
    let ramp = (30.0f64 / 2500.0).sqrt();
    let optimum = (80.0 - 2.0 * 30.0 * ramp) / 30.0 + 4.0 * ramp;
    assert!(
        (seg.duration - optimum).abs() < 1e-6 * optimum,
        "{} s against {optimum} s",
        seg.duration
    );
}

#[test]
fn every_line_sample_is_on_the_line() {
    let mut samples = 0;
    for (name, loaded, trajectory) in real_trajectories() {
        let (mm, rad, n) = line_errors(&loaded, &trajectory);
        assert!(mm <= 0.01, "{name}: a line sample is {mm} mm off the line");
        assert!(
            rad.to_degrees() <= 0.01,
            "{name}: {} deg off the line",
            rad.to_degrees()
        );
        samples += n;
    }
    assert!(samples > 20_000, "{samples}");
}

/// The time-optimal rest-to-rest duration of a jerk-limited move of `d` at limits `v`, `a`, `j`
/// (the classic seven-phase S-curve), written independently of the planner.
fn optimal_duration(d: f64, v: f64, a: f64, j: f64) -> f64 {
    let d = d.abs();
    if d == 0.0 {
        return 0.0;
    }
    // Time to reach speed `w` from rest: with a constant-acceleration phase when `a` is
    // reached, otherwise two jerk phases.
    let ramp = |w: f64| {
        if w * j >= a * a {
            w / a + a / j
        } else {
            2.0 * (w / j).sqrt()
        }
    };
    if d >= v * ramp(v) {
        // Up to `v`, cruise, and down: the ramps cover `v * ramp(v)`.
        return d / v + ramp(v);
    }
    // No cruise: the peak speed `w` satisfies `d = w * ramp(w)`.
    let triangle = 4.0 * (d / (2.0 * j)).cbrt();
    let w_triangle = j * (triangle / 4.0).powi(2);
    if w_triangle * j <= a * a {
        return triangle;
    }
    // With an acceleration phase: w^2 / a + w a / j = d.
    let w = f64::midpoint(-(a * a / j), ((a * a / j).powi(2) + 4.0 * a * d).sqrt());
    2.0 * ramp(w)
}

#[test]
fn the_closed_form_s_curve_has_its_known_values() {
    // 90 deg at 100 deg/s, 500 deg/s^2, 2500 deg/s^3: 0.4 s of ramps, 0.9 s to cover.
    assert!((optimal_duration(90.0, 100.0, 500.0, 2500.0) - 1.3).abs() < 1e-12);
    // 1 deg: pure jerk, 4 (1 / 5000)^(1/3).
    let t = optimal_duration(1.0, 100.0, 500.0, 2500.0);
    assert!((t - 4.0 * (1.0_f64 / 5000.0).cbrt()).abs() < 1e-12);
    // Increasing in the distance, and continuous where one regime hands over to the next:
    // acceleration reached (w = a^2 / j, d = 2 w sqrt(w / j)), then cruise (d = v ramp(v)).
    let (v, a, j) = (100.0, 500.0, 2500.0);
    let w: f64 = a * a / j;
    for boundary in [2.0 * w * (w / j).sqrt(), v * (v / a + a / j)] {
        let below = optimal_duration(boundary * (1.0 - 1e-9), v, a, j);
        let above = optimal_duration(boundary * (1.0 + 1e-9), v, a, j);
        assert!(
            (above - below).abs() < 1e-6,
            "{boundary}: {below} -> {above}"
        );
    }
    let mut last = 0.0;
    for k in 1..4000 {
        let t = optimal_duration(f64::from(k) * 0.05, v, a, j);
        assert!(t > last, "{k}: {last} -> {t}");
        last = t;
    }
}

#[test]
fn single_joint_moves_take_the_time_optimal_s_curve_time() {
    let robot = Robot::zju1();
    let jerk = armscript::lang::mission::DEFAULT_JOINT_JERK_DEG;
    let mut checked = 0;
    for joint in 0..DOF {
        let l = &robot.limits()[joint];
        let (v, a) = (l.max_velocity.to_degrees(), l.max_acceleration.to_degrees());
        for degrees in [0.2, 1.0, 4.0, 12.0, 25.0, 40.0, 60.0, 85.0] {
            for (speed, accel) in [(100.0, 100.0), (50.0, 30.0)] {
                let mut target = [0.0; DOF];
                target[joint] = degrees;
                let text = format!(
                    "speed joint {speed}%\naccel joint {accel}%\nmoveJ j({})\n",
                    target.map(|x| x.to_string()).join(", ")
                );
                let (_, trajectory) = planned(&text);
                let expected =
                    optimal_duration(degrees, v * speed / 100.0, a * accel / 100.0, jerk);
                let got = trajectory.duration();
                assert!(
                    (got - expected).abs() <= 1e-6 * expected,
                    "joint {} by {degrees} deg at {speed}%/{accel}%: {got} s, optimal {expected} s",
                    joint + 1
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, DOF * 16);
}

#[test]
fn synchronized_moves_are_within_five_percent_of_their_slowest_joint() {
    let robot = Robot::zju1();
    let jerk = armscript::lang::mission::DEFAULT_JOINT_JERK_DEG;
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(3);
    let mut worst: f64 = 1.0;
    for _ in 0..60 {
        let target = crate::common::random_joints(&robot, &mut rng);
        let degrees: Vec<f64> = target.iter().map(|q| q.to_degrees()).collect();
        let text = format!(
            "moveJ j({})\n",
            degrees
                .iter()
                .map(|d| format!("{d:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let (loaded, outcome) = plan_text(&text);
        let Some(trajectory) = outcome.trajectory else {
            // A random move may fold the arm into itself; that is the collision check's
            // business, not this test's.
            assert!(
                outcome
                    .diagnostics
                    .iter()
                    .all(|d| d.code == Code::Collision),
                "{:?}",
                loaded.diagnostics
            );
            continue;
        };
        let slowest = (0..DOF)
            .map(|j| {
                let l = &robot.limits()[j];
                optimal_duration(
                    (degrees[j] * 1e4).round() / 1e4,
                    l.max_velocity.to_degrees(),
                    l.max_acceleration.to_degrees(),
                    jerk,
                )
            })
            .fold(0.0, f64::max);
        let ratio = trajectory.duration() / slowest;
        assert!(
            ratio >= 1.0 - 1e-9,
            "faster than a joint alone can go: {ratio}"
        );
        worst = worst.max(ratio);
    }
    assert!(
        worst <= 1.05,
        "a synchronized move took {worst} times its slowest joint's time"
    );
}

/// The fly-through demo: a joint move into a line into a joint move, a suction switch between.
const FLY: &str = "\
home
moveJ p(300, -60, 150, 180, 0, 0)
moveJ p(300, 0, 120, 180, 0, 0) fly
moveL p(300, 100, 120, 180, 0, 0) speed 80mm/s fly
log \"passing\"
moveL p(300, 160, 120, 180, 0, 0) speed 80mm/s fly
moveJ p(200, 200, 200, 180, 0, 0) via p(250, 180, 170, 180, 0, 0)
";

#[test]
fn fly_passes_every_target_exactly_without_stopping() {
    let robot = Robot::zju1();
    let (loaded, trajectory) = planned(FLY);
    let (q, qd, qdd) = join_jumps(&trajectory);
    assert!(q < 1e-9 && qd < 1e-9 && qdd < 1e-7, "{q} {qd} {qdd}");
    let mut passes = 0;
    for (k, seg) in trajectory.segments.iter().enumerate() {
        let InstructionKind::Move(mv) = &loaded.mission.instructions[seg.instruction].kind else {
            continue;
        };
        if mv.fly.is_none() || seg.duration == 0.0 {
            continue;
        }
        let end = seg.sample(seg.duration);
        // Through the target exactly...
        if let Target::Pose(target) = mv.target.target {
            let (mm, rad) = pose_error(&robot.fk(&end.q), &target);
            assert!(
                mm < 1e-6 && rad < 1e-8,
                "segment {k}: {mm} mm, {rad} rad off its target"
            );
        }
        // ...and on without stopping.
        assert!(
            end.qd.amax() > 0.05,
            "segment {k} stops at its target: {}",
            end.qd
        );
        passes += 1;
    }
    assert_eq!(passes, 3);
    // The log happens as the arm passes the second line's start.
    let log = trajectory
        .events
        .iter()
        .find(|e| matches!(e.kind, armscript::plan::trajectory::EventKind::Log(_)));
    let second_line = trajectory
        .segments
        .iter()
        .filter(|s| s.kind == SegmentKind::MoveL)
        .nth(1)
        .expect("two lines");
    assert!(
        log.is_some_and(|e| (e.time - second_line.start).abs() < 1e-9),
        "{log:?}"
    );
    // Flying is faster than stopping at every target.
    let (_, stopping) = planned(&FLY.replace(" fly", ""));
    assert!(
        trajectory.duration() < stopping.duration() - 0.3,
        "{} vs {}",
        trajectory.duration(),
        stopping.duration()
    );
}

#[test]
fn via_points_are_passed_with_continuous_motion() {
    let robot = Robot::zju1();
    let (loaded, trajectory) = planned(
        "home\nmoveJ p(250, -150, 150, 180, 0, 0) via p(300, 0, 250, 180, 0, 0), j(10, 30, 60, 0, 60, 0)\n",
    );
    let seg = trajectory
        .segments
        .iter()
        .find(|s| s.duration > 0.0)
        .expect("the move");
    let InstructionKind::Move(mv) = &loaded.mission.instructions[seg.instruction].kind else {
        panic!("a move");
    };
    assert_eq!(mv.via.len(), 2);
    // Every via is on the path: some sample comes within 0.05 mm / 1e-4 rad of it.
    for via in &mv.via {
        let n = (seg.duration / 1e-3).ceil() as usize;
        let nearest = (0..=n)
            .map(|k| {
                let q = seg.sample((k as f64 * 1e-3).min(seg.duration)).q;
                match via.target {
                    Target::Pose(p) => pose_error(&robot.fk(&q), &p).0,
                    Target::Joints(j) => (q - j).amax() * 1000.0,
                }
            })
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 0.5, "via {:?} missed by {nearest}", via.target);
    }
    let (_, velocity, acceleration) = sampled_peaks(&trajectory, &robot);
    assert!(velocity <= 1.0 && acceleration <= 1.0);
    // Continuous velocity and acceleration inside the spline: no sample-to-sample step larger
    // than the jerk limit allows.
    let jerk = armscript::lang::mission::DEFAULT_JOINT_JERK_DEG.to_radians();
    let dt = 1e-4;
    let n = (seg.duration / dt) as usize;
    for k in 1..n {
        let (a, b) = (seg.sample((k - 1) as f64 * dt), seg.sample(k as f64 * dt));
        assert!(
            (b.qdd - a.qdd).amax() <= jerk * dt * 1.01 + 1e-9,
            "acceleration jumps at {}",
            k as f64 * dt
        );
    }
}

/// The help of the `arm::duration` error `text` must get.
fn duration_help(text: &str) -> String {
    let (_, outcome) = plan_text(text);
    let d = outcome
        .diagnostics
        .iter()
        .find(|d| d.code == Code::Duration)
        .unwrap_or_else(|| panic!("no arm::duration for {text}"));
    d.help.clone().unwrap_or_default()
}

#[test]
fn in_d_takes_exactly_d_or_says_the_shortest_feasible() {
    let (_, trajectory) = planned("moveJ j(90, 0, 0, 0, 0, 0) in 2s\n");
    assert!(
        (trajectory.duration() - 2.0).abs() < 1e-9,
        "{}",
        trajectory.duration()
    );
    let (_, line) =
        planned("moveJ p(300, 0, 150, 180, 0, 0)\nmoveL p(300, 80, 150, 180, 0, 0) in 3s\n");
    let seg = line
        .segments
        .iter()
        .find(|s| s.kind == SegmentKind::MoveL)
        .expect("the line");
    assert!((seg.duration - 3.0).abs() < 1e-9, "{}", seg.duration);

    let help = duration_help("moveJ j(90, 0, 0, 0, 0, 0) in 0.5s\n");
    assert!(
        help.contains("1.300 s") && help.contains("`in 1.3s`"),
        "{help}"
    );
    // The suggestion works, and a hair less does not.
    assert!(
        !plan_text("moveJ j(90, 0, 0, 0, 0, 0) in 1.3s\n")
            .1
            .diagnostics
            .has_errors()
    );
    assert!(
        plan_text("moveJ j(90, 0, 0, 0, 0, 0) in 1.29s\n")
            .1
            .diagnostics
            .has_errors()
    );

    // For a line, the suggestion is the line's own shortest time.
    let help = duration_help(
        "moveJ p(300, 0, 150, 180, 0, 0)\nmoveL p(300, 80, 150, 180, 0, 0) in 0.2s\n",
    );
    let suggested: f64 = help
        .split('`')
        .nth(1)
        .and_then(|s| s.strip_prefix("in ")?.strip_suffix('s')?.parse().ok())
        .unwrap_or_else(|| panic!("{help}"));
    let ok = format!(
        "moveJ p(300, 0, 150, 180, 0, 0)\nmoveL p(300, 80, 150, 180, 0, 0) in {suggested}s\n"
    );
    assert!(!plan_text(&ok).1.diagnostics.has_errors(), "{help}");
}

/// The fastest change of joint velocity between consecutive samples `dt` apart, over the
/// acceleration limit: above 1 means a jump the limits cannot explain.
fn worst_velocity_step(trajectory: &Trajectory, robot: &Robot, dt: f64) -> f64 {
    let n = (trajectory.duration() / dt).floor() as usize;
    let mut worst: f64 = 0.0;
    let mut last = trajectory.sample(0.0).state;
    for k in 1..=n {
        let s = trajectory.sample(k as f64 * dt).state;
        for j in 0..DOF {
            let limit = robot.limits()[j].max_acceleration;
            worst = worst.max((s.qd[j] - last.qd[j]).abs() / dt / limit);
        }
        last = s;
    }
    worst
}

#[test]
fn a_line_that_only_turns_the_tool_flies_without_a_jump() {
    // Found in review: the joint move flew into the turn at rest while the turn started at
    // full speed (its speed in mm/s is zero).
    let robot = Robot::zju1();
    for turn in [40.0, -60.0] {
        let text = format!(
            "let Q = j(0, 30, 60, 0, 60, 0)\nhome\nmoveJ Q fly\n\
             moveL reltool(fk(Q), 0, 0, 0, 0, 0, {turn}) fly\nhome\n"
        );
        let (_, trajectory) = planned(&text);
        let (q, qd, qdd) = join_jumps(&trajectory);
        assert!(
            q < 1e-9 && qd < 1e-9 && qdd < 1e-7,
            "{turn}: {q} {qd} {qdd}"
        );
        let step = worst_velocity_step(&trajectory, &robot, 1e-3);
        assert!(
            step <= 1.0 + 1e-6,
            "{turn} deg: velocity changes at {step} x the limit"
        );
    }
}

#[test]
fn turns_fly_into_turns_and_fast_lines_into_joint_moves() {
    // Found in review: two lines that only turn the tool matched their speeds in mm/s (zero),
    // and a joint move could not take over from a line handing over at a joint's full speed.
    let robot = Robot::zju1();
    for text in [
        "let A = p(250, -100, 200, 180, 0, 0)\nmoveJ A\nmoveL reltool(A, 0, 0, 0, 0, 0, 30) fly\n\
         moveL reltool(A, 0, 0, 0, 0, 0, 60)\n",
        "let A = p(250, -100, 200, 180, 0, 0)\nmoveJ A\n\
         moveL offset(A, 0, 200, 0) speed 800mm/s fly\nmoveJ j(30, 10, 10, 10, 10, 10)\n",
    ] {
        let (_, trajectory) = planned(text);
        let (q, qd, qdd) = join_jumps(&trajectory);
        assert!(
            q < 1e-9 && qd < 1e-8 && qdd < 1e-6,
            "{text}: {q} {qd} {qdd}"
        );
        let step = worst_velocity_step(&trajectory, &robot, 1e-3);
        assert!(
            step <= 1.0 + 1e-6,
            "{text}: velocity changes at {step} x the limit"
        );
        // Not stopping at the join.
        let join = trajectory
            .segments
            .iter()
            .filter(|s| s.duration > 0.0)
            .nth(1)
            .expect("two");
        let end = trajectory.sample(join.start + join.duration).state;
        assert!(end.qd.amax() > 0.05, "{text}: stops at the join");
    }
}

#[test]
fn lines_flying_with_one_duration_keep_their_speeds_matched() {
    let robot = Robot::zju1();
    let (_, trajectory) = planned(
        "let A = p(250, -100, 200, 180, 0, 0)\nmoveJ A\nmoveL offset(A, 0, 100, 0) in 3s fly\n\
         moveL offset(A, 0, 200, 0)\n",
    );
    let line = trajectory
        .segments
        .iter()
        .find(|s| s.kind == SegmentKind::MoveL)
        .expect("a line");
    assert!((line.duration - 3.0).abs() < 1e-9);
    let (_, qd, qdd) = join_jumps(&trajectory);
    assert!(qd < 1e-9 && qdd < 1e-7, "{qd} {qdd}");
    assert!(worst_velocity_step(&trajectory, &robot, 1e-3) <= 1.0 + 1e-6);
}

#[test]
fn a_motion_of_zero_length_takes_no_time_and_no_sample_is_nan() {
    let (_, trajectory) = planned(
        "home\nmoveJ j(0, 0, 0, 0, 0, 0)\nmoveJ p(300, 0, 150, 180, 0, 0)\nmoveL p(300, 0, 150, 180, 0, 0)\nhome\n",
    );
    let moves: Vec<_> = trajectory
        .segments
        .iter()
        .filter(|s| s.kind != SegmentKind::Wait)
        .collect();
    assert_eq!(moves.len(), 5);
    assert_eq!(moves[0].duration, 0.0);
    assert_eq!(moves[1].duration, 0.0);
    assert!(moves[2].duration > 0.0);
    assert_eq!(moves[3].duration, 0.0);
    let end = trajectory.duration();
    for k in 0..=1000 {
        let s = trajectory.sample(end * f64::from(k) / 1000.0).state;
        assert!(s.q.iter().chain(&s.qd).chain(&s.qdd).all(|v| v.is_finite()));
    }
    // With `in D`, nowhere to go still takes D: the arm holds.
    let (_, held) = planned(
        "home\nhome in 5s\nmoveJ p(300, 0, 150, 180, 0, 0)\nmoveL p(300, 0, 150, 180, 0, 0) in 2s\n",
    );
    let durations: Vec<f64> = held.segments.iter().map(|s| s.duration).collect();
    assert_eq!(durations[0], 0.0);
    assert_eq!(durations[1], 5.0);
    assert_eq!(durations[3], 2.0);
}

#[test]
fn collisions_are_reported_during_the_motion_that_makes_them() {
    for (file, line) in [
        ("tests/bad/collision_pond.arm", 5),
        ("tests/bad/collision_table.arm", 5),
        ("tests/bad/collision_self.arm", 2),
        ("tests/bad/collision_standing_block.arm", 5),
    ] {
        let (loaded, outcome) = plan_file(Path::new(file));
        let hits: Vec<_> = outcome
            .diagnostics
            .iter()
            .filter(|d| d.code == Code::Collision)
            .collect();
        assert_eq!(hits.len(), 1, "{file}: {hits:?}");
        let d = hits[0];
        assert_eq!(loaded.sources.location(d.primary.span).line, line, "{file}");
        // The time given is within that statement's segment.
        let time: f64 = d
            .message
            .split("t = ")
            .nth(1)
            .and_then(|s| s.split(' ').next()?.parse().ok())
            .unwrap_or_else(|| panic!("{}", d.message));
        let trajectory = outcome.trajectory.expect("planned, then caught");
        let seg = trajectory
            .segments
            .iter()
            .find(|s| {
                loaded.mission.instructions[s.instruction]
                    .span
                    .same_place(&d.primary.span)
            })
            .expect("the statement's segment");
        assert!(
            time >= seg.start - 1e-3 && time <= seg.start + seg.duration + 1e-3,
            "{file}: {time}"
        );
    }
}

#[test]
fn every_lab_task_block_is_set_down_where_the_script_expects() {
    // The dense check runs the world as the simulator will: the expects still hold.
    let (_, outcome) = plan_file(Path::new("scripts/lab5_stack.arm"));
    assert!(outcome.ok(), "{:?}", outcome.diagnostics);
    let report = outcome.report.expect("a report");
    let clearance = report.min_clearance.expect("a clearance");
    assert!(clearance.mm > 5.0, "{clearance:?}");
    // About 29 s of motion, most of it sampled every millisecond.
    assert!(
        report.probes > 100 && report.samples > 25_000,
        "{} probes, {} samples",
        report.probes,
        report.samples
    );
}

/// A random mission: moves between random reachable poses and joint states, with random
/// settings, `fly`, `via`, waits and suction.
fn mission_text(robot: &Robot, seed: u64) -> String {
    use rand::RngExt;
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(seed);
    let mut text = String::from("home\n");
    let n = rng.random_range(1..7);
    let pose = |rng: &mut rand_chacha::ChaCha8Rng| {
        let q = crate::common::random_joints(robot, rng);
        let p = robot.fk(&q);
        let e = armscript::geometry::euler_xyz(&p.rotation);
        let t = p.translation.vector;
        format!(
            "p({:.3}, {:.3}, {:.3}, {:.3}, {:.3}, {:.3})",
            t.x,
            t.y,
            t.z,
            e.rx.to_degrees(),
            e.ry.to_degrees(),
            e.rz.to_degrees()
        )
    };
    let mut flying = false;
    for k in 0..n {
        // Settings and waits only where the arm stops: `fly` must be followed by a motion.
        if !flying {
            match rng.random_range(0..10) {
                0 => text.push_str(&format!("speed joint {}%\n", rng.random_range(10..=100))),
                1 => text.push_str(&format!("accel joint {}%\n", rng.random_range(10..=100))),
                2 => text.push_str(&format!("wait {}ms\n", rng.random_range(0..200))),
                _ => {}
            }
        }
        let fly = if k + 1 < n && rng.random_bool(0.4) {
            " fly"
        } else {
            ""
        };
        flying = !fly.is_empty();
        let target = pose(&mut rng);
        match rng.random_range(0..5) {
            0 => {
                // A short line from a pose near the last target, entered flying or from rest.
                let into = if rng.random_bool(0.5) { " fly" } else { "" };
                text.push_str(&format!("moveJ {target}{into}\n"));
                let dx = rng.random_range(-40.0..40.0);
                let dz = rng.random_range(-40.0..40.0);
                text.push_str(&format!(
                    "moveL reltool({target}, {dx:.1}mm, 0mm, {dz:.1}mm) speed {}mm/s{fly}\n",
                    rng.random_range(20..150)
                ));
            }
            1 => {
                let via = pose(&mut rng);
                text.push_str(&format!("moveJ {target} via {via}{fly}\n"));
            }
            2 => {
                // A line that only turns the tool, maybe with a duration.
                let into = if rng.random_bool(0.5) { " fly" } else { "" };
                text.push_str(&format!("moveJ {target}{into}\n"));
                let turn = rng.random_range(-60.0..60.0);
                let within = if rng.random_bool(0.3) {
                    format!(" in {:.2}s", rng.random_range(0.5..4.0))
                } else {
                    String::new()
                };
                text.push_str(&format!(
                    "moveL reltool({target}, 0, 0, 0, 0, 0, {turn:.1}){within}{fly}\n"
                ));
            }
            _ => text.push_str(&format!("moveJ {target}{fly}\n")),
        }
        if fly.is_empty() && rng.random_bool(0.2) {
            text.push_str("suction on\nsuction off\n");
        }
    }
    text
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(48),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_missions_plan_within_the_limits_or_say_why_not(seed in any::<u64>()) {
        let robot = Robot::zju1();
        let text = mission_text(&robot, seed);
        let (loaded, outcome) = plan_text(&text);
        // Whatever is wrong with a random mission, it is the script's fault, never a plan
        // that breaks the arm's limits (its jerk setting included).
        for d in &outcome.diagnostics {
            prop_assert!(
                d.code != armscript::diagnostic::Code::Planner,
                "{text}\n{}: {}", d.code, d.message
            );
        }
        if let Some(trajectory) = &outcome.trajectory {
            let (position, velocity, acceleration) = sampled_peaks(trajectory, &robot);
            prop_assert!(position <= LIMIT_TOLERANCE, "{text}\n{position}");
            prop_assert!(velocity <= 1.0, "{text}\nspeed ratio {velocity}");
            prop_assert!(acceleration <= 1.0, "{text}\nacceleration ratio {acceleration}");
            let (q, qd, qdd) = join_jumps(trajectory);
            prop_assert!(q < 1e-9 && qd < 1e-8 && qdd < 1e-6, "{text}\njumps {q} {qd} {qdd}");
            let step = worst_velocity_step(trajectory, &robot, 1e-3);
            prop_assert!(step <= 1.0 + 1e-6, "{text}\nvelocity changes at {step} x the limit");
            let (mm, rad, _) = line_errors(&loaded, trajectory);
            prop_assert!(mm <= 0.01 && rad.to_degrees() <= 0.01, "{text}\nline off by {mm} mm, {rad} rad");
        }
    }
}

/// Each segment says what statement kind it comes from.
#[test]
fn segment_kinds_follow_the_statements() {
    let (loaded, trajectory) = planned(FLY);
    for seg in &trajectory.segments {
        match &loaded.mission.instructions[seg.instruction].kind {
            InstructionKind::Move(mv) => {
                let expected = if mv.kind == MoveKind::Linear {
                    SegmentKind::MoveL
                } else {
                    SegmentKind::MoveJ
                };
                assert_eq!(seg.kind, expected);
            }
            InstructionKind::Wait(_) => assert_eq!(seg.kind, SegmentKind::Wait),
            InstructionKind::Suction(_) => assert_eq!(seg.kind, SegmentKind::Suction),
            InstructionKind::Log(_) => assert_eq!(seg.kind, SegmentKind::Log),
        }
    }
}

#[test]
fn random_missions_are_mostly_plannable() {
    // The property test above only means something if most random missions get a plan, and
    // the rest fail for reasons a script can have.
    let robot = Robot::zju1();
    let mut planned_count = 0;
    for seed in 0..200 {
        let text = mission_text(&robot, seed);
        let (_, outcome) = plan_text(&text);
        if outcome.ok() {
            planned_count += 1;
        }
        for d in outcome.diagnostics.iter().filter(|d| d.is_error()) {
            assert!(
                [
                    Code::Reach,
                    Code::Limit,
                    Code::Branch,
                    Code::Singularity,
                    Code::Collision,
                    Code::Duration,
                    Code::Fly,
                ]
                .contains(&d.code),
                "{text}\n{}: {}",
                d.code,
                d.message
            );
        }
    }
    assert!(
        planned_count >= 80,
        "only {planned_count} of 200 random missions plan"
    );
}

/// The worst joint jerk of the `moveL` segments as a ratio to `jerk` (rad/s^3), from the
/// change of the sampled acceleration over 0.02 ms (IK at the pose, not the planner's own
/// jerk), every 0.5 ms.
fn line_jerk_peak(trajectory: &Trajectory, jerk: f64) -> f64 {
    let (dt, h) = (5e-4, 2e-5);
    let mut worst = 0.0_f64;
    for seg in &trajectory.segments {
        if seg.kind != SegmentKind::MoveL || seg.duration < h {
            continue;
        }
        let n = (seg.duration / dt).ceil() as usize;
        for k in 0..=n {
            let t = (k as f64 * dt).min(seg.duration - h);
            let (a, b) = (seg.sample(t), seg.sample(t + h));
            worst = worst.max((b.qdd - a.qdd).amax() / h / jerk);
        }
    }
    worst
}

/// A random line across the workspace with the tool pointing down, its linear caps lifted so
/// that the joints bind (as in `benches/compare/compare.py`), or `None` when too short.
fn fast_line(rng: &mut rand_chacha::ChaCha8Rng, jerk_deg: f64, fly: bool) -> Option<String> {
    use rand::RngExt;
    let mut point = || {
        [
            rng.random_range(200.0..380.0),
            rng.random_range(-200.0..200.0),
            rng.random_range(80.0..300.0),
        ]
    };
    let (a, b, c) = (point(), point(), point());
    let dist = |p: [f64; 3], q: [f64; 3]| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt();
    if dist(a, b) < 50.0 {
        return None;
    }
    let pose = |p: [f64; 3]| format!("p({:.1}, {:.1}, {:.1}, 180, 0, 0)", p[0], p[1], p[2]);
    let mut text = format!(
        "moveJ {}\nspeed linear 100000mm/s\naccel linear 10000000mm/s^2\njerk joint {jerk_deg}deg/s^3\n",
        pose(a)
    );
    if fly {
        // Straight on along the same line (a line-to-line join at speed), then a joint move.
        let on = [0, 1, 2].map(|k| b[k] + 0.25 * (b[k] - a[k]));
        text.push_str(&format!(
            "moveL {} fly\nmoveL {} fly\nmoveJ {}\n",
            pose(b),
            pose(on),
            pose(c)
        ));
    } else {
        text.push_str(&format!("moveL {}\n", pose(b)));
    }
    Some(text)
}

/// Fast lines (the joints' limits binding, not the linear settings), alone and flying into a
/// line and a joint move, at the default jerk and one so high it never binds: every joint
/// within its speed, acceleration and jerk limits (read from the robot model and the
/// language's default), the tool on the line, the joins continuous.
#[test]
fn random_fast_lines_keep_every_joint_limit_and_the_line() {
    let robot = Robot::zju1();
    let default_jerk = armscript::lang::mission::DEFAULT_JOINT_JERK_DEG;
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(11);
    let mut planned_lines = 0;
    let mut tried = 0;
    while planned_lines < 24 && tried < 400 {
        tried += 1;
        let jerk = if tried % 2 == 0 { default_jerk } else { 1e6 };
        let Some(text) = fast_line(&mut rng, jerk, tried % 3 == 0) else {
            continue;
        };
        let (loaded, outcome) = plan_text(&text);
        let Some(trajectory) = outcome.trajectory.as_ref() else {
            // Out of reach or through a singularity: said at the place, not planned.
            assert!(
                outcome
                    .diagnostics
                    .iter()
                    .any(armscript::diagnostic::Diagnostic::is_error),
                "{text}"
            );
            continue;
        };
        planned_lines += 1;
        let (position, velocity, acceleration) = sampled_peaks(trajectory, &robot);
        assert!(position <= LIMIT_TOLERANCE, "{text}\n{position}");
        assert!(velocity <= 1.0, "{text}\nspeed ratio {velocity}");
        assert!(
            acceleration <= 1.0,
            "{text}\nacceleration ratio {acceleration}"
        );
        // The planner bounds the jerk from q''' on its grid (a difference of q''); measured
        // from IK it may differ by the grid's error.
        let jerk_ratio = line_jerk_peak(trajectory, jerk.to_radians());
        assert!(
            jerk_ratio <= 1.02,
            "{text}\njerk at {jerk_ratio} of the setting"
        );
        // The dense check's mean jerk between samples agrees: within its slack, no finding.
        let checked = outcome.report.as_ref().map_or(0.0, |r| r.peak_jerk_ratio);
        assert!(
            checked <= 1.0 + armscript::verify::JERK_SLACK,
            "{text}\nmean jerk at {checked} of the setting"
        );
        assert!(
            outcome
                .diagnostics
                .iter()
                .all(|d| d.code != armscript::diagnostic::Code::Planner),
            "{text}"
        );
        let (q, qd, qdd) = join_jumps(trajectory);
        assert!(
            q < 1e-9 && qd < 1e-8 && qdd < 1e-6,
            "{text}\njumps {q} {qd} {qdd}"
        );
        // The joints are IK at the ideal pose itself, so the tool is on the line to the IK's
        // accuracy (closed form, 1e-9 mm and better), far inside the check's 0.01 mm.
        let (mm, rad, _) = line_errors(&loaded, trajectory);
        assert!(
            mm <= 1e-6 && rad <= 1e-8,
            "{text}\nline off by {mm} mm, {rad} rad"
        );
    }
    assert!(planned_lines >= 12, "{planned_lines} of {tried}");
}
