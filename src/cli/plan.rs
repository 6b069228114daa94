//! `arm plan FILE`: the planned trajectory of a task script as a table of segments, JSON, a CSV
//! of samples and an SVG plot.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;

use super::check::{FileResult, check_file, clearance_words, start_or_zero};
use super::output::{OutputFormat, plural, print, print_json, stdout_style};
use super::{Failure, samples};
use crate::diagnostic::render::{render, to_json};
use crate::diagnostic::{Diagnostic, Site};
use crate::lang::mission::InstructionKind;
use crate::plan::trajectory::Trajectory;
use crate::robot::Robot;
use crate::verify::{Peaks, Report};

/// Highest `--rate` accepted, Hz: beyond it the file would grow without showing more.
const MAX_RATE: f64 = 100_000.0;

/// Arguments of `arm plan`.
#[derive(Debug, Args)]
pub(crate) struct PlanArgs {
    /// The task script (`.arm`) to plan.
    #[arg(value_name = "FILE")]
    file: PathBuf,
    #[command(flatten)]
    output: OutputFormat,
    /// Write the trajectory sampled at `--rate` to this CSV file: t, q1..q6 (deg), qd1..qd6
    /// (deg/s), qdd1..qdd6 (deg/s^2), x, y, z (mm), rx, ry, rz (deg), suction (0/1), line.
    #[arg(long, value_name = "OUT")]
    csv: Option<PathBuf>,
    /// Samples per second in the CSV file.
    #[arg(long, value_name = "HZ", default_value_t = 1000.0, value_parser = rate, requires = "csv")]
    rate: f64,
    /// Draw joint positions, velocities and accelerations with their limits to this SVG file.
    #[arg(long, value_name = "OUT.svg")]
    plot: Option<PathBuf>,
    /// Write a 3D view of the plan to this HTML file: the arm, the scene and the blocks moving
    /// along the trajectory, with the findings of the check; one page that any browser opens
    /// offline.
    #[arg(long, value_name = "OUT.html")]
    view: Option<PathBuf>,
    /// The joint state the mission starts from (default: the zero position), in degrees,
    /// e.g. "j(0, 30, 60, 0, -30, 0)".
    #[arg(long, value_name = "JOINTS", allow_hyphen_values = true)]
    from: Option<String>,
}

/// Parses `--rate`: a positive number of samples per second.
fn rate(text: &str) -> Result<f64, String> {
    let value = super::finite_number(text)?;
    if value > 0.0 && value <= MAX_RATE {
        Ok(value)
    } else {
        Err(format!("must be above 0 and at most {MAX_RATE} Hz"))
    }
}

