//! pest errors rewritten in words: what was expected, what was found, and a guess at the fix.

use pest::error::{Error, ErrorVariant, InputLocation};

use super::parser::Rule;
use crate::diagnostic::{Code, Diagnostic};
use crate::lang::suggest::closest;
use crate::lang::units::Unit;
use crate::source::{FileId, Span};

/// Keywords that start a statement, for "did you mean" on the first word of a line.
const STATEMENT_WORDS: &[&str] = &[
    "moveJ", "moveL", "home", "suction", "wait", "log", "let", "proc", "repeat", "for", "import",
    "speed", "accel", "jerk", "tool", "table", "obstacle", "block", "expect",
];

/// Reserved words (the grammar's `reserved` rule): they cannot be names.
pub(super) const RESERVED: &[&str] = &[
    "import", "let", "proc", "repeat", "for", "moveJ", "moveL", "home", "via", "speed", "accel",
    "jerk", "in", "conf", "fly", "suction", "wait", "log", "tool", "pi",
];

/// Keywords of motion options.
const OPTION_WORDS: &[&str] = &["via", "speed", "accel", "in", "conf", "fly"];

/// Byte offset where the parse failed.
pub(super) fn position(e: &Error<Rule>) -> usize {
    match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    }
}

/// The diagnostic for a pest error in `text`; `commands` are words the caller also takes as
/// the first word of the text.
pub(super) fn describe(file: FileId, text: &str, e: &Error<Rule>, commands: &[&str]) -> Diagnostic {
    let raw = position(e).min(text.len());
    let found = found_at(text, raw);
    let shown = shown_found(&found, text, raw);
    // Where a line ends too soon, point just after its code, not after its comment.
    let at = if found.is_empty() {
        end_of_code(text, raw)
    } else {
        raw
    };
    let width = if found.is_empty() {
        text[at..].chars().next().map_or(0, char::len_utf8)
    } else {
        found.len()
    };
    let span = Span::new(file, at, at + width);
    let positives: Vec<Rule> = match &e.variant {
        ErrorVariant::ParsingError { positives, .. } => positives.clone(),
        ErrorVariant::CustomError { .. } => Vec::new(),
    };
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let before = text[line_start..at].trim();
    let line_end = text[at..].find('\n').map_or(text.len(), |i| at + i);
    let line = &text[line_start..line_end];

    if let Some(d) = special_case(file, text, at, &found, line_start, line) {
        return d;
    }

    // The file ends inside a `{ ... }` body.
    if text[raw..].trim().is_empty() {
        if let Some(open) = super::unclosed_brace(text) {
            return Diagnostic::error(
                Code::Syntax,
                Span::new(file, open, open + 1),
                "this `{` is never closed",
            )
            .label("opened here")
            .help("add a `}` on its own line where the body ends");
        }
    }

    // A `}` that closes nothing.
    if found == "}" && super::brace_depth(&text[..at]) <= 0 {
        return Diagnostic::error(Code::Syntax, span, "`}` without a matching `{`")
            .label("closes nothing")
            .help("remove it, or check the line that should open the body");
    }

    // A number directly followed by letters: a unit that does not exist.
    if starts_word(&found) && text[..at].ends_with(|c: char| c.is_ascii_digit()) {
        // The whole of what was meant as the unit: `mm/sec`, not only `mm`.
        let len = text[at..]
            .find(|c: char| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '/' | '^')))
            .unwrap_or(text.len() - at);
        let token = text[at..at + len].trim_end_matches(['/', '^']);
        return unknown_unit(Span::new(file, at, at + token.len()), token);
    }

    // An unclosed `(` on this line.
    if let Some(open) = unclosed_paren(&text[line_start..at]) {
        let open = line_start + open;
        // A call's `(` sits right after its name: `p(`.
        let called =
            text[line_start..open].ends_with(|c: char| c.is_ascii_alphanumeric() || c == '_');
        if found == "," && !called {
            return Diagnostic::error(Code::Syntax, span, "a list of values cannot stand here")
                .label("a second value")
                .with_secondary(Span::new(file, open, open + 1), "parentheses group one value")
                .help("a pose is `p(x, y, z, rx, ry, rz)` and joints are `j(q1, ..., q6)`; plain parentheses hold a single value");
        }
        return Diagnostic::error(
            Code::Syntax,
            span,
            format!("expected `,` or `)`, found {shown}"),
        )
        .label(format!("found {shown}"))
        .with_secondary(Span::new(file, open, open + 1), "this `(` is not closed")
        .help("close the parenthesis, or separate the values with commas");
    }

    // The first word of a statement that is neither a keyword nor a call.
    if let Some(word) = first_word_of_failed_statement(text, line_start, before) {
        let indent = text[line_start..].len() - text[line_start..].trim_start().len();
        let word_start = line_start + indent;
        let word_span = Span::new(file, word_start, word_start + word.len());
        let after = text[word_start + word.len()..].trim_start();
        let help = if after.starts_with('=') {
            format!("to bind a name, write `let {word} = ...`")
        } else if let Some(k) = closest(
            word,
            // A command stands only at the start of the text; on a tie the statement wins.
            (STATEMENT_WORDS.iter())
                .chain(commands.iter().filter(|_| line_start == 0))
                .copied(),
        ) {
            format!("did you mean `{k}`?")
        } else {
            "a statement starts with a keyword such as `moveJ`, `moveL`, `wait`, `suction`, or is \
             a procedure call `name(...)`"
                .to_string()
        };
        return Diagnostic::error(
            Code::Syntax,
            word_span,
            format!("`{word}` is not a statement"),
        )
        .label("unknown statement")
        .help(help);
    }

    let statement = line.split_whitespace().next().unwrap_or("");
    expected_here(span, &positives, before, (statement, &found), &shown)
}

