//! `arm repl [FILE]`: the REPL on a terminal (rustyline: history, completion, hints, Ctrl-C
//! and Ctrl-D) or on piped input (line by line, no prompt, no colour, exit 1 if anything
//! failed). What each input does is `crate::repl`'s.

use std::io::{BufRead, IsTerminal};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use clap::Args;
use rustyline::error::ReadlineError;
use rustyline::history::DefaultHistory;
use rustyline::{CompletionType, Config, Editor};

use super::Failure;
use super::output::stdout_style;
use crate::clock::Clock;
use crate::diagnostic::render::render;
use crate::lang::Session;
use crate::repl::arm::{Arm, Endpoint};
use crate::repl::command::complete;
use crate::repl::editor::ArmHelper;
use crate::repl::{Done, Options, Repl};
use crate::robot::Robot;

/// Exit codes, as `arm repl --help` gives them.
const EXIT_CODES: &str = "Exit codes:
  0  the session ended (quit, Ctrl-D, the end of piped input) and, with piped input, every
     command succeeded
  1  with piped input, a command failed (a refused statement or jog, a failed motion); or
     FILE has an error
  2  usage: a bad argument, a FILE that cannot be read
  3  the arm could not be reached: the port could not be opened, or no session";

/// Arguments of `arm repl`.
#[derive(Debug, Args)]
#[command(after_help = EXIT_CODES)]
pub(crate) struct ReplArgs {
    /// A script whose names, procedures and scene are loaded first (its motions do not run).
    #[arg(value_name = "FILE")]
    file: Option<PathBuf>,
    /// The arm's serial device (`/dev/ttyUSB0`, or the path `arm sim --pty` prints). Without
    /// it, the built-in simulator runs on a pseudo-terminal, in FILE's scene.
    #[arg(long, value_name = "PATH")]
    port: Option<String>,
    /// Serial speed, bits per second (a pseudo-terminal takes any).
    #[arg(long, value_name = "N", default_value_t = 115_200,
          value_parser = clap::value_parser!(u32).range(1..))]
    baud: u32,
    /// The control period: one setpoint is sent every period, 1ms to 100ms.
    #[arg(long, value_name = "DURATION", default_value = "20ms", value_parser = super::run::period,
          allow_hyphen_values = true)]
    period: Duration,
    /// Run the built-in simulator on simulated time, as fast as the link allows.
    #[arg(long, conflicts_with = "port")]
    fast: bool,
    /// Stop when a joint is further than this from where it was sent, deg.
    #[arg(long, value_name = "DEG", default_value_t = 5.0, value_parser = super::run::positive)]
    max_following_error: f64,
}

pub(crate) fn run(args: &ReplArgs) -> Result<(), Failure> {
    let robot = Robot::zju1();
    let loader = super::FsLoader;
    let mut session = Session::new(&robot, &loader);
    let style = stdout_style();
    if let Some(file) = &args.file {
        if let Err(e) = std::fs::read_to_string(file) {
            return Err(super::unreadable(file, &e));
        }
        let shown = file.display().to_string();
        let at = session.argument(&format!("load {shown}"));
        let path = crate::source::Span::new(at.file, 5, 5 + shown.len());
        let mut found = session.load(&shown, path);
        found.extend(crate::check::check_scene(session.scene(), &robot));
        let sorted = found.sorted();
        if !sorted.is_empty() {
            print!("{}", render(&sorted, session.sources(), style, 100));
        }
        if found.has_errors() {
            eprintln!("error: {shown} has errors: fix them, then start the session again");
            return Err(Failure::Negative);
        }
    }
    let clock = if args.fast {
        Clock::simulated()
    } else {
        Clock::wall()
    };
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let interrupt = Arc::clone(&interrupt);
        // Ctrl-C (SIGINT, and SIGTERM, SIGHUP) while the arm moves stops it (the streamer sends
        // stop) and the prompt comes back; while an input is checked, its motion does not
        // start. At a terminal's prompt the editor takes Ctrl-C itself; piped input stops
        // being read after it.
        let _ = ctrlc::set_handler(move || interrupt.store(true, Ordering::SeqCst));
    }
    let place = match &args.port {
        Some(path) => Endpoint::Port {
            path: path.clone(),
            baud: args.baud,
        },
        None => Endpoint::Builtin,
    };
    let arm = match Arm::open(place, &robot, session.scene(), &clock, &interrupt) {
        Ok(arm) => arm,
        Err(e) => {
            eprintln!("error: cannot open {}: {}", e.what, e.why);
            if args.port.is_some() {
                eprintln!(
                    "help: is the arm plugged in, and is this its port? Leave out --port to use \
                     the built-in simulator"
                );
            }
            return Err(Failure::Link);
        }
    };
    let terminal = std::io::stdin().is_terminal();
    let options = Options {
        period: args.period,
        max_following_error: args.max_following_error.to_radians(),
        style,
        terminal,
    };
    let mut repl = match Repl::new(&robot, &loader, session, arm, clock, interrupt, options) {
        Ok(repl) => repl,
        Err(why) => {
            eprintln!("error: {why}");
            return Err(Failure::Negative);
        }
    };
    if let Some(file) = &args.file {
        repl.adopt_loaded(&file.display().to_string());
    }
    let greeting = format!(
        "connected to {}; `help` lists the commands, Ctrl-D ends the session",
        repl.arm_name()
    );
    let failed = if terminal {
        println!("{greeting}");
        interactive(&mut repl);
        0
    } else {
        eprintln!("{greeting}");
        piped(&mut repl)
    };
    repl.close();
    if failed > 0 {
        eprintln!(
            "{failed} command{} failed",
            if failed == 1 { "" } else { "s" }
        );
        return Err(Failure::Negative);
    }
    Ok(())
}