pub(crate) fn run(args: &PlanArgs) -> Result<(), Failure> {
    let robot = Robot::zju1();
    let start = start_or_zero(args.from.as_deref(), &robot)?;
    if let Some(path) = &args.plot {
        super::plot::check_svg_name(path)?;
    }
    if let Some(path) = &args.view {
        super::view::check_name(path)?;
    }
    let outputs = [
        ("--csv", &args.csv),
        ("--plot", &args.plot),
        ("--view", &args.view),
    ];
    for (k, (one, a)) in outputs.iter().enumerate() {
        for (other, b) in &outputs[k + 1..] {
            if let (Some(a), Some(b)) = (a, b) {
                if a == b {
                    eprintln!(
                        "error: {one} and {other} both name {}; give them different files",
                        a.display()
                    );
                    return Err(Failure::Usage);
                }
            }
        }
    }
    let result = match check_file(&args.file, &robot, &start) {
        Ok(result) => result,
        Err(e) => {
            let failure = super::unreadable(&args.file, &e);
            if args.output.json() {
                // The same object as for a script with errors: nothing planned.
                let file = args.file.display().to_string();
                print_json(&serde_json::json!({
                    "ok": false,
                    "duration_s": null,
                    "segments": [],
                    "peak_velocity_ratio": null,
                    "peak_acceleration_ratio": null,
                    "min_clearance_mm": null,
                    "min_clearance_between": null,
                    "min_clearance_time_s": null,
                    "max_line_deviation_mm": null,
                    "max_line_orientation_error_deg": null,
                    "diagnostics": [super::check::io_diagnostic(&file, &super::io_reason(&e))],
                }))?;
            }
            return Err(failure);
        }
    };
    // A trajectory that fails its dense checks is still written out: the plot and the samples
    // are how one sees what goes wrong. The exit code says it may not run.
    if let Some(trajectory) = &result.trajectory {
        if let Some(path) = &args.csv {
            samples::fits(trajectory, args.rate).map_err(|message| {
                eprintln!("error: --csv {}: {message}", path.display());
                Failure::Usage
            })?;
            let written = samples::write_csv(path, trajectory, &result, &robot, args.rate);
            written.map_err(|e| output_error(path, &e))?;
        }
        if let Some(path) = &args.plot {
            let written = super::plot::write_svg(path, trajectory, &result, &robot);
            written.map_err(|e| output_error(path, &e))?;
        }
        if let Some(path) = &args.view {
            let page = super::view::of_plan(&result, trajectory, &robot, &start);
            super::view::write(path, &page)?;
        }
    } else {
        // Say so: a file left from an earlier run must not pass for this one's.
        for path in args.csv.iter().chain(&args.plot).chain(&args.view) {
            eprintln!(
                "note: {} not written: the script has errors before a trajectory exists",
                path.display()
            );
        }
    }
    if args.output.json() {
        print_json(&json_report(&result))?;
    } else {
        print(&text_report(&args.file, &result))?;
    }
    if result.errors() > 0 || result.trajectory.is_none() {
        Err(Failure::Negative)
    } else {
        Ok(())
    }
}

/// Says that an output file could not be written.
fn output_error(path: &Path, e: &std::io::Error) -> Failure {
    let why = if e.kind() == std::io::ErrorKind::NotFound {
        "its folder does not exist".to_string()
    } else {
        super::io_reason(e)
    };
    eprintln!("error: cannot write {}: {why}", path.display());
    Failure::Usage
}

/// The `--json` object.
fn json_report(result: &FileResult) -> serde_json::Value {
    let diagnostics: Vec<serde_json::Value> = result
        .diagnostics
        .iter()
        .map(|d| serde_json::to_value(to_json(d, &result.sources)).unwrap_or_default())
        .collect();
    let report = result.report.as_ref();
    let segments: Vec<serde_json::Value> = result
        .trajectory
        .iter()
        .flat_map(|t| t.segments.iter().enumerate())
        .map(|(k, seg)| {
            let peaks = peaks_of(report, k);
            let instruction = result.mission.instructions.get(seg.instruction);
            let calls: Vec<usize> = instruction.map_or_else(Vec::new, |i| {
                let calls = i.calls.iter().filter_map(Site::call);
                calls.map(|c| result.line_of(c)).collect()
            });
            let mut row = json!({
                "line": result.segment_line(k),
                "kind": seg.kind.as_str(),
                "start_s": seg.start,
                "duration_s": seg.duration,
                "peak_velocity_ratio": peaks.velocity,
                "peak_acceleration_ratio": peaks.acceleration,
                "called_from_lines": calls,
            });
            if let Some(InstructionKind::Log(text)) = instruction.map(|i| &i.kind) {
                row["log"] = json!(text);
            }
            row
        })
        .collect();
    let clearance = report.and_then(|r| r.min_clearance.as_ref());
    json!({
        "ok": result.errors() == 0 && result.trajectory.is_some(),
        "duration_s": result.trajectory.as_ref().map(Trajectory::duration),
        "segments": segments,
        "peak_velocity_ratio": report.map(|r| r.peak_velocity_ratio),
        "peak_acceleration_ratio": report.map(|r| r.peak_acceleration_ratio),
        "min_clearance_mm": clearance.map(|c| c.mm),
        "min_clearance_between": clearance.map(|c| [c.between.0.clone(), c.between.1.clone()]),
        "min_clearance_time_s": clearance.map(|c| c.time),
        "max_line_deviation_mm": report.map(|r| r.max_line_deviation_mm),
        "max_line_orientation_error_deg": report.map(|r| r.max_line_orientation_error_deg),
        "diagnostics": diagnostics,
    })
}

