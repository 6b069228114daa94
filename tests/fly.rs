//! Fly chains and `via` points of joint moves, checked on random chains by sampling the
//! trajectory independently of the planner and of `verify`: never slower than stopping at
//! every point, within every joint limit (position, velocity, acceleration, jerk) at every
//! sample, continuous at every point, exactly through every point, and never further out than
//! the overshoot the planner allows ([`armscript::plan::PASS_OVERSHOOT`]).

use std::path::Path;

use armscript::diagnostic::Code;
use armscript::lang::mission::DEFAULT_JOINT_JERK_DEG;
use armscript::lang::{MemoryLoader, load_source};
use armscript::pipeline::{Outcome, run_loaded};
use armscript::plan::PASS_OVERSHOOT;
use armscript::plan::trajectory::{Motion, Segment, Trajectory};
use armscript::robot::{DOF, Joints, LIMIT_TOLERANCE, Robot};
use armscript::state::ArmState;
use rand::RngExt;

/// The outcome of `text`, planned from all joints at 0 (the script itself sound).
fn outcome(text: &str) -> Outcome {
    let robot = Robot::zju1();
    let loaded = load_source(Path::new("fly.arm"), text, &MemoryLoader::new(), &robot);
    assert!(!loaded.diagnostics.has_errors(), "{text}");
    run_loaded(
        &loaded,
        &robot,
        &ArmState::new(&loaded.mission.scene, Joints::zeros()),
    )
}

/// The trajectory of `text`, planned from all joints at 0; `None` when only a collision (the
/// collision check's business, not the timing's) stops it.
fn trajectory(text: &str) -> Option<Trajectory> {
    let outcome = outcome(text);
    for d in outcome.diagnostics.iter().filter(|d| d.is_error()) {
        assert_eq!(d.code, Code::Collision, "{text}\n{}: {}", d.code, d.message);
    }
    outcome.trajectory
}

/// `n + 1` random joint states (deg) well inside the robot's position limits.
fn random_points(robot: &Robot, rng: &mut impl rand::Rng, n: usize) -> Vec<[f64; DOF]> {
    (0..=n)
        .map(|_| {
            std::array::from_fn(|i| {
                let l = &robot.limits()[i];
                let (low, high) = (l.min.to_degrees() * 0.9, l.max.to_degrees() * 0.9);
                (rng.random_range(low..high) * 1000.0).round() / 1000.0
            })
        })
        .collect()
}

fn joints_text(q: &[f64; DOF]) -> String {
    let values: Vec<String> = q.iter().map(|v| format!("{v:.3}")).collect();
    format!("j({})", values.join(", "))
}

fn radians(q: &[f64; DOF]) -> Joints {
    Joints::from_iterator(q.iter().map(|v| v.to_radians()))
}

/// A chain from rest at the first point through the others, `fly` on every one between.
fn chain_text(points: &[[f64; DOF]], fly: bool) -> String {
    let mut text = format!("moveJ {}\n", joints_text(&points[0]));
    for (k, p) in points.iter().enumerate().skip(1) {
        let tail = if fly && k + 1 < points.len() {
            " fly"
        } else {
            ""
        };
        text.push_str(&format!("moveJ {}{tail}\n", joints_text(p)));
    }
    text
}

/// The moving segments, in order.
fn moves(trajectory: &Trajectory) -> Vec<&Segment> {
    trajectory
        .segments
        .iter()
        .filter(|s| s.duration > 0.0)
        .collect()
}

