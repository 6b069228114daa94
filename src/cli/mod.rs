//! The `arm` command line: argument parsing, dispatch, and the one place errors become exit
//! codes (0 success, 1 a negative answer such as an unreachable pose or a failed run, 2 usage
//! or I/O errors, 3 a link that failed).

mod check;
mod kinematics;
mod output;
mod plan;
mod plot;
pub(crate) mod progress;
mod reach;
mod reach_plot;
mod repl;
mod run;
mod samples;
mod sim;
mod view;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// armscript: program the ZJU-I 6-DoF arm.
#[derive(Debug, Parser)]
#[command(name = "arm", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Forward kinematics: the tool pose for six joint angles (deg).
    #[command(allow_negative_numbers = true)]
    Fk(kinematics::FkArgs),
    /// Inverse kinematics: every joint solution within limits for a tool pose (mm, deg).
    #[command(allow_negative_numbers = true)]
    Ik(kinematics::IkArgs),
    /// Where the tool can be with one orientation (default: the cup pointing down): a top view
    /// at one height and a side view through the base, as a summary, JSON or an SVG picture.
    Reach(reach::ReachArgs),
    /// Check task scripts: syntax, names, units, reach and joint limits, then plan them and
    /// check the whole plan densely (every millisecond where a joint moves fast) for limits,
    /// line fidelity and collisions.
    Check(check::CheckArgs),
    /// Plan a task script: its segments, duration and peaks; optionally a CSV of samples and
    /// an SVG plot.
    Plan(plan::PlanArgs),
    /// Run a task script on the arm, or on the built-in simulator when no --port is given:
    /// check it, connect, stream the plan, and report the blocks and every expect.
    Run(run::RunArgs),
    /// The simulated ZJU-I, served on a pseudo-terminal for `arm run --port`.
    Sim(sim::SimArgs),
    /// An interactive session on the arm (or the built-in simulator): jog, read where it is,
    /// teach and save points, try statements and run scripts from where it is.
    Repl(repl::ReplArgs),
}

/// How a command ended, when it did not succeed.
#[derive(Debug)]
pub(crate) enum Failure {
    /// The command ran and the answer is negative (exit 1); its message is already printed.
    Negative,
    /// A usage or input error (exit 2); its message is already printed.
    Usage,
    /// Output could not be written (exit 2), e.g. a closed pipe.
    Io(std::io::Error),
    /// The link to the arm failed (exit 3); its message is already printed.
    Link,
}

/// Reads scripts from the file system: the one place the language touches files.
pub(crate) struct FsLoader;

impl crate::lang::Loader for FsLoader {
    fn load(&self, path: &std::path::Path) -> std::io::Result<String> {
        // Bytes that are not text say what they are (binary, UTF-16, another encoding).
        std::fs::read(path).and_then(crate::source::decode_io)
    }

    fn identity(&self, path: &std::path::Path) -> std::path::PathBuf {
        std::fs::canonicalize(path).unwrap_or_else(|_| crate::lang::elaborate::normalize(path))
    }
}

/// Runs the command line and returns the process exit code.
pub fn run() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout with code 0, usage errors to stderr with code 2.
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    let result = match &cli.command {
        Command::Fk(args) => kinematics::fk(args),
        Command::Ik(args) => kinematics::ik(args),
        Command::Reach(args) => reach::run(args),
        Command::Check(args) => check::run(args),
        Command::Plan(args) => plan::run(args),
        Command::Run(args) => run::run(args),
        Command::Sim(args) => sim::run(args),
        Command::Repl(args) => repl::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Negative) => ExitCode::from(1),
        Err(Failure::Usage) => ExitCode::from(2),
        Err(Failure::Link) => ExitCode::from(3),
        Err(Failure::Io(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(Failure::Io(e)) => {
            eprintln!("error: cannot write the output: {e}");
            ExitCode::from(2)
        }
    }
}

/// Says that the script at `path` cannot be read: a usage error (exit 2).
fn unreadable(path: &std::path::Path, e: &std::io::Error) -> Failure {
    eprintln!("error: cannot read {}: {}", path.display(), io_reason(e));
    Failure::Usage
}

/// An I/O error in words, without the OS error number.
pub(crate) fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
        std::io::ErrorKind::IsADirectory => "it is a directory".to_string(),
        std::io::ErrorKind::InvalidData => e
            .get_ref()
            .and_then(|inner| inner.downcast_ref::<crate::source::NotText>())
            .map_or_else(|| "it is not UTF-8 text".to_string(), ToString::to_string),
        _ => e.to_string(),
    }
}

/// Parses a command-line number that must be finite (`nan` and `inf` are refused).
fn finite_number(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err("must be a finite number".to_string()),
        Err(_) => Err("not a number (write e.g. 90 or -30.5)".to_string()),
    }
}