/// A segment's peaks, or zeros when there is no report.
fn peaks_of(report: Option<&Report>, segment: usize) -> Peaks {
    report
        .and_then(|r| r.peaks.get(segment))
        .copied()
        .unwrap_or_default()
}

/// Diagnostics, the table of segments and the totals.
fn text_report(file: &Path, result: &FileResult) -> String {
    let style = stdout_style();
    let refs: Vec<&Diagnostic> = result.diagnostics.iter().collect();
    let mut text = render(&refs, &result.sources, style, 100);
    let Some(trajectory) = &result.trajectory else {
        let _ = writeln!(
            text,
            "{}: not planned: {} to fix first",
            file.display(),
            plural(result.errors(), "error")
        );
        return text;
    };
    let report = result.report.as_ref();
    let _ = writeln!(
        text,
        "{:>5}  {:<8} {:>9} {:>10} {:>8} {:>8}  statement",
        "line", "kind", "start s", "duration s", "speed %", "accel %"
    );
    for (k, seg) in trajectory.segments.iter().enumerate() {
        let peaks = peaks_of(report, k);
        let instruction = result.mission.instructions.get(seg.instruction);
        let statement = match instruction.map(|i| &i.kind) {
            // What a log says, as it will be printed.
            Some(InstructionKind::Log(said)) => {
                first_line(&format!("log: {}", crate::diagnostic::printable(said)), 40)
            }
            _ => first_line(
                instruction.map_or("", |i| result.sources.snippet(i.span)),
                40,
            ),
        };
        let _ = writeln!(
            text,
            "{:>5}  {:<8} {:>9.3} {:>10.3} {:>8.1} {:>8.1}  {statement}{}",
            result.segment_line(k),
            seg.kind.as_str(),
            seg.start,
            seg.duration,
            100.0 * peaks.velocity,
            100.0 * peaks.acceleration,
            instruction.map_or_else(String::new, |i| way_there(result, &i.calls)),
        );
    }
    let _ = write!(
        text,
        "{}: {} segments, {:.3} s",
        file.display(),
        trajectory.segments.len(),
        trajectory.duration()
    );
    if let Some(r) = report {
        let _ = write!(
            text,
            "; peak speed {:.1} %, peak acceleration {:.1} % of the limits",
            100.0 * r.peak_velocity_ratio,
            100.0 * r.peak_acceleration_ratio
        );
        if let Some(c) = &r.min_clearance {
            let _ = write!(text, "; {} at {:.2} s", clearance_words(c), c.time);
        }
    }
    let errors = result.errors();
    if errors > 0 {
        let _ = write!(text, "; {}: it may not run", plural(errors, "error"));
    }
    text.push('\n');
    text
}

/// The first line of `text`, at most `width` characters (cut with `...`).
/// How a statement in a procedure or a loop was reached, for the table:
/// `  (called at line 14, k = 2)`; nothing for a statement at the top level.
fn way_there(result: &FileResult, calls: &[Site]) -> String {
    let steps: Vec<String> = calls
        .iter()
        .map(|site| match site {
            Site::Call(span) => format!("called at line {}", result.line_of(*span)),
            Site::Pass { pass, .. } => pass.clone(),
        })
        .collect();
    if steps.is_empty() {
        String::new()
    } else {
        format!("  ({})", steps.join(", "))
    }
}

fn first_line(text: &str, width: usize) -> String {
    let line = text.lines().next().unwrap_or("").trim();
    if line.chars().count() <= width {
        line.to_string()
    } else {
        let cut: String = line.chars().take(width.saturating_sub(3)).collect();
        format!("{cut}...")
    }
}
