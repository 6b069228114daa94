//! `arm check` as a user and a tool run it: exit codes, JSON, plain output, `--from`.

use crate::common::{arm, code, json};

#[test]
fn a_clean_script_exits_0_with_a_summary() {
    let out = arm(&["check", "scripts/lab5_stack.arm"]);
    assert_eq!(code(&out), 0);
    let text = String::from_utf8_lossy(&out.stdout);
    // `scripts/lab5_stack.arm: ok, 18 motions, 31.98 s, min clearance 21.4 mm (a to b)`, with
    // the figures the JSON report gives.
    let rest = text
        .trim()
        .strip_prefix("scripts/lab5_stack.arm: ok, 18 motions, ")
        .unwrap_or_else(|| panic!("{text}"));
    let (seconds, rest) = rest
        .split_once(" s, min clearance ")
        .expect("duration, clearance");
    let (mm, between) = rest.split_once(" mm (").expect("clearance in mm");
    assert!(between.ends_with(')') && between.contains(" to "), "{text}");
    let v = json(&arm(&[
        "check",
        "scripts/lab5_stack.arm",
        "--format",
        "json",
    ]));
    let duration = v["duration_s"].as_f64().expect("duration_s");
    let clearance = v["min_clearance_mm"].as_f64().expect("min_clearance_mm");
    assert_eq!(seconds, format!("{duration:.2}"));
    assert_eq!(mm, format!("{clearance:.1}"));
    assert!(duration > 10.0 && clearance > 0.0, "{v}");
}

#[test]
fn errors_exit_1_and_warnings_do_not() {
    let out = arm(&["check", "tests/bad/unit_wait_bare_number.arm"]);
    assert_eq!(code(&out), 1);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("arm::unit") && text.contains("write `2s`"),
        "{text}"
    );
    assert!(text.trim_end().ends_with("1 error, 0 motions"), "{text}");
    let out = arm(&["check", "tests/bad/warn_unused_let.arm"]);
    assert_eq!(code(&out), 0);
    assert!(String::from_utf8_lossy(&out.stdout).contains("ok, 1 motion, 1 warning"));
}

/// A help that points at a place the report marks ("leave `fly` out ... (marked)") has that
/// place in the JSON too, as a label with its line.
#[test]
fn json_carries_the_places_a_help_points_at() {
    let out = arm(&[
        "check",
        "tests/bad/collision_block_picked_on_the_fly_is_dragged_through_the_table.arm",
        "--format",
        "json",
    ]);
    assert_eq!(code(&out), 1);
    let v = json(&out);
    let d = &v["diagnostics"][0];
    assert_eq!(d["line"], 8, "{v}");
    assert!(
        d["help"].as_str().unwrap_or_default().contains("(marked)"),
        "{v}"
    );
    let labels = d["labels"].as_array().expect("labels");
    assert_eq!(labels.len(), 1, "{v}");
    assert!(
        labels[0]["at"]
            .as_str()
            .unwrap_or_default()
            .ends_with(".arm:6:14"),
        "{v}"
    );
    assert!(
        labels[0]["text"]
            .as_str()
            .unwrap_or_default()
            .contains("`fly`"),
        "{v}"
    );
}

#[test]
fn json_is_one_object_with_the_contract_fields() {
    let out = arm(&[
        "check",
        "tests/bad/limit_pose_target.arm",
        "--format",
        "json",
    ]);
    assert_eq!(code(&out), 1);
    let v = json(&out);
    assert_eq!(v["ok"], false);
    assert_eq!(v["motions"], 1);
    let d = &v["diagnostics"][0];
    assert_eq!(d["severity"], "error");
    assert_eq!(d["code"], "arm::limit");
    assert_eq!(d["file"], "tests/bad/limit_pose_target.arm");
    assert_eq!(d["line"], 1);
    assert_eq!(d["column"], 7);
    assert!(d["message"].as_str().unwrap().contains("within the limits"));
    // The help says what the joint would need, then names the nearest pose within the limits.
    let help = d["help"].as_str().expect("a help");
    assert!(
        help.starts_with("joint 2 would need 105.6 deg; its limit is 90 deg; the nearest pose")
            && help.contains("p(93, 94, 147, 0, 0, 0)"),
        "{help}"
    );
    let out = arm(&["check", "scripts/lab5_stack.arm", "--format", "json"]);
    assert_eq!(code(&out), 0);
    let v = json(&out);
    assert_eq!(v["ok"], true);
    assert_eq!(v["motions"], 18);
    assert_eq!(v["diagnostics"].as_array().unwrap().len(), 0);
}

