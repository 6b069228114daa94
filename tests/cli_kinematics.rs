//! `arm fk` and `arm ik` as a user runs them.

use armscript::geometry::{deg, pose_from_xyz_euler};
use armscript::robot::{Joints, Robot};

use crate::common::{arm, code, json, pose_error};

fn numbers(value: &serde_json::Value) -> Vec<f64> {
    value
        .as_array()
        .expect("an array")
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect()
}

#[test]
fn fk_json_at_zero() {
    let out = arm(&["fk", "0", "0", "0", "0", "0", "0", "--json"]);
    assert_eq!(code(&out), 0);
    let v = json(&out);
    let p = numbers(&v["position_mm"]);
    assert!(
        (p[0] - 85.5).abs() < 1e-9 && (p[1] - 23.0).abs() < 1e-9 && (p[2] - 662.0).abs() < 1e-9
    );
    let e = numbers(&v["euler_xyz_deg"]);
    assert!((e[0] - 90.0).abs() < 1e-9 && (e[1] - 90.0).abs() < 1e-9 && e[2].abs() < 1e-9);
    let rows: Vec<Vec<f64>> = v["matrix"]
        .as_array()
        .unwrap()
        .iter()
        .map(numbers)
        .collect();
    let expected = [
        [0.0, 0.0, 1.0, 85.5],
        [1.0, 0.0, 0.0, 23.0],
        [0.0, 1.0, 0.0, 662.0],
        [0.0, 0.0, 0.0, 1.0],
    ];
    for (row, want) in rows.iter().zip(expected) {
        for (a, b) in row.iter().zip(want) {
            assert!((a - b).abs() < 1e-9, "{rows:?}");
        }
    }
}

#[test]
fn fk_accepts_negative_numbers_and_prints_a_target() {
    let out = arm(&["fk", "-30", "0", "60", "60", "-30", "0"]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("as a target  p("), "{text}");
    assert!(text.contains("matrix"), "{text}");
    // The printed target is the pose: feed it back through ik.
    let target = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("as a target  p("))
        .and_then(|rest| rest.strip_suffix(')'))
        .expect("a p(...) line");
    let args: Vec<&str> = target.split(", ").collect();
    let mut ik_args = vec!["ik"];
    ik_args.extend(&args);
    ik_args.push("--json");
    let ik = json(&arm(&ik_args));
    let found = ik["solutions"].as_array().unwrap().iter().any(|s| {
        let q = numbers(&s["joints_deg"]);
        q.iter()
            .zip([-30.0, 0.0, 60.0, 60.0, -30.0, 0.0])
            .all(|(a, b)| (a - b).abs() < 1e-2)
    });
    assert!(found, "{ik}");
}

#[test]
fn fk_beyond_a_limit_warns_but_answers() {
    let out = arm(&["fk", "300", "0", "0", "0", "0", "0", "--json"]);
    assert_eq!(code(&out), 0);
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("joint 1 = 300 deg is beyond its limit of 200 deg")
    );
    assert_eq!(json(&out)["within_limits"], false);
}

#[test]
fn wrong_argument_count_is_a_usage_error() {
    let out = arm(&["fk", "0", "0", "0"]);
    assert_eq!(code(&out), 2);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("<Q4>") && err.contains("required"), "{err}");
    let out = arm(&["ik", "1", "2", "3", "4", "5", "6", "7"]);
    assert_eq!(code(&out), 2);
    assert!(String::from_utf8_lossy(&out.stderr).contains("unexpected argument '7'"));
}

#[test]
fn a_non_number_is_a_usage_error() {
    for bad in ["abc", "nan", "inf", "1,5"] {
        let out = arm(&["fk", "0", bad, "0", "0", "0", "0"]);
        assert_eq!(code(&out), 2, "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("<Q2>") && err.contains(bad), "{err}");
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn ik_json_solutions_reproduce_the_pose_nearest_zero_first() {
    let out = arm(&["ik", "300", "-100", "150", "180", "0", "-90", "--json"]);
    assert_eq!(code(&out), 0);
    let v = json(&out);
    assert_eq!(v["reachable"], true);
    let robot = Robot::zju1();
    let pose = pose_from_xyz_euler([300.0, -100.0, 150.0], [deg(180.0), 0.0, deg(-90.0)]);
    let solutions = v["solutions"].as_array().unwrap();
    assert!(!solutions.is_empty());
    let mut last = 0.0;
    for s in solutions {
        let q = Joints::from_iterator(numbers(&s["joints_deg"]).into_iter().map(deg));
        let (mm, rad) = pose_error(&robot.fk(&q), &pose);
        assert!(mm < 1e-6 && rad < 1e-8, "{s}");
        let branch = s["branch"].as_str().unwrap();
        assert_eq!(branch.split('/').count(), 3, "{branch}");
        let distance = q.amax();
        assert!(distance >= last - 1e-12, "not nearest first: {v}");
        last = distance;
    }
}

#[test]
fn ik_text_lists_the_branches() {
    let out = arm(&["ik", "370", "-90", "115", "180", "0", "-90", "--all"]);
    assert_eq!(code(&out), 0);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("1 solution within limits"), "{text}");
    assert!(text.contains("right/up/noflip"), "{text}");
    assert!(
        text.contains("right/down/noflip joint 2 would need 125.1 deg; its limit is 90 deg"),
        "{text}"
    );
}

#[test]
fn unreachable_pose_exits_1_with_the_reason() {
    let out = arm(&["ik", "1000", "0", "0", "0", "0", "0"]);
    assert_eq!(code(&out), 1);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cannot reach p(1000, 0, 0, 0, 0, 0)") && err.contains("mm further"),
        "{err}"
    );
    let out = arm(&["ik", "1000", "0", "0", "0", "0", "0", "--json"]);
    assert_eq!(code(&out), 1);
    let v = json(&out);
    assert_eq!(v["reachable"], false);
    assert!(v["reason"].as_str().unwrap().contains("stretch"), "{v}");
    assert_eq!(v["solutions"].as_array().unwrap().len(), 0);
    let out = arm(&["ik", "100", "100", "100", "0", "0", "0", "--json"]);
    assert_eq!(code(&out), 1);
    assert!(
        json(&out)["reason"]
            .as_str()
            .unwrap()
            .contains("joint 2 would need")
    );
}
