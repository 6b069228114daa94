//! Characters that do not belong in a script's code: typographic minus signs and dashes,
//! no-break spaces and smart quotes from a PDF or a word processor, the full-width commas,
//! parentheses and digits a Chinese input method types, NUL bytes. Each is named (`U+2212
//! MINUS SIGN`) with the ASCII to write instead.
//!
//! Texts and comments may hold any character; the code around them is ASCII. A line with such
//! a character is reported once, pointing at every one of them, and then left out of the
//! parse like a line with a syntax error.

use super::code_chars;
use crate::diagnostic::{Code, Diagnostic};
use crate::source::{FileId, Span};

/// Characters that look like (or stand for) ASCII, with their Unicode names and the ASCII to
/// write. The full-width forms `U+FF01..U+FF5E` are computed, not listed.
const LOOKALIKES: &[(char, &str, &str)] = &[
    ('\u{2212}', "MINUS SIGN", "-"),
    ('\u{2010}', "HYPHEN", "-"),
    ('\u{2011}', "NON-BREAKING HYPHEN", "-"),
    ('\u{2012}', "FIGURE DASH", "-"),
    ('\u{2013}', "EN DASH", "-"),
    ('\u{2014}', "EM DASH", "-"),
    ('\u{2015}', "HORIZONTAL BAR", "-"),
    ('\u{fe63}', "SMALL HYPHEN-MINUS", "-"),
    ('\u{00a0}', "NO-BREAK SPACE", " "),
    ('\u{2002}', "EN SPACE", " "),
    ('\u{2003}', "EM SPACE", " "),
    ('\u{2004}', "THREE-PER-EM SPACE", " "),
    ('\u{2005}', "FOUR-PER-EM SPACE", " "),
    ('\u{2006}', "SIX-PER-EM SPACE", " "),
    ('\u{2007}', "FIGURE SPACE", " "),
    ('\u{2008}', "PUNCTUATION SPACE", " "),
    ('\u{2009}', "THIN SPACE", " "),
    ('\u{200a}', "HAIR SPACE", " "),
    ('\u{202f}', "NARROW NO-BREAK SPACE", " "),
    ('\u{3000}', "IDEOGRAPHIC SPACE", " "),
    ('\u{200b}', "ZERO WIDTH SPACE", ""),
    ('\u{200c}', "ZERO WIDTH NON-JOINER", ""),
    ('\u{200d}', "ZERO WIDTH JOINER", ""),
    ('\u{2060}', "WORD JOINER", ""),
    ('\u{feff}', "ZERO WIDTH NO-BREAK SPACE", ""),
    ('\u{00ad}', "SOFT HYPHEN", ""),
    ('\u{201c}', "LEFT DOUBLE QUOTATION MARK", "\""),
    ('\u{201d}', "RIGHT DOUBLE QUOTATION MARK", "\""),
    ('\u{201e}', "DOUBLE LOW-9 QUOTATION MARK", "\""),
    ('\u{201f}', "DOUBLE HIGH-REVERSED-9 QUOTATION MARK", "\""),
    ('\u{2033}', "DOUBLE PRIME", "\""),
    (
        '\u{00ab}',
        "LEFT-POINTING DOUBLE ANGLE QUOTATION MARK",
        "\"",
    ),
    (
        '\u{00bb}',
        "RIGHT-POINTING DOUBLE ANGLE QUOTATION MARK",
        "\"",
    ),
    ('\u{2018}', "LEFT SINGLE QUOTATION MARK", "\""),
    ('\u{2019}', "RIGHT SINGLE QUOTATION MARK", "\""),
    ('\u{300c}', "LEFT CORNER BRACKET", "\""),
    ('\u{300d}', "RIGHT CORNER BRACKET", "\""),
    ('\u{300e}', "LEFT WHITE CORNER BRACKET", "\""),
    ('\u{300f}', "RIGHT WHITE CORNER BRACKET", "\""),
    ('\u{3001}', "IDEOGRAPHIC COMMA", ","),
    ('\u{3002}', "IDEOGRAPHIC FULL STOP", "."),
    ('\u{ff61}', "HALFWIDTH IDEOGRAPHIC FULL STOP", "."),
    ('\u{2024}', "ONE DOT LEADER", "."),
    ('\u{2025}', "TWO DOT LEADER", ".."),
    ('\u{2026}', "HORIZONTAL ELLIPSIS", ".."),
    ('\u{00d7}', "MULTIPLICATION SIGN", "*"),
    ('\u{22c5}', "DOT OPERATOR", "*"),
    ('\u{2217}', "ASTERISK OPERATOR", "*"),
    ('\u{00f7}', "DIVISION SIGN", "/"),
    ('\u{2215}', "DIVISION SLASH", "/"),
    ('\u{2044}', "FRACTION SLASH", "/"),
    ('\u{00b0}', "DEGREE SIGN", "deg"),
    ('\u{03c0}', "GREEK SMALL LETTER PI", "pi"),
    ('\u{00b2}', "SUPERSCRIPT TWO", "^2"),
    ('\u{00b3}', "SUPERSCRIPT THREE", "^3"),
];

