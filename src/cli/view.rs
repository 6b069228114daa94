//! `--view OUT.html` of `arm plan` and `arm run`: the 3D view of the plan, or of the run as
//! the arm measured it, written as one self-contained HTML page (`src/view/`).

use std::fs::File;
use std::io::Write as _;
use std::path::Path;

use super::Failure;
use super::check::FileResult;
use crate::diagnostic::Diagnostic;
use crate::exec::run::Ran;
use crate::lang::Loaded;
use crate::plan::trajectory::Trajectory;
use crate::robot::{Joints, Robot};
use crate::state::ArmState;
use crate::view::{self, Script, page};

/// Refuses a `--view` path that is not named `.html` (or `.htm`): a usage error.
pub(crate) fn check_name(path: &Path) -> Result<(), Failure> {
    let html = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("html") || e.eq_ignore_ascii_case("htm"));
    if html {
        Ok(())
    } else {
        eprintln!(
            "error: --view {}: the view is written as an HTML page; name the file `.html`",
            path.display()
        );
        Err(Failure::Usage)
    }
}

/// Writes `page` to `path`, or says why it cannot (a usage error, exit 2).
pub(crate) fn write(path: &Path, page: &str) -> Result<(), Failure> {
    std::fs::write(path, page).map_err(|e| cannot_write(path, &e))
}

/// Writes `page` to `file`, opened at `path` before the run.
pub(crate) fn write_open(mut file: File, path: &Path, page: &str) -> Result<(), Failure> {
    file.write_all(page.as_bytes())
        .and_then(|()| file.flush())
        .map_err(|e| cannot_write(path, &e))
}

/// Says that the view could not be written.
pub(crate) fn cannot_write(path: &Path, e: &std::io::Error) -> Failure {
    let why = if e.kind() == std::io::ErrorKind::NotFound {
        "its folder does not exist".to_string()
    } else {
        super::io_reason(e)
    };
    eprintln!("error: cannot write the view {}: {why}", path.display());
    Failure::Usage
}

/// The page of `arm plan`'s trajectory, planned from `start`.
pub(crate) fn of_plan(
    result: &FileResult,
    trajectory: &Trajectory,
    robot: &Robot,
    start: &Joints,
) -> String {
    let start = ArmState::new(&result.mission.scene, *start);
    let diagnostics: Vec<&Diagnostic> = result.diagnostics.iter().collect();
    let script = Script {
        title: result.path.display().to_string(),
        robot,
        mission: &result.mission,
        sources: &result.sources,
        diagnostics: &diagnostics,
        start: &start,
    };
    page::html(&view::of_plan(&script, trajectory))
}

/// The page of a run, from what the arm measured; none when there was no plan to run.
pub(crate) fn of_run(file: &Path, loaded: &Loaded, ran: &Ran, robot: &Robot) -> Option<String> {
    let trajectory = ran.outcome.trajectory.as_ref()?;
    let diagnostics = ran.outcome.diagnostics.sorted();
    let script = Script {
        title: file.display().to_string(),
        robot,
        mission: &loaded.mission,
        sources: &loaded.sources,
        diagnostics: &diagnostics,
        start: &ran.start,
    };
    let view = view::run::of_run(&script, trajectory, &ran.setpoints, &ran.streamed);
    Some(page::html(&view))
}
