//! `arm run FILE`: check the script, connect to the arm (or start the built-in simulator on a
//! pseudo-terminal), stream the plan, and say how it went, as it goes.

use std::cell::{Cell, RefCell};
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write as _};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use clap::Args;
use serde_json::json;

use super::Failure;
use super::check::clearance_words;
use super::output::{OutputFormat, compact, plural, print, print_json, stdout_style, tidy};
use super::progress::Progress as Bar;
use crate::clock::Clock;
use crate::diagnostic::render::{render, to_json};
use crate::diagnostic::{Diagnostic, Site};
use crate::exec::Failure as RunFailure;
use crate::exec::connect::DeviceInfo;
use crate::exec::run::{Options, Progress, Ran, Run, WorldProblem, run as run_on};
use crate::exec::stream::{Setpoints, Streamed};
use crate::lang::Loaded;
use crate::lang::units::Dim;
use crate::lang::value::Value;
use crate::link::port::Serial;
use crate::pipeline::{self, Outcome};
use crate::protocol::FaultKind;
use crate::robot::{DOF, Joints, Robot};
use crate::sim::{Config, Device, Running};
use crate::state::ArmState;

/// Exit codes, as `arm run --help` gives them.
const EXIT_CODES: &str = "Exit codes:
  0  done: the plan ran to its end and every `expect` holds
  1  the script failed its check (nothing was sent), an `expect` does not hold, the arm
     halted on a limit or a collision, the following error grew too large, or Ctrl-C
  2  usage: a bad argument, a script that cannot be read, a log that cannot be written
  3  the link failed: the port could not be opened, the handshake failed, the link was lost
     mid-run (silence, lost or damaged frames, the device's watchdog or queue), or a
     simulator did not say where its blocks are after the run";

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
    #[arg(long, value_name = "N", default_value_t = 115_200,
          value_parser = clap::value_parser!(u32).range(1..))]
    baud: u32,
    /// The control period: one setpoint is sent every period, 1ms to 100ms.
    #[arg(long, value_name = "DURATION", default_value = "20ms", value_parser = period,
          allow_hyphen_values = true)]
    period: Duration,
    /// Run the built-in simulator on simulated time, as fast as the link allows.
    #[arg(long, conflicts_with = "port")]
    fast: bool,
    /// Write, per period: t, commanded and measured joints (deg), suction, script line (CSV).
    #[arg(long, value_name = "OUT.csv")]
    log: Option<PathBuf>,
    /// Write a 3D view of the run, as the arm measured it, to this HTML file: the arm, the
    /// scene and the blocks moving; one page that any browser opens offline.
    #[arg(long, value_name = "OUT.html")]
    view: Option<PathBuf>,
    #[command(flatten)]
    output: OutputFormat,
    /// Stop when a joint is further than this from where it was sent, deg.
    #[arg(long, value_name = "DEG", default_value_t = 5.0, value_parser = positive)]
    max_following_error: f64,
}

/// The shortest and longest control periods accepted.
const PERIODS: (Duration, Duration) = (Duration::from_millis(1), Duration::from_millis(100));

/// Parses `--period`: a duration such as `20ms` or `0.02s`, 1 ms to 100 ms.
pub(super) fn period(text: &str) -> Result<Duration, String> {
    let value = match crate::lang::evaluate(text, &Robot::zju1()) {
        Ok(Value::Quantity(v, dim)) if dim == Dim::TIME => v,
        _ => return Err("a duration such as `20ms` or `0.02s`".to_string()),
    };
    let (low, high) = PERIODS;
    let inside = value >= low.as_secs_f64() - 1e-12 && value <= high.as_secs_f64() + 1e-12;
    if value.is_finite() && inside {
        Ok(Duration::from_secs_f64(value))
    } else {
        Err(format!(
            "must be {} ms to {} ms",
            low.as_millis(),
            high.as_millis()
        ))
    }
}

