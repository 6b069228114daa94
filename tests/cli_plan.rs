//! `arm plan` as users and tools run it: the table, JSON, CSV and SVG outputs, exit codes.

use std::path::PathBuf;

use crate::common::{arm, code, json};
use serde_json::json;

/// A fresh path in the system's temporary folder.
fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("armscript-cli-plan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    dir.join(name)
}

#[test]
fn the_table_lists_every_segment_and_the_total() {
    let out = arm(&["plan", "scripts/lab5_stack.arm"]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with(" line  kind"), "{text}");
    let v = json(&arm(&["plan", "scripts/lab5_stack.arm", "--json"]));
    let segments = v["segments"].as_array().expect("segments");
    // One row per segment between the header and the summary.
    assert_eq!(lines.len(), segments.len() + 2, "{text}");
    for (row, seg) in lines[1..=segments.len()].iter().zip(segments) {
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(cells[0], seg["line"].to_string());
        assert_eq!(cells[1], seg["kind"].as_str().expect("kind"));
        let start: f64 = cells[2].parse().expect("start");
        assert!((start - seg["start_s"].as_f64().expect("start_s")).abs() < 1e-3);
        let speed: f64 = cells[4].parse().expect("speed %");
        assert!((speed - 100.0 * seg["peak_velocity_ratio"].as_f64().expect("ratio")).abs() < 0.06);
    }
    let total = v["duration_s"].as_f64().expect("duration_s");
    assert!(
        lines[lines.len() - 1].contains(&format!("{total:.3} s")),
        "{text}"
    );
}

#[test]
fn json_has_the_documented_fields_and_they_agree() {
    let out = arm(&["plan", "scripts/lab5_stack.arm", "--json"]);
    assert_eq!(code(&out), 0);
    let v = json(&out);
    for field in [
        "duration_s",
        "segments",
        "peak_velocity_ratio",
        "peak_acceleration_ratio",
        "min_clearance_mm",
        "max_line_deviation_mm",
    ] {
        assert!(!v[field].is_null(), "{field} missing: {v}");
    }
    let segments = v["segments"].as_array().expect("segments");
    let mut end = 0.0;
    let mut max_velocity: f64 = 0.0;
    for seg in segments {
        let start = seg["start_s"].as_f64().expect("start_s");
        let duration = seg["duration_s"].as_f64().expect("duration_s");
        assert!(
            (start - end).abs() < 1e-9,
            "segments are back to back: {seg}"
        );
        assert!(duration >= 0.0);
        end = start + duration;
        assert!(
            ["moveJ", "moveL", "wait", "suction", "log"]
                .contains(&seg["kind"].as_str().expect("kind"))
        );
        assert!(
            seg["line"].as_u64().is_some_and(|l| (1..=40).contains(&l)),
            "{seg}"
        );
        max_velocity = max_velocity.max(seg["peak_velocity_ratio"].as_f64().expect("ratio"));
    }
    assert!((end - v["duration_s"].as_f64().expect("duration")).abs() < 1e-9);
    let peak = v["peak_velocity_ratio"].as_f64().expect("peak");
    assert!(
        (peak - max_velocity).abs() < 1e-12 && peak <= 1.0 && peak > 0.9,
        "{peak}"
    );
    let accel = v["peak_acceleration_ratio"].as_f64().expect("peak");
    assert!(accel <= 1.0 && accel > 0.9, "{accel}");
    assert!(v["max_line_deviation_mm"].as_f64().expect("deviation") <= 0.01);
    assert!(v["min_clearance_mm"].as_f64().expect("clearance") > 0.0);
    assert_eq!(v["ok"], true);
}

