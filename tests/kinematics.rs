//! Forward, inverse and differential kinematics of the ZJU-I model.

use std::f64::consts::{FRAC_PI_2, PI};

use armscript::geometry::{deg, pose_from_xyz_euler};
use armscript::robot::{
    Branch, BranchMiss, Elbow, IkError, Joints, ReachFailure, Robot, Shoulder, Wrist,
};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::common::{pose_error, random_joints};

/// Position tolerance of the IK round trip, mm.
const MM: f64 = 1e-6;
/// Orientation tolerance of the IK round trip, rad.
const RAD: f64 = 1e-8;

fn j(degrees: [f64; 6]) -> Joints {
    Joints::from_iterator(degrees.iter().map(|&d| deg(d)))
}

#[test]
fn fk_at_zero_is_the_reference_pose() {
    let robot = Robot::zju1();
    let pose = robot.fk(&Joints::zeros());
    let t = pose.translation.vector;
    assert!((t - Vector3::new(85.5, 23.0, 662.0)).norm() < 1e-12, "{t}");
    let expected = Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    let r = pose.rotation.to_rotation_matrix().into_inner();
    assert!((r - expected).amax() < 1e-12, "{r}");
}

#[test]
fn fk_matches_the_symbolic_position_formula() {
    let robot = Robot::zju1();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..2000 {
        let q = random_joints(&robot, &mut rng);
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let (s5, c5) = q[4].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        let (s234, c234) = (q[1] + q[2] + q[3]).sin_cos();
        let x = -85.5 * s1 * s5 - 23.0 * s1
            + 185.0 * s2 * c1
            + 170.0 * s23 * c1
            + 77.0 * s234 * c1
            + 85.5 * c1 * c5 * c234;
        let z = -85.5 * s234 * c5 + 185.0 * c2 + 170.0 * c23 + 77.0 * c234 + 230.0;
        let t = robot.fk(&q).translation.vector;
        assert!((t.x - x).abs() < 1e-9 && (t.z - z).abs() < 1e-9, "q = {q}");
    }
}

#[test]
fn link_frames_end_at_the_tool() {
    let robot = Robot::zju1().with_tool(Isometry3::translation(0.0, 0.0, 40.0));
    let q = j([10.0, 20.0, 30.0, 40.0, 50.0, 60.0]);
    let frames = robot.link_frames(&q);
    let (mm, rad) = pose_error(&frames.tool, &robot.fk(&q));
    assert!(mm < 1e-12 && rad < 1e-12);
    // The tool sits 40 mm along the flange's z axis.
    let flange = frames.frames[6];
    let offset = frames.tool.translation.vector - flange.translation.vector;
    assert!((offset - flange.rotation * Vector3::new(0.0, 0.0, 40.0)).norm() < 1e-12);
}

/// The property the whole planner rests on: every solution IK returns reproduces the pose, and
/// the joint vector the pose came from is among them.
#[test]
fn ik_round_trip_on_ten_thousand_random_joint_vectors() {
    let robot = Robot::zju1();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut total_solutions = 0;
    for _ in 0..10_000 {
        let q = random_joints(&robot, &mut rng);
        let pose = robot.fk(&q);
        let solutions = robot
            .ik(&pose)
            .unwrap_or_else(|e| panic!("no solution for q = {q}: {e}"));
        for s in solutions.iter() {
            assert!(s.joints.iter().all(|v| v.is_finite()));
            assert!(robot.within_limits(&s.joints), "{}", s.joints);
            let (mm, rad) = pose_error(&robot.fk(&s.joints), &pose);
            assert!(
                mm < MM && rad < RAD,
                "q = {q}, solution {s:?}: {mm} mm, {rad} rad"
            );
        }
        let found = solutions.iter().any(|s| (s.joints - q).amax() < 1e-7);
        assert!(found, "q = {q} is not among {solutions:?}");
        total_solutions += solutions.len();
    }
    // Not a tautology: most poses have more than one solution within limits.
    assert!(total_solutions > 15_000, "{total_solutions}");
}

