//! The whole check of an elaborated mission: static checks, the plan, the dense checks. What
//! `arm check` and `arm plan` run, and the executor before it moves anything.
//!
//! It starts from an [`ArmState`] and, when there is a plan, gives the state it ends in: the
//! last joint state of the plan, the suction as the last switch left it, the blocks where the
//! mission leaves them, and the tool of the last motion. Every `expect` of the scene is
//! evaluated on that world.

use crate::check::check;
use crate::diagnostic::{Code, Diagnostic, Diagnostics};
use crate::lang::Loaded;
use crate::lang::mission::Mission;
use crate::plan::plan;
use crate::plan::trajectory::{EventKind, Trajectory};
use crate::robot::Robot;
use crate::state::ArmState;
use crate::verify::{Report, verify};
use crate::world::{World, expect};

/// Everything known about a mission after checking it.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Every finding of every stage.
    pub diagnostics: Diagnostics,
    /// The plan, when the static checks passed and it could be made.
    pub trajectory: Option<Trajectory>,
    /// The dense checks of the plan.
    pub report: Option<Report>,
    /// The state the plan ends in, when there is a plan.
    pub end: Option<ArmState>,
}

impl Outcome {
    /// Whether the mission may run: a plan, and no error anywhere.
    pub fn ok(&self) -> bool {
        self.trajectory.is_some() && !self.diagnostics.has_errors()
    }

    fn refused(diagnostics: Diagnostics) -> Outcome {
        Outcome {
            diagnostics,
            trajectory: None,
            report: None,
            end: None,
        }
    }
}

/// Checks `mission` statically, plans it, and checks the plan densely, from `start`. A stage
/// runs only when the ones before it found no error (a plan of a broken mission would say
/// nothing true).
pub fn run(mission: &Mission, robot: &Robot, start: &ArmState) -> Outcome {
    let checked = check(mission, robot, start);
    let mut diagnostics = checked.diagnostics.clone();
    let steps = match checked.complete_steps() {
        Some(steps) if !diagnostics.has_errors() => steps,
        _ => return Outcome::refused(diagnostics),
    };
    let trajectory = match plan(mission, &steps, robot, start) {
        Ok(t) => t,
        Err(found) => {
            diagnostics.extend(found);
            return Outcome::refused(diagnostics);
        }
    };
    let report = verify(&trajectory, mission, robot, start);
    diagnostics.extend(report.diagnostics.clone());
    let end = end_state(&trajectory, &report, start);
    diagnostics.extend_from(unmet_expects(mission, &end.world));
    Outcome {
        diagnostics,
        trajectory: Some(trajectory),
        report: Some(report),
        end: Some(end),
    }
}

/// What `arm check` runs on an elaborated script: when elaboration found errors, the static
/// checks only (statements with errors are missing from the mission, so a plan of it would say
/// nothing true, but more findings help); otherwise [`run`]. The outcome's diagnostics include
/// the elaboration's.
pub fn run_loaded(loaded: &Loaded, robot: &Robot, start: &ArmState) -> Outcome {
    let mut diagnostics = loaded.diagnostics.clone();
    if diagnostics.has_errors() {
        diagnostics.extend(check(&loaded.mission, robot, start).diagnostics);
        return Outcome::refused(diagnostics);
    }
    let outcome = run(&loaded.mission, robot, start);
    diagnostics.extend(outcome.diagnostics);
    Outcome {
        diagnostics,
        ..outcome
    }
}

/// The state `trajectory` leaves the arm in: its last joints, the suction as its last switch
/// left it, the world as the dense check followed it, and the tool of the last segment.
fn end_state(trajectory: &Trajectory, report: &Report, start: &ArmState) -> ArmState {
    let suction = (trajectory.events.iter().rev())
        .find_map(|e| match e.kind {
            EventKind::Suction(on) => Some(on),
            EventKind::Log(_) => None,
        })
        .unwrap_or(start.suction);
    ArmState {
        joints: trajectory.sample(trajectory.duration()).state.q,
        suction,
        world: report.world.clone().unwrap_or_else(|| start.world.clone()),
        tool: trajectory.segments.last().map_or(start.tool, |s| s.tool),
    }
}

/// An error for every `expect` of the mission's scene that `world` does not meet.
fn unmet_expects<'m>(
    mission: &'m Mission,
    world: &'m World,
) -> impl Iterator<Item = Diagnostic> + 'm {
    mission.scene.expects.iter().filter_map(move |e| {
        let verdict = expect::evaluate(e, world);
        (!verdict.ok).then(|| {
            let fix = if verdict.miss_mm.is_finite() {
                "move where the block is set down, or change the expectation"
            } else {
                "switch the suction off where the block is to end"
            };
            Diagnostic::error(
                Code::Expect,
                e.span,
                format!(
                    "{} does not hold at the end of the mission",
                    verdict.expected
                ),
            )
            .label("not met")
            .help(format!("{}: {fix}", verdict.detail))
        })
    })
}