/// The general case: what the grammar expected at `span` and what it found there, with a
/// "did you mean", what to give a keyword left without its value, or else the form of the
/// statement (`line_word`, the first word of the line, names it).
fn expected_here(
    span: Span,
    positives: &[Rule],
    before: &str,
    (line_word, found): (&str, &str),
    shown: &str,
) -> Diagnostic {
    let mut expected = expected_phrases(positives);
    // A line or `home` takes fewer options than a joint move.
    if before.starts_with("moveL") || before.starts_with("home") {
        for p in &mut expected {
            if p == ALL_OPTIONS {
                *p = "a motion option (`speed`, `accel`, `in`, `fly`)".to_string();
            }
        }
    }
    // pest names the innermost expression rule; the word before says what the slot is for.
    if expected.iter().any(|p| p == GENERIC_VALUE) {
        if let Some(slot) = slot_from_context(before) {
            expected.retain(|p| p != GENERIC_VALUE);
            expected.insert(0, slot.to_string());
        }
    }
    // The end of the line was wanted and found: what the grammar wanted has no phrase (the
    // `..` of a range).
    if found.is_empty() && expected == ["the end of the line"] {
        expected = vec![if line_word == "for" {
            "`..` and the end of the range".to_string()
        } else {
            "more".to_string()
        }];
    }
    // An option's keyword without a value it can take (`conf right`): the parse stops at the
    // keyword, which is no option as it stands; say so, with the option's form.
    let options_here: &[&str] = match line_word {
        "moveL" | "home" => &["speed", "accel", "in", "fly"],
        _ => OPTION_WORDS,
    };
    if positives.iter().any(|r| is_option_rule(*r)) && options_here.contains(&found) {
        let mut d = Diagnostic::error(
            Code::Syntax,
            span,
            format!("`{found}` is not followed by what it takes"),
        )
        .label(format!("`{found}` needs a value"));
        if let Some(help) = value_help(&format!("{before} {found}")) {
            d = d.help(help);
        }
        return d;
    }
    let message = if expected.is_empty() {
        format!("unexpected {shown}")
    } else {
        format!("expected {}, found {shown}", join_or(&expected))
    };
    let mut d = Diagnostic::error(Code::Syntax, span, message).label(format!("found {shown}"));
    let statement = before.split_whitespace().next().unwrap_or("");
    let suggestion = starts_word(found)
        .then(|| keyword_help(found, positives, statement))
        .flatten();
    let form = || form_help(line_word).map(str::to_string);
    if let Some(help) = suggestion.or_else(|| value_help(before)).or_else(form) {
        d = d.help(help);
    }
    d
}