/// The Unicode names of the printable ASCII characters `!` to `~` that are not letters or
/// digits, for the names of their full-width forms.
const ASCII_NAMES: &[(char, &str)] = &[
    ('!', "EXCLAMATION MARK"),
    ('"', "QUOTATION MARK"),
    ('#', "NUMBER SIGN"),
    ('$', "DOLLAR SIGN"),
    ('%', "PERCENT SIGN"),
    ('&', "AMPERSAND"),
    ('\'', "APOSTROPHE"),
    ('(', "LEFT PARENTHESIS"),
    (')', "RIGHT PARENTHESIS"),
    ('*', "ASTERISK"),
    ('+', "PLUS SIGN"),
    (',', "COMMA"),
    ('-', "HYPHEN-MINUS"),
    ('.', "FULL STOP"),
    ('/', "SOLIDUS"),
    (':', "COLON"),
    (';', "SEMICOLON"),
    ('<', "LESS-THAN SIGN"),
    ('=', "EQUALS SIGN"),
    ('>', "GREATER-THAN SIGN"),
    ('?', "QUESTION MARK"),
    ('@', "COMMERCIAL AT"),
    ('[', "LEFT SQUARE BRACKET"),
    ('\\', "REVERSE SOLIDUS"),
    (']', "RIGHT SQUARE BRACKET"),
    ('^', "CIRCUMFLEX ACCENT"),
    ('_', "LOW LINE"),
    ('`', "GRAVE ACCENT"),
    ('{', "LEFT CURLY BRACKET"),
    ('|', "VERTICAL LINE"),
    ('}', "RIGHT CURLY BRACKET"),
    ('~', "TILDE"),
];

/// Names of the control characters a file is likely to hold by accident.
const CONTROL_NAMES: &[(char, &str)] = &[
    ('\0', "NULL"),
    ('\u{7}', "BELL"),
    ('\u{8}', "BACKSPACE"),
    ('\u{b}', "LINE TABULATION"),
    ('\u{c}', "FORM FEED"),
    ('\u{1a}', "SUBSTITUTE"),
    ('\u{1b}', "ESCAPE"),
    ('\u{7f}', "DELETE"),
];

const DIGIT_NAMES: [&str; 10] = [
    "ZERO", "ONE", "TWO", "THREE", "FOUR", "FIVE", "SIX", "SEVEN", "EIGHT", "NINE",
];

/// A character of the code that is not ASCII, or an ASCII control character.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Stray {
    /// The character.
    pub(crate) c: char,
    /// Its Unicode name, when this table knows it.
    pub(crate) name: Option<String>,
    /// The ASCII to write instead (empty: remove it), when there is an equivalent.
    pub(crate) ascii: Option<String>,
}

/// A sentence's full stop typed at the end of a statement: not a `.` but nothing.
const ENDS: &[char] = &['\u{3002}', '\u{ff0e}', '\u{ff61}', '\u{ff1b}'];

impl Stray {
    /// `U+2212 MINUS SIGN`, or `U+2603` when the name is not known.
    pub(crate) fn described(&self) -> String {
        match &self.name {
            Some(name) => format!("{} {name}", code_point(self.c)),
            None => code_point(self.c),
        }
    }

    /// `` `−` ``, or words for a character that shows as nothing or as a space.
    fn shown(&self) -> String {
        match self.ascii.as_deref() {
            _ if self.c == '\0' => "a NUL byte".to_string(),
            _ if self.c.is_control() => "a control character".to_string(),
            Some("") if !ENDS.contains(&self.c) => "an invisible character".to_string(),
            Some(" ") => "this space".to_string(),
            _ => format!("`{}`", self.c),
        }
    }

