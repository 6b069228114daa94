//! The arm's state: where its joints are, whether the suction is on, the world it acts in
//! (where every block is, which one the cup holds) and the tool in use.
//!
//! It is the value that flows through the pipeline: [`crate::pipeline::run`] checks and plans
//! a mission from a start state and returns the state the mission ends in. `arm check` starts
//! from the zero position and the scene as declared; the executor starts from what the arm
//! reports; the REPL continues from where the last statement left the arm.

use nalgebra::Isometry3;

use crate::lang::mission::Scene;
use crate::robot::Joints;
use crate::world::World;

/// Everything about the arm that a mission starts from and leaves behind.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmState {
    /// Joint positions, rad.
    pub joints: Joints,
    /// Whether the suction is switched on.
    pub suction: bool,
    /// The blocks, and the one the cup holds.
    pub world: World,
    /// The tool point relative to the flange (the `tool` setting in effect).
    pub tool: Isometry3<f64>,
}

impl ArmState {
    /// The arm at rest at `joints`, the suction off, no tool offset, in the world as `scene`
    /// declares it.
    pub fn new(scene: &Scene, joints: Joints) -> ArmState {
        ArmState {
            joints,
            suction: false,
            world: World::new(scene),
            tool: Isometry3::identity(),
        }
    }
}
