//! `arm run FILE`: check the script, connect to the arm (or start the built-in simulator on a
//! pseudo-terminal), stream the plan, and say how it went.

use std::cell::Cell;
use std::fmt::Write as _;
use std::io::{BufWriter, IsTerminal, Write as _};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use clap::Args;
use serde_json::json;

use super::Failure;
use super::check::clearance_words;
use super::output::{plural, print, print_json, stdout_style};
use super::progress::Progress;
use crate::clock::Clock;
use crate::diagnostic::Diagnostic;
use crate::diagnostic::render::{render, to_json};
use crate::exec::run::{Options, Ran, Run, run as run_on};
use crate::exec::stream::{Setpoints, Streamed};
use crate::lang::Loaded;
use crate::lang::units::Dim;
use crate::lang::value::Value;
use crate::link::port::Serial;
use crate::pipeline::{self, Outcome};
use crate::robot::{DOF, Joints, Robot};
use crate::sim::{Config, Device, Running};
use crate::state::ArmState;

/// Exit codes, as `arm run --help` gives them.
const EXIT_CODES: &str = "Exit codes:
  0  done: the plan ran to its end and every `expect` holds
  1  the script failed its check (nothing was sent), an `expect` does not hold, the arm
     halted on a limit or a collision, the following error grew too large, or Ctrl-C
  2  usage: a bad argument or an unreadable file
  3  the link failed: the port could not be opened, the handshake failed, or the link was
     lost mid-run (silence, lost or damaged frames, the device's watchdog or queue)";

/// Arguments of `arm run`.
#[derive(Debug, Args)]
#[command(after_help = EXIT_CODES)]
pub(crate) struct RunArgs {
    /// The task script (`.arm`) to run.
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// The arm's serial device (`/dev/ttyUSB0`, or the path `arm sim --pty` prints). Without
    /// it, the built-in simulator runs on a pseudo-terminal.
    #[arg(long, value_name = "PATH")]
    port: Option<String>,
    /// Serial speed, bits per second (a pseudo-terminal takes any).
    #[arg(long, value_name = "N", default_value_t = 115_200)]
    baud: u32,
    /// The control period: one setpoint is sent every period.
    #[arg(long, value_name = "DURATION", default_value = "20ms", value_parser = period)]
    period: Duration,
    /// Run the built-in simulator on simulated time, as fast as the link allows.
    #[arg(long, conflicts_with = "port")]
    fast: bool,
    /// Write, per period: t, commanded and measured joints (deg), suction, script line (CSV).
    #[arg(long, value_name = "OUT.csv")]
    log: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Stop when a joint is further than this from where it was sent, deg.
    #[arg(long, value_name = "DEG", default_value_t = 5.0, value_parser = positive)]
    max_following_error: f64,
}

/// The shortest and longest control periods accepted.
const PERIODS: (Duration, Duration) = (Duration::from_millis(1), Duration::from_millis(100));

/// Parses `--period`: a duration such as `20ms` or `0.02s`, 1 ms to 100 ms.
fn period(text: &str) -> Result<Duration, String> {
    let value = match crate::lang::evaluate(text, &Robot::zju1()) {
        Ok(Value::Quantity(v, dim)) if dim == Dim::TIME => v,
        _ => return Err("a duration such as `20ms` or `0.02s`".to_string()),
    };
    let (low, high) = PERIODS;
    if value.is_finite()
        && value >= low.as_secs_f64() - 1e-12
        && value <= high.as_secs_f64() + 1e-12
    {
        Ok(Duration::from_secs_f64(value))
    } else {
        Err(format!(
            "must be {} ms to {} ms",
            low.as_millis(),
            high.as_millis()
        ))
    }
}

fn positive(text: &str) -> Result<f64, String> {
    match super::finite_number(text)? {
        v if v > 0.0 => Ok(v),
        _ => Err("must be above 0".to_string()),
    }
}

pub(crate) fn run(args: &RunArgs) -> Result<(), Failure> {
    let robot = Robot::zju1();
    let loaded = crate::lang::load(&args.file, &super::FsLoader, &robot).map_err(|e| {
        eprintln!(
            "error: cannot read {}: {}",
            args.file.display(),
            super::io_reason(&e)
        );
        Failure::Usage
    })?;
    let zero = ArmState::new(&loaded.mission.scene, Joints::zeros());
    let checked = pipeline::run_loaded(&loaded, &robot, &zero);
    let report = Report {
        args,
        loaded: &loaded,
        logged: Cell::new(0),
    };
    if !checked.ok() {
        // Nothing is sent: no port is even opened.
        report.refused(None, &checked)?;
        return Err(Failure::Negative);
    }
    if !args.json {
        print(&report.check_summary(&checked))?;
    }
    let clock = if args.fast {
        Clock::simulated()
    } else {
        Clock::wall()
    };
    let (simulator, mut port, path) = connect(args, &robot, &loaded, &clock).inspect_err(|_| {
        report.write_empty_log();
    })?;
    let interrupt = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&interrupt);
    // Ctrl-C stops the arm: the loops see the flag and send stop at once.
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    let options = Options {
        period: args.period,
        max_following_error: args.max_following_error.to_radians(),
    };
    let total =
        (checked.trajectory.as_ref()).map_or(0.0, crate::plan::trajectory::Trajectory::duration);
    let terminal = !args.json && std::io::stderr().is_terminal();
    let progress = Progress::start(total, terminal);
    let outcome = {
        let mut on_progress = |s: &Streamed, plan: &Setpoints| report.progress(&progress, s, plan);
        run_on(
            &loaded.mission,
            &robot,
            checked,
            &mut port,
            &clock,
            &interrupt,
            &options,
            &mut on_progress,
        )
    };
    progress.finish();
    drop(port);
    drop(simulator);
    let where_ = if args.port.is_some() {
        path.clone()
    } else {
        format!("the built-in simulator ({path})")
    };
    match outcome {
        Run::NoSession(failure) => {
            report.write_empty_log();
            report.failed_json(&failure.describe())?;
            eprintln!("error: {where_}: {}", failure.describe());
            Err(if failure.is_link() {
                Failure::Link
            } else {
                Failure::Negative
            })
        }
        Run::Refused { reason, outcome } => {
            report.write_empty_log();
            eprintln!("error: {reason}: nothing was moved");
            match outcome {
                Some(outcome) => report.refused(Some(&reason), outcome.as_ref())?,
                None => report.failed_json(&reason)?,
            }
            Err(Failure::Negative)
        }
        Run::Ran(ran) => report.ran(&ran, &where_),
    }
}

