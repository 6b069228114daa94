//! What of a source file a report shows: the text with its long lines cut around the places
//! the report points at, and characters a terminal would not show made visible; and the
//! offsets of those places mapped into it.
//!
//! A script can hold a line of 200,000 characters (a generated file, a paste gone wrong); a
//! report quotes it, so without a cut it would print the whole line for every finding on it.
//! Lines are never removed or joined, so line numbers stay as they are; columns are computed on
//! the original text (see [`Shown::original`]).

use std::ops::Range;
use std::sync::Arc;

/// Lines longer than this many characters are cut around what the report points at.
pub(crate) const MAX_LINE_CHARS: usize = 160;

/// Characters kept on either side of a place a report points at, in a cut line.
const WINDOW: usize = 40;

/// What stands for the characters left out of a cut line.
const ELLIPSIS: &str = "…";

/// A source text as a report shows it.
#[derive(Debug)]
pub(crate) struct Shown {
    /// The text as shown.
    pub(crate) text: Arc<str>,
    /// The text of the file.
    pub(crate) original: Arc<str>,
    /// Pieces of the original replaced in the shown text, in order: (original bytes, shown
    /// bytes).
    edits: Vec<(Range<usize>, Range<usize>)>,
}

impl Shown {
    /// The text of `original` as a report that points at the byte offsets `points` shows it.
    pub(crate) fn new(original: &Arc<str>, points: &[usize]) -> Shown {
        let mut points: Vec<usize> = points.to_vec();
        points.sort_unstable();
        // Byte lengths bound character counts, so this is a quick sufficient test.
        let plain = original.split('\n').all(|l| l.len() <= MAX_LINE_CHARS)
            && !original.chars().any(needs_picture);
        if plain {
            return Shown {
                text: Arc::clone(original),
                original: Arc::clone(original),
                edits: Vec::new(),
            };
        }
        let mut b = Builder {
            text: String::with_capacity(original.len().min(1 << 16)),
            edits: Vec::new(),
        };
        let mut line_start = 0;
        for line in original.split_inclusive('\n') {
            let start = line_start;
            line_start += line.len();
            let body = line.strip_suffix('\n').unwrap_or(line);
            let here: Vec<usize> = points
                .iter()
                .filter(|p| (start..=start + body.len()).contains(p))
                .map(|p| p - start)
                .collect();
            b.line(body, start, &here);
            if body.len() < line.len() {
                b.text.push('\n');
            }
        }
        Shown {
            text: Arc::from(b.text),
            original: Arc::clone(original),
            edits: b.edits,
        }
    }

    /// Where the byte `offset` of the original is in the shown text; an offset inside a piece
    /// that was replaced is its start.
    pub(crate) fn start(&self, offset: usize) -> usize {
        self.map(offset, false)
    }

    /// As [`Shown::start`], but an offset inside a replaced piece is its end: for the end of a
    /// span.
    pub(crate) fn end(&self, offset: usize) -> usize {
        self.map(offset, true)
    }

    fn map(&self, offset: usize, end: bool) -> usize {
        let k = self.edits.partition_point(|(from, _)| from.start <= offset);
        let Some((from, to)) = k.checked_sub(1).and_then(|k| self.edits.get(k)) else {
            return offset;
        };
        if offset >= from.end {
            to.end + (offset - from.end)
        } else if offset == from.start || !end {
            to.start
        } else {
            to.end
        }
    }

    /// Where the byte `offset` of the shown text is in the original; an offset inside a
    /// replacement is the start of what it replaced.
    pub(crate) fn original(&self, offset: usize) -> usize {
        let k = self.edits.partition_point(|(_, to)| to.start <= offset);
        let Some((from, to)) = k.checked_sub(1).and_then(|k| self.edits.get(k)) else {
            return offset;
        };
        if offset >= to.end {
            from.end + (offset - to.end)
        } else {
            from.start
        }
    }
}

/// Builds the shown text line by line.
struct Builder {
    text: String,
    edits: Vec<(Range<usize>, Range<usize>)>,
}

impl Builder {
    /// One line (without its `\n`) that starts at byte `start` of the original, with the byte
    /// offsets into it of the places a report points at.
    fn line(&mut self, line: &str, start: usize, points: &[usize]) {
        let chars: Vec<(usize, char)> = line.char_indices().collect();
        if chars.len() <= MAX_LINE_CHARS {
            self.copy(line, start, 0..line.len());
            return;
        }
        // Character windows around every place, merged; a line pointed at nowhere (a context
        // line) keeps its start.
        let index_of = |byte: usize| chars.partition_point(|(b, _)| *b < byte);
        let mut windows: Vec<Range<usize>> = if points.is_empty() {
            std::iter::once(0..2 * WINDOW).collect()
        } else {
            points
                .iter()
                .map(|p| {
                    let i = index_of(*p);
                    i.saturating_sub(WINDOW)..(i + WINDOW).min(chars.len())
                })
                .collect()
        };
        windows.sort_by_key(|w| w.start);
        let mut merged: Vec<Range<usize>> = Vec::new();
        for w in windows {
            match merged.last_mut() {
                Some(last) if w.start <= last.end => last.end = last.end.max(w.end),
                _ => merged.push(w),
            }
        }
        let byte_of = |i: usize| chars.get(i).map_or(line.len(), |(b, _)| *b);
        let mut at = 0;
        for w in merged {
            let (from, to) = (byte_of(w.start), byte_of(w.end));
            if from > at {
                self.replace(start + at..start + from, ELLIPSIS);
            }
            self.copy(line, start, from..to);
            at = to;
        }
        if at < line.len() {
            self.replace(start + at..start + line.len(), ELLIPSIS);
        }
    }

