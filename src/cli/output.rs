//! Writing results: numbers for people, JSON for tools, and stdout that never panics.

use std::io::Write;

use clap::{Args, ValueEnum};

use super::Failure;
use crate::diagnostic::render::Style;

/// How to draw diagnostics on stdout: in colour on a terminal, plain when piped or when
/// `NO_COLOR` is set.
pub(crate) fn stdout_style() -> Style {
    use std::io::IsTerminal;
    if std::io::stdout().is_terminal() && std::env::var_os("NO_COLOR").is_none() {
        Style::Colour
    } else {
        Style::Plain
    }
}

/// Writes `text` to stdout in one piece.
pub(crate) fn print(text: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(Failure::Io)
}

/// Writes one JSON value and a newline to stdout.
pub(crate) fn print_json(value: &serde_json::Value) -> Result<(), Failure> {
    print(&format!("{value}\n"))
}

/// `1 error`, `2 errors`: a count and its noun, plural when it is not one.
pub(crate) fn plural(n: usize, word: &str) -> String {
    format!("{n} {word}{}", if n == 1 { "" } else { "s" })
}

/// A number with at most `decimals` decimals, trailing zeros removed: `85.5`, `-90`, `0`.
pub(crate) fn compact(value: f64, decimals: usize) -> String {
    let text = format!("{value:.decimals$}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    };
    if text == "-0" { "0".to_string() } else { text }
}

/// `value` with anything that rounds to zero at `decimals` decimals shown as `0`, not `-0`.
pub(crate) fn tidy(value: f64, decimals: i32) -> f64 {
    if value.abs() < 0.5 * 10f64.powi(-decimals) {
        0.0
    } else {
        value
    }
}

/// `-0.0` becomes `0.0`, so JSON never shows `-0.0`.
pub(crate) fn clean(value: f64) -> f64 {
    if value == 0.0 { 0.0 } else { value }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compact_numbers() {
        assert_eq!(compact(85.5, 4), "85.5");
        assert_eq!(compact(-90.0, 4), "-90");
        assert_eq!(compact(-0.00001, 4), "0");
        assert_eq!(compact(1.23456, 3), "1.235");
    }
}

/// An output format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum Format {
    /// For people: text, tables, diagnostics drawn.
    Text,
    /// One JSON object.
    Json,
}

/// `--json` or `--format text|json`: every command that prints JSON takes both.
#[derive(Clone, Copy, Debug, Args)]
pub(crate) struct OutputFormat {
    /// Print one JSON object instead of text (the same as `--format json`).
    #[arg(long, conflicts_with = "format")]
    json: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    format: Format,
}

impl OutputFormat {
    /// Whether JSON was asked for.
    pub(crate) fn json(self) -> bool {
        self.json || self.format == Format::Json
    }
}
