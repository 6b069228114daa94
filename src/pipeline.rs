//! The whole check of an elaborated mission: static checks, the plan, the dense checks. What
//! `arm check` and `arm plan` run, and later the executor before it moves anything.

use crate::check::check;
use crate::diagnostic::Diagnostics;
use crate::lang::Loaded;
use crate::lang::mission::Mission;
use crate::plan::{plan, trajectory::Trajectory};
use crate::robot::{Joints, Robot};
use crate::verify::{Report, verify};

/// Everything known about a mission after checking it.
#[derive(Debug)]
pub struct Outcome {
    /// Every finding of every stage.
    pub diagnostics: Diagnostics,
    /// The plan, when the static checks passed and it could be made.
    pub trajectory: Option<Trajectory>,
    /// The dense checks of the plan.
    pub report: Option<Report>,
}

impl Outcome {
    /// Whether the mission may run: a plan, and no error anywhere.
    pub fn ok(&self) -> bool {
        self.trajectory.is_some() && !self.diagnostics.has_errors()
    }
}

/// Checks `mission` statically, plans it, and checks the plan densely. A stage runs only when
/// the ones before it found no error (a plan of a broken mission would say nothing true).
pub fn run(mission: &Mission, robot: &Robot, start: &Joints) -> Outcome {
    let checked = check(mission, robot, start);
    let mut diagnostics = checked.diagnostics.clone();
    let steps = match checked.complete_steps() {
        Some(steps) if !diagnostics.has_errors() => steps,
        _ => {
            return Outcome {
                diagnostics,
                trajectory: None,
                report: None,
            };
        }
    };
    let trajectory = match plan(mission, &steps, robot, start) {
        Ok(t) => t,
        Err(found) => {
            diagnostics.extend(found);
            return Outcome {
                diagnostics,
                trajectory: None,
                report: None,
            };
        }
    };
    let report = verify(&trajectory, mission, robot);
    diagnostics.extend(report.diagnostics.clone());
    Outcome {
        diagnostics,
        trajectory: Some(trajectory),
        report: Some(report),
    }
}

/// What `arm check` runs on an elaborated script: when elaboration found errors, the static
/// checks only (statements with errors are missing from the mission, so a plan of it would say
/// nothing true, but more findings help); otherwise [`run`]. The outcome's diagnostics include
/// the elaboration's.
pub fn run_loaded(loaded: &Loaded, robot: &Robot, start: &Joints) -> Outcome {
    let mut diagnostics = loaded.diagnostics.clone();
    if diagnostics.has_errors() {
        diagnostics.extend(check(&loaded.mission, robot, start).diagnostics);
        return Outcome {
            diagnostics,
            trajectory: None,
            report: None,
        };
    }
    let outcome = run(&loaded.mission, robot, start);
    diagnostics.extend(outcome.diagnostics);
    Outcome {
        diagnostics,
        ..outcome
    }
}