/// The form of the statement a line starts with, for an error no closer help explains
/// (`block b at p(...)` without its `size`).
fn form_help(statement: &str) -> Option<&'static str> {
    Some(match statement {
        "block" => {
            "a block is `block NAME at p(x, y, z, 0, 0, rz) size (30, 30, 30)`: the centre of \
             its bottom face, then its size in mm"
        }
        "obstacle" => {
            "an obstacle is `obstacle NAME box (x, y, z) size (110, 230, 50)`: its centre, \
             then its full size in mm, in the base frame"
        }
        "table" => "write `table z 0mm`: the height of the table's top",
        "expect" => {
            "write `expect NAME on OTHER` or `expect NAME at p(...)`, optionally followed \
             by `within 3mm, 3deg`"
        }
        "suction" => "write `suction on` or `suction off`",
        "wait" => "write e.g. `wait 300ms`: one duration",
        "speed" => "write e.g. `speed joint 80%` or `speed linear 100mm/s`",
        "accel" => "write e.g. `accel joint 80%` or `accel linear 500mm/s^2`",
        "jerk" => "write e.g. `jerk joint 2500deg/s^3`",
        "tool" => {
            "write e.g. `tool p(0, 0, 50, 0, 0, 0)`: the tool point relative to the flange's \
             suction tip"
        }
        "log" => "write e.g. `log \"picked\"`: the text in double quotes",
        "import" => "write e.g. `import \"scene.arm\"`: the path in double quotes",
        "let" => "write `let NAME = value`",
        "proc" => "write `proc NAME(a, b) { ... }`, the `{` on the line of the name",
        "repeat" => "write `repeat 3 { ... }`",
        "for" => "write `for i in 0..3 { ... }`: `i` runs 0, 1, 2",
        "moveJ" => "write e.g. `moveJ p(300, 0, 200, 180, 0, 0)` or `moveJ A speed 50% fly`",
        "moveL" => "write e.g. `moveL p(300, 0, 200, 180, 0, 0)` or `moveL A speed 40mm/s`",
        "home" => "write `home`, optionally with `speed`, `accel`, `in` or `fly`",
        _ => return None,
    })
}

/// "Did you mean" for a word where the grammar wanted a keyword: chosen among the words valid
/// there (a motion's options depend on the motion), or, for a word that belongs to another
/// place, why it does not apply here.
fn keyword_help(found: &str, positives: &[Rule], statement: &str) -> Option<String> {
    if positives.iter().any(|r| is_option_rule(*r)) {
        let (valid, elsewhere): (&[&str], &[&str]) = match statement {
            "moveL" | "home" => (&["speed", "accel", "in", "fly"], &["via", "conf"]),
            _ => (OPTION_WORDS, &[]),
        };
        if let Some(k) = closest(found, valid.iter().copied()) {
            return Some(format!("did you mean `{k}`?"));
        }
        let exact = elsewhere.iter().copied().find(|k| *k == found);
        return exact.or_else(|| closest(found, elsewhere.iter().copied())).map(|k| {
            format!("`{k}` is an option of `moveJ` only; `{statement}` takes `speed`, `accel`, `in` and `fly`")
        });
    }
    let mut valid: Vec<&str> = Vec::new();
    for r in positives {
        let words: &[&str] = match r {
            Rule::on_off => &["on", "off"],
            Rule::axis if statement == "jerk" => &["joint"],
            Rule::axis => &["joint", "linear"],
            Rule::expect_on | Rule::expect_at => &["on", "at"],
            Rule::kw_size => &["size"],
            Rule::kw_at => &["at"],
            Rule::kw_on => &["on"],
            Rule::kw_z => &["z"],
            Rule::kw_box => &["box"],
            Rule::kw_within => &["within"],
            Rule::kw_in => &["in"],
            _ => &[],
        };
        for w in words {
            if !valid.contains(w) {
                valid.push(w);
            }
        }
    }
    if let Some(k) = closest(found, valid.iter().copied()) {
        return Some(format!("did you mean `{k}`?"));
    }
    (statement == "jerk" && closest(found, ["linear"]).is_some())
        .then(|| "only joints have a jerk setting: write `jerk joint 2500deg/s^3`".to_string())
}

/// Help for an option or statement keyword left without its value (`moveJ A speed`), by the
/// motion it is on. `before` is the line up to the error.
fn value_help(before: &str) -> Option<String> {
    let mut words = before.split_whitespace();
    let statement = words.next()?;
    let last = before.split_whitespace().last()?;
    let linear = statement == "moveL";
    Some(match (statement, last) {
        (_, "speed") if linear => "give `speed` a value: a ratio of the linear setting such as \
             `50%`, or a speed such as `40mm/s`"
            .to_string(),
        ("moveJ" | "home", "speed") => "give `speed` a value: a ratio of the arm's joint \
             limits such as `50%`, or a cap such as `60deg/s`"
            .to_string(),
        (_, "accel") if linear => "give `accel` a value: a ratio of the linear setting such as \
             `50%`, or an acceleration such as `500mm/s^2`"
            .to_string(),
        ("moveJ" | "home", "accel") => "give `accel` a value: a ratio of the arm's joint \
             limits such as `50%`, or a cap such as `300deg/s^2`"
            .to_string(),
        ("moveJ" | "moveL" | "home", "in") => {
            "give `in` the duration the motion is to take, e.g. `in 2s`".to_string()
        }
        ("moveJ", "via") => {
            "list the points to pass, e.g. `via p(300, 0, 250, 180, 0, 0)`".to_string()
        }
        ("moveJ", "conf") => "give `conf` its labels in parentheses, e.g. \
                              `conf(right, up, noflip)`"
            .to_string(),
        ("wait", "wait") => "say how long, e.g. `wait 300ms`".to_string(),
        ("speed", "joint") => "write e.g. `speed joint 80%` or `speed joint 60deg/s`".to_string(),
        ("speed", "linear") => "write e.g. `speed linear 100mm/s`".to_string(),
        ("accel", "joint") => {
            "write e.g. `accel joint 80%` or `accel joint 300deg/s^2`".to_string()
        }
        ("accel", "linear") => "write e.g. `accel linear 500mm/s^2`".to_string(),
        ("jerk", "joint") => "write e.g. `jerk joint 2500deg/s^3`".to_string(),
        _ => return None,
    })
}