pub(super) fn positive(text: &str) -> Result<f64, String> {
    match super::finite_number(text)? {
        v if v > 0.0 => Ok(v),
        _ => Err("must be above 0".to_string()),
    }
}

/// `20 ms`, `2.5 ms`.
fn ms(d: Duration) -> String {
    format!("{} ms", compact(d.as_secs_f64() * 1e3, 3))
}

pub(crate) fn run(args: &RunArgs) -> Result<(), Failure> {
    let robot = Robot::zju1();
    if let Some(path) = &args.view {
        super::view::check_name(path)?;
        if args.log.as_ref() == Some(path) {
            eprintln!(
                "error: --log and --view both name {}; give them different files",
                path.display()
            );
            return Err(Failure::Usage);
        }
    }
    let loaded = crate::lang::load(&args.file, &super::FsLoader, &robot)
        .map_err(|e| super::unreadable(&args.file, &e))?;
    let zero = ArmState::new(&loaded.mission.scene, Joints::zeros());
    let checked = pipeline::run_loaded(&loaded, &robot, &zero);
    let report = Report {
        args,
        loaded: &loaded,
        logged: Cell::new(0),
        log: RefCell::new(None),
        view: RefCell::new(None),
        place: RefCell::new(String::new()),
    };
    if !checked.ok() {
        // Nothing is sent: no port is even opened.
        if let Some(path) = &args.view {
            eprintln!("note: {} not written: nothing ran", path.display());
        }
        report.refused(None, &checked)?;
        return Err(Failure::Negative);
    }
    // The log and the view open before anything moves: one that cannot be written stops the
    // run here.
    report.open_log()?;
    report.open_view()?;
    if !args.output.json() {
        print(&report.check_summary(&checked))?;
    }
    let clock = if args.fast {
        Clock::simulated()
    } else {
        Clock::wall()
    };
    let (simulator, mut port) = match connect(args, &robot, &loaded, &clock) {
        Ok(link) => link,
        Err((what, why)) => {
            report.end_log(None);
            report.end_view(None, &robot);
            report.failed_json(&format!("cannot open {what}: {why}"), &checked)?;
            eprintln!("error: cannot open {what}: {why}");
            if args.port.is_some() {
                eprintln!(
                    "help: is the arm plugged in, and is this its port? Leave out --port to run \
                     on the built-in simulator"
                );
            }
            return Err(Failure::Link);
        }
    };
    *report.place.borrow_mut() = match &simulator {
        Some(s) => format!("the built-in simulator ({})", s.path),
        None => args.port.clone().unwrap_or_default(),
    };
    let interrupt = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&interrupt);
    // Ctrl-C (and SIGTERM, SIGHUP) stops the arm: the loops see the flag and send stop at once.
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    let options = Options {
        period: args.period,
        max_following_error: args.max_following_error.to_radians(),
    };
    let total =
        (checked.trajectory.as_ref()).map_or(0.0, crate::plan::trajectory::Trajectory::duration);
    let bar = Bar::start(
        total,
        !args.output.json() && std::io::stderr().is_terminal(),
    );
    let outcome = {
        let mut on_progress = |p: Progress<'_>| report.progress(&bar, &p);
        run_on(
            &loaded.mission,
            &robot,
            checked.clone(),
            &mut port,
            &clock,
            &interrupt,
            &options,
            &mut on_progress,
        )
    };
    bar.finish();
    drop(port);
    drop(simulator);
    report.end(outcome, &checked, &robot)
}