#[test]
fn several_files_are_checked_in_one_run() {
    let out = arm(&[
        "check",
        "scripts/lab5_stack.arm",
        "scripts/square.arm",
        "--format",
        "json",
    ]);
    assert_eq!(code(&out), 0);
    assert_eq!(json(&out)["motions"], 18 + 9);
    let out = arm(&["check", "scripts/square.arm", "tests/bad/reach_too_far.arm"]);
    assert_eq!(code(&out), 1);
    assert!(String::from_utf8_lossy(&out.stdout).contains("2 files: 1 error"));
}

#[test]
fn piped_output_has_no_colour() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_arm"))
        .args(["check", "tests/bad/name_typo.arm"])
        .env_remove("NO_COLOR")
        .output()
        .expect("runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("did you mean `target`?"), "{text}");
    assert!(!text.contains('\u{1b}'), "{text}");
}

#[test]
fn a_missing_file_is_one_line_and_exit_2() {
    let out = arm(&["check", "no/such/file.arm"]);
    assert_eq!(code(&out), 2);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("cannot read no/such/file.arm"), "{err}");
    assert!(!err.contains("panicked"));
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(code(&arm(&["check"])), 2);
    assert_eq!(
        code(&arm(&["check", "scripts/square.arm", "--format", "yaml"])),
        2
    );
}

#[test]
fn from_sets_the_start_state() {
    let script = "tests/fixtures/first_line.arm";
    // The zero position has the elbow stretched: a line cannot start there.
    let out = arm(&["check", script, "--format", "json"]);
    assert_eq!(code(&out), 1);
    assert_eq!(json(&out)["diagnostics"][0]["code"], "arm::singularity");
    assert_eq!(
        code(&arm(&["check", script, "--from", "j(0, 30, 60, 0, 30, 0)"])),
        0,
        "from a bent elbow the line is fine"
    );
    // With the wrist turned over (joint 5 beyond 90 deg) the line would have to flip it back.
    let out = arm(&[
        "check",
        script,
        "--from",
        "j(0, 30, 60, 0, 120, 0)",
        "--format",
        "json",
    ]);
    assert_eq!(code(&out), 1);
    let v = json(&out);
    assert_eq!(v["diagnostics"][0]["code"], "arm::branch");
    assert!(
        v["diagnostics"][0]["message"]
            .as_str()
            .unwrap()
            .contains("right/up/flip")
    );
    for bad in [
        "j(0, 100, 0, 0, 0, 0)",
        "p(1, 2, 3, 0, 0, 0)",
        "j(0, 0)",
        "nonsense (",
    ] {
        let out = arm(&["check", script, "--from", bad]);
        assert_eq!(code(&out), 2, "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with("error: --from"), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    let out = arm(&["check", script, "--from", "j(0, 100, 0, 0, 0, 0)"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("joint 2 = 100 deg is beyond its limit of 90 deg"),
        "{err}"
    );
}

#[test]
fn a_byte_order_mark_is_not_part_of_the_script() {
    let out = arm(&["check", "tests/fixtures/with_bom.arm", "--format", "json"]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stdout));
    assert_eq!(json(&out)["motions"], 1);
}

#[test]
fn unreadable_files_are_errors_in_json_and_never_ok_in_text() {
    let out = arm(&[
        "check",
        "scripts/square.arm",
        "no/such.arm",
        "--format",
        "json",
    ]);
    assert_eq!(code(&out), 2);
    let v = json(&out);
    assert_eq!(v["ok"], false);
    let io: Vec<&serde_json::Value> = v["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|d| d["code"] == "arm::io")
        .collect();
    assert_eq!(io.len(), 1);
    assert_eq!(io[0]["file"], "no/such.arm");
    let out = arm(&["check", "scripts/square.arm", "no/such.arm"]);
    let text = String::from_utf8_lossy(&out.stdout);
    // The file that was read is ok on its own line; the total never is.
    let total = text.lines().last().unwrap_or("");
    assert!(!total.contains(": ok"), "{text}");
    assert!(total.contains("1 file could not be read"), "{text}");
    let out = arm(&["check", "tests"]);
    assert_eq!(code(&out), 2);
    assert!(out.stdout.is_empty(), "no summary for nothing read");
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read tests: it is a directory"));
}

#[test]
fn repeated_findings_are_capped_and_counted() {
    let out = arm(&["check", "tests/fixtures/many_findings.arm"]);
    assert_eq!(code(&out), 1);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.matches("arm::range").count(), 3, "{text}");
    assert!(
        text.contains("(997 more findings at places already reported are not shown)"),
        "{text}"
    );
}

