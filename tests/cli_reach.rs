//! `arm reach` as users and tools run it: the summary, the JSON grid, the SVG picture with a
//! scene, and its usage errors.

use std::path::PathBuf;

use armscript::geometry::pose_from_xyz_euler;
use armscript::robot::{Reach, Robot};

use crate::common::{arm, code, json};

/// A fresh path in the system's temporary folder.
fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("armscript-cli-reach-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    dir.join(name)
}

/// The cell of a JSON view nearest `(a, b)` (its two axes, mm).
fn cell(view: &serde_json::Value, axes: (&str, &str), a: f64, b: f64, step: f64) -> u64 {
    let a0 = view[format!("{}0_mm", axes.0)].as_f64().expect("origin");
    let b0 = view[format!("{}0_mm", axes.1)].as_f64().expect("origin");
    let column = ((a - a0) / step).round() as usize;
    let row = ((b - b0) / step).round() as usize;
    view["cells"][row][column].as_u64().expect("a cell")
}

#[test]
fn the_summary_gives_the_ring_for_the_cup_pointing_down() {
    let out = arm(&["reach"]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.starts_with("tool orientation (180, 0, -90) deg, grid 5 mm\n"),
        "{text}"
    );
    assert!(text.contains("top view at z = 115 mm:"), "{text}");
    let facing = text
        .lines()
        .find(|l| l.trim_start().starts_with("reachable facing it"))
        .expect("a facing line");
    // "... 254 to 430 mm from joint 1's axis (N cells)": the lab's points A (381 mm out) and
    // B (407 mm) lie in the ring.
    let numbers: Vec<f64> = facing
        .split(|c: char| !c.is_ascii_digit())
        .filter_map(|w| w.parse().ok())
        .collect();
    let (inner, outer) = (numbers[0], numbers[1]);
    assert!(inner < 381.0 && 407.0 < outer && outer < 500.0, "{facing}");
}

#[test]
fn json_grid_agrees_with_the_ik_cell_by_cell() {
    let out = arm(&["reach", "--json", "--step", "20", "--z", "115"]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stderr));
    let v = json(&out);
    assert_eq!(v["orientation_deg"], serde_json::json!([180.0, 0.0, -90.0]));
    assert_eq!(v["step_mm"], 20.0);
    let legend = v["legend"].as_array().expect("legend");
    assert_eq!(legend.len(), 4);
    for kind in Reach::ALL {
        assert_eq!(legend[usize::from(kind.code())], kind.words());
    }
    let robot = Robot::zju1();
    for (name, axes, fixed) in [("top", ("x", "y"), "z_mm"), ("side", ("x", "z"), "y_mm")] {
        let view = &v[name];
        let (columns, rows) = (
            view["columns"].as_u64().expect("columns") as usize,
            view["rows"].as_u64().expect("rows") as usize,
        );
        let cells = view["cells"].as_array().expect("cells");
        assert_eq!(cells.len(), rows);
        let a0 = view[format!("{}0_mm", axes.0)].as_f64().expect("origin");
        let b0 = view[format!("{}0_mm", axes.1)].as_f64().expect("origin");
        let at = view[fixed].as_f64().expect("the fixed coordinate");
        let mut counts = [0_u64; 4];
        for (row, cells_row) in cells.iter().enumerate() {
            let cells_row = cells_row.as_array().expect("a row");
            assert_eq!(cells_row.len(), columns);
            for (column, c) in cells_row.iter().enumerate() {
                let c = c.as_u64().expect("a code");
                counts[c as usize] += 1;
                let (a, b) = (a0 + 20.0 * column as f64, b0 + 20.0 * row as f64);
                let position = if name == "top" {
                    [a, b, at]
                } else {
                    [a, at, b]
                };
                let pose = pose_from_xyz_euler(
                    position,
                    [180.0_f64.to_radians(), 0.0, (-90.0_f64).to_radians()],
                );
                assert_eq!(
                    c,
                    u64::from(robot.reach_at(&pose).code()),
                    "{name} at {position:?}"
                );
            }
        }
        for kind in Reach::ALL {
            let key = match kind {
                Reach::OutOfReach => "out_of_reach",
                Reach::BeyondLimits => "beyond_limits",
                Reach::ReachingBack => "reaching_back",
                Reach::Facing => "facing",
            };
            assert_eq!(
                view["kinds"][key]["cells"].as_u64(),
                Some(counts[usize::from(kind.code())]),
                "{name} {key}"
            );
        }
    }
    // The lab's points: A at the carrying height is reachable facing it; close to the base the
    // cup can only be put down by reaching back over the shoulder.
    assert_eq!(cell(&v["top"], ("x", "y"), 370.0, -90.0, 20.0), 3);
    assert_eq!(cell(&v["top"], ("x", "y"), 160.0, 0.0, 20.0), 2);
    assert_eq!(cell(&v["top"], ("x", "y"), 620.0, 0.0, 20.0), 0);
}