/// The port to the arm, or to the built-in simulator started on a pseudo-terminal of its own
/// when no `--port` is given (kept running while the returned handle lives); or what could not
/// be opened, and why.
fn connect(
    args: &RunArgs,
    robot: &Robot,
    loaded: &Loaded,
    clock: &Clock,
) -> Result<(Option<Running>, Serial), (String, String)> {
    let simulator = if args.port.is_some() {
        None
    } else {
        let scene = &loaded.mission.scene;
        let device = Device::new(robot, scene, Joints::zeros(), Config::default());
        let running = Running::start(device, clock.clone(), Box::new(|_| {}))
            .map_err(|e| ("the built-in simulator".to_string(), e.to_string()))?;
        Some(running)
    };
    let path = (args.port.clone())
        .or_else(|| simulator.as_ref().map(|s| s.path.clone()))
        .unwrap_or_default();
    let port = Serial::open(&path, args.baud).map_err(|e| (path.clone(), e.to_string()))?;
    Ok((simulator, port))
}

/// What is printed, for one run.
struct Report<'a> {
    args: &'a RunArgs,
    loaded: &'a Loaded,
    /// The `log` texts printed so far.
    logged: Cell<usize>,
    /// The `--log` file, open from before the run.
    log: RefCell<Option<BufWriter<File>>>,
    /// The `--view` file, open from before the run.
    view: RefCell<Option<File>>,
    /// What the run is connected to, in words.
    place: RefCell<String>,
}

/// Where a setpoint is in the script.
struct StatementAt {
    /// `file:line`.
    at: String,
    /// The source line.
    line: usize,
    /// The statement's first line.
    statement: String,
    /// The outermost call it came through, `file:line`, and its line, if any.
    called_from: Option<(String, usize)>,
}