    /// What is wrong with it, in a few words.
    fn complaint(&self) -> String {
        match self.ascii.as_deref() {
            Some("") => format!(
                "{} ({}) does not belong in a script",
                self.shown(),
                self.described()
            ),
            Some(" ") => format!(
                "{} is {}, not a plain space",
                self.shown(),
                self.described()
            ),
            Some(a) => format!("{} is {}, not `{a}`", self.shown(), self.described()),
            None => format!(
                "`{}` ({}) cannot stand outside a text or a comment",
                self.c,
                self.described()
            ),
        }
    }
}

/// `U+2212`.
pub(crate) fn code_point(c: char) -> String {
    format!("U+{:04X}", c as u32)
}

/// What `c` is, if it does not belong in code: `None` for printable ASCII, tab and line ends,
/// and for letters outside ASCII (a name written with them is reported by the parser, as a
/// name).
pub(crate) fn stray(c: char) -> Option<Stray> {
    if c.is_ascii() && (!c.is_control() || matches!(c, '\t' | '\n' | '\r')) {
        return None;
    }
    if let Some((_, name, ascii)) = LOOKALIKES.iter().find(|(l, _, _)| *l == c) {
        return Some(Stray {
            c,
            name: Some((*name).to_string()),
            ascii: Some((*ascii).to_string()),
        });
    }
    if let Some(ascii) = fullwidth(c) {
        return Some(Stray {
            c,
            name: Some(format!("FULLWIDTH {}", ascii_name(ascii))),
            ascii: Some(ascii.to_string()),
        });
    }
    if c.is_control() {
        let name = CONTROL_NAMES
            .iter()
            .find(|(k, _)| *k == c)
            .map(|(_, n)| (*n).to_string());
        return Some(Stray {
            c,
            name,
            ascii: Some(String::new()),
        });
    }
    if c.is_alphabetic() {
        return None;
    }
    Some(Stray {
        c,
        name: None,
        ascii: None,
    })
}

/// The ASCII character a full-width form stands for (`，` is `,`).
fn fullwidth(c: char) -> Option<char> {
    let n = c as u32;
    (0xff01..=0xff5e)
        .contains(&n)
        .then(|| char::from_u32(n - 0xfee0))
        .flatten()
}

/// The Unicode name of a printable ASCII character.
fn ascii_name(c: char) -> String {
    if c.is_ascii_digit() {
        let d = (c as u8 - b'0') as usize;
        format!("DIGIT {}", DIGIT_NAMES[d])
    } else if c.is_ascii_uppercase() {
        format!("LATIN CAPITAL LETTER {c}")
    } else if c.is_ascii_lowercase() {
        format!("LATIN SMALL LETTER {}", c.to_ascii_uppercase())
    } else {
        ASCII_NAMES
            .iter()
            .find(|(k, _)| *k == c)
            .map_or_else(|| code_point(c), |(_, n)| (*n).to_string())
    }
}

/// Most lines reported; past this the file is likely in another encoding altogether.
const MAX_LINES: usize = 50;

/// At most this many places are labelled in one line's report.
const MAX_LABELS: usize = 8;

/// What [`scan`] found.
#[derive(Debug, Default)]
pub(crate) struct Scan {
    /// Every line whose code (outside texts and comments) holds stray characters: its
    /// report, and the byte offset of its first stray character (where the parse is to skip
    /// the line).
    pub(crate) lines: Vec<(Diagnostic, usize)>,
    /// The file as a whole is not text the parser can read (UTF-16): this is its one report.
    pub(crate) whole_file: Option<Diagnostic>,
}

/// The stray characters of `text`, line by line.
pub(crate) fn scan(file: FileId, text: &str) -> Scan {
    let nuls = text.bytes().filter(|b| *b == 0).count();
    if nuls > 0 && nuls * 4 >= text.len() {
        let at = text.find('\0').unwrap_or(0);
        let d = Diagnostic::error(
            Code::Syntax,
            Span::new(file, at, at + 1),
            format!(
                "this file is full of NUL bytes ({nuls} of {} bytes)",
                text.len()
            ),
        )
        .label("U+0000 NULL")
        .help(
            "it is most likely saved as UTF-16; save it as UTF-8 (plain text) and check it again",
        );
        return Scan {
            lines: Vec::new(),
            whole_file: Some(d),
        };
    }
    // Stray characters by line: (line start, [(offset, character)]).
    let mut lines: Vec<(usize, Vec<(usize, Stray)>)> = Vec::new();
    for (i, c) in code_chars(text) {
        let Some(s) = stray(c) else { continue };
        let line_start = text[..i].rfind('\n').map_or(0, |k| k + 1);
        match lines.last_mut() {
            Some((start, found)) if *start == line_start => found.push((i, s)),
            _ => {
                if lines.len() == MAX_LINES {
                    break;
                }
                lines.push((line_start, vec![(i, s)]));
            }
        }
    }
    let lines = lines
        .into_iter()
        .filter_map(|(start, found)| {
            let first = found.first().map(|(i, _)| *i)?;
            Some((line_report(file, text, start, &found)?, first))
        })
        .collect();
    Scan {
        lines,
        whole_file: None,
    }
}

