//! What scripts mean: the elaborated mission of small scripts, against `docs/language.md`.

use std::f64::consts::PI;
use std::path::Path;

use armscript::geometry::{deg, pose_from_xyz_euler};
use armscript::lang::mission::{InstructionKind, Mission, Move, MoveKind, Target};
use armscript::lang::{MemoryLoader, load_source};
use armscript::robot::{Elbow, Joints, Robot, Shoulder, Wrist};

use crate::common::pose_error;

/// Elaborates `text` (with `scene.arm` importable) and insists on no errors.
fn mission(text: &str) -> Mission {
    let robot = Robot::zju1();
    let loader = MemoryLoader::new().with(
        "dir/scene.arm",
        "block b1 at p(300, 60, 0, 0, 0, -90) size (30, 30, 30)\nlet spot = p(300, 0, 150, 180, 0, 0)\n",
    );
    let loaded = load_source(Path::new("dir/main.arm"), text, &loader, &robot);
    let errors: Vec<String> = loaded
        .diagnostics
        .iter()
        .filter(|d| d.is_error())
        .map(|d| format!("{}: {}", d.code, d.message))
        .collect();
    assert!(errors.is_empty(), "{errors:?}");
    loaded.mission
}

fn moves(m: &Mission) -> Vec<&Move> {
    m.instructions
        .iter()
        .filter_map(|i| match &i.kind {
            InstructionKind::Move(mv) => Some(mv),
            _ => None,
        })
        .collect()
}

fn pose_of(mv: &Move) -> armscript::geometry::Pose {
    match mv.target.target {
        Target::Pose(p) => p,
        Target::Joints(_) => panic!("expected a pose target"),
    }
}

#[test]
fn bare_numbers_in_p_are_mm_and_deg_and_pi_is_180_deg() {
    let m = mission(
        "moveJ p(370, -90, 115, pi, 0, -pi/2)\nmoveJ p(37cm, -90mm, 115, 180deg, 0, -90)\n",
    );
    let expected = pose_from_xyz_euler([370.0, -90.0, 115.0], [PI, 0.0, -PI / 2.0]);
    for mv in moves(&m) {
        let (mm, rad) = pose_error(&pose_of(mv), &expected);
        assert!(mm < 1e-9 && rad < 1e-12);
    }
}

#[test]
fn arithmetic_keeps_units() {
    let m = mission(
        "let h = 2.5cm + 5mm\nlet v = 60mm / 2s\nmoveJ above(p(300, 0, 100, 180, 0, 0), h)\nmoveL p(300, 50, 130, 180, 0, 0) speed v\nmoveL p(300, 0, 130, 180, 0, 0) speed 50% * 80mm/s\n",
    );
    let mv = moves(&m);
    assert!((pose_of(mv[0]).translation.vector.z - 130.0).abs() < 1e-9);
    assert!((mv[1].limits.linear_speed - 30.0).abs() < 1e-9);
    assert!((mv[2].limits.linear_speed - 40.0).abs() < 1e-9);
}

#[test]
fn functions_move_poses_as_documented() {
    let m = mission(
        "let a = p(300, 0, 100, 180, 0, 0)\nmoveJ offset(a, 10, -20, 30)\nmoveJ reltool(a, 0, 0, 10)\nmoveJ fk(j(0, 0, 0, 0, 0, 0))\n",
    );
    let mv = moves(&m);
    let t = pose_of(mv[0]).translation.vector;
    assert!((t.x - 310.0).abs() < 1e-9 && (t.y + 20.0).abs() < 1e-9 && (t.z - 130.0).abs() < 1e-9);
    // The tool points down, so 10 mm along the tool frame's z is 10 mm lower.
    assert!((pose_of(mv[1]).translation.vector.z - 90.0).abs() < 1e-9);
    let zero = Robot::zju1().fk(&Joints::zeros());
    assert!(pose_error(&pose_of(mv[2]), &zero).0 < 1e-9);
}

#[test]
fn top_of_a_block_is_the_cup_pose_on_its_top_face() {
    let m = mission("import \"scene.arm\"\nmoveJ top(b1)\n");
    let expected = pose_from_xyz_euler([300.0, 60.0, 30.0], [PI, 0.0, deg(-90.0)]);
    let (mm, rad) = pose_error(&pose_of(moves(&m)[0]), &expected);
    assert!(mm < 1e-9 && rad < 1e-12, "{mm} {rad}");
    assert_eq!(m.scene.blocks.len(), 1);
}