#[test]
fn csv_samples_at_the_rate_with_the_documented_columns() {
    let path = temp("lab5.csv");
    let out = arm(&[
        "plan",
        "scripts/lab5_stack.arm",
        "--csv",
        path.to_str().expect("utf-8"),
        "--rate",
        "200",
    ]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&path).expect("the CSV file");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            "t,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6,qdd1,qdd2,qdd3,qdd4,qdd5,qdd6,x,y,z,rx,ry,rz,suction,line"
        )
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().expect("a number")).collect())
        .collect();
    let duration = json(&arm(&["plan", "scripts/lab5_stack.arm", "--json"]))["duration_s"]
        .as_f64()
        .expect("duration");
    // Every 5 ms from 0, and the end itself.
    assert_eq!(rows.len(), (duration * 200.0).floor() as usize + 2);
    for (k, row) in rows.iter().enumerate().take(rows.len() - 1) {
        assert_eq!(row.len(), 27);
        assert!((row[0] - k as f64 / 200.0).abs() < 1e-6);
    }
    assert!((rows[rows.len() - 1][0] - duration).abs() < 1e-6);
    // Velocities are the derivative of the positions (deg and deg/s alike).
    for k in 1..rows.len() - 2 {
        for j in 0..6 {
            let slope = (rows[k + 1][1 + j] - rows[k - 1][1 + j]) / (2.0 / 200.0);
            // A central difference is off by at most jerk * dt^2 / 6 (2500 deg/s^3: 0.01 deg/s).
            let tolerance = 0.02;
            assert!(
                (slope - rows[k][7 + j]).abs() < tolerance,
                "row {k} joint {}: {slope} vs {}",
                j + 1,
                rows[k][7 + j]
            );
        }
    }
    // The pose columns are the forward kinematics of the joint columns.
    let robot = armscript::robot::Robot::zju1();
    for row in rows.iter().step_by(97) {
        let q = armscript::robot::Joints::from_iterator(row[1..7].iter().map(|d| d.to_radians()));
        let p = robot.fk(&q).translation.vector;
        assert!(
            (p.x - row[19]).abs() < 1e-4
                && (p.y - row[20]).abs() < 1e-4
                && (p.z - row[21]).abs() < 1e-4
        );
    }
    // Suction is 0 or 1 and on twice (two blocks carried); lines are the script's.
    let switches = rows
        .windows(2)
        .filter(|w| w[0][25] == 0.0 && w[1][25] == 1.0)
        .count();
    assert_eq!(switches, 2);
    assert!(rows.iter().all(|r| r[25] == 0.0 || r[25] == 1.0));
    assert!(rows.iter().all(|r| (1.0..=40.0).contains(&r[26])));
    assert!(rows.iter().any(|r| r[26] == 8.0), "the pick's line runs");
}

#[test]
fn plot_is_an_svg_with_every_joint_quantity() {
    let path = temp("lab5.svg");
    let out = arm(&[
        "plan",
        "scripts/lab5_stack.arm",
        "--plot",
        path.to_str().expect("utf-8"),
    ]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stderr));
    let svg = std::fs::read_to_string(&path).expect("the SVG file");
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    for joint in 1..=6 {
        for what in [
            "position (deg)",
            "velocity (deg/s)",
            "acceleration (deg/s²)",
        ] {
            assert!(
                svg.contains(&format!("joint {joint} {what}")),
                "joint {joint} {what}"
            );
        }
    }
    // 18 curves, and dashed limit lines in red.
    assert!(svg.matches("<polyline").count() > 18);
    assert!(svg.contains("#FF0000"));
}