/// The phrase for the options of a joint move.
const ALL_OPTIONS: &str = "a motion option (`via`, `speed`, `accel`, `in`, `conf`, `fly`)";

/// The phrase for "any expression"; refined from context when possible.
const GENERIC_VALUE: &str = "a value such as `10mm`, `p(...)` or a name";

/// What belongs after the last word before the error, when that word says.
fn slot_from_context(before: &str) -> Option<&'static str> {
    let last = before
        .rsplit(|c: char| c.is_whitespace())
        .next()
        .unwrap_or("");
    Some(match last {
        "moveJ" | "moveL" | "tool" | "at" => "a target: a pose `p(...)`, joints `j(...)` or a name",
        "in" if before.starts_with("for") => "the start of the range, a whole number such as `0`",
        l if l.ends_with("..") && before.starts_with("for") => {
            "the end of the range, a whole number such as `3`"
        }
        "wait" | "in" => "a duration such as `300ms`",
        "via" => "a via point: a pose, joints or a name",
        "speed" if before.starts_with("moveL") => "a speed such as `50%` or `40mm/s`",
        "speed" if before.starts_with("moveJ") || before.starts_with("home") => {
            "a speed such as `50%` or `60deg/s`"
        }
        "speed" => "a speed such as `80%` or `100mm/s`",
        "accel" if before.starts_with("moveL") => "an acceleration such as `50%` or `500mm/s^2`",
        "accel" if before.starts_with("moveJ") || before.starts_with("home") => {
            "an acceleration such as `50%` or `300deg/s^2`"
        }
        "repeat" => "a number of repetitions such as `3`",
        "=" => "a value for the name",
        "z" => "a height such as `0mm`",
        "joint" | "linear" if before.starts_with("jerk") => "a jerk such as `2500deg/s^3`",
        "joint" if before.starts_with("speed") => "a speed such as `80%` or `60deg/s`",
        "linear" if before.starts_with("speed") => "a speed such as `100mm/s`",
        "joint" if before.starts_with("accel") => "an acceleration such as `80%` or `300deg/s^2`",
        "linear" if before.starts_with("accel") => "an acceleration such as `500mm/s^2`",
        "accel" | "joint" | "linear" => "an acceleration such as `50%` or `500mm/s^2`",
        _ => return None,
    })
}

/// Just after the last character of code before `at` on its line (outside a comment), or `at`
/// when the line has none.
fn end_of_code(text: &str, at: usize) -> usize {
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    super::code_chars(&text[line_start..at])
        .filter(|(_, c)| !c.is_whitespace())
        .last()
        .map_or(at, |(i, c)| line_start + i + c.len_utf8())
}

/// The offset of the last `(` in `line` that is not closed.
fn unclosed_paren(line: &str) -> Option<usize> {
    let mut open = Vec::new();
    for (i, c) in super::code_chars(line) {
        match c {
            '(' => open.push(i),
            ')' => {
                open.pop();
            }
            _ => {}
        }
    }
    open.last().copied()
}

/// `2sec`: the unit does not exist; suggest the one meant.
fn unknown_unit(span: Span, found: &str) -> Diagnostic {
    let lower = found.to_ascii_lowercase();
    let not_a_unit = |help: &str| {
        Diagnostic::error(Code::Syntax, span, format!("unknown unit `{found}`"))
            .label("not a unit")
            .help(help.to_string())
    };
    if lower.starts_with("min") {
        return not_a_unit("minutes are not a unit; write seconds, e.g. `120s`");
    }
    if matches!(lower.as_str(), "h" | "hr" | "hrs" | "hour" | "hours") {
        return not_a_unit("hours are not a unit; write seconds, e.g. `3600s` for an hour");
    }
    if matches!(
        found,
        "um" | "µm" | "μm" | "micron" | "microns" | "micrometer" | "micrometre"
    ) {
        return not_a_unit("micrometres are not a unit; write mm, e.g. `0.005mm` for 5 µm");
    }
    if found.ends_with("/s^3") && !found.starts_with("deg") && !found.starts_with("rad") {
        return Diagnostic::error(Code::Syntax, span, format!("unknown unit `{found}`"))
            .label("not a unit")
            .help("jerk exists only for joints: `jerk joint 2500deg/s^3` (or `rad/s^3`)");
    }
    let symbols: Vec<&str> = Unit::ALL.iter().map(|(_, s)| *s).collect();
    let help = match meant_unit(found) {
        Some(unit) => format!("did you mean `{unit}`?"),
        None => format!("units are {}", symbols.join(", ")),
    };
    Diagnostic::error(Code::Syntax, span, format!("unknown unit `{found}`"))
        .label("not a unit")
        .help(help)
}