    /// Copies `range` of `line` (which starts at byte `start` of the original), with its
    /// invisible characters replaced by pictures.
    fn copy(&mut self, line: &str, start: usize, range: Range<usize>) {
        let piece = &line[range.clone()];
        let mut last = 0;
        for (i, c) in piece.char_indices().filter(|(_, c)| needs_picture(*c)) {
            self.text.push_str(&piece[last..i]);
            let from = start + range.start + i;
            let mut buf = [0; 4];
            self.replace(from..from + c.len_utf8(), picture(c).encode_utf8(&mut buf));
            last = i + c.len_utf8();
        }
        self.text.push_str(&piece[last..]);
    }

    fn replace(&mut self, from: Range<usize>, with: &str) {
        let at = self.text.len();
        self.text.push_str(with);
        self.edits.push((from, at..self.text.len()));
    }
}

/// `text` as it can be printed to a terminal: each character a terminal would act on (an
/// escape, a bell) or show as nothing drawn as its picture (`␛`, `␇`), as reports draw them.
/// A script's `log` texts are printed through this.
pub fn printable(text: &str) -> std::borrow::Cow<'_, str> {
    if text
        .chars()
        .any(|c| needs_picture(c) || c == '\n' || c == '\r')
    {
        let drawn = text
            .chars()
            .map(|c| {
                if needs_picture(c) || c == '\n' || c == '\r' {
                    picture(c)
                } else {
                    c
                }
            })
            .collect();
        std::borrow::Cow::Owned(drawn)
    } else {
        std::borrow::Cow::Borrowed(text)
    }
}

/// Whether a terminal would show `c` as nothing, or act on it: control characters (but tab),
/// and the invisible format characters (zero-width spaces, direction marks and overrides).
fn needs_picture(c: char) -> bool {
    (c.is_control() && c != '\t' && c != '\n' && c != '\r')
        || matches!(c,
            '\u{200b}'..='\u{200f}' | '\u{2028}'..='\u{202e}' | '\u{2060}'..='\u{2064}'
            | '\u{2066}'..='\u{2069}' | '\u{feff}')
}

/// What is shown for an invisible character: the control pictures (`␀` for NUL), `�` for
/// the others.
fn picture(c: char) -> char {
    match c as u32 {
        n @ 0..=0x1f => char::from_u32(0x2400 + n).unwrap_or('\u{fffd}'),
        0x7f => '\u{2421}',
        _ => '\u{fffd}',
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shown(text: &str, points: &[usize]) -> Shown {
        Shown::new(&Arc::from(text), points)
    }

    #[test]
    fn a_short_plain_text_is_shown_as_it_is() {
        let s = shown("wait 1s\nhome\n", &[5]);
        assert_eq!(&*s.text, "wait 1s\nhome\n");
        assert_eq!((s.start(5), s.end(7), s.original(5)), (5, 7, 5));
    }

    #[test]
    fn a_long_line_is_cut_around_the_places_and_offsets_follow() {
        let long = format!("wait 1s {}x\nhome\n", "a".repeat(1000));
        let at = long.find('x').unwrap_or(0);
        let s = shown(&long, &[at, at + 1]);
        let first = s.text.lines().next().unwrap_or("");
        assert!(
            first.starts_with('…') && first.chars().count() < 2 * WINDOW + 3,
            "{first}"
        );
        let x = s.start(at);
        assert_eq!(&s.text[x..s.end(at + 1)], "x");
        assert_eq!(s.original(x), at);
        assert!(s.text.ends_with("\nhome\n"));
    }

    #[test]
    fn a_long_context_line_keeps_its_start() {
        let text = format!("{}\nwait 2\n", "b".repeat(500));
        let at = text.find('2').unwrap_or(0);
        let s = shown(&text, &[at]);
        let first = s.text.lines().next().unwrap_or("");
        assert_eq!(first, format!("{}…", "b".repeat(2 * WINDOW)));
        assert_eq!(&s.text[s.start(at)..s.end(at + 1)], "2");
    }

    #[test]
    fn log_texts_print_escapes_and_bells_as_pictures() {
        assert_eq!(printable("plain text"), "plain text");
        assert_eq!(printable("\u{1b}[31mred\u{7}"), "\u{241b}[31mred\u{2407}");
        assert_eq!(printable("a\u{200b}b\nc"), "a\u{fffd}b\u{240a}c");
    }

    #[test]
    fn invisible_characters_get_pictures_and_keep_their_place() {
        let s = shown("wait 1s\0 \u{200b}x\n", &[7, 8]);
        assert_eq!(&*s.text, "wait 1s\u{2400} \u{fffd}x\n");
        assert_eq!((s.start(7), s.end(8)), (7, 10));
        let x = s.text.find('x').unwrap_or(0);
        assert_eq!(s.original(x), 12);
    }

    #[test]
    fn a_span_over_a_cut_covers_the_ellipsis() {
        let long = format!("moveJ {}\n", "c".repeat(600));
        let s = shown(&long, &[6, long.len() - 1]);
        let (a, b) = (s.start(6), s.end(long.len() - 1));
        assert!(s.text[a..b].contains('…'));
        assert_eq!(s.original(b), long.len() - 1);
    }
}
