//! Parsing: text to the typed AST. The only module that sees pest types.
//!
//! A syntax error does not stop the parse: the statement it is in is blanked out (replaced by
//! spaces, so every offset stays valid) and the file is parsed again, so one run reports every
//! syntax error of a file. A statement that opens a `{` body is blanked through its closing
//! `}`, and names it would have bound are remembered so later uses of them are not reported as
//! unknown.

mod chars;
mod errors;
mod lower;

use pest::Parser as _;

use super::ast;
use crate::diagnostic::{Code, Diagnostic};
use crate::source::{FileId, Span};

#[allow(missing_docs, unreachable_pub, clippy::pedantic)]
mod parser {
    #[derive(pest_derive::Parser)]
    #[grammar = "../grammar/arm.pest"]
    pub struct ArmParser;
}

use parser::{ArmParser, Rule};

/// Most syntax errors reported for one file; past this the rest is likely noise.
const MAX_SYNTAX_ERRORS: usize = 50;

/// The result of parsing one file.
#[derive(Debug)]
pub struct Parsed {
    /// The statements that parsed (the whole file when there was no error).
    pub file: ast::File,
    /// Syntax errors, in the order of the text.
    pub errors: Vec<Diagnostic>,
    /// Names that a blanked-out statement would have bound (`let x = ...` with a syntax
    /// error): uses of them are not reported again as unknown.
    pub poisoned: Vec<String>,
}

/// Deepest nesting of `(` and `{` a file may have: the parser and evaluator recurse on it.
pub const MAX_NESTING: usize = 64;

/// Most operators (`+ - * /`) on one line. An expression never spans lines, so this bounds the
/// depth of every expression tree, which evaluation walks recursively.
pub const MAX_OPERATORS_PER_LINE: usize = 256;

/// Parses a whole file, recovering from syntax errors statement by statement.
pub fn parse_file(file: FileId, text: &str) -> Parsed {
    parse_input(file, text, &[])
}

/// Parses a whole file like [`parse_file`], where `commands` are other words a caller accepts
/// as the first word of the text (the REPL's `jog`, `where`, ...): a misspelt first word may
/// be taken for one of them.
pub fn parse_input(file: FileId, text: &str, commands: &[&str]) -> Parsed {
    if let std::borrow::Cow::Owned(fixed) = crate::source::with_line_feeds(text) {
        return parse_input(file, &fixed, commands);
    }
    // A byte-order mark (Windows editors write one) is not part of the script.
    let bom = '\u{feff}';
    if let Some(rest) = text.strip_prefix(bom) {
        let mut without = " ".repeat(bom.len_utf8());
        without.push_str(rest);
        return parse_input(file, &without, commands);
    }
    if let Some((at, why)) = too_complex(text) {
        let d = syntax_error(Span::new(file, at, at + 1), why)
            .label("here")
            .help("split the expression or the bodies into `let`s and procedures");
        return Parsed {
            file: ast::File {
                statements: Vec::new(),
            },
            errors: vec![d],
            poisoned: Vec::new(),
        };
    }
    let mut work = text.to_string();
    let mut errors = Vec::new();
    let mut poisoned = Vec::new();
    // Lines with characters that do not belong in code (a typographic minus, a full-width
    // comma, a NUL byte) are reported as such and left out, like a line with a syntax error.
    let strays = chars::scan(file, text);
    if let Some(d) = strays.whole_file {
        return Parsed {
            file: ast::File {
                statements: Vec::new(),
            },
            errors: vec![d],
            poisoned: Vec::new(),
        };
    }
    for (d, at) in strays.lines {
        errors.push(d);
        let region = recovery_region(text, at);
        poisoned.extend(bound_names(&text[region.clone()]));
        blank(&mut work, region);
    }
    loop {
        match ArmParser::parse(Rule::file, &work) {
            Ok(mut pairs) => {
                let lower = lower::Lower::new(file);
                let ast = pairs.next().map_or_else(
                    || ast::File {
                        statements: Vec::new(),
                    },
                    |pair| lower.file(pair),
                );
                let (lowering, names) = lower.into_errors();
                errors.extend(lowering);
                errors.sort_by_key(|d| d.primary.span.start);
                poisoned.extend(names);
                return Parsed {
                    file: ast,
                    errors,
                    poisoned,
                };
            }
            Err(e) => {
                let position = errors::position(&e);
                errors.push(errors::describe(file, &work, &e, commands));
                let region = recovery_region(&work, position);
                poisoned.extend(bound_names(&work[region.clone()]));
                let changed = blank(&mut work, region);
                if !changed || errors.len() >= MAX_SYNTAX_ERRORS {
                    return Parsed {
                        file: ast::File {
                            statements: Vec::new(),
                        },
                        errors,
                        poisoned,
                    };
                }
            }
        }
    }
}