#[test]
fn ik_nearest_returns_the_state_it_starts_from() {
    let robot = Robot::zju1();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..1000 {
        let q = random_joints(&robot, &mut rng);
        let s = robot.ik_nearest(&robot.fk(&q), &q).expect("reachable");
        assert!((s.joints - q).amax() < 1e-7, "{q} -> {}", s.joints);
    }
}

#[test]
fn nearest_minimises_the_largest_single_joint_move() {
    let robot = Robot::zju1();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..500 {
        let pose = robot.fk(&random_joints(&robot, &mut rng));
        let from = random_joints(&robot, &mut rng);
        let all = robot.ik(&pose).expect("reachable");
        let nearest = robot.ik_nearest(&pose, &from).expect("reachable");
        let best = all
            .iter()
            .map(|s| (s.joints - from).amax())
            .fold(f64::INFINITY, f64::min);
        assert!(((nearest.joints - from).amax() - best).abs() < 1e-9);
    }
}

#[test]
fn branch_labels_mean_what_the_docs_say() {
    let robot = Robot::zju1();
    let dh = robot.dh();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut checked_shoulder, mut checked_elbow) = (0, 0);
    for _ in 0..3000 {
        let q = random_joints(&robot, &mut rng);
        let solutions = robot.ik(&robot.fk(&q)).expect("reachable");
        let s = solutions
            .iter()
            .find(|s| (s.joints - q).amax() < 1e-7)
            .expect("q is a solution");
        let frames = robot.link_frames(&q).frames;
        // Wrist: noflip is joint 5 within ±90 deg.
        assert_eq!(s.branch.wrist == Wrist::NoFlip, q[4].cos() >= 0.0, "{q}");
        // Shoulder: the side of the line from the base axis to the wrist centre, seen from
        // behind, on which the upper arm's offset lies.
        let z1 = frames[1].rotation * Vector3::z();
        let upper_arm = dh[1].d * z1;
        let wrist_centre = frames[5].translation.vector;
        let side = wrist_centre.x * upper_arm.y - wrist_centre.y * upper_arm.x;
        if side.abs() > 1.0 {
            let left = side > 0.0;
            assert_eq!(s.branch.shoulder == Shoulder::Left, left, "{q}");
            checked_shoulder += 1;
        }
        // Elbow: above the shoulder-wrist line, where the wrist (joint 4's axis) is on the
        // side of the base the wrist centre is on.
        let to_local = frames[1].inverse();
        let elbow = to_local * nalgebra::Point3::from(frames[2].translation.vector);
        let wrist = to_local * nalgebra::Point3::from(frames[4].translation.vector);
        let x1 = frames[1].rotation * Vector3::x();
        let wrist_ahead = wrist.x;
        let centre_ahead = x1.dot(&Vector3::new(wrist_centre.x, wrist_centre.y, 0.0));
        if wrist_ahead.abs() > 5.0 && wrist_ahead.signum() == centre_ahead.signum() {
            // Normal of the shoulder-wrist line in the arm plane, pointing up in the world.
            let up_local = to_local.rotation * Vector3::z();
            let mut normal = Vector3::new(-wrist.y, wrist.x, 0.0);
            if normal.dot(&up_local) < 0.0 {
                normal = -normal;
            }
            let above = Vector3::new(elbow.x, elbow.y, 0.0).dot(&normal) > 0.0;
            assert_eq!(s.branch.elbow == Elbow::Up, above, "{q}");
            checked_elbow += 1;
        }
    }
    assert!(
        checked_shoulder > 2500 && checked_elbow > 1000,
        "{checked_shoulder} {checked_elbow}"
    );
}