/// The port to the arm, or to the built-in simulator started on a pseudo-terminal of its own
/// when no `--port` is given (kept running while the returned handle lives): the simulator,
/// the port, and its path.
fn connect(
    args: &RunArgs,
    robot: &Robot,
    loaded: &Loaded,
    clock: &Clock,
) -> Result<(Option<Running>, Serial, String), Failure> {
    let simulator = if args.port.is_some() {
        None
    } else {
        let scene = &loaded.mission.scene;
        let device = Device::new(robot, scene, Joints::zeros(), Config::default());
        let running = Running::start(device, clock.clone(), Box::new(|_| {}))
            .map_err(|e| link_error("the built-in simulator", &e.to_string()))?;
        Some(running)
    };
    let path = (args.port.clone())
        .or_else(|| simulator.as_ref().map(|s| s.path.clone()))
        .unwrap_or_default();
    let port = Serial::open(&path, args.baud).map_err(|e| link_error(&path, &e.to_string()))?;
    Ok((simulator, port, path))
}

/// Says that the link could not be made (exit 3).
fn link_error(what: &str, why: &str) -> Failure {
    eprintln!("error: cannot open {what}: {why}");
    Failure::Link
}

/// What is printed, for one run.
struct Report<'a> {
    args: &'a RunArgs,
    loaded: &'a Loaded,
    /// The `log` texts printed so far.
    logged: Cell<usize>,
}

/// Where a setpoint is in the script.
struct Place {
    /// `file:line`.
    at: String,
    /// The source line.
    line: usize,
    /// The statement's first line.
    statement: String,
    /// The outermost call it came through, `file:line`, if any.
    called_from: Option<String>,
}