#[test]
fn from_is_the_start_even_without_a_motion() {
    // Found in review: with no motion, the plan started from the zero position whatever
    // `--from` said. Folded down like this, the wrist is in the table.
    let dir = std::env::temp_dir().join(format!("armscript-from-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let script = dir.join("wait.arm");
    std::fs::write(&script, "table z 0mm\nwait 1s\n").expect("the script");
    let path = script.to_str().expect("utf-8");
    assert_eq!(code(&arm(&["check", path])), 0);
    let out = arm(&[
        "check",
        path,
        "--from",
        "j(0, 90, 90, 0, 0, 0)",
        "--format",
        "json",
    ]);
    assert_eq!(code(&out), 1);
    let v = json(&out);
    assert_eq!(v["diagnostics"][0]["code"], "arm::collision", "{v}");
    assert_eq!(v["diagnostics"][0]["line"], 2, "{v}");
    // The help blames the start state, not a target or a path the script does not have.
    let help = v["diagnostics"][0]["help"].as_str().unwrap_or_default();
    assert!(help.starts_with("the mission starts with the "), "{v}");
    assert!(help.contains("`--from`"), "{v}");
    // Also when nothing takes time: the start state itself is probed.
    std::fs::write(&script, "table z 0mm\nlog \"here\"\n").expect("the script");
    let out = arm(&[
        "check",
        path,
        "--from",
        "j(0, 90, 90, 0, 0, 0)",
        "--format",
        "json",
    ]);
    assert_eq!(code(&out), 1);
    assert_eq!(json(&out)["diagnostics"][0]["code"], "arm::collision");
}

#[test]
fn every_pass_of_a_loop_is_reported_with_its_value_up_to_three_then_counted() {
    let dir = std::env::temp_dir().join(format!("armscript-passes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let script = dir.join("passes.arm");
    // k = 2 .. 7 are out of reach, each by more.
    std::fs::write(
        &script,
        "for k in 0..8 {\n    moveJ p(250 + 150 * k, 0, 200, 180, 0, 0)\n}\nrepeat 2 { moveJ p(900, 0, 200, 180, 0, 0) }\n",
    )
    .unwrap();
    let path = script.to_str().unwrap();
    let v = crate::common::json(&crate::common::arm(&["check", "--format", "json", path]));
    let found = v["diagnostics"].as_array().expect("diagnostics");
    let in_loop: Vec<_> = found.iter().filter(|d| d["line"] == 2).collect();
    let passes: Vec<_> = in_loop
        .iter()
        .map(|d| d["chain"][0]["pass"].as_str().unwrap_or("").to_string())
        .collect();
    assert_eq!(passes, ["k = 2", "k = 3", "k = 4"], "{v}");
    for d in &in_loop {
        assert_eq!(d["chain"][0]["kind"], "pass");
        assert_eq!(d["chain"][0]["at"], format!("{path}:1:5"));
        assert_eq!(d["calls"].as_array().map(Vec::len), Some(0));
    }
    // Different helps (each pass its own target), so none is lost: three, then 3 more.
    assert_eq!(in_loop[2]["more"], 3, "{v}");
    assert!(
        in_loop[0]["help"]
            .as_str()
            .unwrap()
            .contains("p(550, 0, 200")
    );
    // The same finding in each pass of a `repeat` is one finding, at its first pass.
    let repeated: Vec<_> = found.iter().filter(|d| d["line"] == 4).collect();
    assert_eq!(repeated.len(), 1, "{v}");
    assert_eq!(repeated[0]["chain"][0]["pass"], "pass 1 of 2");
    assert_eq!(repeated[0]["more"], 0);
    // The text says the pass under the loop variable, and how many more.
    let out = crate::common::arm(&["check", path]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("╰── k = 3"), "{text}");
    assert!(text.contains("and 3 more like this here"), "{text}");
}

#[test]
fn every_command_that_prints_json_takes_json_and_format_json() {
    use crate::common::{arm, code, json};
    let commands: [&[&str]; 5] = [
        &["fk", "0", "0", "0", "0", "0", "0"],
        &["ik", "250", "0", "200", "180", "0", "0"],
        &["check", "scripts/square.arm"],
        &["plan", "scripts/square.arm"],
        &["reach", "--step", "25"],
    ];
    for args in commands {
        let with = |flags: &[&str]| {
            let all: Vec<&str> = args.iter().chain(flags).copied().collect();
            arm(&all)
        };
        let (a, b) = (with(&["--json"]), with(&["--format", "json"]));
        assert_eq!(code(&a), code(&b), "{args:?}");
        assert_eq!(json(&a), json(&b), "{args:?}");
        // Both at once, disagreeing, is a usage error.
        assert_eq!(code(&with(&["--json", "--format", "text"])), 2, "{args:?}");
    }
    // An unreadable script: no duration (not -0.0), and the plan prints its JSON too.
    let v = json(&arm(&["check", "--json", "no/such/file.arm"]));
    assert!(v["duration_s"].is_null(), "{v}");
    let out = arm(&["plan", "--format", "json", "no/such/file.arm"]);
    assert_eq!(code(&out), 2);
    let v = json(&out);
    assert_eq!(v["ok"], false);
    assert_eq!(v["diagnostics"][0]["code"], "arm::io", "{v}");
    assert!(v["duration_s"].is_null());
}

#[test]
fn several_files_have_a_line_each_then_the_total() {
    let out = crate::common::arm(&["check", "scripts/square.arm", "scripts/palletize.arm"]);
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert!(
        lines[0].starts_with("scripts/square.arm: ok, 9 motions"),
        "{text}"
    );
    assert!(
        lines[1].starts_with("scripts/palletize.arm: ok, 26 motions"),
        "{text}"
    );
    assert!(lines[2].starts_with("2 files: ok, 35 motions"), "{text}");
}

/// `arm check --format json` of `text`, written to `name` in a temporary folder: the exit
/// code and the JSON report.
fn check_text(name: &str, text: &str) -> (i32, serde_json::Value) {
    let dir = std::env::temp_dir().join(format!("armscript-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let script = dir.join(format!("{name}.arm"));
    std::fs::write(&script, text).expect("write");
    let out = arm(&["check", script.to_str().expect("utf-8"), "--format", "json"]);
    (code(&out), json(&out))
}

/// The `p(...)` that follows `marker` in `help`.
fn pose_after<'h>(help: &'h str, marker: &str) -> &'h str {
    let start = help.find(marker).map(|i| i + marker.len() - 2);
    let named = start.and_then(|s| Some(&help[s..=s + help[s..].find(')')?]));
    named.unwrap_or_else(|| panic!("no pose after `{marker}` in {help}"))
}

#[test]
fn the_nearest_pose_a_help_names_is_clear_of_the_table_and_of_the_arm() {
    // Found in the student trial: the tool point of the pose named was above the table, but the
    // cup, reaching sideways, was in it (and, once raised, in the base).
    for target in [
        "p(10, 0, 5, 0, 90, 0)",
        "p(600, 0, -20, 180, 0, 0)",
        "p(500, 300, 10, 90, 0, 0)",
        "p(0, -20, 3, 90, 90, 0)",
    ] {
        let (code, v) = check_text("nearest", &format!("table z 0mm\nhome\nmoveJ {target}\n"));
        assert_eq!(code, 1, "{target}");
        let help = v["diagnostics"][0]["help"].as_str().unwrap_or_default();
        let named = pose_after(help, "is p(");
        let (code, v) = check_text("nearest", &format!("table z 0mm\nhome\nmoveJ {named}\n"));
        assert_eq!(code, 0, "{target} -> {named}: {v}");
    }
}

#[test]
fn a_target_whose_nearest_pose_reaches_back_is_also_given_one_facing_it() {
    // Found in the student trial: inside the ring the nearest pose within the limits reaches
    // back over the shoulder, and pasted in it draws an `arm::branch` warning naming a second
    // pose; the help names the one facing the target as well, which checks clean.
    let (code, v) = check_text("facing", "moveJ p(200, 0, 200, 180, 0, 0)\n");
    assert_eq!(code, 1);
    let help = v["diagnostics"][0]["help"].as_str().unwrap_or_default();
    assert!(help.contains("reaching back over the shoulder"), "{help}");
    let named = pose_after(help, "facing it, the nearest is p(");
    let (code, v) = check_text("facing", &format!("moveJ {named}\n"));
    assert_eq!(code, 0, "{named}: {v}");
    assert_eq!(
        v["diagnostics"].as_array().map(Vec::len),
        Some(0),
        "{named}: {v}"
    );
}