/// Where the text first nests deeper than [`MAX_NESTING`] or puts more than
/// [`MAX_OPERATORS_PER_LINE`] operators on a line, and which.
fn too_complex(text: &str) -> Option<(usize, &'static str)> {
    let mut depth = 0_usize;
    let mut operators = 0_usize;
    for (i, c) in code_chars(text) {
        match c {
            '(' | '{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some((i, "too deeply nested (more than 64 open `(` and `{`)"));
                }
            }
            ')' | '}' => depth = depth.saturating_sub(1),
            '+' | '-' | '*' | '/' => {
                operators += 1;
                if operators > MAX_OPERATORS_PER_LINE {
                    return Some((
                        i,
                        "too long an expression (more than 256 operators on a line)",
                    ));
                }
            }
            '\n' => operators = 0,
            _ => {}
        }
    }
    None
}

/// Whether `text` is a name the language can bind: a letter or `_`, then letters, digits and
/// `_`, and not a reserved word.
pub fn is_identifier(text: &str) -> bool {
    ArmParser::parse(Rule::ident, text)
        .ok()
        .and_then(|mut pairs| pairs.next())
        .is_some_and(|pair| pair.as_str().len() == text.len())
}

/// The words statements start with and the words of their options, for completion and help.
pub const KEYWORDS: &[&str] = &[
    "import", "let", "proc", "repeat", "for", "in", "moveJ", "moveL", "home", "via", "speed",
    "accel", "jerk", "conf", "fly", "suction", "on", "off", "wait", "log", "tool", "linear",
    "joint", "table", "obstacle", "box", "size", "block", "at", "expect", "within", "pi",
];

/// Parses a single expression (e.g. the `--from` joint state).
pub fn parse_expr(file: FileId, text: &str) -> Result<ast::Expr, Diagnostic> {
    let strays = chars::scan(file, text);
    if let Some(d) = strays
        .whole_file
        .or_else(|| strays.lines.into_iter().next().map(|(d, _)| d))
    {
        return Err(d);
    }
    if let Some((at, why)) = too_complex(text) {
        return Err(syntax_error(Span::new(file, at, at + 1), why));
    }
    match ArmParser::parse(Rule::lone_expr, text) {
        Ok(mut pairs) => {
            let lower = lower::Lower::new(file);
            let pair = pairs
                .next()
                .ok_or_else(|| lower::internal(Span::new(file, 0, text.len())))?;
            lower.lone_expr(pair)
        }
        Err(e) => Err(errors::describe(file, text, &e, &[])),
    }
}

/// The bytes to blank after an error at `position`: its line; through the matching `}` when
/// that line opens a body; the unclosed body when the error is at the end of the file.
fn recovery_region(text: &str, position: usize) -> std::ops::Range<usize> {
    let position = position.min(text.len());
    // A `}` that closes nothing: only it goes, not the line (which may close a body too).
    if text[position..].starts_with('}') && brace_depth(&text[..position]) <= 0 {
        return position..position + 1;
    }
    let line_start = text[..position].rfind('\n').map_or(0, |i| i + 1);
    let rest_is_blank = text[position..].trim().is_empty();
    if rest_is_blank {
        // Missing `}`: blank from the unclosed `{` to the end.
        if let Some(open) = unclosed_brace(text) {
            let start = text[..open].rfind('\n').map_or(0, |i| i + 1);
            return start..text.len();
        }
        return line_start..text.len();
    }
    let line_end = text[position..]
        .find('\n')
        .map_or(text.len(), |i| position + i);
    let mut depth = brace_depth(&text[line_start..line_end]);
    if depth <= 0 {
        return line_start..line_end;
    }
    // The line opens a body: extend to where it closes.
    let mut end = line_end;
    for (offset, c) in code_chars(&text[line_end..]) {
        end = line_end + offset + c.len_utf8();
        match c {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
            _ => {}
        }
    }
    line_start..end
}

/// Characters outside strings and comments, with their byte offsets.
pub(super) fn code_chars(text: &str) -> impl Iterator<Item = (usize, char)> + '_ {
    let mut in_string = false;
    let mut in_comment = false;
    let mut escaped = false;
    text.char_indices().filter(move |&(_, c)| {
        if in_comment {
            if c == '\n' {
                in_comment = false;
            }
            return false;
        }
        if in_string {
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' || c == '\n' {
                in_string = false;
            }
            return false;
        }
        match c {
            '"' => {
                in_string = true;
                false
            }
            '#' => {
                in_comment = true;
                false
            }
            _ => true,
        }
    })
}