#[test]
fn settings_apply_to_the_rest_of_their_body_and_options_win() {
    let m = mission(
        "speed joint 50%\nmoveJ j(0, 10, 0, 0, 0, 0)\nrepeat 1 {\n    speed joint 20%\n    moveJ j(0, 20, 0, 0, 0, 0)\n}\nmoveJ j(0, 30, 0, 0, 0, 0)\nmoveJ j(0, 40, 0, 0, 0, 0) speed 90%\nmoveJ j(0, 50, 0, 0, 0, 0) speed 60deg/s\n",
    );
    let speeds: Vec<(f64, Option<f64>)> = moves(&m)
        .iter()
        .map(|mv| (mv.limits.joint_speed, mv.limits.joint_speed_cap))
        .collect();
    assert_eq!(
        speeds[..4],
        [(0.5, None), (0.2, None), (0.5, None), (0.9, None)]
    );
    assert_eq!(speeds[4].0, 1.0);
    assert!((speeds[4].1.unwrap() - deg(60.0)).abs() < 1e-12);
    let defaults = moves(&m)[0].limits;
    assert!((defaults.joint_jerk - deg(2500.0)).abs() < 1e-9);
    assert!(
        (defaults.linear_speed - 100.0).abs() < 1e-12
            && (defaults.linear_accel - 500.0).abs() < 1e-12
    );
}

#[test]
fn procedures_inherit_the_callers_settings_and_see_earlier_names() {
    let m = mission(
        "let base = p(300, 0, 150, 180, 0, 0)\nproc go(dz) {\n    moveL above(base, dz)\n}\nspeed linear 40mm/s\ngo(10mm)\n",
    );
    let mv = moves(&m)[0];
    assert_eq!(mv.kind, MoveKind::Linear);
    assert!((mv.limits.linear_speed - 40.0).abs() < 1e-12);
    assert!((pose_of(mv).translation.vector.z - 160.0).abs() < 1e-9);
    assert_eq!(
        m.instructions[0].calls.len(),
        1,
        "the call site is recorded"
    );
}

#[test]
fn loops_unroll_with_their_variable() {
    let m = mission(
        "for i in 0..3 {\n    moveJ offset(p(300, 0, 150, 180, 0, 0), 40 * i, 0, 0)\n}\nrepeat 2 { wait 1s }\nrepeat 0 { wait 5s }\n",
    );
    let xs: Vec<f64> = moves(&m)
        .iter()
        .map(|mv| pose_of(mv).translation.vector.x)
        .collect();
    assert_eq!(xs.len(), 3);
    for (x, want) in xs.iter().zip([300.0, 340.0, 380.0]) {
        assert!((x - want).abs() < 1e-9);
    }
    let waits = m
        .instructions
        .iter()
        .filter(|i| i.kind == InstructionKind::Wait(1.0))
        .count();
    assert_eq!(waits, 2);
    assert_eq!(m.instructions.len(), 5);
}

#[test]
fn motion_options_are_recorded() {
    let m = mission(
        "home\nmoveJ p(300, 0, 150, 180, 0, 0) via j(0, 20, 20, 0, 0, 0), p(250, 50, 200, 180, 0, 0) conf(right, up, noflip) in 3s fly\nsuction on\nmoveL p(300, 0, 100, 180, 0, 0) accel 50%\n",
    );
    let mv = moves(&m);
    assert_eq!(mv[0].target.target, Target::Joints(Joints::zeros()));
    assert_eq!(mv[1].via.len(), 2);
    let (branch, _) = mv[1].conf.unwrap();
    assert_eq!(
        (branch.shoulder, branch.elbow, branch.wrist),
        (Shoulder::Right, Elbow::Up, Wrist::NoFlip)
    );
    assert!((mv[1].duration.unwrap().0 - 3.0).abs() < 1e-12);
    assert!(mv[1].fly.is_some());
    assert!((mv[2].limits.linear_accel - 250.0).abs() < 1e-12);
}

#[test]
fn imports_are_relative_to_the_importing_file_and_bring_names_and_scene() {
    let m = mission("import \"./scene.arm\"\nimport \"../dir/scene.arm\"\nmoveJ spot\n");
    assert_eq!(
        m.scene.blocks.len(),
        1,
        "the same file imported twice is loaded once"
    );
    assert!((pose_of(moves(&m)[0]).translation.vector.z - 150.0).abs() < 1e-9);
}

#[test]
fn scene_statements_fill_the_scene() {
    let m = mission(
        "table z 5\nobstacle pond box (329, -189, 25) size (110, 230, 50)\nblock b1 at p(300, 60, 0, 0, 0, -90) size (30, 30, 30)\nblock b2 at p(300, 130, 0, 0, 0, -90) size (3cm, 30, 30)\nexpect b2 on b1\nexpect b1 at p(-20, 300, 0, 0, 0, -90) within 2deg, 1mm\n",
    );
    let s = &m.scene;
    assert!((s.table.unwrap().0 - 5.0).abs() < 1e-12);
    assert_eq!(s.obstacles[0].name, "pond");
    assert!((s.obstacles[0].size.y - 230.0).abs() < 1e-12);
    assert!((s.blocks[1].size.x - 30.0).abs() < 1e-12);
    assert_eq!(s.expects.len(), 2);
    assert!(
        (s.expects[0].tolerance_mm - 3.0).abs() < 1e-12,
        "default tolerance"
    );
    assert!((s.expects[1].tolerance_mm - 1.0).abs() < 1e-12);
    assert!((s.expects[1].tolerance_rad - deg(2.0)).abs() < 1e-12);
}