impl Report<'_> {
    fn file(&self) -> String {
        self.args.file.display().to_string()
    }

    /// The summary line of the check, as `arm check` prints it.
    fn check_summary(&self, checked: &Outcome) -> String {
        let mut text = render_all(checked, self.loaded);
        let motions = self.loaded.mission.motion_count();
        let warnings = checked.diagnostics.warning_count();
        let _ = write!(text, "{}: ok, {}", self.file(), plural(motions, "motion"));
        if warnings > 0 {
            let _ = write!(text, ", {}", plural(warnings, "warning"));
        }
        if let Some(t) = &checked.trajectory {
            let _ = write!(text, ", {:.2} s", t.duration());
        }
        if let Some(c) = checked
            .report
            .as_ref()
            .and_then(|r| r.min_clearance.as_ref())
        {
            let _ = write!(text, ", {}", clearance_words(c));
        }
        text.push('\n');
        text
    }

    /// The script does not check (from the zero position, or from where the arm is).
    fn refused(&self, reason: Option<&str>, outcome: &Outcome) -> Result<(), Failure> {
        let errors = outcome.diagnostics.error_count();
        let why = match reason {
            Some(r) => format!("{r}: {}", plural(errors, "error")),
            None => format!(
                "the script has {}: nothing was sent",
                plural(errors, "error")
            ),
        };
        if self.args.json {
            let diagnostics: Vec<serde_json::Value> = (outcome.diagnostics.sorted().into_iter())
                .map(|d| serde_json::to_value(to_json(d, &self.loaded.sources)).unwrap_or_default())
                .collect();
            let mut value = failed_value(&why);
            value["diagnostics"] = json!(diagnostics);
            return print_json(&value);
        }
        let mut text = render_all(outcome, self.loaded);
        let _ = writeln!(text, "{}: {why}", self.file());
        print(&text)
    }

    fn failed_json(&self, why: &str) -> Result<(), Failure> {
        if self.args.json {
            print_json(&failed_value(why))
        } else {
            Ok(())
        }
    }

    /// The stream so far: the progress bar moved on, and the `log` texts reached printed.
    fn progress(&self, progress: &Progress, s: &Streamed, plan: &Setpoints) {
        let Some(last) = s.applied.last() else {
            return;
        };
        if !self.args.json {
            let reached = plan.logs.iter().skip(self.logged.get());
            for (index, text) in reached.take_while(|(index, _)| *index <= last.index) {
                let t = plan.time(*index).as_secs_f64();
                progress.line(format!("log at t = {t:.2} s: {text}"));
                self.logged.set(self.logged.get() + 1);
            }
        }
        let t = plan.time(last.index);
        let total = plan.time(plan.setpoints.len().saturating_sub(1) as u32);
        let statement = self.place(plan, last.index).map_or_else(String::new, |p| {
            format!("  line {}: {}", p.line, p.statement)
        });
        let message = format!(
            "{:.1} / {:.1} s{statement}",
            t.as_secs_f64(),
            total.as_secs_f64()
        );
        progress.update(t.as_millis() as u64, message);
    }

    /// The statement setpoint `index` of `plan` comes from.
    fn place(&self, plan: &Setpoints, index: u32) -> Option<Place> {
        let last = plan.instructions.len().checked_sub(1)?;
        let instruction = (*plan.instructions.get((index as usize).min(last))?)?;
        let instruction = self.loaded.mission.instructions.get(instruction)?;
        let sources = &self.loaded.sources;
        let at = sources.location(instruction.span);
        let statement = sources.snippet(instruction.span);
        let statement = statement.lines().next().unwrap_or("").trim().to_string();
        let called_from = instruction.calls.first().map(|c| {
            let l = sources.location(*c);
            format!("{}:{}", l.file, l.line)
        });
        Some(Place {
            at: format!("{}:{}", at.file, at.line),
            line: at.line,
            statement,
            called_from,
        })
    }

    /// `t = 2.140 s, at scripts/x.arm:8 (`moveL top(b1)`, called from scripts/x.arm:26)`.
    fn when_and_where(&self, ran: &Ran, index: Option<u32>) -> String {
        let Some(index) = index else {
            return "before the first setpoint".to_string();
        };
        let t = ran.setpoints.time(index).as_secs_f64();
        match self.place(&ran.setpoints, index) {
            Some(p) => {
                let called = p
                    .called_from
                    .map_or_else(String::new, |c| format!(", called from {c}"));
                format!("at t = {t:.3} s, at {} (`{}`{called})", p.at, p.statement)
            }
            None => format!("at t = {t:.3} s"),
        }
    }

    /// The run's outcome: text or JSON, the log, and the exit code.
    fn ran(&self, ran: &Ran, where_: &str) -> Result<(), Failure> {
        if let Some(path) = &self.args.log {
            if let Err(e) = write_log(path, ran, self) {
                eprintln!(
                    "error: cannot write {}: {}",
                    path.display(),
                    super::io_reason(&e)
                );
            }
        }
        let failure = ran.streamed.failure.as_ref();
        let fault = failure.map(|(f, index)| (f, self.when_and_where(ran, *index)));
        if let Some((f, when)) = &fault {
            eprintln!("error: {}, {when}", f.describe());
        }
        if self.args.json {
            print_json(&self.json(ran, where_, fault.as_ref().map(|(f, w)| (*f, w.as_str()))))?;
        } else {
            print(&self.text(ran, where_))?;
        }
        match failure {
            Some((f, _)) if f.is_link() => Err(Failure::Link),
            _ if ran.ok() => Ok(()),
            _ => Err(Failure::Negative),
        }
    }

    fn text(&self, ran: &Ran, where_: &str) -> String {
        let mut text = String::new();
        let w = &ran.device.welcome;
        let _ = writeln!(
            text,
            "connected to {where_}: protocol v{}, queue {}, watchdog {} ms",
            w.version, w.queue, w.watchdog_ms
        );
        if let Some(why) = &ran.replanned {
            let _ = writeln!(
                text,
                "{why}: the script was checked and planned again from there"
            );
        }
        let s = &ran.streamed;
        let total = ran.setpoints.setpoints.len();
        let verdict = if s.failure.is_some() {
            "stopped"
        } else {
            "done"
        };
        let _ = writeln!(
            text,
            "{verdict}: {} of {total} setpoints applied in {:.2} s (every {} ms), max following \
             error {:.3} deg",
            s.applied.len(),
            s.duration.as_secs_f64(),
            ran.setpoints.period.as_millis(),
            s.max_following_error.to_degrees()
        );
        match &ran.blocks {
            Some(blocks) if !blocks.is_empty() => {
                let _ = writeln!(text, "blocks:");
                let width = blocks.iter().map(|b| b.name.len()).max().unwrap_or(0);
                for b in blocks {
                    let [x, y, z] = b.position;
                    let held = if b.held { ", in the cup" } else { "" };
                    let _ = writeln!(
                        text,
                        "  {:<width$}  ({x:.1}, {y:.1}, {z:.1}) mm, yaw {:.1} deg{held}",
                        b.name.as_str(),
                        b.yaw.to_degrees()
                    );
                }
            }
            Some(_) => {}
            None if ran.device.welcome.simulated => {
                let _ = writeln!(
                    text,
                    "the link failed before the blocks could be read: `expect` is not evaluated"
                );
            }
            None => {
                let _ = writeln!(
                    text,
                    "the arm does not report where the blocks are: `expect` is not evaluated"
                );
            }
        }
        for (e, v) in self.loaded.mission.scene.expects.iter().zip(&ran.expects) {
            let line = self.loaded.sources.location(e.span).line;
            let met = if v.ok { "met" } else { "NOT met" };
            let _ = writeln!(
                text,
                "expect {} (line {line}): {met}: {}",
                v.expected, v.detail
            );
        }
        text
    }

    fn json(
        &self,
        ran: &Ran,
        where_: &str,
        fault: Option<(&crate::exec::Failure, &str)>,
    ) -> serde_json::Value {
        let s = &ran.streamed;
        let blocks: serde_json::Map<String, serde_json::Value> = (ran.blocks.iter().flatten())
            .map(|b| {
                (
                    b.name.to_string(),
                    json!({
                        "position_mm": b.position,
                        "yaw_deg": b.yaw.to_degrees(),
                        "held": b.held,
                    }),
                )
            })
            .collect();
        let expects: Vec<serde_json::Value> = (self.loaded.mission.scene.expects.iter())
            .zip(&ran.expects)
            .map(|(e, v)| {
                json!({
                    "line": self.loaded.sources.location(e.span).line,
                    "ok": v.ok,
                    "detail": v.detail,
                })
            })
            .collect();
        let faults: Vec<String> = fault
            .iter()
            .map(|(f, when)| format!("{}, {when}", f.describe()))
            .collect();
        let fault_detail = s.failure.as_ref().map(|(f, index)| {
            let place = index.and_then(|i| self.place(&ran.setpoints, i));
            json!({
                "what": f.describe(),
                "link": f.is_link(),
                "t_s": index.map(|i| ran.setpoints.time(i).as_secs_f64()),
                "setpoint": index,
                "line": place.as_ref().map(|p| p.line),
                "statement": place.as_ref().map(|p| p.statement.clone()),
            })
        });
        let lateness: Vec<f64> = s
            .send_lateness
            .iter()
            .map(|d| d.as_secs_f64() * 1e3)
            .collect();
        let frames_acked = s.applied.len();
        json!({
            "ok": ran.ok(),
            "duration_s": s.duration.as_secs_f64(),
            "frames_sent": s.sent,
            "frames_acked": frames_acked,
            "max_following_error_deg": s.max_following_error.to_degrees(),
            "faults": faults,
            "blocks": blocks,
            "expects": expects,
            "device": where_,
            "simulated": ran.device.welcome.simulated,
            "period_s": ran.setpoints.period.as_secs_f64(),
            "setpoints": ran.setpoints.setpoints.len(),
            "replanned": ran.replanned,
            "fault": fault_detail,
            "min_queue": s.min_queue,
            "logs": (ran.setpoints.logs.iter())
                .filter(|(index, _)| s.applied.last().is_some_and(|a| a.index >= *index))
                .map(|(index, text)| json!({"t_s": ran.setpoints.time(*index).as_secs_f64(), "text": text}))
                .collect::<Vec<_>>(),
            "send_lateness_ms": percentiles(&lateness),
        })
    }

    /// A log with only its header: nothing ran, and an old log must not pass for this run's.
    fn write_empty_log(&self) {
        if let Some(path) = &self.args.log {
            let written =
                std::fs::File::create(path).and_then(|mut f| writeln!(f, "{}", log_header()));
            if let Err(e) = written {
                eprintln!(
                    "error: cannot write {}: {}",
                    path.display(),
                    super::io_reason(&e)
                );
            }
        }
    }
}