/// The unit a misspelt one most likely means (`sec` is `s`, `degrees` is `deg`, `mm/sec` is
/// `mm/s`).
fn meant_unit(found: &str) -> Option<String> {
    const ALIASES: &[(&str, &str)] = &[
        ("sec", "s"),
        ("secs", "s"),
        ("second", "s"),
        ("seconds", "s"),
        ("msec", "ms"),
        ("millis", "ms"),
        ("degree", "deg"),
        ("degrees", "deg"),
        ("degs", "deg"),
        ("rads", "rad"),
        ("radian", "rad"),
        ("radians", "rad"),
        ("millimeter", "mm"),
        ("millimetre", "mm"),
        ("millimeters", "mm"),
        ("millimetres", "mm"),
        ("percent", "%"),
    ];
    let symbols: Vec<&'static str> = Unit::ALL.iter().map(|(_, s)| *s).collect();
    let alias = |word: &str| {
        let lower = word.to_ascii_lowercase();
        ALIASES
            .iter()
            .find(|(alias, _)| *alias == lower)
            .map(|(_, unit)| *unit)
    };
    if let Some(unit) = alias(found) {
        return Some(unit.to_string());
    }
    // `mm/sec`, `deg/secs^2`: each part on its own.
    if let Some((top, bottom)) = found.split_once('/') {
        let (per, power) = bottom.split_once('^').map_or((bottom, ""), |(b, p)| (b, p));
        // `mm/s2`, `deg/s3`: the power without its `^`.
        let (per, power) = match per.strip_suffix(['2', '3']) {
            Some(base) if power.is_empty() && !base.is_empty() => (base, &per[base.len()..]),
            _ => (per, power),
        };
        let tops = ["mm", "cm", "m", "deg", "rad"];
        let top = if tops.contains(&top) {
            top
        } else {
            alias(top).or_else(|| closest(top, tops)).unwrap_or(top)
        };
        let per = if per == "s" {
            per
        } else {
            alias(per).or_else(|| closest(per, ["s"])).unwrap_or(per)
        };
        let power = if power.is_empty() {
            String::new()
        } else {
            format!("^{power}")
        };
        let unit = format!("{top}/{per}{power}");
        if symbols.contains(&unit.as_str()) && unit != found {
            return Some(unit);
        }
    }
    closest_same_length(found, &symbols)
        .or_else(|| {
            let spelled = closest(found, ALIASES.iter().map(|(a, _)| *a))?;
            alias(spelled)
        })
        .map(str::to_string)
}

/// The unit nearest `found`, preferring among the nearest one of the same length: `mn` is
/// `mm` (one key off), not `m`, which is a thousand times more.
fn closest_same_length<'a>(found: &str, symbols: &[&'a str]) -> Option<&'a str> {
    let best = closest(found, symbols.iter().copied())?;
    // `ss` is `s` with a key pressed twice.
    let mut once: Vec<char> = found.chars().collect();
    once.dedup();
    if once.iter().collect::<String>() == best {
        return Some(best);
    }
    let d = crate::lang::suggest::distance(found, best);
    let length = found.chars().count();
    let same = symbols
        .iter()
        .copied()
        .filter(|s| *s != found && s.chars().count() == length)
        .find(|s| crate::lang::suggest::distance(found, s) == d);
    Some(same.unwrap_or(best))
}

/// Mistakes common enough to deserve their own words.
fn special_case(
    file: FileId,
    text: &str,
    at: usize,
    found: &str,
    line_start: usize,
    line: &str,
) -> Option<Diagnostic> {
    let span = Span::new(file, at, at + found.len().max(1));
    let before = text[line_start..at].trim_end();
    non_ascii_name(file, line_start, line)
        .or_else(|| reserved_name(found, before, span))
        .or_else(|| text_problem(file, at, found, &line[at - line_start..], span))
        .or_else(|| unit_problem(file, text, at, found, line_start, span))
        .or_else(|| proc_without_params(file, line_start, line))
        .or_else(|| other_language_form(file, line_start, line))
}