/// The worst ratio of any joint's velocity, acceleration and (in the segments `with_jerk`
/// picks) jerk to the arm's limits (the jerk to the default setting), and the worst excess
/// past a position limit, over samples every 0.2 ms of every segment and at its ends.
fn worst_over_limits(
    trajectory: &Trajectory,
    robot: &Robot,
    with_jerk: impl Fn(&Segment) -> bool,
) -> (f64, f64) {
    let jerk = DEFAULT_JOINT_JERK_DEG.to_radians();
    let (mut ratio, mut excess) = (0.0_f64, 0.0_f64);
    for seg in moves(trajectory) {
        let judge_jerk = with_jerk(seg);
        let n = (seg.duration / 2e-4).ceil() as usize;
        for k in 0..=n {
            let s = seg.sample((k as f64 * 2e-4).min(seg.duration));
            for j in 0..DOF {
                let l = &robot.limits()[j];
                excess = excess.max(l.excess(s.q[j]));
                ratio = ratio
                    .max(s.qd[j].abs() / l.max_velocity)
                    .max(s.qdd[j].abs() / l.max_acceleration);
                if judge_jerk {
                    ratio = ratio.max(s.qddd[j].abs() / jerk);
                }
            }
        }
    }
    (ratio, excess)
}

/// The largest jumps in position, velocity and acceleration where one segment hands over to
/// the next, and the largest velocity and acceleration steps between samples 0.1 ms apart
/// inside the segments, over what the acceleration and jerk limits allow in that time.
fn worst_discontinuity(trajectory: &Trajectory, robot: &Robot) -> ([f64; 3], f64) {
    let jerk = DEFAULT_JOINT_JERK_DEG.to_radians();
    let segments = moves(trajectory);
    let mut jumps = [0.0_f64; 3];
    for pair in segments.windows(2) {
        let (a, b) = (pair[0].sample(pair[0].duration), pair[1].sample(0.0));
        jumps[0] = jumps[0].max((a.q - b.q).amax());
        jumps[1] = jumps[1].max((a.qd - b.qd).amax());
        jumps[2] = jumps[2].max((a.qdd - b.qdd).amax());
    }
    let dt = 1e-4;
    let mut step = 0.0_f64;
    let end = trajectory.duration();
    let mut last = trajectory.sample(0.0).state;
    for k in 1..=(end / dt) as usize {
        let s = trajectory.sample(k as f64 * dt).state;
        for j in 0..DOF {
            let l = &robot.limits()[j];
            step = step
                .max((s.qd[j] - last.qd[j]).abs() / (l.max_acceleration * dt))
                .max((s.qdd[j] - last.qdd[j]).abs() / (jerk * dt));
        }
        last = s;
    }
    (jumps, step)
}

/// Every sample of `trajectory` within every limit (jerk included), no jump where segments
/// meet, and no step between samples beyond what the limits allow; `text` names the script.
fn assert_smooth_within_limits(trajectory: &Trajectory, robot: &Robot, text: &str) {
    let (ratio, excess) = worst_over_limits(trajectory, robot, |_| true);
    assert!(ratio <= 1.0 + 1e-9, "{text}: at {ratio} of a limit");
    assert!(
        excess <= LIMIT_TOLERANCE,
        "{text}: {excess} rad past a limit"
    );
    let (jumps, step) = worst_discontinuity(trajectory, robot);
    assert!(
        jumps[0] < 1e-9 && jumps[1] < 1e-9 && jumps[2] < 1e-7,
        "{text}: jumps {jumps:?}"
    );
    assert!(step <= 1.0 + 1e-6, "{text}: a step {step} x the limits");
}

/// How far each joint goes past the box between a segment's two points, over the overshoot
/// allowed there: `PASS_OVERSHOOT` times its largest move over the segment and the ones beside.
fn worst_overshoot(trajectory: &Trajectory, points: &[Joints]) -> f64 {
    // The first segment comes to the first point from where the arm started.
    let segments = &moves(trajectory)[1..];
    let mut worst = 0.0_f64;
    for (k, seg) in segments.iter().enumerate() {
        let (a, b) = (points[k], points[k + 1]);
        let n = (seg.duration / 1e-3).ceil() as usize;
        for j in 0..DOF {
            let largest = (k.saturating_sub(1)..(k + 2).min(points.len() - 1))
                .map(|m| (points[m + 1][j] - points[m][j]).abs())
                .fold(0.0, f64::max);
            let allowed = PASS_OVERSHOOT * largest + 1e-9;
            for s in 0..=n {
                let q = seg.sample((s as f64 * 1e-3).min(seg.duration)).q[j];
                let out = (a[j].min(b[j]) - q).max(q - a[j].max(b[j])).max(0.0);
                worst = worst.max(out / allowed);
            }
        }
    }
    worst
}