/// The report for one line and its stray characters (none if there are none).
fn line_report(
    file: FileId,
    text: &str,
    line_start: usize,
    found: &[(usize, Stray)],
) -> Option<Diagnostic> {
    let line_end = text[line_start..]
        .find('\n')
        .map_or(text.len(), |k| line_start + k);
    // The code of the line, without its comment.
    let code_end = line_start + code_len(&text[line_start..line_end]);
    let mut found: Vec<(usize, Stray)> = found.to_vec();
    if let Some((i, s)) = found.last_mut() {
        if ENDS.contains(&s.c)
            && text
                .get(*i + s.c.len_utf8()..code_end)
                .unwrap_or("")
                .trim()
                .is_empty()
        {
            s.ascii = Some(String::new());
        }
    }
    let found = &found[..];
    let span_of = |i: usize, s: &Stray| Span::new(file, i, i + s.c.len_utf8());
    let (first_at, first) = found.first()?;
    let unknown: Vec<&Stray> = found
        .iter()
        .map(|(_, s)| s)
        .filter(|s| s.ascii.is_none())
        .collect();
    let message = match found.len() {
        1 => first.complaint(),
        2 => format!(
            "{}; 1 more character on this line is not ASCII either",
            first.complaint()
        ),
        n => format!(
            "{}; {} more characters on this line are not ASCII either",
            first.complaint(),
            n - 1
        ),
    };
    let mut d = Diagnostic::error(Code::Syntax, span_of(*first_at, first), message)
        .label(first.described());
    // Every place is underlined; each character is named at its first.
    let mut named = vec![first.c];
    for (i, s) in found.iter().skip(1).take(MAX_LABELS - 1) {
        let text = if named.contains(&s.c) {
            String::new()
        } else {
            named.push(s.c);
            s.described()
        };
        d = d.with_secondary(span_of(*i, s), text);
    }
    // The line in ASCII, when every stray character has an equivalent and it is short enough
    // to read.
    let rewritten: Option<String> = unknown.is_empty().then(|| {
        let mut out = String::new();
        let mut last = line_start;
        for (i, s) in found {
            out.push_str(&text[last..*i]);
            out.push_str(s.ascii.as_deref().unwrap_or(""));
            last = i + s.c.len_utf8();
        }
        out.push_str(text.get(last..code_end).unwrap_or(""));
        out.trim().to_string()
    });
    let whence = whence(found);
    let help = match rewritten {
        Some(_) if found.len() == 1 => match first.ascii.as_deref() {
            Some("") if ENDS.contains(&first.c) => {
                format!("remove it: a statement ends with its line{whence}")
            }
            Some("") => format!("remove it{whence}"),
            Some(" ") => format!("write a plain space{whence}"),
            Some(a) => format!("write `{a}` instead{whence}"),
            None => String::new(),
        },
        Some(ascii) if ascii.chars().count() <= 72 => {
            format!("write the line in ASCII: `{ascii}`{whence}")
        }
        Some(_) => {
            let mut pairs: Vec<String> = Vec::new();
            for (_, s) in found {
                let pair = match s.ascii.as_deref() {
                    Some("") => format!("remove {}", s.described()),
                    Some(a) => format!("`{a}` for {}", s.shown()),
                    None => continue,
                };
                if !pairs.contains(&pair) {
                    pairs.push(pair);
                }
            }
            format!("write ASCII: {}{whence}", pairs.join(", "))
        }
        None => {
            let list: Vec<String> = unknown
                .iter()
                .map(|s| format!("`{}` ({})", s.c, code_point(s.c)))
                .collect();
            format!(
                "outside texts and comments a script is ASCII; remove {} or put it in a comment",
                list.join(", ")
            )
        }
    };
    Some(d.help(help))
}