#[test]
fn a_tool_setting_changes_what_fk_gives() {
    let m = mission("tool p(0, 0, 40, 0, 0, 0)\nmoveJ fk(j(0, 0, 0, 0, 0, 0))\n");
    let mv = moves(&m)[0];
    let flange = Robot::zju1().fk(&Joints::zeros());
    let expected = flange * nalgebra::Translation3::new(0.0, 0.0, 40.0);
    assert!(pose_error(&pose_of(mv), &expected).0 < 1e-9);
    assert!((mv.tool.translation.vector.z - 40.0).abs() < 1e-12);
}

#[test]
fn the_from_start_state_is_an_expression() {
    let robot = Robot::zju1();
    let v = armscript::lang::evaluate("j(0, 30, -60, 0, 0, 10)", &robot).unwrap();
    assert_eq!(v.to_string(), "j(0, 30, -60, 0, 0, 10)");
    let err = armscript::lang::evaluate("j(0, 30)", &robot).unwrap_err();
    assert!(err.contains("takes 6 values"), "{err}");
}

#[test]
fn imports_nest_at_most_the_documented_depth() {
    let robot = Robot::zju1();
    let chain = |files: usize| {
        let mut loader = armscript::lang::MemoryLoader::new();
        for k in 0..files {
            let next = if k + 1 < files {
                format!("import \"f{}.arm\"\n", k + 1)
            } else {
                String::new()
            };
            loader = loader.with(format!("f{k}.arm"), format!("{next}let p{k} = 1\n"));
        }
        armscript::lang::load_source(
            Path::new("main.arm"),
            "import \"f0.arm\"\n",
            &loader,
            &robot,
        )
    };
    let depth = armscript::lang::elaborate::MAX_IMPORT_DEPTH;
    let fine = chain(depth);
    assert!(!fine.diagnostics.has_errors(), "{:?}", fine.diagnostics);
    let deep = chain(depth + 40);
    let found: Vec<_> = deep.diagnostics.iter().collect();
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].code, armscript::diagnostic::Code::TooLarge);
    assert!(
        found[0].message.contains("imports nest more than 64"),
        "{}",
        found[0].message
    );
}

#[test]
fn a_mission_past_its_source_size_is_refused_before_it_is_parsed() {
    use armscript::lang::elaborate::MAX_SOURCE_BYTES;
    let robot = Robot::zju1();
    let lines = |n: usize| format!("home\n{}", "wait 0s\n".repeat(n));
    // Just within the bound, in one file: no error.
    let fits = lines((MAX_SOURCE_BYTES - 5) / 8);
    let loader = armscript::lang::MemoryLoader::new();
    let fine = armscript::lang::load_source(Path::new("main.arm"), &fits, &loader, &robot);
    assert!(!fine.diagnostics.has_errors(), "{:?}", fine.diagnostics);
    // Past it, in one file, or in all files together: one error, at the file that crosses it.
    let over = lines(MAX_SOURCE_BYTES / 8);
    let one = armscript::lang::load_source(Path::new("main.arm"), &over, &loader, &robot);
    let half = lines(MAX_SOURCE_BYTES / 16);
    let loader = armscript::lang::MemoryLoader::new().with("half.arm", half.clone());
    let two = armscript::lang::load_source(
        Path::new("main.arm"),
        &format!("import \"half.arm\"\n{half}"),
        &loader,
        &robot,
    );
    // The import is read after its importer: it is the one that crosses the bound.
    for (loaded, file) in [(&one, "main.arm"), (&two, "half.arm")] {
        let found: Vec<_> = loaded.diagnostics.iter().collect();
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].code, armscript::diagnostic::Code::TooLarge);
        assert!(found[0].message.contains(file), "{}", found[0].message);
        assert_eq!(
            loaded.sources.location(found[0].primary.span).to_string(),
            format!("{file}:1:1")
        );
    }
    assert!(one.mission.instructions.is_empty());
}

#[test]
fn a_mission_past_its_motion_count_is_refused_at_the_motion_past_it() {
    use armscript::lang::elaborate::MAX_MOTIONS;
    let robot = Robot::zju1();
    let loader = armscript::lang::MemoryLoader::new();
    let script = |n: usize| format!("repeat {n} {{\n    moveJ j(0, 10, 0, 0, 0, 0)\n}}\nhome\n");
    let fine = armscript::lang::load_source(
        Path::new("main.arm"),
        &script(MAX_MOTIONS - 1),
        &loader,
        &robot,
    );
    assert!(!fine.diagnostics.has_errors(), "{:?}", fine.diagnostics);
    let over =
        armscript::lang::load_source(Path::new("main.arm"), &script(MAX_MOTIONS), &loader, &robot);
    let found: Vec<_> = over.diagnostics.iter().collect();
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].code, armscript::diagnostic::Code::TooLarge);
    assert!(
        found[0].message.contains("past 100000 motions"),
        "{}",
        found[0].message
    );
    // The `home` after the loop is the one past the bound.
    assert_eq!(
        over.sources.location(found[0].primary.span).to_string(),
        "main.arm:4:1"
    );
    assert_eq!(over.mission.instructions.len(), MAX_MOTIONS);
}