#[test]
fn random_fly_chains_are_never_slower_than_stopping_and_keep_every_limit() {
    let robot = Robot::zju1();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(11);
    let (mut checked, mut faster, mut turned_beyond) = (0, 0, 0);
    for _ in 0..30 {
        let n = rng.random_range(3..=5);
        let points = random_points(&robot, &mut rng, n);
        let (Some(fly), Some(stop)) = (
            trajectory(&chain_text(&points, true)),
            trajectory(&chain_text(&points, false)),
        ) else {
            continue;
        };
        let text = chain_text(&points, true);
        assert!(
            fly.duration() <= stop.duration() * (1.0 + 1e-9),
            "{text}: flying takes {} s, stopping {} s",
            fly.duration(),
            stop.duration()
        );
        if fly.duration() < stop.duration() * 0.99 {
            faster += 1;
        }
        assert_smooth_within_limits(&fly, &robot, &text);
        // Exactly through every point, moving on through the ones between.
        let targets: Vec<Joints> = points.iter().map(radians).collect();
        let segments = &moves(&fly)[1..];
        assert_eq!(segments.len(), n, "{text}");
        for (k, seg) in segments.iter().enumerate() {
            let end = seg.sample(seg.duration);
            assert!(
                (end.q - targets[k + 1]).amax() < 1e-9,
                "{text}: point {} missed by {}",
                k + 1,
                (end.q - targets[k + 1]).amax()
            );
        }
        let overshoot = worst_overshoot(&fly, &targets);
        assert!(
            overshoot <= 1.0,
            "{text}: {overshoot} x the overshoot allowed"
        );
        if overshoot > 0.0 {
            turned_beyond += 1;
        }
        checked += 1;
    }
    // The properties mean something only if most chains plan, fly faster, and some turn
    // beyond a point.
    assert!(checked >= 20, "{checked}");
    assert!(faster * 2 >= checked, "{faster} of {checked} faster");
    assert!(turned_beyond > 0);
}

#[test]
fn via_points_are_passed_exactly_and_on_the_move() {
    let robot = Robot::zju1();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(12);
    let mut checked = 0;
    for _ in 0..12 {
        let points = random_points(&robot, &mut rng, 3);
        let text = format!(
            "moveJ {}\nmoveJ {} via {}, {}\n",
            joints_text(&points[0]),
            joints_text(&points[3]),
            joints_text(&points[1]),
            joints_text(&points[2])
        );
        let Some(trajectory) = trajectory(&text) else {
            continue;
        };
        let segments = moves(&trajectory);
        let seg = segments.last().expect("the move with its via points");
        let Motion::Pieces { run, offset } = &seg.motion else {
            panic!("{text}: a move through via points flies through them");
        };
        let mut t = 0.0;
        let times: Vec<f64> = run
            .piece_durations()
            .map(|d| {
                t += d;
                t
            })
            .collect();
        assert_eq!(times.len(), 3, "{text}");
        assert!((seg.duration - (t - offset)).abs() < 1e-9);
        for (k, &t) in times.iter().enumerate() {
            let s = run.sample(t);
            let target = radians(&points[k + 1]);
            assert!((s.q - target).amax() < 1e-9, "{text}: via {k} missed");
        }
        let (ratio, excess) = worst_over_limits(&trajectory, &robot, |_| true);
        assert!(ratio <= 1.0 + 1e-9 && excess <= LIMIT_TOLERANCE, "{text}");
        let (_, step) = worst_discontinuity(&trajectory, &robot);
        assert!(step <= 1.0 + 1e-6, "{text}: a step {step} x the limits");
        checked += 1;
    }
    assert!(checked >= 8, "{checked}");
}