/// A name with letters outside ASCII.
fn non_ascii_name(file: FileId, line_start: usize, line: &str) -> Option<Diagnostic> {
    let (offset, word) = non_ascii_word(line)?;
    let start = line_start + offset;
    let label = word.chars().find(|c| !c.is_ascii()).map_or_else(
        || "not ASCII".to_string(),
        |c| format!("`{c}` ({}) is not ASCII", super::chars::code_point(c)),
    );
    Some(
        Diagnostic::error(
            Code::Syntax,
            Span::new(file, start, start + word.len()),
            format!("`{word}` cannot be a name"),
        )
        .label(label)
        .help("names use ASCII letters, digits and `_`; rename it"),
    )
}

/// A reserved word where a name belongs.
fn reserved_name(found: &str, before: &str, span: Span) -> Option<Diagnostic> {
    let name_expected = before.ends_with("let")
        || before.ends_with("for")
        || before.ends_with('(')
        || before.ends_with(',');
    (RESERVED.contains(&found) && name_expected).then(|| {
        Diagnostic::error(
            Code::Syntax,
            span,
            format!("`{found}` is a reserved word and cannot be a name"),
        )
        .label("reserved")
        .help(format!("choose another name, e.g. `{found}_`"))
    })
}

/// A text that is not closed, or has an escape that does not exist. `rest` starts at the
/// opening quote.
fn text_problem(
    file: FileId,
    at: usize,
    found: &str,
    rest: &str,
    span: Span,
) -> Option<Diagnostic> {
    if found != "\"" {
        return None;
    }
    let inside = &rest[1..];
    let mut chars = inside.char_indices();
    while let Some((i, c)) = chars.next() {
        match c {
            '"' => return None,
            '\\' => {
                if let Some((_, other)) = chars
                    .next()
                    .filter(|(_, e)| !matches!(e, '"' | '\\' | 'n' | 't'))
                {
                    let start = at + 1 + i;
                    return Some(
                        Diagnostic::error(
                            Code::Syntax,
                            Span::new(file, start, start + 1 + other.len_utf8()),
                            format!("unknown escape `\\{other}` in a text"),
                        )
                        .label("not an escape")
                        .help("the escapes are `\\\"`, `\\\\`, `\\n` and `\\t`; write `\\\\` for a backslash"),
                    );
                }
            }
            _ => {}
        }
    }
    Some(
        Diagnostic::error(Code::Syntax, span, "this text is not closed")
            .label("opened here")
            .help("end it with `\"` on the same line"),
    )
}

/// A number, a space, then its unit (`2 s`, `30 mm/s`, `2 sec`); or a unit with more after it
/// (`mm/s^3`), where the whole word is the unknown unit.
fn unit_problem(
    file: FileId,
    text: &str,
    at: usize,
    found: &str,
    line_start: usize,
    span: Span,
) -> Option<Diagnostic> {
    let before = text[line_start..at].trim_end();
    let spaced = text[line_start..at].ends_with(char::is_whitespace);
    if let Some(number) = trailing_number(before).filter(|_| spaced) {
        let unit = Unit::ALL
            .iter()
            .map(|(_, s)| *s)
            .filter(|u| {
                text[at..].starts_with(u)
                    && !text[at + u.len()..].starts_with(|c: char| c.is_ascii_alphanumeric())
            })
            .max_by_key(|u| u.len())
            .map(str::to_string)
            .or_else(|| starts_word(found).then(|| meant_unit(found)).flatten());
        if let Some(unit) = unit {
            return Some(
                Diagnostic::error(Code::Syntax, span, "a unit follows its number directly")
                    .label("separated from its number")
                    .help(format!("write `{number}{unit}`, without the space")),
            );
        }
    }
    if at > 0 && (found.starts_with('^') || found.starts_with('/')) {
        let start = text[..at]
            .rfind(|c: char| c.is_ascii_digit() || c == '.')
            .map(|i| i + 1)?;
        let end = text[at..]
            .find(|c: char| c.is_whitespace() || c == ',' || c == ')')
            .map_or(text.len(), |i| at + i);
        let token = &text[start..end];
        if token.starts_with(|c: char| c.is_ascii_alphabetic()) {
            return Some(unknown_unit(Span::new(file, start, end), token));
        }
    }
    None
}

/// `proc name { ... }` without its parameter list.
fn proc_without_params(file: FileId, line_start: usize, line: &str) -> Option<Diagnostic> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let plain_name = |w: &&str| w.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if words.first() != Some(&"proc")
        || !words.get(1).is_some_and(plain_name)
        || !words.get(2).is_some_and(|w| w.starts_with('{'))
    {
        return None;
    }
    let name = words[1];
    let start = line_start + line.find("proc").unwrap_or(0);
    Some(
        Diagnostic::error(
            Code::Syntax,
            Span::new(file, start, start + 4 + 1 + name.len()),
            "a procedure lists its parameters in parentheses",
        )
        .label("no `(...)` after the name")
        .help(format!(
            "write `proc {name}() {{ ... }}`, with its parameters between the parentheses"
        )),
    )
}