/// Inputs from a pipe: line by line (a `{` goes on until closed), no prompt. The number of
/// inputs that failed.
fn piped(repl: &mut Repl<'_>) -> usize {
    let mut failed = 0;
    let mut input = String::new();
    for line in std::io::stdin().lock().lines() {
        let Ok(line) = line else {
            eprintln!("error: standard input is not UTF-8 text");
            return failed + 1;
        };
        input.push_str(&line);
        input.push('\n');
        if !complete(&input) {
            continue;
        }
        if repl.interrupted() {
            eprintln!("interrupted: the rest of the input is not run");
            return failed + 1;
        }
        let done = repl.execute(input.trim_end());
        input.clear();
        match done {
            Done::Ok => {}
            Done::Failed => failed += 1,
            Done::Quit => return failed,
        }
        if repl.interrupted() {
            eprintln!("interrupted: the rest of the input is not run");
            return failed.max(1);
        }
    }
    if !input.trim().is_empty() {
        eprintln!("error: the input ends inside a `{{ ... }}` body: close it with `}}`");
        failed += 1;
    }
    failed
}

/// Where the history is kept: the user's data directory (`~/.local/share/armscript/history`
/// on Linux).
fn history_path() -> Option<PathBuf> {
    let dir = dirs::data_dir()?.join("armscript");
    std::fs::create_dir_all(&dir).ok()?;
    Some(dir.join("history"))
}

/// Inputs from a terminal, with the line editor.
fn interactive(repl: &mut Repl<'_>) {
    let config = Config::builder()
        .completion_type(CompletionType::List)
        .auto_add_history(false)
        .max_history_size(1000)
        .unwrap_or_else(|_| Config::builder())
        .build();
    let mut editor: Editor<ArmHelper, DefaultHistory> = match Editor::with_config(config) {
        Ok(editor) => editor,
        Err(e) => {
            eprintln!("error: the terminal cannot be used for editing ({e}); reading lines");
            piped(repl);
            return;
        }
    };
    editor.set_helper(Some(ArmHelper::new()));
    let history = history_path();
    if let Some(path) = &history {
        // No history yet is not an error.
        let _ = editor.load_history(path);
    }
    loop {
        if let Some(helper) = editor.helper_mut() {
            helper.names = repl.names();
        }
        match editor.readline("arm> ") {
            Ok(line) => {
                if !line.trim().is_empty() {
                    let _ = editor.add_history_entry(line.as_str());
                }
                if repl.execute(&line) == Done::Quit {
                    break;
                }
            }
            // Ctrl-C at the prompt: the line is dropped, the session goes on.
            Err(ReadlineError::Interrupted) => {}
            Err(ReadlineError::Eof) => break,
            Err(e) => {
                eprintln!("error: the terminal failed: {e}");
                break;
            }
        }
    }
    if let Some(path) = &history {
        if let Err(e) = editor.save_history(path) {
            eprintln!(
                "warning: cannot keep the history in {}: {e}",
                path.display()
            );
        }
    }
}