#[test]
fn a_joint_move_between_lines_takes_over_their_state_and_keeps_every_limit() {
    let robot = Robot::zju1();
    let text = "let A = p(250, -100, 200, 180, 0, 0)\nmoveJ A\n\
                moveL offset(A, 0, 120, 0) speed 200mm/s fly\n\
                moveJ j(40, 20, 40, 10, 60, 10) fly\n\
                moveJ j(-20, 30, 50, -10, 50, -30) fly\n\
                moveL offset(fk(j(-20, 30, 50, -10, 50, -30)), 0, 0, -60) speed 150mm/s\n";
    let trajectory = trajectory(text).expect("no collision");
    // The joint moves keep every limit, jerk included; the lines bound their path's jerk, not
    // the joints' (docs/planning.md), so only their velocity and acceleration are judged.
    let joint_moves = moves(&trajectory)
        .into_iter()
        .filter(|s| matches!(s.motion, Motion::Pieces { .. }))
        .count();
    assert_eq!(joint_moves, 2);
    let (ratio, excess) = worst_over_limits(&trajectory, &robot, |s| {
        matches!(s.motion, Motion::Pieces { .. })
    });
    assert!(
        ratio <= 1.0 + 1e-9 && excess <= LIMIT_TOLERANCE,
        "{ratio} {excess}"
    );
    let (jumps, _) = worst_discontinuity(&trajectory, &robot);
    assert!(
        jumps[0] < 1e-9 && jumps[1] < 1e-8 && jumps[2] < 1e-6,
        "{jumps:?}"
    );
    // Faster than stopping at the points between the lines.
    let stopping = trajectory_of_stops(text);
    assert!(
        trajectory.duration() < stopping,
        "{} vs {stopping}",
        trajectory.duration()
    );
}

/// The duration of `text` with the joint moves stopping at their targets (the lines still fly
/// into and out of them).
fn trajectory_of_stops(text: &str) -> f64 {
    let stopped = text.replace(") fly\nmoveJ", ")\nmoveJ");
    assert_ne!(stopped, text);
    trajectory(&stopped).expect("no collision").duration()
}

#[test]
fn a_via_path_the_spline_swung_past_a_limit_stays_within_the_range() {
    // Once tests/bad/limit_via_path_overshoots.arm: with its `in 10s` the spline took joint 6
    // to -185 deg. The fly timing keeps every joint within its range by construction, with
    // `in D` (its run slowed down to D) and without.
    let robot = Robot::zju1();
    let text = "home\nmoveJ p(-188.550, 406.654, 128.687, -77.765, -28.670, -80.130)\n\
                moveJ p(128.946, 278.633, 168.682, 157.621, 85.789, 104.065)\n\
                moveJ p(-27.061, -127.743, -20.129, -117.049, 64.092, -164.926) \
                via p(22.817, 56.462, 533.448, -77.776, 25.521, 41.045)";
    for duration in ["", " in 10s"] {
        let text = format!("{text}{duration}\n");
        let trajectory = trajectory(&text).expect("no collision");
        let (ratio, excess) = worst_over_limits(&trajectory, &robot, |_| true);
        assert!(
            ratio <= 1.0 + 1e-9 && excess <= LIMIT_TOLERANCE,
            "{text}: {ratio} {excess}"
        );
        if !duration.is_empty() {
            let last = moves(&trajectory).last().map(|s| s.duration);
            assert!(last.is_some_and(|d| (d - 10.0).abs() < 1e-9), "{last:?}");
        }
    }
}

/// One motion of a random run: its via points, its target, and its `in D` if any.
struct Timed {
    via: Vec<[f64; DOF]>,
    target: [f64; DOF],
    duration: Option<f64>,
}

