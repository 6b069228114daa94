//! `arm check FILE...`: elaborate, check, plan and densely check task scripts; print the
//! diagnostics and a summary with the mission's duration and its nearest approach.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use super::Failure;
use super::output::{OutputFormat, plural, print, print_json, stdout_style};
use crate::diagnostic::Diagnostic;
use crate::diagnostic::render::{render, to_json};
use crate::lang::mission::Mission;
use crate::pipeline;
use crate::plan::trajectory::Trajectory;
use crate::robot::{Joints, Robot};
use crate::source::SourceMap;
use crate::state::ArmState;
use crate::verify::{Clearance, Report};

/// Arguments of `arm check`.
#[derive(Debug, Args)]
pub(crate) struct CheckArgs {
    /// Task scripts (`.arm`) to check.
    #[arg(required = true, value_name = "FILE")]
    files: Vec<PathBuf>,
    #[command(flatten)]
    output: OutputFormat,
    /// The joint state the mission starts from (default: the zero position), in degrees,
    /// e.g. "j(0, 30, 60, 0, -30, 0)".
    #[arg(long, value_name = "JOINTS", allow_hyphen_values = true)]
    from: Option<String>,
}

/// One file's result.
pub(crate) struct FileResult {
    /// The script, as given.
    pub(crate) path: PathBuf,
    pub(crate) sources: SourceMap,
    /// Errors and warnings, in source order.
    pub(crate) diagnostics: Vec<Diagnostic>,
    pub(crate) motions: usize,
    /// Findings left out because their place already had enough.
    pub(crate) suppressed: usize,
    pub(crate) mission: Mission,
    /// The plan, when the script elaborated and passed the static checks.
    pub(crate) trajectory: Option<Trajectory>,
    /// The dense checks of the plan.
    pub(crate) report: Option<Report>,
}

pub(crate) fn run(args: &CheckArgs) -> Result<(), Failure> {
    let robot = Robot::zju1();
    let start = start_or_zero(args.from.as_deref(), &robot)?;
    let mut results = Vec::new();
    let mut unreadable: Vec<(String, String)> = Vec::new();
    for path in &args.files {
        match check_file(path, &robot, &start) {
            Ok(result) => results.push(result),
            Err(e) => {
                let why = super::io_reason(&e);
                eprintln!("error: cannot read {}: {why}", path.display());
                unreadable.push((path.display().to_string(), why));
            }
        }
    }
    let errors: usize = results.iter().map(FileResult::errors).sum();
    if args.output.json() {
        print_json(&json_report(&results, &unreadable))?;
    } else {
        print(&text_report(&args.files, &results, &unreadable))?;
    }
    if !unreadable.is_empty() {
        Err(Failure::Usage)
    } else if errors > 0 {
        Err(Failure::Negative)
    } else {
        Ok(())
    }
}

/// Elaborates one script and, when that found no error, checks, plans and densely checks it.
pub(crate) fn check_file(
    path: &std::path::Path,
    robot: &Robot,
    start: &Joints,
) -> std::io::Result<FileResult> {
    let loaded = crate::lang::load(path, &super::FsLoader, robot)?;
    let state = ArmState::new(&loaded.mission.scene, *start);
    let outcome = pipeline::run_loaded(&loaded, robot, &state);
    let all = outcome.diagnostics;
    let (trajectory, report) = (outcome.trajectory, outcome.report);
    let suppressed = all.suppressed();
    let diagnostics = all.sorted().into_iter().cloned().collect();
    Ok(FileResult {
        path: path.to_path_buf(),
        sources: loaded.sources,
        diagnostics,
        motions: loaded.mission.motion_count(),
        suppressed,
        mission: loaded.mission,
        trajectory,
        report,
    })
}

impl FileResult {
    pub(crate) fn errors(&self) -> usize {
        self.diagnostics.iter().filter(|d| d.is_error()).count()
    }

    pub(crate) fn warnings(&self) -> usize {
        self.diagnostics.len() - self.errors()
    }

    /// The 1-based source line of a statement.
    pub(crate) fn line_of(&self, span: crate::source::Span) -> usize {
        self.sources.location(span).line
    }

    /// The source line of the statement segment `k` of the plan comes from (0 if none).
    pub(crate) fn segment_line(&self, k: usize) -> usize {
        let instruction = (self.trajectory.as_ref())
            .and_then(|t| t.segments.get(k))
            .and_then(|seg| self.mission.instructions.get(seg.instruction));
        instruction.map_or(0, |i| self.line_of(i.span))
    }

    /// The nearest approach of the whole mission.
    pub(crate) fn clearance(&self) -> Option<&Clearance> {
        self.report.as_ref()?.min_clearance.as_ref()
    }
}

/// The summed duration of every file, when every file was planned.
fn total_duration(results: &[FileResult]) -> Option<f64> {
    // Nothing planned is no duration (a sum of none would be `-0.0`).
    if results.is_empty() {
        return None;
    }
    let each = results.iter();
    let total: Option<f64> = each
        .map(|r| r.trajectory.as_ref().map(Trajectory::duration))
        .sum();
    total.map(|d| d + 0.0)
}

/// The nearest approach over every file.
fn nearest(results: &[FileResult]) -> Option<&Clearance> {
    results
        .iter()
        .filter_map(FileResult::clearance)
        .min_by(|a, b| a.mm.total_cmp(&b.mm))
}

