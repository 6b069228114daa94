//! The `arm` command.

fn main() -> std::process::ExitCode {
    armscript::cli::run()
}