/// A run from rest at `start` through `motions`, each flying into the next.
fn timed_text(start: &[f64; DOF], motions: &[Timed]) -> String {
    let mut text = format!("moveJ {}\n", joints_text(start));
    for (k, m) in motions.iter().enumerate() {
        text.push_str(&format!("moveJ {}", joints_text(&m.target)));
        if !m.via.is_empty() {
            let via: Vec<String> = m.via.iter().map(joints_text).collect();
            text.push_str(&format!(" via {}", via.join(", ")));
        }
        if let Some(d) = m.duration {
            text.push_str(&format!(" in {d}s"));
        }
        text.push_str(if k + 1 < motions.len() {
            " fly\n"
        } else {
            "\n"
        });
    }
    text
}

/// The duration the `arm::duration` error of `text` suggests (`in Xs` in its help), if any.
fn suggested(text: &str) -> Option<f64> {
    let outcome = outcome(text);
    let d = outcome
        .diagnostics
        .iter()
        .find(|d| d.code == Code::Duration)?;
    let help = d.help.clone().unwrap_or_default();
    help.split('`')
        .nth(1)
        .and_then(|s| s.strip_prefix("in ")?.strip_suffix('s')?.parse().ok())
}

/// The shortest `in D` (to the millisecond, as the error suggests it) that motion `m` of the
/// run can take, every other motion without `in`.
fn shortest_in(start: &[f64; DOF], motions: &[Timed], m: usize) -> f64 {
    let probe: Vec<Timed> = motions
        .iter()
        .enumerate()
        .map(|(k, t)| Timed {
            via: t.via.clone(),
            target: t.target,
            duration: (k == m).then_some(0.001),
        })
        .collect();
    let text = timed_text(start, &probe);
    suggested(&text).unwrap_or_else(|| panic!("{text}: no suggestion"))
}

/// How far each joint goes past the box between two consecutive points of `run` (from its
/// start), over the overshoot allowed there, sampled every millisecond.
fn worst_run_overshoot(run: &armscript::plan::fly::PieceRun, points: &[Joints]) -> f64 {
    let mut worst = 0.0_f64;
    let mut start = 0.0;
    for (k, d) in run.piece_durations().enumerate() {
        let (a, b) = (points[k], points[k + 1]);
        let n = (d / 1e-3).ceil() as usize;
        for j in 0..DOF {
            let largest = (k.saturating_sub(1)..(k + 2).min(points.len() - 1))
                .map(|m| (points[m + 1][j] - points[m][j]).abs())
                .fold(0.0, f64::max);
            let allowed = PASS_OVERSHOOT * largest + 1e-9;
            for s in 0..=n {
                let q = run.sample(start + (s as f64 * 1e-3).min(d)).q[j];
                let out = (a[j].min(b[j]) - q).max(q - a[j].max(b[j])).max(0.0);
                worst = worst.max(out / allowed);
            }
        }
        start += d;
    }
    worst
}