impl Report<'_> {
    fn file(&self) -> String {
        self.args.file.display().to_string()
    }

    /// `scripts/x.arm: ok, 18 motions, 31.51 s, min clearance ...`, as `arm check` says it.
    fn summary_line(&self, outcome: &Outcome, verdict: &str) -> String {
        let motions = self.loaded.mission.motion_count();
        let warnings = outcome.diagnostics.warning_count();
        let mut text = format!("{}: {verdict}, {}", self.file(), plural(motions, "motion"));
        if warnings > 0 {
            let _ = write!(text, ", {}", plural(warnings, "warning"));
        }
        if let Some(t) = &outcome.trajectory {
            let _ = write!(text, ", {:.2} s", t.duration());
        }
        if let Some(c) = outcome
            .report
            .as_ref()
            .and_then(|r| r.min_clearance.as_ref())
        {
            let _ = write!(text, ", {}", clearance_words(c));
        }
        text
    }

    /// The findings of the check and its summary line.
    fn check_summary(&self, checked: &Outcome) -> String {
        let mut text = render_all(checked, self.loaded);
        text.push_str(&self.summary_line(checked, "ok"));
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
        if self.args.output.json() {
            return print_json(&failed_value(&why, &self.diagnostics(outcome)));
        }
        let mut text = render_all(outcome, self.loaded);
        let _ = writeln!(text, "{}: {why}", self.file());
        print(&text)
    }

    /// Every finding of `outcome`, as JSON.
    fn diagnostics(&self, outcome: &Outcome) -> serde_json::Value {
        let list: Vec<serde_json::Value> = (outcome.diagnostics.sorted().into_iter())
            .map(|d| serde_json::to_value(to_json(d, &self.loaded.sources)).unwrap_or_default())
            .collect();
        json!(list)
    }

    fn failed_json(&self, why: &str, outcome: &Outcome) -> Result<(), Failure> {
        if self.args.output.json() {
            print_json(&failed_value(why, &self.diagnostics(outcome)))
        } else {
            Ok(())
        }
    }

    /// Opens the `--log` file, before anything moves.
    fn open_log(&self) -> Result<(), Failure> {
        let Some(path) = &self.args.log else {
            return Ok(());
        };
        match File::create(path) {
            Ok(file) => {
                *self.log.borrow_mut() = Some(BufWriter::new(file));
                Ok(())
            }
            Err(e) => {
                let why = if e.kind() == std::io::ErrorKind::NotFound {
                    "its folder does not exist".to_string()
                } else {
                    super::io_reason(&e)
                };
                eprintln!(
                    "error: cannot write the log {}: {why}; nothing was sent",
                    path.display()
                );
                Err(Failure::Usage)
            }
        }
    }

    /// Opens the `--view` file, before anything moves.
    fn open_view(&self) -> Result<(), Failure> {
        let Some(path) = &self.args.view else {
            return Ok(());
        };
        match File::create(path) {
            Ok(file) => {
                *self.view.borrow_mut() = Some(file);
                Ok(())
            }
            Err(e) => {
                let failure = super::view::cannot_write(path, &e);
                eprintln!("note: nothing was sent");
                Err(failure)
            }
        }
    }

    /// Writes the view of what ran; when nothing ran, removes the file opened for it (a page
    /// left from an earlier run must not pass for this one's) and says so. Whether it is
    /// written (or none was asked for).
    fn end_view(&self, ran: Option<&Ran>, robot: &Robot) -> bool {
        let (Some(file), Some(path)) = (self.view.borrow_mut().take(), &self.args.view) else {
            return true;
        };
        let page =
            ran.and_then(|ran| super::view::of_run(&self.args.file, self.loaded, ran, robot));
        if let Some(page) = page {
            return super::view::write_open(file, path, &page).is_ok();
        }
        drop(file);
        let _ = std::fs::remove_file(path);
        eprintln!("note: {} not written: nothing ran", path.display());
        true
    }

    /// Writes the log: a row per setpoint applied (none when nothing ran), then closes it.
    fn end_log(&self, ran: Option<&Ran>) {
        let Some(mut out) = self.log.borrow_mut().take() else {
            return;
        };
        let written = write_log(&mut out, ran, self).and_then(|()| out.flush());
        if let (Err(e), Some(path)) = (written, &self.args.log) {
            eprintln!(
                "error: cannot write the log {}: {}",
                path.display(),
                super::io_reason(&e)
            );
        }
    }

    /// How the run goes, as it goes: printed above the progress bar.
    fn progress(&self, bar: &Bar, p: &Progress<'_>) {
        if self.args.output.json() {
            return;
        }
        match p {
            Progress::Connected(info) => bar.line(self.connected(info)),
            Progress::Replanned { why, outcome } => {
                let mut text =
                    format!("{why}: the script was checked and planned again from there");
                if why.contains("block `") {
                    text.push_str(
                        "\n(positions such as `top(b1)` are where the script's scene declares the \
                         blocks; a simulator keeps its world between runs: restart `arm sim` for \
                         the scene as declared)",
                    );
                }
                let findings = render_all(outcome, self.loaded);
                if !findings.is_empty() {
                    text.push('\n');
                    text.push_str(findings.trim_end());
                }
                text.push('\n');
                text.push_str(&self.summary_line(outcome, "ok from there"));
                bar.line(text);
            }
            Progress::Streaming {
                setpoints,
                streamed,
            } => self.streaming(bar, streamed, setpoints),
        }
    }

    /// `connected to the built-in simulator (/dev/pts/3): protocol v1, queue 64, ...`.
    fn connected(&self, info: &DeviceInfo) -> String {
        let w = &info.welcome;
        let place = self.place.borrow();
        let what = if w.simulated && self.args.port.is_some() {
            format!("the simulator on {place}")
        } else {
            place.clone()
        };
        format!(
            "connected to {what}: protocol v{}, queue {}, watchdog {} ms",
            w.version, w.queue, w.watchdog_ms
        )
    }

    /// The bar moved on, and the `log` texts reached printed.
    fn streaming(&self, bar: &Bar, s: &Streamed, plan: &Setpoints) {
        let Some(last) = s.applied.last() else {
            return;
        };
        let reached = plan.logs.iter().skip(self.logged.get());
        for (index, text) in reached.take_while(|(index, _)| *index <= last.index) {
            let t = plan.time(*index).as_secs_f64();
            let text = crate::diagnostic::printable(text);
            bar.line(format!("log at t = {t:.2} s: {text}"));
            self.logged.set(self.logged.get() + 1);
        }
        let t = plan.time(last.index);
        let total = plan.time(plan.setpoints.len().saturating_sub(1) as u32);
        let statement = self.place(plan, last.index).map_or_else(String::new, |p| {
            let called = p
                .called_from
                .map_or_else(String::new, |(_, line)| format!(" (from line {line})"));
            format!("  line {}{called}: {}", p.line, p.statement)
        });
        let message = format!(
            "{:.1} / {:.1} s{statement}",
            t.as_secs_f64(),
            total.as_secs_f64()
        );
        bar.update(t.as_millis() as u64, total.as_millis() as u64, message);
    }

    /// The statement setpoint `index` of `plan` comes from.
    fn place(&self, plan: &Setpoints, index: u32) -> Option<StatementAt> {
        let last = plan.instructions.len().checked_sub(1)?;
        let instruction = (*plan.instructions.get((index as usize).min(last))?)?;
        let instruction = self.loaded.mission.instructions.get(instruction)?;
        let sources = &self.loaded.sources;
        let at = sources.location(instruction.span);
        let statement = sources.snippet(instruction.span);
        let statement = statement.lines().next().unwrap_or("").trim().to_string();
        let called_from = instruction.calls.iter().find_map(Site::call).map(|c| {
            let l = sources.location(c);
            (format!("{}:{}", l.file, l.line), l.line)
        });
        Some(StatementAt {
            at: format!("{}:{}", at.file, at.line),
            line: at.line,
            statement,
            called_from,
        })
    }

    /// `at t = 2.140 s, at scripts/x.arm:8 (`moveL top(b1)`, called from scripts/x.arm:26)`.
    fn when_and_where(&self, ran: &Ran, index: Option<u32>) -> String {
        let Some(index) = index else {
            return "before the first setpoint".to_string();
        };
        let t = ran.setpoints.time(index).as_secs_f64();
        match self.place(&ran.setpoints, index) {
            Some(p) => {
                let called = p
                    .called_from
                    .map_or_else(String::new, |(c, _)| format!(", called from {c}"));
                format!("at t = {t:.3} s, at {} (`{}`{called})", p.at, p.statement)
            }
            None => format!("at t = {t:.3} s"),
        }
    }

    /// How the run ended: the log, what is printed, and the exit code.
    fn end(&self, outcome: Run, checked: &Outcome, robot: &Robot) -> Result<(), Failure> {
        match outcome {
            Run::NoSession(failure) => {
                self.end_log(None);
                self.end_view(None, robot);
                let where_ = self.place.borrow().clone();
                self.failed_json(&failure.describe(), checked)?;
                eprintln!("error: {where_}: {}", failure.describe());
                eprintln!(
                    "help: is the arm on, and is --baud its rate? For the simulator: is `arm sim \
                     --pty` running, and is this the path it printed?"
                );
                Err(if failure.is_link() {
                    Failure::Link
                } else {
                    Failure::Negative
                })
            }
            Run::Refused { reason, outcome } => {
                self.end_log(None);
                self.end_view(None, robot);
                eprintln!("error: {reason}: nothing was moved");
                match outcome {
                    Some(outcome) => self.refused(Some(&reason), outcome.as_ref())?,
                    None => self.failed_json(&reason, checked)?,
                }
                Err(Failure::Negative)
            }
            Run::Ran(ran) => {
                self.end_log(Some(&ran));
                let viewed = self.end_view(Some(&ran), robot);
                match self.ran(&ran) {
                    // The run went well, but the view asked for is missing: say so by the code.
                    Ok(()) if !viewed => Err(Failure::Usage),
                    other => other,
                }
            }
        }
    }

    /// The run's outcome: text or JSON, and the exit code.
    fn ran(&self, ran: &Ran) -> Result<(), Failure> {
        let failure = ran.streamed.failure.as_ref();
        if let Some((f, index)) = failure {
            eprintln!(
                "error: {}, {}",
                f.describe(),
                self.when_and_where(ran, *index)
            );
            if let Some(help) = help_for(f, ran.device.welcome.simulated) {
                eprintln!("help: {help}");
            }
        }
        if let Some(problem) = &ran.world_problem {
            eprintln!("error: {}: `expect` is not evaluated", world_words(problem));
        }
        if self.args.output.json() {
            print_json(&self.json(ran))?;
        } else {
            print(&self.text(ran))?;
        }
        match (failure, &ran.world_problem) {
            (Some((f, _)), _) if f.is_link() => Err(Failure::Link),
            (_, Some(WorldProblem::Unread)) => Err(Failure::Link),
            _ if ran.ok() => Ok(()),
            _ => Err(Failure::Negative),
        }
    }

    fn text(&self, ran: &Ran) -> String {
        let mut text = String::new();
        let s = &ran.streamed;
        let total = ran.setpoints.setpoints.len();
        let period = ran.setpoints.period;
        let moved = s
            .applied
            .last()
            .map_or(Duration::ZERO, |a| period * a.index);
        let planned = period * total.saturating_sub(1) as u32;
        let simulated = if self.args.fast {
            "; simulated time"
        } else {
            ""
        };
        let how_far = if s.failure.is_some() {
            format!(
                "stopped: {} of {total} setpoints applied, {:.2} s of {:.2} s",
                s.applied.len(),
                moved.as_secs_f64(),
                planned.as_secs_f64()
            )
        } else {
            format!(
                "done: {} of {total} setpoints applied, {:.2} s of motion",
                s.applied.len(),
                moved.as_secs_f64()
            )
        };
        let _ = writeln!(
            text,
            "{how_far} (every {}{simulated}), max following error {:.3} deg",
            ms(period),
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
                let _ = writeln!(text, "the link failed before the blocks could be read");
            }
            None => {
                let _ = writeln!(text, "the arm does not report where the blocks are");
            }
        }
        let expects = &self.loaded.mission.scene.expects;
        if ran.expects.is_empty() && !expects.is_empty() {
            let why = match (&s.failure, &ran.world_problem) {
                (Some(_), _) => "the run stopped before its end".to_string(),
                (None, Some(problem)) => world_words(problem),
                (None, None) => "the blocks are not known".to_string(),
            };
            let _ = writeln!(text, "{why}: `expect` is not evaluated");
        }
        for (e, v) in expects.iter().zip(&ran.expects) {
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

    fn json(&self, ran: &Ran) -> serde_json::Value {
        let s = &ran.streamed;
        let round = |v: f64| tidy((v * 1e6).round() / 1e6, 6);
        let blocks: serde_json::Map<String, serde_json::Value> = (ran.blocks.iter().flatten())
            .map(|b| {
                (
                    b.name.to_string(),
                    json!({
                        "position_mm": b.position.map(round),
                        "yaw_deg": round(b.yaw.to_degrees()),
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
        let faults: Vec<String> = (s.failure.iter())
            .map(|(f, index)| format!("{}, {}", f.describe(), self.when_and_where(ran, *index)))
            .collect();
        let fault_detail = s.failure.as_ref().map(|(f, index)| {
            let place = index.and_then(|i| self.place(&ran.setpoints, i));
            json!({
                "what": f.describe(),
                "link": f.is_link(),
                "t_s": index.map(|i| ran.setpoints.time(i).as_secs_f64()),
                "found_s": s.found_at.map(|d| d.as_secs_f64()),
                "setpoint": index,
                "line": place.as_ref().map(|p| p.line),
                "statement": place.as_ref().map(|p| p.statement.clone()),
            })
        });
        let lateness: Vec<f64> = (s.send_lateness.iter())
            .map(|d| d.as_secs_f64() * 1e3)
            .collect();
        let reached = |index: u32| s.applied.last().is_some_and(|a| a.index >= index);
        let logs: Vec<serde_json::Value> = (ran.setpoints.logs.iter())
            .filter(|(index, _)| reached(*index))
            .map(|(index, text)| json!({"t_s": ran.setpoints.time(*index).as_secs_f64(), "text": text}))
            .collect();
        json!({
            "ok": ran.ok(),
            "duration_s": round(s.duration.as_secs_f64()),
            "frames_sent": s.sent,
            "frames_acked": s.applied.len(),
            "max_following_error_deg": s.max_following_error.to_degrees(),
            "faults": faults,
            "blocks": blocks,
            "expects": expects,
            "device": *self.place.borrow(),
            "simulated": ran.device.welcome.simulated,
            "period_s": ran.setpoints.period.as_secs_f64(),
            "setpoints": ran.setpoints.setpoints.len(),
            "replanned": ran.replanned,
            "fault": fault_detail,
            "min_queue": s.min_queue,
            "send_lateness_ms": percentiles(&lateness),
            "logs": logs,
            "diagnostics": self.diagnostics(&ran.outcome),
            "world_problem": ran.world_problem.as_ref().map(world_words),
            "halt_confirmed": s.halt_confirmed,
        })
    }
}

/// Why the world after a run is not known, in words.
fn world_words(problem: &WorldProblem) -> String {
    match problem {
        WorldProblem::Unread => "the simulator did not say where the blocks are".to_string(),
        WorldProblem::Mismatch(why) => why.clone(),
    }
}

/// What to do about a failure, when there is something to say.
fn help_for(failure: &RunFailure, simulated: bool) -> Option<&'static str> {
    match failure {
        RunFailure::Device { fault } if fault.kind == FaultKind::Collision && simulated => Some(
            "the simulator's world has something the script's scene does not declare: declare it, \
             or start `arm sim` with the script's scene (it stays where it stopped: restart it)",
        ),
        RunFailure::Device { fault } if fault.kind == FaultKind::Collision => {
            Some("the arm hit something the script's scene does not declare: declare it")
        }
        RunFailure::Device { fault }
            if matches!(
                fault.kind,
                FaultKind::PositionLimit | FaultKind::VelocityLimit | FaultKind::AccelerationLimit
            ) =>
        {
            Some(
                "the device refused a setpoint of a plan that passed the check: the device's \
                 limits differ from the robot model's, or this is a fault to report",
            )
        }
        RunFailure::Following { .. } => Some(
            "the arm lags behind or is held: raise --max-following-error only for an arm known \
             to lag",
        ),
        RunFailure::Link { .. } | RunFailure::Device { .. } => Some(
            "check the cable and that the device is on and served (for the simulator: `arm sim` \
             still running)",
        ),
        RunFailure::Handshake { .. } | RunFailure::Interrupted => None,
    }
}

/// The JSON of a run that moved nothing.
fn failed_value(why: &str, diagnostics: &serde_json::Value) -> serde_json::Value {
    json!({
        "ok": false,
        "duration_s": null,
        "frames_sent": 0,
        "frames_acked": 0,
        "max_following_error_deg": null,
        "faults": [why],
        "blocks": {},
        "expects": [],
        "diagnostics": diagnostics,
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

/// The log: its header, then one row per setpoint applied, in degrees.
fn write_log(
    out: &mut impl std::io::Write,
    ran: Option<&Ran>,
    report: &Report<'_>,
) -> std::io::Result<()> {
    writeln!(out, "{}", log_header())?;
    let Some(ran) = ran else {
        return Ok(());
    };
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
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periods_take_units_and_stay_in_range() {
        assert_eq!(period("20ms"), Ok(Duration::from_millis(20)));
        assert_eq!(period("0.002s"), Ok(Duration::from_millis(2)));
        assert!(period("20").is_err() && period("0.5ms").is_err() && period("1s").is_err());
        assert!(period("20mm").is_err() && period("-5ms").is_err());
        assert_eq!(ms(Duration::from_micros(2500)), "2.5 ms");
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
