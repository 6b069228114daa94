//! The arm's state through the pipeline: a mission's end state is where its plan leaves the
//! arm and the blocks, and a mission run from the end state of another continues it exactly.

use std::path::Path;

use armscript::lang::{Loaded, MemoryLoader, load_source};
use armscript::pipeline::{Outcome, run};
use armscript::robot::{Joints, Robot};
use armscript::state::ArmState;

/// `text` elaborated as if it were `scripts/part.arm`, with the lab scene to import.
fn loaded(text: &str) -> Loaded {
    let robot = Robot::zju1();
    let scene = std::fs::read_to_string("scripts/lab5_scene.arm").expect("the lab scene");
    let loader = MemoryLoader::new().with("scripts/lab5_scene.arm", scene);
    let loaded = load_source(Path::new("scripts/part.arm"), text, &loader, &robot);
    assert!(
        !loaded.diagnostics.has_errors(),
        "{text}\n{:?}",
        loaded.diagnostics
    );
    loaded
}

fn ran(loaded: &Loaded, start: &ArmState) -> Outcome {
    let outcome = run(&loaded.mission, &Robot::zju1(), start);
    assert!(outcome.ok(), "{:?}", outcome.diagnostics);
    outcome
}

const PICK: &str = r#"import "lab5_scene.arm"
moveJ above(top(b1), 50mm)
moveL top(b1) speed 30mm/s
suction on
wait 300ms
moveL above(top(b1), 50mm)
"#;

const PLACE: &str = r#"import "lab5_scene.arm"
moveJ above(target, 60mm)
moveL target speed 30mm/s
suction off
wait 300ms
moveL above(target, 60mm)
home
"#;

#[test]
fn the_end_state_is_where_the_plan_leaves_the_arm_and_the_blocks() {
    let pick = loaded(PICK);
    let start = ArmState::new(&pick.mission.scene, Joints::zeros());
    let outcome = ran(&pick, &start);
    let end = outcome.end.expect("an end state");
    let trajectory = outcome.trajectory.expect("a plan");
    let robot = Robot::zju1();
    assert_eq!(end.joints, trajectory.sample(trajectory.duration()).state.q);
    assert!(end.suction);
    let held = end.world.held.expect("the cup holds b1");
    assert_eq!(end.world.blocks[held.block].name, "b1");
    // b1 hangs under the cup, 50 mm above where it stood.
    let cup = robot.fk(&end.joints).translation.vector;
    let b1 = end.world.blocks[held.block].pose.translation.vector;
    assert!((b1.z - 50.0).abs() < 1e-6, "{b1}");
    assert!((cup.z - b1.z - 30.0).abs() < 1e-6, "{cup} {b1}");
    // The start state is not changed by running from it.
    assert!(start.world.held.is_none());
}

#[test]
fn a_mission_continued_from_an_end_state_ends_as_the_whole_mission_does() {
    let pick = loaded(PICK);
    let place = loaded(PLACE);
    let whole_text = format!(
        "{PICK}{}",
        PLACE.replacen("import \"lab5_scene.arm\"\n", "", 1)
    );
    let whole = loaded(&whole_text);
    let zero = ArmState::new(&whole.mission.scene, Joints::zeros());
    let whole_end = ran(&whole, &zero).end.expect("an end state");
    let halfway = ran(&pick, &zero).end.expect("an end state");
    let chained = ran(&place, &halfway).end.expect("an end state");
    assert!(!chained.suction && chained.world.held.is_none());
    assert!((chained.joints - whole_end.joints).amax() < 1e-12);
    for (a, b) in chained.world.blocks.iter().zip(&whole_end.world.blocks) {
        let d = (a.pose.translation.vector - b.pose.translation.vector).norm();
        assert!(d < 1e-9, "{}: {d} mm apart", a.name);
    }
    // And b1 is where the place statements put it, on the table under `target`.
    let b1 = &chained.world.blocks[0];
    assert_eq!(b1.name, "b1");
    let at = b1.pose.translation.vector;
    assert!((at.x + 20.0).abs() < 1e-6 && (at.y - 300.0).abs() < 1e-6 && at.z.abs() < 1e-6);
    // Placing from the zero state instead, with nothing in the cup, leaves b1 where it stands.
    let unheld = ran(&place, &zero).end.expect("an end state");
    assert_eq!(unheld.world.blocks[0].pose, zero.world.blocks[0].pose);
}