/// The JSON of a run that moved nothing.
fn failed_value(why: &str) -> serde_json::Value {
    json!({
        "ok": false,
        "duration_s": null,
        "frames_sent": 0,
        "frames_acked": 0,
        "max_following_error_deg": null,
        "faults": [why],
        "blocks": {},
        "expects": [],
    })
}

/// The 50th and 99th percentiles and the maximum of `values` (null when there are none).
fn percentiles(values: &[f64]) -> serde_json::Value {
    if values.is_empty() {
        return serde_json::Value::Null;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
    json!({"p50": at(0.5), "p99": at(0.99), "max": at(1.0)})
}

/// The diagnostics of an outcome, drawn as `arm check` draws them.
fn render_all(outcome: &Outcome, loaded: &Loaded) -> String {
    let sorted: Vec<&Diagnostic> = outcome.diagnostics.sorted();
    render(&sorted, &loaded.sources, stdout_style(), 100)
}

/// The log's header: a contract other tools read by name.
fn log_header() -> String {
    let mut header = "t".to_string();
    for kind in ["cmd", "meas"] {
        for j in 1..=DOF {
            let _ = write!(header, ",q{j}_{kind}");
        }
    }
    header.push_str(",suction,line");
    header
}

/// Writes the log: one row per setpoint applied, in degrees.
fn write_log(path: &Path, ran: &Ran, report: &Report<'_>) -> std::io::Result<()> {
    let mut out = BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, "{}", log_header())?;
    for a in &ran.streamed.applied {
        write!(out, "{:.6}", ran.setpoints.time(a.index).as_secs_f64())?;
        for v in a.commanded.iter() {
            write!(out, ",{:.6}", v.to_degrees())?;
        }
        for j in 0..DOF {
            match a.measured {
                Some(m) => write!(out, ",{:.6}", m[j].to_degrees())?,
                None => write!(out, ",")?,
            }
        }
        let suction = a.suction.map_or(String::new(), |s| u8::from(s).to_string());
        let line = report.place(&ran.setpoints, a.index).map_or(0, |p| p.line);
        writeln!(out, ",{suction},{line}")?;
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periods_take_units_and_stay_in_range() {
        assert_eq!(period("20ms"), Ok(Duration::from_millis(20)));
        assert_eq!(period("0.002s"), Ok(Duration::from_millis(2)));
        assert!(period("20").is_err() && period("0.5ms").is_err() && period("1s").is_err());
        assert!(period("20mm").is_err());
    }

    #[test]
    fn the_log_header_names_every_column() {
        let header = log_header();
        let columns: Vec<&str> = header.split(',').collect();
        assert_eq!(columns.len(), 1 + 2 * DOF + 2);
        assert_eq!(columns[1], "q1_cmd");
        assert_eq!(columns[7], "q1_meas");
        assert_eq!(&columns[13..], ["suction", "line"]);
    }
}
