//! Static checks on a mission, before any trajectory exists: every target resolved to a joint
//! state within limits (and on the requested or required branch), `fly` only where the arm can
//! fly through, `suction on` only where a block can be taken, and a scene whose blocks stand
//! where blocks can stand.
//!
//! Pure: the mission and robot in, diagnostics and the resolved joint states out.

mod fly;
mod reach;
mod resolve;
mod scene;

use crate::diagnostic::Diagnostics;
use crate::lang::mission::Mission;
use crate::robot::{Branch, Joints, Robot};
use crate::state::ArmState;

/// A motion with its joint states.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedMove {
    /// Where it starts.
    pub start: Joints,
    /// The via points, solved in order.
    pub via: Vec<Joints>,
    /// Where it ends.
    pub end: Joints,
    /// For a line: the branch it starts on and must keep.
    pub branch: Option<Branch>,
}

/// One instruction with what the checker resolved for it.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// A motion.
    Move(ResolvedMove),
    /// Suction on or off.
    Suction(bool),
    /// Hold still, seconds.
    Wait(f64),
    /// A log line.
    Log(String),
}

/// The result of checking a mission.
#[derive(Clone, Debug)]
pub struct Checked {
    /// Errors and warnings.
    pub diagnostics: Diagnostics,
    /// One entry per mission instruction: `None` where it could not be resolved.
    pub steps: Vec<Option<Step>>,
}

impl Checked {
    /// The steps, when every instruction was resolved.
    pub fn complete_steps(&self) -> Option<Vec<&Step>> {
        self.steps.iter().map(Option::as_ref).collect()
    }
}

/// The checks of a scene on its own (blocks standing on something and inside nothing): what
/// a REPL asks of a declaration when it is typed, before any motion.
pub fn check_scene(scene: &crate::lang::mission::Scene, robot: &Robot) -> Diagnostics {
    let mut diagnostics = Diagnostics::new();
    scene::check(scene, robot, &mut diagnostics);
    diagnostics
}

/// Checks `mission` for `robot`, starting from the arm's state `start`.
pub fn check(mission: &Mission, robot: &Robot, start: &ArmState) -> Checked {
    let mut diagnostics = Diagnostics::new();
    scene::check(&mission.scene, robot, &mut diagnostics);
    fly::check(mission, &mut diagnostics);
    let steps = resolve::resolve(mission, robot, start, &mut diagnostics);
    Checked { diagnostics, steps }
}