#[test]
fn bad_input_and_failed_plans_have_the_documented_exit_codes() {
    // A script with an error: exit 1, not planned, and JSON says so.
    let out = arm(&["plan", "tests/bad/unit_wait_bare_number.arm", "--json"]);
    assert_eq!(code(&out), 1);
    let v = json(&out);
    assert_eq!(v["ok"], false);
    assert!(v["duration_s"].is_null());
    assert_eq!(v["diagnostics"][0]["code"], "arm::unit");
    // With no trajectory there is nothing to write, and it says so rather than leave an older
    // file to pass for this run's.
    let stale = temp("stale.csv");
    std::fs::write(&stale, "from an earlier run").expect("a file");
    let out = arm(&[
        "plan",
        "tests/bad/unit_wait_bare_number.arm",
        "--csv",
        stale.to_str().expect("utf-8"),
    ]);
    assert_eq!(code(&out), 1);
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("stale.csv not written"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Planned, but the dense check finds a collision: exit 1, and the outputs are still written
    // so that one can see what goes wrong.
    let csv = temp("pond.csv");
    let out = arm(&[
        "plan",
        "tests/bad/collision_pond.arm",
        "--csv",
        csv.to_str().expect("utf-8"),
    ]);
    assert_eq!(code(&out), 1);
    assert!(String::from_utf8_lossy(&out.stdout).contains("arm::collision"));
    assert!(std::fs::read_to_string(&csv).is_ok_and(|t| t.lines().count() > 100));
    // Usage errors: exit 2 with a one-line reason.
    for args in [
        vec!["plan"],
        vec!["plan", "no/such/file.arm"],
        vec![
            "plan",
            "scripts/square.arm",
            "--rate",
            "0",
            "--csv",
            "x.csv",
        ],
        vec![
            "plan",
            "scripts/square.arm",
            "--rate",
            "fast",
            "--csv",
            "x.csv",
        ],
        vec!["plan", "scripts/square.arm", "--plot", "out.png"],
        vec![
            "plan",
            "scripts/square.arm",
            "--csv",
            "/no/such/folder/out.csv",
        ],
        vec!["plan", "scripts/square.arm", "--rate", "100"],
        vec![
            "plan",
            "scripts/square.arm",
            "--csv",
            "same.svg",
            "--plot",
            "same.svg",
        ],
    ] {
        let out = arm(&args);
        assert_eq!(
            code(&out),
            2,
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            !String::from_utf8_lossy(&out.stderr).trim().is_empty(),
            "{args:?}"
        );
    }
}

#[test]
fn a_csv_too_large_for_its_rate_is_refused_before_anything_is_written() {
    let script = temp("long-holds.arm");
    std::fs::write(
        &script,
        "moveJ j(10, 0, 0, 0, 0, 0)\nrepeat 20 { wait 86400s }\n",
    )
    .unwrap();
    let csv = temp("long-holds.csv");
    let _ = std::fs::remove_file(&csv);
    let (script_arg, csv_arg) = (script.to_str().unwrap(), csv.to_str().unwrap());
    let out = arm(&["plan", script_arg, "--csv", csv_arg]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(code(&out), 2, "{err}");
    assert!(!csv.exists(), "nothing is written");
    // It says how many rows, the bound, and a rate that fits.
    assert!(
        err.contains("1728000.504 s, so 1728000505 rows at 1000 Hz"),
        "{err}"
    );
    assert!(err.contains("at most 4000000 rows"), "{err}");
    let rate: f64 = err
        .split("`--rate ")
        .nth(1)
        .and_then(|r| r.split('`').next())
        .and_then(|r| r.parse().ok())
        .expect("a rate to give");
    // The rate it names fits, and is not far below the most that would (two digits).
    let rows = 1_728_000.504 * rate + 1.0;
    assert!(rows <= 4e6 && rows > 0.9 * 4e6, "{rows} rows at {rate} Hz");
    // A short plan at the same rate is written as before.
    let out = arm(&["plan", "scripts/square.arm", "--csv", csv_arg]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stderr));
    assert!(csv.exists());
}

#[test]
fn table_rows_say_how_a_statement_was_reached_and_what_a_log_says() {
    let script = temp("reached.arm");
    std::fs::write(
        &script,
        "proc go(k) {\n    moveJ j(10 * k, 0, 0, 0, 0, 0)\n    log \"at pass\"\n}\nfor k in 0..2 {\n    go(k)\n}\n",
    )
    .unwrap();
    let out = arm(&["plan", script.to_str().unwrap()]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<&str> = text.lines().filter(|l| l.contains("moveJ")).collect();
    assert_eq!(rows.len(), 2, "{text}");
    assert!(rows[1].ends_with("(k = 1, called at line 6)"), "{text}");
    assert!(
        text.contains("log: at pass  (k = 0, called at line 6)"),
        "{text}"
    );
    let v = crate::common::json(&arm(&["plan", script.to_str().unwrap(), "--json"]));
    let segments = v["segments"].as_array().unwrap();
    let logs: Vec<_> = segments.iter().filter(|s| s["kind"] == "log").collect();
    assert_eq!(logs.len(), 2);
    assert_eq!(logs[0]["log"], "at pass");
    assert_eq!(logs[0]["called_from_lines"], json!([6]));
}