#[test]
fn random_runs_with_in_d_take_exactly_d_and_keep_every_limit() {
    let robot = Robot::zju1();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(13);
    let (mut checked, mut at_shortest, mut flown_into) = (0, 0, 0);
    for _ in 0..16 {
        let n = rng.random_range(2..=4);
        let points = random_points(&robot, &mut rng, 2 * n);
        let start = points[0];
        let mut motions: Vec<Timed> = (0..n)
            .map(|k| Timed {
                via: if rng.random_bool(0.4) {
                    vec![points[2 * k + 1]]
                } else {
                    Vec::new()
                },
                target: points[2 * k + 2],
                duration: None,
            })
            .collect();
        // Some motions with `in D`: the shortest the error suggests, or longer.
        let fixed: Vec<usize> = (0..n).filter(|_| rng.random_bool(0.5)).collect();
        let fixed = if fixed.is_empty() { vec![0] } else { fixed };
        for &m in &fixed {
            let shortest = shortest_in(&start, &motions, m);
            let d = if rng.random_bool(0.3) {
                at_shortest += 1;
                shortest
            } else {
                (shortest * rng.random_range(1.0..2.5) * 1000.0).round() / 1000.0
            };
            motions[m].duration = Some(d);
        }
        let text = timed_text(&start, &motions);
        let Some(trajectory) = trajectory(&text) else {
            continue;
        };
        let segments = &moves(&trajectory)[1..];
        // Exactly D where asked for.
        assert_eq!(segments.len(), n, "{text}");
        for (seg, motion) in segments.iter().zip(&motions) {
            if let Some(d) = motion.duration {
                assert!(
                    (seg.duration - d).abs() <= 1e-9 * d,
                    "{text}: {} s, not {d} s",
                    seg.duration
                );
            }
        }
        assert_smooth_within_limits(&trajectory, &robot, &text);
        // Exactly through every point, via points included, and within the overshoot bound.
        let Motion::Pieces { run, .. } = &segments[0].motion else {
            panic!("{text}: the run is timed in pieces");
        };
        let mut targets = vec![radians(&start)];
        for m in &motions {
            targets.extend(m.via.iter().map(radians));
            targets.push(radians(&m.target));
        }
        // Which pieces belong to a motion with `in D`.
        let fixed_piece: Vec<bool> = motions
            .iter()
            .flat_map(|m| vec![m.duration.is_some(); m.via.len() + 1])
            .collect();
        let mut t = 0.0;
        for (k, d) in run.piece_durations().enumerate() {
            t += d;
            let miss = (run.sample(t).q - targets[k + 1]).amax();
            assert!(miss < 1e-9, "{text}: point {} missed by {miss}", k + 1);
            let next_fixed = fixed_piece.get(k + 1).copied();
            if run.sample(t).qd.amax() > 1e-6
                && next_fixed.is_some_and(|next| next != fixed_piece[k])
            {
                flown_into += 1;
            }
        }
        let overshoot = worst_run_overshoot(run, &targets);
        assert!(
            overshoot <= 1.0,
            "{text}: {overshoot} x the overshoot allowed"
        );
        checked += 1;
    }
    // The properties mean something only if most runs plan, some at the shortest D, and some
    // fly into or out of a motion with `in D`.
    assert!(checked >= 12, "{checked}");
    assert!(
        at_shortest > 0 && flown_into > 0,
        "{at_shortest} {flown_into}"
    );
}

#[test]
fn a_too_short_in_d_suggests_the_shortest_that_works() {
    let robot = Robot::zju1();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(14);
    let mut checked = 0;
    for _ in 0..10 {
        let points = random_points(&robot, &mut rng, 4);
        let mut motions = vec![
            Timed {
                via: Vec::new(),
                target: points[1],
                duration: None,
            },
            Timed {
                via: vec![points[2]],
                target: points[3],
                duration: None,
            },
            Timed {
                via: Vec::new(),
                target: points[4],
                duration: None,
            },
        ];
        let m = rng.random_range(0..3);
        let shortest = shortest_in(&points[0], &motions, m);
        motions[m].duration = Some(shortest);
        let text = timed_text(&points[0], &motions);
        let outcome = outcome(&text);
        let timing: Vec<_> = outcome
            .diagnostics
            .iter()
            .filter(|d| d.is_error() && d.code != Code::Collision)
            .collect();
        assert!(timing.is_empty(), "{text}: {timing:?}");
        motions[m].duration = Some(shortest - 0.001);
        let less = timed_text(&points[0], &motions);
        assert!(
            suggested(&less).is_some(),
            "{less}: a millisecond less fits"
        );
        checked += 1;
    }
    assert_eq!(checked, 10);
}

