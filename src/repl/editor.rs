//! The line editor's helper (rustyline): completion of commands, keywords and bound names,
//! file names after `load`, `run` and `save`; a hint of a command's form; and inputs that go
//! on over several lines while a `{` is open.

use std::borrow::Cow;

use rustyline::completion::{Completer, FilenameCompleter, Pair};
use rustyline::highlight::Highlighter;
use rustyline::hint::Hinter;
use rustyline::validate::{ValidationContext, ValidationResult, Validator};
use rustyline::{Context, Helper};

use super::command::{COMMANDS, JOG_AXES, complete};
use crate::lang::syntax::KEYWORDS;

/// The helper: what it completes is refreshed before each prompt.
pub struct ArmHelper {
    /// Names bound in the session (points, `let`s, procedures, blocks).
    pub names: Vec<String>,
    files: FilenameCompleter,
}

impl Default for ArmHelper {
    fn default() -> ArmHelper {
        ArmHelper::new()
    }
}

impl ArmHelper {
    /// A helper with no names yet.
    pub fn new() -> ArmHelper {
        ArmHelper {
            names: Vec::new(),
            files: FilenameCompleter::new(),
        }
    }
}

/// The form of each command, shown as a hint after its word.
const FORMS: &[(&str, &str)] = &[
    (
        "jog",
        "j1..j6 | x y z | rx ry rz | tool z | speed 20%  [+5 | -2mm | + | -]",
    ),
    ("step", "1mm | 2deg"),
    ("teach", "NAME"),
    ("save", "FILE.arm"),
    ("load", "FILE.arm"),
    ("run", "FILE.arm"),
    (
        "help",
        "[jog | step | where | teach | save | load | run | stop | statements | keys]",
    ),
];

/// Where the word under the cursor starts.
fn word_start(line: &str, pos: usize) -> usize {
    line[..pos]
        .char_indices()
        .rev()
        .find(|(_, c)| !(c.is_ascii_alphanumeric() || *c == '_'))
        .map_or(0, |(i, c)| i + c.len_utf8())
}

impl Completer for ArmHelper {
    type Candidate = Pair;

    fn complete(
        &self,
        line: &str,
        pos: usize,
        ctx: &Context<'_>,
    ) -> rustyline::Result<(usize, Vec<Pair>)> {
        let before: Vec<&str> = line[..pos].split_whitespace().collect();
        let typing_word = !line[..pos].ends_with(char::is_whitespace);
        let done = if typing_word {
            before.len().saturating_sub(1)
        } else {
            before.len()
        };
        let first = before.first().copied();
        if done >= 1 && matches!(first, Some("load" | "run" | "save")) {
            return self.files.complete(line, pos, ctx);
        }
        let start = word_start(line, pos);
        let partial = &line[start..pos];
        let words: Vec<&str> = match (first, done) {
            (_, 0) => (COMMANDS.iter().chain(KEYWORDS))
                .copied()
                .chain(self.names.iter().map(String::as_str))
                .collect(),
            (Some("jog"), 1) => JOG_AXES.to_vec(),
            (Some("jog"), 2) if before.get(1) == Some(&"tool") => {
                vec!["x", "y", "z", "rx", "ry", "rz"]
            }
            (Some("help"), 1) => FORMS
                .iter()
                .map(|(c, _)| *c)
                .chain(["where", "points", "stop", "statements", "keys"])
                .filter(|t| *t != "help")
                .collect(),
            (Some("jog" | "step" | "where" | "points" | "stop" | "quit" | "exit" | "teach"), _) => {
                Vec::new()
            }
            _ => {
                let mut words: Vec<&str> = KEYWORDS.to_vec();
                for name in crate::lang::elaborate::builtin_names() {
                    words.push(name);
                }
                words.extend(self.names.iter().map(String::as_str));
                words
            }
        };
        let mut found: Vec<Pair> = words
            .into_iter()
            .filter(|w| w.starts_with(partial))
            .map(|w| Pair {
                display: w.to_string(),
                replacement: w.to_string(),
            })
            .collect();
        found.sort_by(|a, b| a.display.cmp(&b.display));
        found.dedup_by(|a, b| a.display == b.display);
        Ok((start, found))
    }
}

impl Hinter for ArmHelper {
    type Hint = String;

    fn hint(&self, line: &str, pos: usize, _ctx: &Context<'_>) -> Option<String> {
        if pos != line.len() {
            return None;
        }
        let word = line.strip_suffix(' ')?;
        FORMS
            .iter()
            .find(|(c, _)| *c == word)
            .map(|(_, form)| (*form).to_string())
    }
}

impl Highlighter for ArmHelper {
    fn highlight_hint<'h>(&self, hint: &'h str) -> Cow<'h, str> {
        // Hints are dim, so that they are not taken for typed text.
        Cow::Owned(format!("\x1b[2m{hint}\x1b[0m"))
    }
}

impl Validator for ArmHelper {
    fn validate(&self, ctx: &mut ValidationContext<'_>) -> rustyline::Result<ValidationResult> {
        if complete(ctx.input()) {
            Ok(ValidationResult::Valid(None))
        } else {
            Ok(ValidationResult::Incomplete)
        }
    }
}

impl Helper for ArmHelper {}

#[cfg(test)]
mod tests {
    use super::*;
    use rustyline::history::DefaultHistory;

    fn completions(helper: &ArmHelper, line: &str) -> Vec<String> {
        let history = DefaultHistory::new();
        let ctx = Context::new(&history);
        let (_, found) = helper
            .complete(line, line.len(), &ctx)
            .unwrap_or_else(|e| panic!("{e}"));
        found.into_iter().map(|p| p.replacement).collect()
    }

    #[test]
    fn completes_commands_keywords_names_and_jog_axes() {
        let mut helper = ArmHelper::new();
        helper.names = vec!["pick_up".into(), "place".into()];
        assert_eq!(completions(&helper, "te"), vec!["teach"]);
        assert_eq!(completions(&helper, "mo"), vec!["moveJ", "moveL"]);
        assert_eq!(completions(&helper, "moveL pi"), vec!["pi", "pick_up"]);
        assert_eq!(completions(&helper, "moveJ to"), vec!["tool", "top"]);
        assert_eq!(completions(&helper, "jog r"), vec!["rx", "ry", "rz"]);
        assert_eq!(
            completions(&helper, "jog tool "),
            vec!["rx", "ry", "rz", "x", "y", "z"]
        );
        assert_eq!(completions(&helper, "jog x "), Vec::<String>::new());
        assert_eq!(completions(&helper, "pl"), vec!["place"]);
        let history = DefaultHistory::new();
        let hint = helper.hint("jog ", 4, &Context::new(&history));
        assert!(hint.is_some_and(|h| h.contains("j1..j6")));
    }
}