/// The `--format json` object.
fn json_report(results: &[FileResult], unreadable: &[(String, String)]) -> serde_json::Value {
    let mut list: Vec<serde_json::Value> = results
        .iter()
        .flat_map(|r| {
            r.diagnostics
                .iter()
                .map(|d| serde_json::to_value(to_json(d, &r.sources)).unwrap_or_default())
        })
        .collect();
    for (file, why) in unreadable {
        list.push(io_diagnostic(file, why));
    }
    let errors: usize = results.iter().map(FileResult::errors).sum();
    json!({
        "ok": errors == 0 && unreadable.is_empty(),
        "motions": results.iter().map(|r| r.motions).sum::<usize>(),
        "errors": errors + unreadable.len(),
        "warnings": results.iter().map(FileResult::warnings).sum::<usize>(),
        "duration_s": total_duration(results),
        "min_clearance_mm": nearest(results).map(|c| c.mm),
        "diagnostics": list,
    })
}

/// The JSON diagnostic for a script that cannot be read (`arm::io`).
pub(crate) fn io_diagnostic(file: &str, why: &str) -> serde_json::Value {
    json!({
        "severity": "error",
        "code": "arm::io",
        "message": format!("cannot read {file}: {why}"),
        "file": file,
        "line": 1,
        "column": 1,
        "help": "check the path and that the file can be read",
        "calls": [],
        "chain": [],
        "more": 0,
        "labels": [],
    })
}

/// The drawn diagnostics and the summary line.
fn text_report(
    files: &[PathBuf],
    results: &[FileResult],
    unreadable: &[(String, String)],
) -> String {
    let style = stdout_style();
    let mut text = String::new();
    for r in results {
        let refs: Vec<&Diagnostic> = r.diagnostics.iter().collect();
        text.push_str(&render(&refs, &r.sources, style, 100));
    }
    let suppressed: usize = results.iter().map(|r| r.suppressed).sum();
    if suppressed > 0 {
        let _ = writeln!(
            text,
            "({suppressed} more findings at places already reported are not shown)"
        );
    }
    if !results.is_empty() {
        // Several files: each one's line first, then the total.
        if files.len() > 1 {
            for r in results {
                text.push_str(&summary_line(
                    std::slice::from_ref(&r.path),
                    std::slice::from_ref(r),
                ));
                text.push('\n');
            }
        }
        text.push_str(&summary_line(files, results));
        if !unreadable.is_empty() {
            let _ = write!(
                text,
                "; {} could not be read",
                plural(unreadable.len(), "file")
            );
        }
        text.push('\n');
    }
    text
}

/// The summary of `results` (of `files`): verdict, motions, warnings, and when there is no
/// error the duration and the nearest approach.
fn summary_line(files: &[PathBuf], results: &[FileResult]) -> String {
    let errors = results.iter().map(FileResult::errors).sum();
    let warnings = results.iter().map(FileResult::warnings).sum();
    let motions = results.iter().map(|r| r.motions).sum();
    let mut text = summary(files, results.len(), motions, errors, warnings);
    if errors == 0 {
        if let Some(duration) = total_duration(results) {
            let _ = write!(text, ", {duration:.2} s");
        }
        if let Some(c) = nearest(results) {
            let _ = write!(text, ", {}", clearance_words(c));
        }
    }
    text
}

/// `min clearance 21.4 mm (block `b1` to `pond`)`.
pub(crate) fn clearance_words(c: &Clearance) -> String {
    format!(
        "min clearance {:.1} mm ({} to {})",
        c.mm, c.between.0, c.between.1
    )
}

/// `scripts/lab5_stack.arm: ok, 22 motions, 1 warning`.
fn summary(
    files: &[PathBuf],
    checked: usize,
    motions: usize,
    errors: usize,
    warnings: usize,
) -> String {
    let what = match files {
        [one] => one.display().to_string(),
        _ => plural(checked, "file"),
    };
    let verdict = if errors == 0 && checked == files.len() {
        "ok".to_string()
    } else if errors == 0 {
        "no errors".to_string()
    } else {
        plural(errors, "error")
    };
    let mut parts = vec![verdict, plural(motions, "motion")];
    if warnings > 0 {
        parts.push(plural(warnings, "warning"));
    }
    format!("{what}: {}", parts.join(", "))
}

/// The `--from` joint state, or the zero position without one.
pub(crate) fn start_or_zero(from: Option<&str>, robot: &Robot) -> Result<Joints, Failure> {
    from.map_or(Ok(Joints::zeros()), |text| start_state(text, robot))
}

/// The `--from` joint state: a `j(...)` expression within the limits.
fn start_state(text: &str, robot: &Robot) -> Result<Joints, Failure> {
    let fail = |message: String| {
        eprintln!("error: --from {text:?}: {message}");
        Failure::Usage
    };
    match crate::lang::evaluate(text, robot) {
        Ok(crate::lang::value::Value::Joints(q)) => {
            if let Some((i, value, limit)) = robot.first_limit_violation(&q) {
                return Err(fail(format!(
                    "joint {} = {} deg is beyond its limit of {} deg",
                    i + 1,
                    crate::diagnostic::short(value.to_degrees()),
                    crate::diagnostic::short(limit.to_degrees())
                )));
            }
            Ok(q)
        }
        Ok(other) => Err(fail(format!(
            "expected joints such as \"j(0, 30, 60, 0, -30, 0)\", found {}",
            other.kind()
        ))),
        Err(message) => Err(fail(format!(
            "{message}; write joints as \"j(q1, q2, q3, q4, q5, q6)\" in degrees"
        ))),
    }
}