#[test]
fn a_joint_move_with_in_d_between_lines_takes_exactly_d() {
    let robot = Robot::zju1();
    let base = "let A = p(250, -100, 200, 180, 0, 0)\nmoveJ A\n\
                moveL offset(A, 0, 120, 0) speed 200mm/s fly\n\
                moveJ j(40, 20, 40, 10, 60, 10)VIA IN fly\n\
                moveJ j(-20, 30, 50, -10, 50, -30) fly\n\
                moveL offset(fk(j(-20, 30, 50, -10, 50, -30)), 0, 0, -60) speed 150mm/s\n";
    for via in ["", " via j(20, 10, 50, 0, 40, 0)"] {
        let probe = base.replace("VIA", via).replace("IN", " in 0.01s");
        let shortest = suggested(&probe).unwrap_or_else(|| panic!("{probe}"));
        for d in [shortest, shortest + 0.5, 2.0 * shortest] {
            let text = base.replace("VIA", via).replace("IN", &format!(" in {d}s"));
            let trajectory = trajectory(&text).expect("no collision");
            let joint_moves: Vec<_> = moves(&trajectory)
                .into_iter()
                .filter(|s| matches!(s.motion, Motion::Pieces { .. }))
                .collect();
            assert_eq!(joint_moves.len(), 2, "{text}");
            assert!(
                (joint_moves[0].duration - d).abs() <= 1e-9 * d,
                "{text}: {} s",
                joint_moves[0].duration
            );
            let (ratio, excess) = worst_over_limits(&trajectory, &robot, |s| {
                matches!(s.motion, Motion::Pieces { .. })
            });
            assert!(
                ratio <= 1.0 + 1e-9 && excess <= LIMIT_TOLERANCE,
                "{text}: {ratio} {excess}"
            );
            let (jumps, _) = worst_discontinuity(&trajectory, &robot);
            assert!(
                jumps[0] < 1e-9 && jumps[1] < 1e-8 && jumps[2] < 1e-6,
                "{text}: {jumps:?}"
            );
        }
    }
}

/// Every duration `in Xs` the `arm::duration` help of `text` names.
fn named_durations(text: &str) -> Vec<f64> {
    let outcome = outcome(text);
    let help = (outcome.diagnostics.iter())
        .find(|d| d.code == Code::Duration)
        .and_then(|d| d.help.clone())
        .unwrap_or_default();
    (help.split('`').skip(1).step_by(2))
        .filter_map(|s| s.strip_prefix("in ")?.strip_suffix('s')?.parse().ok())
        .collect()
}

#[test]
fn a_joint_move_between_lines_is_told_the_durations_it_can_take() {
    // Joint 1 keeps moving at both ends of the move between the lines: just above its shortest
    // duration, there are durations it cannot take exactly, which the help must not name.
    let script = |d: f64| {
        format!(
            "moveJ p(300, 0, 200, 180, 0, 0)\nmoveL p(300, 0, 250, 180, 0, 0) fly\n\
             moveJ p(300, 100, 250, 180, 0, 0) in {d}s fly\nmoveL p(300, 100, 200, 180, 0, 0)\n"
        )
    };
    let plans = |d: f64| !outcome(&script(d)).diagnostics.has_errors();
    let least = suggested(&script(0.001)).expect("a too short D names one");
    assert!(plans(least), "the suggested {least} s does not plan");
    assert!(!plans(least - 0.001), "{least} s is not the least");
    let mut refused = 0;
    for ms in 1..=40 {
        let d = f64::from(ms).mul_add(0.001, least - 0.02);
        if plans(d) {
            continue;
        }
        refused += 1;
        let named = named_durations(&script(d));
        assert!(!named.is_empty(), "{d} s: nothing named");
        for &t in &named {
            assert!(plans(t), "{d} s names {t} s, which does not plan");
            // Below `d` the least one; above it the nearest: nothing on the millisecond grid
            // between `least` or `d` and `t` plans.
            let from = if t < d { least } else { d };
            let mut between = from + 0.001;
            while between < t - 0.0005 {
                assert!(!plans(between), "{d} s names {t} s, but {between} s plans");
                between += 0.001;
            }
        }
    }
    // The case means something only if it meets durations refused.
    assert!(refused > 0, "no duration near {least} s was refused");
    // An hour is the most a motion may take, and beyond it is said so, not searched.
    let too_long = outcome(&script(3600.5));
    assert!(
        too_long
            .diagnostics
            .iter()
            .any(|d| d.message.contains("would take")),
        "{:?}",
        too_long
            .diagnostics
            .iter()
            .map(|d| &d.message)
            .collect::<Vec<_>>()
    );
    assert!(plans(3600.0), "exactly an hour does not plan");
}