/// A form from another language that armscript writes its own way: `let a := ...` (Pascal,
/// Go) and `for i in range(3)` (Python).
fn other_language_form(file: FileId, line_start: usize, line: &str) -> Option<Diagnostic> {
    let code = line.split('#').next().unwrap_or(line);
    let words: Vec<&str> = code.split_whitespace().collect();
    if words.first() == Some(&"let") {
        let at = code.find(":=")?;
        let name = words
            .get(1)
            .and_then(|w| w.split(":=").next())
            .filter(|w| !w.is_empty())
            .unwrap_or("a");
        let start = line_start + at;
        return Some(
            Diagnostic::error(
                Code::Syntax,
                Span::new(file, start, start + 2),
                "`let` binds a name with `=`",
            )
            .label("not `=`")
            .help(format!("write `let {name} = ...`")),
        );
    }
    if words.first() == Some(&"for") && words.get(2) == Some(&"in") {
        let at = code.find("range(")?;
        let close = at + code[at..].find(')')?;
        if code[at + 6..close].contains('(') {
            return None;
        }
        let inside: Vec<&str> = code[at + 6..close].split(',').map(str::trim).collect();
        let (from, to) = match inside.as_slice() {
            [n] => ("0", *n),
            [a, b] => (*a, *b),
            _ => return None,
        };
        let name = words.get(1).copied().unwrap_or("i");
        let start = line_start + at;
        return Some(
            Diagnostic::error(
                Code::Syntax,
                Span::new(file, start, line_start + close + 1),
                "a `for` loop runs over a range written `A..B`",
            )
            .label("not a range")
            .help(match (from.parse::<i64>(), to.parse::<i64>()) {
                (Ok(a), Ok(b)) if a < b => format!(
                    "write `for {name} in {from}..{to}` ({name} takes {a} to {}, as in Python)",
                    b - 1
                ),
                _ => format!(
                    "write `for {name} in {from}..{to}` ({name} from {from} up to {to} - 1)"
                ),
            }),
        );
    }
    None
}

/// The first word of `line` (outside texts and comments) that mixes in letters outside ASCII,
/// with its offset.
fn non_ascii_word(line: &str) -> Option<(usize, &str)> {
    let (index, _) = super::code_chars(line).find(|(_, c)| !c.is_ascii() && c.is_alphabetic())?;
    let start = line[..index]
        .rfind(|c: char| !(c.is_alphanumeric() || c == '_'))
        .map_or(0, |i| {
            i + line[i..].chars().next().map_or(1, char::len_utf8)
        });
    let end = line[index..]
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .map_or(line.len(), |i| index + i);
    Some((start, &line[start..end]))
}

/// The number `text` ends with, if it ends with one.
fn trailing_number(text: &str) -> Option<&str> {
    let start = text
        .char_indices()
        .rev()
        .find(|&(_, c)| !(c.is_ascii_digit() || c == '.'))
        .map_or(0, |(i, c)| i + c.len_utf8());
    let number = &text[start..];
    if number.is_empty() || !number.starts_with(|c: char| c.is_ascii_digit()) {
        return None;
    }
    match text[..start].chars().next_back() {
        // `1e5`: the mantissa is part of the number.
        Some('e' | 'E') if trailing_number(&text[..start - 1]).is_some() => {
            let mantissa = trailing_number(&text[..start - 1]).unwrap_or("");
            Some(&text[start - 1 - mantissa.len()..])
        }
        // `b1`, `p_2`: the end of a name, not a number.
        Some(c) if c.is_alphanumeric() || c == '_' => None,
        _ => Some(number),
    }
}

/// When the parse failed right after the first word of a line, and that word is not a keyword
/// and not followed by `(`: the word.
fn first_word_of_failed_statement<'t>(
    text: &'t str,
    line_start: usize,
    before: &'t str,
) -> Option<&'t str> {
    let line = text[line_start..].trim_start();
    let word_len = line
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(line.len());
    let word = &line[..word_len];
    let after_word = line[word_len..].trim_start();
    let failed_at_start = before.is_empty();
    let failed_after_word = before == word;
    if word.is_empty()
        || !word.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
        || STATEMENT_WORDS.contains(&word)
        || after_word.starts_with('(')
        || !(failed_at_start || failed_after_word)
    {
        return None;
    }
    Some(word)
}