/// The length in bytes of the code of `line`: up to a `#` outside a text.
fn code_len(line: &str) -> usize {
    let mut in_text = false;
    let mut escaped = false;
    for (i, c) in line.char_indices() {
        match c {
            _ if escaped => escaped = false,
            '\\' if in_text => escaped = true,
            '"' => in_text = !in_text,
            '#' if !in_text => return i,
            _ => {}
        }
    }
    line.len()
}

/// Where such characters usually come from, for the end of a help line.
fn whence(found: &[(usize, Stray)]) -> &'static str {
    let full_width = found.iter().any(|(_, s)| {
        fullwidth(s.c).is_some() || matches!(s.c, '\u{3000}'..='\u{300f}' | '\u{ff61}')
    });
    let typographic = found
        .iter()
        .any(|(_, s)| s.name.is_some() && !s.c.is_control() && fullwidth(s.c).is_none());
    if full_width {
        "; a Chinese input method types full-width forms: switch it to half-width (English) punctuation"
    } else if found.iter().all(|(_, s)| s.c == '\0') {
        "; a NUL byte is invisible in most editors"
    } else if typographic {
        "; text copied from a PDF or a word processor often has these"
    } else {
        ""
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reports(text: &str) -> Vec<Diagnostic> {
        let s = scan(FileId(0), text);
        s.whole_file
            .into_iter()
            .chain(s.lines.into_iter().map(|(d, _)| d))
            .collect()
    }

    #[test]
    fn lookalikes_are_named_with_their_ascii() {
        let s = stray('\u{2212}').expect("a minus sign is stray");
        assert_eq!(s.described(), "U+2212 MINUS SIGN");
        assert_eq!(s.ascii.as_deref(), Some("-"));
        let s = stray('，').expect("a full-width comma is stray");
        assert_eq!(s.described(), "U+FF0C FULLWIDTH COMMA");
        assert_eq!(s.ascii.as_deref(), Some(","));
        let s = stray('１').expect("a full-width digit is stray");
        assert_eq!(s.described(), "U+FF11 FULLWIDTH DIGIT ONE");
        assert_eq!(
            stray('ｍ').map(|s| s.described()).as_deref(),
            Some("U+FF4D FULLWIDTH LATIN SMALL LETTER M")
        );
        assert_eq!(
            stray('\0').map(|s| s.described()).as_deref(),
            Some("U+0000 NULL")
        );
        assert_eq!(stray('☃').map(|s| s.described()).as_deref(), Some("U+2603"));
        assert_eq!(stray('é'), None);
        assert_eq!(stray('-'), None);
        assert_eq!(stray('\t'), None);
    }

    #[test]
    fn the_span_covers_the_character_in_bytes() {
        let text = "moveJ p(300, \u{2212}100, 200, 180, 0, 0)\n";
        let d = &reports(text)[0];
        let at = text.find('\u{2212}').unwrap_or(0);
        assert_eq!(
            (d.primary.span.start as usize, d.primary.span.len()),
            (at, 3)
        );
        assert_eq!(d.message, "`\u{2212}` is U+2212 MINUS SIGN, not `-`");
        assert!(
            d.help
                .as_deref()
                .unwrap_or("")
                .starts_with("write `-` instead"),
            "{d:?}"
        );
    }

    #[test]
    fn one_report_per_line_with_the_line_in_ascii() {
        let d = reports("moveJ j（0， 0， 0， 0， 0， 0）\nwait 1s\n");
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(d[0].secondary.len(), 6);
        assert!(
            d[0].help
                .as_deref()
                .unwrap_or("")
                .starts_with("write the line in ASCII: `moveJ j(0, 0, 0, 0, 0, 0)`"),
            "{:?}",
            d[0].help
        );
    }

    #[test]
    fn texts_and_comments_may_hold_anything() {
        assert!(reports("log \"–30 °C, “ok”\"  # – π\n").is_empty());
    }

    #[test]
    fn a_file_of_nul_bytes_is_said_to_be_utf_16() {
        let utf16: String = "wait 1s\n".chars().flat_map(|c| [c, '\0']).collect();
        let d = reports(&utf16);
        assert_eq!(d.len(), 1);
        assert!(d[0].help.as_deref().unwrap_or("").contains("UTF-16"));
    }
}