#[test]
fn branch_of_a_state_matches_the_label_ik_gives_it() {
    let robot = Robot::zju1();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for _ in 0..3000 {
        let q = random_joints(&robot, &mut rng);
        let solutions = robot.ik(&robot.fk(&q)).expect("reachable");
        let s = solutions
            .iter()
            .find(|s| (s.joints - q).amax() < 1e-7)
            .expect("q is a solution");
        let (branch, singular) = robot.branch_of(&q);
        assert!(
            branch.matches(s.branch, singular),
            "{q}: {branch} vs {}",
            s.branch
        );
    }
    let (_, singular) = robot.branch_of(&Joints::zeros());
    assert!(singular.shoulder && singular.elbow && !singular.wrist);
}

#[test]
fn ik_on_branch_agrees_with_the_full_solve_on_every_branch() {
    // `ik_on_branch` solves only the branch asked for; the answer must be the one the full
    // solve would pick, including on singular poses where two labels share a solution.
    let robot = Robot::zju1();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut poses: Vec<Joints> = (0..2000).map(|_| random_joints(&robot, &mut rng)).collect();
    poses.extend([
        Joints::zeros(),
        j([30.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        j([10.0, 20.0, 30.0, 0.0, 0.0, 40.0]),
    ]);
    let mut answered = 0;
    for q in &poses {
        let pose = robot.fk(q);
        let from = q + Joints::repeat(0.05);
        let full = robot.ik(&pose).expect("reachable");
        for branch in Branch::ALL {
            let expected =
                full.nearest_where(&robot, &from, |s| s.branch.matches(branch, s.singular));
            match (robot.ik_on_branch(&pose, branch, &from), expected) {
                (Ok(got), Some(want)) => {
                    answered += 1;
                    assert!(
                        robot.joint_move_time(&from, &got.joints)
                            <= robot.joint_move_time(&from, &want.joints) + 1e-9,
                        "{q} on {branch}: {got:?} is farther than {want:?}"
                    );
                    let (mm, rad) = pose_error(&robot.fk(&got.joints), &pose);
                    assert!(mm < MM && rad < RAD);
                    let (label, singular) = robot.branch_of(&got.joints);
                    assert!(
                        label.matches(branch, singular),
                        "{q}: {label} is not {branch}"
                    );
                }
                (Err(_), None) => {}
                (got, want) => panic!("{q} on {branch}: {got:?} but the full solve has {want:?}"),
            }
        }
    }
    assert!(answered > 4000, "{answered}");
}

#[test]
fn the_lab_pose_is_right_up_noflip() {
    let robot = Robot::zju1();
    let a = pose_from_xyz_euler([370.0, -90.0, 115.0], [PI, 0.0, -FRAC_PI_2]);
    let solutions = robot.ik(&a).expect("A is reachable");
    let labels: Vec<String> = solutions.iter().map(|s| s.branch.to_string()).collect();
    assert_eq!(labels, ["right/up/noflip"]);
}

#[test]
fn zero_position_is_shoulder_and_elbow_singular_and_solved_exactly() {
    let robot = Robot::zju1();
    let solutions = robot.ik(&robot.fk(&Joints::zeros())).expect("reachable");
    assert_eq!(solutions.len(), 1, "{solutions:?}");
    let s = solutions[0];
    assert!(s.joints.amax() < 1e-7, "{}", s.joints);
    assert!(s.singular.shoulder && s.singular.elbow && !s.singular.wrist);
    // On a singularity the solution carries both labels of the singular parts.
    for shoulder in [Shoulder::Left, Shoulder::Right] {
        for elbow in [Elbow::Up, Elbow::Down] {
            let wanted = Branch {
                shoulder,
                elbow,
                wrist: Wrist::NoFlip,
            };
            let found = robot.ik_on_branch(&robot.fk(&Joints::zeros()), wanted, &Joints::zeros());
            assert!(found.is_ok(), "{wanted}: {found:?}");
        }
    }
}

#[test]
fn wrist_singularity_keeps_joint_six_where_it_was() {
    let robot = Robot::zju1();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for k in 0..500 {
        let mut q = random_joints(&robot, &mut rng);
        // Joint 6's axis is parallel to joints 2-4 at q5 = ±90 deg.
        q[4] = if k % 2 == 0 { FRAC_PI_2 } else { -FRAC_PI_2 };
        let pose = robot.fk(&q);
        let s = robot.ik_nearest(&pose, &q).expect("reachable");
        assert!(s.singular.wrist);
        assert!((s.joints - q).amax() < 1e-7, "{q} -> {}", s.joints);
        // Without a hint, joint 6 is 0 and joint 4 takes the turn; the pose is still exact.
        for s in robot.ik(&pose).expect("reachable").iter() {
            let (mm, rad) = pose_error(&robot.fk(&s.joints), &pose);
            assert!(mm < MM && rad < RAD, "{q} -> {s:?}");
        }
    }
}

#[test]
fn stretched_elbow_is_solved_exactly() {
    let robot = Robot::zju1();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut checked = 0;
    while checked < 500 {
        let mut q = random_joints(&robot, &mut rng);
        q[2] = 0.0;
        // One singularity at a time: next to the wrist singularity joint 6 is ill-conditioned
        // (an error of 1e-16 / sin t5), which the stretched elbow amplifies to ~1e-6 rad in
        // joint 3 while the pose stays exact (checked below for every solution anyway).
        if q[4].cos().abs() < 0.1 {
            continue;
        }
        checked += 1;
        let pose = robot.fk(&q);
        let solutions = robot.ik(&pose).expect("reachable");
        let s = solutions
            .iter()
            .find(|s| (s.joints - q).amax() < 1e-7)
            .unwrap_or_else(|| panic!("{q} not among {solutions:?}"));
        assert!(s.singular.elbow);
        for s in solutions.iter() {
            let (mm, rad) = pose_error(&robot.fk(&s.joints), &pose);
            assert!(mm < MM && rad < RAD);
        }
    }
}

#[test]
fn wrist_centre_at_the_shoulder_radius_is_solved_exactly() {
    let robot = Robot::zju1();
    let dh = robot.dh();
    // Joints 2 and 3 placed, joint 4 chosen so the wrist centre lies 23 mm from joint 1's
    // axis: the two shoulder solutions coincide.
    for (q1, q2, q3, q5, q6) in [
        (0.4, 0.3, -0.5, 0.2, 1.0),
        (-1.2, -0.6, 1.1, -0.7, -2.0),
        (2.5, 0.9, -2.0, 1.3, 0.1),
    ] {
        let t2 = q2 + dh[1].theta_offset;
        let reach_x = dh[1].a * t2.cos() + dh[2].a * (t2 + q3).cos();
        let t234 = (-reach_x / dh[4].d).asin();
        let q4 = t234 - t2 - q3 - dh[3].theta_offset;
        let q = Joints::from([q1, q2, q3, q4, q5, q6]);
        let q = q.map(armscript::geometry::wrap_to_pi);
        let centre = robot.link_frames(&q).frames[5].translation.vector;
        assert!((centre.x.hypot(centre.y) - 23.0).abs() < 1e-9);
        let s = robot.ik_nearest(&robot.fk(&q), &q).expect("reachable");
        assert!(s.singular.shoulder);
        assert!((s.joints - q).amax() < 1e-6, "{q} -> {}", s.joints);
    }
}

#[test]
fn too_far_reports_the_missing_stretch() {
    let robot = Robot::zju1();
    // Stretch the elbow, then move the pose 10 mm further along the shoulder-wrist line.
    let q = j([20.0, 40.0, 0.0, 30.0, 10.0, 0.0]);
    let frames = robot.link_frames(&q).frames;
    let line = (frames[4].translation.vector - frames[1].translation.vector)
        .cross(&(frames[1].rotation * Vector3::z()))
        .cross(&(frames[1].rotation * Vector3::z()));
    let out = -line.normalize() * 10.0;
    let pose = Translation3::from(out) * robot.fk(&q);
    let report = robot.ik_report(&pose, &q).expect("finite");
    let miss = report
        .misses
        .iter()
        .find(|(b, _)| b.shoulder == Shoulder::Right && b.wrist == Wrist::NoFlip)
        .map(|(_, m)| *m);
    match miss {
        Some(BranchMiss::OutOfReach {
            failure: ReachFailure::TooFar,
            by_mm,
        }) => assert!((by_mm - 10.0).abs() < 1e-6, "{by_mm}"),
        other => panic!("expected too far by 10 mm, got {other:?}"),
    }
    let far = pose_from_xyz_euler([1000.0, 0.0, 0.0], [0.0, 0.0, 0.0]);
    match robot.ik(&far) {
        Err(IkError::OutOfReach {
            failure: ReachFailure::TooFar,
            by_mm,
        }) => assert!(by_mm > 500.0),
        other => panic!("{other:?}"),
    }
}

#[test]
fn wrist_centre_on_the_base_axis_is_out_of_reach() {
    let robot = Robot::zju1();
    // Tool pointing up, wrist centre on joint 1's axis at z = 400.
    let pose = pose_from_xyz_euler([0.0, 0.0, 485.5], [0.0, 0.0, 0.0]);
    match robot.ik(&pose) {
        Err(IkError::OutOfReach {
            failure: ReachFailure::NearBaseAxis,
            by_mm,
        }) => assert!((by_mm - 23.0).abs() < 1e-9, "{by_mm}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn folded_too_tight_reports_the_missing_fold() {
    let robot = Robot::zju1();
    // Tool along +x with its wrist centre 77 mm above the shoulder: the wrist that hangs joint
    // 4's axis down puts it on the shoulder itself, 15 mm (a2 - a3) inside the folded reach.
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::new(
        0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0,
    ));
    let pose = Isometry3::from_parts(
        Translation3::new(85.5, 23.0, 307.0),
        UnitQuaternion::from_rotation_matrix(&rotation),
    );
    let report = robot.ik_report(&pose, &Joints::zeros()).expect("finite");
    let folded = report.misses.iter().any(|(_, m)| {
        matches!(m, BranchMiss::OutOfReach { failure: ReachFailure::TooClose, by_mm }
            if (by_mm - 15.0).abs() < 1e-6)
    });
    assert!(folded, "{:?}", report.misses);
}

#[test]
fn joint_limit_error_names_the_joint_and_the_value_it_needs() {
    let robot = Robot::zju1();
    let pose = pose_from_xyz_euler([100.0, 100.0, 100.0], [0.0, 0.0, 0.0]);
    let Err(IkError::JointLimit {
        joint,
        needed,
        limit,
        branch,
    }) = robot.ik(&pose)
    else {
        panic!("expected a joint-limit error");
    };
    assert_eq!(joint, 2);
    assert!((limit - deg(90.0)).abs() < 1e-12);
    assert!(needed > limit);
    // With joint 2 free, that branch reaches the pose with exactly the value reported.
    let mut limits = *robot.limits();
    limits[1].min = deg(-170.0);
    limits[1].max = deg(170.0);
    let free = robot.clone().with_limits(limits).expect("valid limits");
    let solutions = free.ik(&pose).expect("reachable without the joint 2 limit");
    let s = solutions
        .iter()
        .find(|s| s.branch == branch)
        .expect("the branch named in the error");
    assert!((s.joints[1] - needed).abs() < 1e-9);
    let message = robot.ik(&pose).unwrap_err().to_string();
    assert!(
        message.contains("joint 2 would need 105.6 deg; its limit is 90 deg"),
        "{message}"
    );
}

#[test]
fn missing_branch_says_why_and_lists_the_others() {
    let robot = Robot::zju1();
    let a = pose_from_xyz_euler([370.0, -90.0, 115.0], [PI, 0.0, -FRAC_PI_2]);
    let wanted = Branch {
        shoulder: Shoulder::Right,
        elbow: Elbow::Down,
        wrist: Wrist::NoFlip,
    };
    match robot.ik_on_branch(&a, wanted, &Joints::zeros()) {
        Err(IkError::BranchUnavailable {
            miss: BranchMiss::JointLimit { joint: 2, .. },
            available,
            ..
        }) => assert_eq!(available.len(), 1),
        other => panic!("{other:?}"),
    }
    let ok = Branch {
        elbow: Elbow::Up,
        ..wanted
    };
    assert_eq!(
        robot.ik_on_branch(&a, ok, &Joints::zeros()).unwrap().branch,
        ok
    );
}

#[test]
fn joint_one_beyond_half_a_turn_has_wrapped_copies() {
    let robot = Robot::zju1();
    let q = j([190.0, 10.0, 50.0, 20.0, 30.0, 40.0]);
    let solutions = robot.ik(&robot.fk(&q)).expect("reachable");
    let near = |target: f64| {
        solutions
            .iter()
            .any(|s| (s.joints[0] - deg(target)).abs() < 1e-7)
    };
    assert!(near(190.0) && near(-170.0), "{solutions:?}");
}

#[test]
fn coordinates_of_any_size_are_out_of_reach_in_mm_never_nan() {
    // p(1e308, 0, 200, ...) once overflowed to NaN in the reach test and came out as a joint 3
    // limit. Every size of coordinate, up to the largest f64, on every axis and mixed.
    let robot = Robot::zju1();
    let ball = robot.reach_ball();
    for magnitude in [1.1e6, 1e9, 1e15, 1e100, 1e200, 1e300, 1e308, f64::MAX] {
        for position in [
            [magnitude, 0.0, 200.0],
            [0.0, -magnitude, 0.0],
            [300.0, 0.0, magnitude],
            [-magnitude, magnitude, -magnitude],
        ] {
            for euler in [
                [PI, 0.0, -FRAC_PI_2],
                [0.0, FRAC_PI_2, 0.0],
                [0.3, -0.2, 1.0],
            ] {
                let pose = pose_from_xyz_euler(position, euler);
                let (failure, by_mm) = match robot.ik_nearest(&pose, &Joints::zeros()) {
                    Err(IkError::OutOfReach { failure, by_mm }) => (failure, by_mm),
                    other => panic!("{position:?} {euler:?}: {other:?}"),
                };
                assert_eq!(failure, ReachFailure::Beyond);
                // How much farther than the ball, to rounding (or saturated at the largest f64).
                let distance = Vector3::from(position) - ball.centre;
                let expected = (distance.amax() * (distance / distance.amax()).norm())
                    .min(f64::MAX)
                    - ball.radius;
                assert!(
                    by_mm.is_finite() && (by_mm - expected).abs() <= 1e-12 * expected,
                    "{position:?}: {by_mm} vs {expected}"
                );
                let message = robot.ik(&pose).unwrap_err().to_string();
                assert!(
                    message.contains("mm farther from the shoulder") && !message.contains("NaN"),
                    "{message}"
                );
                assert!(robot.ik_report(&pose, &Joints::zeros()).is_ok());
            }
        }
    }
    // Up to a kilometre away the closed form still says how much the arm would have to stretch.
    let far = pose_from_xyz_euler([9.9e5, 0.0, 0.0], [PI, 0.0, 0.0]);
    match robot.ik(&far) {
        Err(IkError::OutOfReach {
            failure: ReachFailure::TooFar,
            by_mm,
        }) => assert!(by_mm > 9.8e5 && by_mm < 9.9e5, "{by_mm}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn non_finite_pose_is_an_error_not_nan() {
    let robot = Robot::zju1();
    let pose = pose_from_xyz_euler([f64::NAN, 0.0, 0.0], [0.0, 0.0, 0.0]);
    assert_eq!(robot.ik(&pose).unwrap_err(), IkError::NotFinite);
}

#[test]
fn jacobian_matches_finite_differences() {
    let robot = Robot::zju1();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let h = 1e-6;
    for _ in 0..200 {
        let q = random_joints(&robot, &mut rng);
        let jac = robot.jacobian(&q);
        for i in 0..6 {
            let mut plus = q;
            let mut minus = q;
            plus[i] += h;
            minus[i] -= h;
            let (a, b) = (robot.fk(&plus), robot.fk(&minus));
            let linear = (a.translation.vector - b.translation.vector) / (2.0 * h);
            let angular = (a.rotation * b.rotation.inverse()).scaled_axis() / (2.0 * h);
            let col = jac.column(i);
            assert!(
                (linear - col.fixed_rows::<3>(0)).amax() < 1e-5,
                "q {q} joint {i}"
            );
            assert!(
                (angular - col.fixed_rows::<3>(3)).amax() < 1e-8,
                "q {q} joint {i}"
            );
        }
    }
}

#[test]
fn jacobian_derivative_matches_finite_differences() {
    let robot = Robot::zju1();
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let h = 1e-6;
    for _ in 0..200 {
        let q = random_joints(&robot, &mut rng);
        let qd = Joints::from_iterator((0..6).map(|_| rng.random_range(-1.5..1.5)));
        let numeric = (robot.jacobian(&(q + qd * h)) - robot.jacobian(&(q - qd * h))) / (2.0 * h);
        let analytic = robot.jacobian_derivative(&q, &qd);
        let scale = numeric.amax().max(1.0);
        assert!(
            (numeric - analytic).amax() < 1e-6 * scale,
            "q {q}: {}",
            (numeric - analytic).amax()
        );
    }
}

/// The fused rates a line sample uses agree with the matrix forms: `J-dot qd` without the
/// matrix, and `q'`, `q''` from one factorization against nalgebra's LU.
#[test]
fn path_rates_match_the_matrix_forms() {
    let robot = Robot::zju1();
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    for _ in 0..500 {
        let q = random_joints(&robot, &mut rng);
        let qd = Joints::from_iterator((0..6).map(|_| rng.random_range(-1.5..1.5)));
        let frames = robot.link_frames(&q);
        let product = frames.jacobian_derivative(&qd) * qd;
        let fused = frames.jacobian_derivative_times(&qd);
        assert!(
            (product - fused).amax() < 1e-9 * product.amax().max(1.0),
            "q {q}"
        );
        let twist = Vector6::from_iterator((0..6).map(|_| rng.random_range(-100.0..100.0)));
        let lu = frames.jacobian().lu();
        let (Some(dq), Some((fused_dq, fused_ddq))) = (lu.solve(&twist), frames.path_rates(&twist))
        else {
            continue;
        };
        let ddq = lu
            .solve(&-(frames.jacobian_derivative(&dq) * dq))
            .unwrap_or_default();
        let scale = dq.amax().max(1.0);
        assert!((dq - fused_dq).amax() < 1e-9 * scale, "q {q}");
        assert!(
            (ddq - fused_ddq).amax() < 1e-8 * ddq.amax().max(1.0),
            "q {q}: {ddq} {fused_ddq}"
        );
    }
}

#[test]
fn joint_velocities_invert_the_jacobian_away_from_singularities() {
    let robot = Robot::zju1();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut exact = 0;
    for _ in 0..500 {
        let q = random_joints(&robot, &mut rng);
        let qd_true = Joints::from_iterator((0..6).map(|_| rng.random_range(-1.0..1.0)));
        let twist = robot.jacobian(&q) * qd_true;
        let v = robot.joint_velocities(&q, &twist);
        assert!(v.qd.iter().all(|x| x.is_finite()));
        if v.damping == 0.0 {
            assert!((v.qd - qd_true).amax() < 1e-8, "{q}");
            exact += 1;
        }
    }
    assert!(exact > 300, "{exact}");
}

#[test]
fn singularity_measure_vanishes_on_singularities_and_velocities_stay_bounded() {
    let robot = Robot::zju1();
    // Elbow stretched and wrist singular at once.
    let q = j([0.0, 30.0, 0.0, 20.0, 90.0, 0.0]);
    assert!(robot.singularity_measure(&q) < 1e-9);
    assert!(robot.singularity_measure(&j([10.0, 30.0, 60.0, 20.0, 30.0, 0.0])) > 0.05);
    // A twist the arm cannot make at the singularity still gives bounded velocities.
    let twist = nalgebra::Vector6::new(100.0, 50.0, -30.0, 0.2, 0.1, 0.3);
    let v = robot.joint_velocities(&q, &twist);
    assert!(v.damping > 0.0);
    assert!(v.qd.amax() < 100.0, "{}", v.qd);
}

#[test]
fn custom_robots_are_validated() {
    let robot = Robot::zju1();
    let mut dh = *robot.dh();
    dh[3].a = 5.0;
    let err = Robot::new(
        "bent",
        dh,
        *robot.limits(),
        Isometry3::identity(),
        *robot.suction(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("joint 4"), "{err}");
    let mut limits = *robot.limits();
    limits[2].min = limits[2].max;
    assert!(robot.clone().with_limits(limits).is_err());
}

#[test]
fn a_tool_offset_is_honoured_by_ik() {
    let tool = Isometry3::from_parts(
        Translation3::new(10.0, -5.0, 60.0),
        UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
    );
    let robot = Robot::zju1().with_tool(tool);
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    for _ in 0..500 {
        let q = random_joints(&robot, &mut rng);
        let pose = robot.fk(&q);
        let s = robot.ik_nearest(&pose, &q).expect("reachable");
        assert!((s.joints - q).amax() < 1e-7);
    }
}

proptest::proptest! {
    /// Any pose at all, reachable or not: solutions are finite and exact, errors are finite
    /// and positive, nothing panics.
    #[test]
    fn ik_of_any_pose_is_exact_or_a_typed_error(
        x in -800.0..800.0f64, y in -800.0..800.0f64, z in -400.0..900.0f64,
        rx in -PI..PI, ry in -FRAC_PI_2..FRAC_PI_2, rz in -PI..PI,
        // Snap some coordinates to special values: on an axis, at the zero pose's height.
        snap in 0usize..8,
    ) {
        let (x, y) = match snap { 0 => (0.0, y), 1 => (x, 0.0), 2 => (0.0, 0.0), _ => (x, y) };
        let ry = if snap == 3 { FRAC_PI_2 } else { ry };
        let robot = Robot::zju1();
        let pose = pose_from_xyz_euler([x, y, z], [rx, ry, rz]);
        match robot.ik(&pose) {
            Ok(solutions) => {
                proptest::prop_assert!(!solutions.is_empty());
                for s in solutions.iter() {
                    proptest::prop_assert!(robot.within_limits(&s.joints));
                    let (mm, rad) = pose_error(&robot.fk(&s.joints), &pose);
                    proptest::prop_assert!(mm < MM && rad < RAD, "{:?}: {} mm {} rad", s, mm, rad);
                }
            }
            Err(IkError::OutOfReach { by_mm, .. }) => {
                proptest::prop_assert!(by_mm.is_finite() && by_mm > 0.0);
            }
            Err(IkError::JointLimit { needed, limit, .. }) => {
                proptest::prop_assert!(needed.is_finite() && (needed - limit).abs() > 0.0);
            }
            Err(other) => proptest::prop_assert!(false, "unexpected {:?}", other),
        }
    }
}