#[test]
fn another_orientation_and_height_change_the_grid() {
    let flat = json(&arm(&[
        "reach",
        "--json",
        "--step",
        "25",
        "--orientation",
        "90",
        "0",
        "-90",
        "--z",
        "-40",
    ]));
    assert_eq!(
        flat["orientation_deg"],
        serde_json::json!([90.0, 0.0, -90.0])
    );
    assert_eq!(flat["top"]["z_mm"], -40.0);
    let down = json(&arm(&["reach", "--json", "--step", "25", "--z", "-40"]));
    assert_ne!(flat["top"]["cells"], down["top"]["cells"]);
}

#[test]
fn the_picture_shows_both_views_the_legend_and_the_scene() {
    let path = temp("lab.svg");
    let out = arm(&[
        "reach",
        "--scene",
        "scripts/lab5_stack.arm",
        "--plot",
        path.to_str().expect("a UTF-8 path"),
    ]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains(&format!("picture: {}", path.display())));
    let svg = std::fs::read_to_string(&path).expect("the SVG is written");
    assert!(svg.starts_with("<svg"), "{}", &svg[..60.min(svg.len())]);
    for text in [
        "where the tool can be with orientation (180, 0, -90) deg",
        "top view at z = 115 mm (115 mm above the table)",
        "side view through the base",
        "reachable facing it",
        "reachable only reaching back over the shoulder",
        "reachable only beyond a joint limit",
        "out of reach",
        "table, z = 0",
        "\npond\n",
        "\nb1\n",
        "\nb2\n",
    ] {
        assert!(svg.contains(text), "no `{text}` in the picture");
    }
    // Cells are drawn as runs, not one rectangle each: the file stays small.
    assert!(svg.len() < 400_000, "{} bytes", svg.len());
    let plain = temp("plain.svg");
    let out = arm(&["reach", "--plot", plain.to_str().expect("a UTF-8 path")]);
    assert_eq!(code(&out), 0);
    let svg = std::fs::read_to_string(&plain).expect("the SVG is written");
    assert!(svg.contains("no table declared") && !svg.contains("\npond\n"));
}

#[test]
fn ik_says_absurd_coordinates_are_out_of_reach_in_mm() {
    let out = arm(&["ik", "1e308", "0", "200", "180", "0", "0"]);
    assert_eq!(code(&out), 1);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("1.00e308 mm farther from the shoulder") && !stderr.contains("joint 3"),
        "{stderr}"
    );
}

#[test]
fn usage_errors_exit_2_and_say_why() {
    for (args, says) in [
        (vec!["reach", "--orientation", "180", "0"], "RZ"),
        (vec!["reach", "--step", "0"], "between 1 and 50 mm"),
        (vec!["reach", "--step", "500"], "between 1 and 50 mm"),
        (vec!["reach", "--z", "nan"], "finite"),
        (vec!["reach", "--scene", "no/such/file.arm"], "no such file"),
        (
            vec!["reach", "--plot", "no/such/folder/out.svg"],
            "cannot write",
        ),
        (
            vec!["reach", "--scene", "tests/bad/name_typo.arm"],
            "has errors",
        ),
    ] {
        let out = arm(&args);
        assert_eq!(code(&out), 2, "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
}

#[test]
fn a_picture_named_other_than_svg_is_a_usage_error_and_nothing_is_written() {
    for name in ["reach.png", "reach"] {
        let path = temp(name);
        let _ = std::fs::remove_file(&path);
        let out = arm(&["reach", "--step", "40", "--plot", &path.to_string_lossy()]);
        assert_eq!(code(&out), 2, "{}", String::from_utf8_lossy(&out.stdout));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("name the file `.svg`"), "{err}");
        assert!(!path.exists(), "{} was written", path.display());
    }
}