pub(super) fn brace_depth(text: &str) -> i32 {
    code_chars(text).fold(0, |d, (_, c)| match c {
        '{' => d + 1,
        '}' => d - 1,
        _ => d,
    })
}

/// The offset of the last `{` that is never closed.
pub(super) fn unclosed_brace(text: &str) -> Option<usize> {
    let mut open = Vec::new();
    for (i, c) in code_chars(text) {
        match c {
            '{' => open.push(i),
            '}' => {
                open.pop();
            }
            _ => {}
        }
    }
    open.first().copied()
}

/// Names a blanked region would have bound: `let x`, `proc x`, `block x`, `obstacle x`.
pub(super) fn bound_names(region: &str) -> Vec<String> {
    region
        .lines()
        .filter_map(|line| {
            let mut words = line.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'));
            let words: Vec<&str> = words.by_ref().filter(|w| !w.is_empty()).take(2).collect();
            match words.as_slice() {
                [kw, name] if matches!(*kw, "let" | "proc" | "block" | "obstacle") => {
                    Some((*name).to_string())
                }
                _ => None,
            }
        })
        .collect()
}

/// Replaces every character of `region` but newlines with spaces of the same byte length, so
/// offsets stay valid. Returns whether anything changed.
fn blank(text: &mut String, region: std::ops::Range<usize>) -> bool {
    let mut start = region.start.min(text.len());
    let mut end = region.end.min(text.len());
    while !text.is_char_boundary(start) {
        start -= 1;
    }
    while !text.is_char_boundary(end) {
        end += 1;
    }
    let original = &text[start..end];
    let blanked: String = original
        .chars()
        .map(|c| {
            if c == '\n' {
                "\n".to_string()
            } else {
                " ".repeat(c.len_utf8())
            }
        })
        .collect();
    let changed = blanked != original;
    text.replace_range(start..end, &blanked);
    changed
}

/// A syntax error for something the grammar accepts but the language does not.
pub(crate) fn syntax_error(span: Span, message: impl Into<String>) -> Diagnostic {
    Diagnostic::error(Code::Syntax, span, message)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Parsed {
        parse_file(FileId(0), text)
    }

    #[test]
    fn the_lab_script_parses() {
        let text = r#"import "lab5_scene.arm"

let A = p(370, -90, 115, 180, 0, -90)
proc pick(at) {
    moveJ above(at, 50mm)
    moveL at speed 30mm/s
    suction on
    wait 300ms
    moveL above(at, 50mm)
}
home
moveL A speed 60mm/s fly
pick(top(b1))
expect b2 on b1
"#;
        let parsed = parse(text);
        assert!(parsed.errors.is_empty(), "{:?}", parsed.errors);
        assert_eq!(parsed.file.statements.len(), 7);
    }

    #[test]
    fn every_broken_statement_is_reported_and_the_rest_parses() {
        let text =
            "moveJ j(0, 0, 0, 0, 0, 0)\nmoveL A speeed 30mm/s\nwait 2s\nmovel B\nlog \"ok\"\n";
        let parsed = parse(text);
        assert_eq!(parsed.errors.len(), 2, "{:?}", parsed.errors);
        assert_eq!(parsed.file.statements.len(), 3);
    }

    #[test]
    fn a_broken_body_header_blanks_the_whole_body() {
        let text = "proc pick(at {\n    moveJ at\n}\nwait 1s\n";
        let parsed = parse(text);
        assert_eq!(parsed.errors.len(), 1, "{:?}", parsed.errors);
        assert_eq!(parsed.file.statements.len(), 1);
        assert_eq!(parsed.poisoned, ["pick"]);
    }

    #[test]
    fn an_unclosed_body_is_one_error() {
        let parsed = parse("wait 1s\nrepeat 2 {\n    wait 1s\n");
        assert_eq!(parsed.errors.len(), 1, "{:?}", parsed.errors);
        assert_eq!(parsed.file.statements.len(), 1);
    }

    #[test]
    fn non_ascii_text_is_blanked_safely() {
        let parsed = parse("wait 1s\nmoveJ ünïcödé ±\nwait 2s\n");
        assert_eq!(parsed.errors.len(), 1);
        assert_eq!(parsed.file.statements.len(), 2);
    }
}