/// The word or character at `at`.
fn found_at(text: &str, at: usize) -> String {
    let rest = &text[at..];
    let word_len = rest
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(rest.len());
    if word_len > 0 {
        rest[..word_len].to_string()
    } else {
        rest.chars()
            .next()
            .filter(|c| *c != '\n' && *c != '\r')
            .map(String::from)
            .unwrap_or_default()
    }
}

fn shown_found(found: &str, text: &str, at: usize) -> String {
    if at >= text.len() {
        "the end of the file".to_string()
    } else if found.is_empty() {
        "the end of the line".to_string()
    } else {
        format!("`{found}`")
    }
}

fn starts_word(s: &str) -> bool {
    s.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
}

fn is_option_rule(r: Rule) -> bool {
    matches!(
        r,
        Rule::via_opt
            | Rule::speed_opt
            | Rule::accel_opt
            | Rule::in_opt
            | Rule::conf_opt
            | Rule::fly_opt
    )
}

/// What the grammar wanted, in words, without repeats. Operators are never listed: they only
/// show that an expression may end here. "The end of the line" is added when the statement
/// could end (only options or operators were expected).
fn expected_phrases(positives: &[Rule]) -> Vec<String> {
    let mut phrases: Vec<String> = Vec::new();
    let options = positives.iter().any(|r| is_option_rule(*r));
    let operators = positives
        .iter()
        .any(|r| matches!(r, Rule::add_op | Rule::mul_op));
    for r in positives {
        let skip = matches!(r, Rule::add_op | Rule::mul_op | Rule::EOI)
            || is_option_rule(*r)
            || (options && *r == Rule::kw_in);
        if skip {
            continue;
        }
        if let Some(p) = phrase(*r) {
            if !phrases.iter().any(|q| q == p) {
                phrases.push(p.to_string());
            }
        }
    }
    if options {
        phrases.push(ALL_OPTIONS.to_string());
    }
    let could_end =
        options || (phrases.is_empty() && (operators || positives.contains(&Rule::EOI)));
    if could_end {
        phrases.push("the end of the line".to_string());
    }
    phrases
}

fn phrase(r: Rule) -> Option<&'static str> {
    Some(match r {
        Rule::target => "a target: a pose `p(...)`, joints `j(...)` or a name",
        Rule::via_point => "a via point: a pose, joints or a name",
        Rule::duration => "a duration such as `300ms`",
        Rule::speed => "a speed such as `80%` or `100mm/s`",
        Rule::accel => "an acceleration such as `50%` or `500mm/s^2`",
        Rule::jerk => "a jerk such as `2500deg/s^3`",
        Rule::count => "a number of repetitions such as `3`",
        Rule::range_start | Rule::range_end => "a whole number such as `0`",
        Rule::height => "a height such as `0mm`",
        Rule::triple => "three values in parentheses such as `(30, 30, 30)`",
        Rule::tolerance => "a tolerance such as `3mm` or `3deg`",
        Rule::value
        | Rule::expr
        | Rule::product
        | Rule::unary
        | Rule::paren
        | Rule::call
        | Rule::quantity
        | Rule::number
        | Rule::pi
        | Rule::name
        | Rule::neg => GENERIC_VALUE,
        Rule::path => "a path in double quotes such as `\"scene.arm\"`",
        Rule::text | Rule::string | Rule::string_inner => {
            "a text in double quotes such as `\"picked\"`"
        }
        Rule::ident | Rule::conf_label => "a name",
        Rule::params => "parameter names",
        Rule::on_off => "`on` or `off`",
        Rule::axis => "`joint` or `linear`",
        Rule::body => "a `{ ... }` body",
        Rule::expect_on | Rule::expect_at => "`on BLOCK` or `at POSE`",
        Rule::within | Rule::kw_within => "`within`",
        Rule::kw_size => "`size`",
        Rule::kw_at => "`at`",
        Rule::kw_on => "`on`",
        Rule::kw_z => "`z`",
        Rule::kw_box => "`box`",
        Rule::kw_in => "`in`",
        Rule::import_stmt
        | Rule::let_stmt
        | Rule::proc_def
        | Rule::repeat_stmt
        | Rule::for_stmt
        | Rule::motion
        | Rule::home_stmt
        | Rule::suction_stmt
        | Rule::wait_stmt
        | Rule::log_stmt
        | Rule::speed_setting
        | Rule::accel_setting
        | Rule::jerk_setting
        | Rule::tool_setting
        | Rule::table_stmt
        | Rule::obstacle_stmt
        | Rule::block_stmt
        | Rule::expect_stmt
        | Rule::call_stmt => "a statement",
        _ => return None,
    })
}

fn join_or(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} or {last}", rest.join(", ")),
    }
}
