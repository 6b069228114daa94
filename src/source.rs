//! Source files and spans: where every node and diagnostic points.

use std::borrow::Cow;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Index of a file in a [`SourceMap`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FileId(pub u32);

/// A byte range in one source file.
///
/// Spans compare equal whatever their position (`PartialEq` is always true), so syntax trees
/// and values compare by meaning in tests; use [`Span::same_place`] to compare positions.
#[derive(Clone, Copy, Debug, Eq)]
pub struct Span {
    /// The file.
    pub file: FileId,
    /// First byte.
    pub start: u32,
    /// One past the last byte.
    pub end: u32,
}

impl PartialEq for Span {
    fn eq(&self, _other: &Span) -> bool {
        true
    }
}

impl Span {
    /// A span from byte offsets.
    pub fn new(file: FileId, start: usize, end: usize) -> Span {
        Span {
            file,
            start: u32::try_from(start).unwrap_or(u32::MAX),
            end: u32::try_from(end.max(start)).unwrap_or(u32::MAX),
        }
    }

    /// Whether two spans cover the same bytes of the same file.
    pub fn same_place(&self, other: &Span) -> bool {
        self.file == other.file && self.start == other.start && self.end == other.end
    }

    /// The smallest span covering both (same file assumed).
    #[must_use]
    pub fn to(self, other: Span) -> Span {
        Span {
            file: self.file,
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }

    /// Length in bytes.
    pub fn len(&self) -> usize {
        (self.end - self.start) as usize
    }

    /// Whether the span is empty.
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }
}

/// One loaded file.
#[derive(Debug)]
pub struct SourceFile {
    /// The path as given or resolved (relative to the importing file).
    pub path: PathBuf,
    /// The text, shared so diagnostics can hold it cheaply.
    pub text: Arc<str>,
    /// Byte offset of the start of every line.
    line_starts: Vec<usize>,
}

impl SourceFile {
    fn new(path: PathBuf, text: Arc<str>) -> SourceFile {
        let text = match with_line_feeds(&text) {
            Cow::Borrowed(_) => text,
            Cow::Owned(fixed) => Arc::from(fixed),
        };
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        SourceFile {
            path,
            text,
            line_starts,
        }
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_column(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset) - 1;
        let start = self.line_starts[line];
        let column = self
            .text
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count());
        (line + 1, column + 1)
    }

    /// The path for display.
    pub fn name(&self) -> String {
        self.path.display().to_string()
    }
}

/// Why the bytes of a file are not a script's text.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum NotText {
    /// Binary data: a NUL byte at this offset (an image, an archive, a compiled file).
    Binary {
        /// Offset of the first NUL byte.
        at: usize,
    },
    /// Text saved as UTF-16 (a byte-order mark says so, or every other byte is NUL).
    Utf16,
    /// Bytes that are not UTF-8 at this place: text saved in another encoding.
    NotUtf8 {
        /// 1-based line of the first bad byte.
        line: usize,
        /// 1-based column, in characters, of the first bad byte.
        column: usize,
        /// The byte.
        byte: u8,
    },
}

impl fmt::Display for NotText {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NotText::Binary { at } => write!(f, "it holds binary data (a NUL byte at byte {at})"),
            NotText::Utf16 => f.write_str("it is saved as UTF-16, not UTF-8"),
            NotText::NotUtf8 { line, column, byte } => write!(
                f,
                "it is not UTF-8 text (byte 0x{byte:02X} at line {line}, column {column})"
            ),
        }
    }
}

impl std::error::Error for NotText {}

impl NotText {
    /// What to do about it, for a help line.
    pub fn help(&self) -> &'static str {
        match self {
            NotText::Binary { .. } => "a script is a text file; check the path",
            NotText::Utf16 => "save it as UTF-8 (plain text)",
            NotText::NotUtf8 { .. } => {
                "save it as UTF-8; an editor set to another encoding (GBK, Latin-1) writes such \
                 bytes"
            }
        }
    }
}

/// The text of a file from its bytes: UTF-8, or why it is not a script's text.
pub fn decode(bytes: Vec<u8>) -> Result<String, NotText> {
    if bytes.starts_with(&[0xff, 0xfe]) || bytes.starts_with(&[0xfe, 0xff]) {
        return Err(NotText::Utf16);
    }
    let nuls = bytes.iter().fold(0, |n, b| n + usize::from(*b == 0));
    if nuls > 0 && nuls * 4 >= bytes.len() && bytes.len() >= 4 {
        // Every other byte NUL: ASCII in UTF-16.
        let odd = bytes.iter().skip(1).step_by(2).filter(|b| **b == 0).count();
        let even = bytes.iter().step_by(2).filter(|b| **b == 0).count();
        if odd.max(even) * 2 >= bytes.len() * 9 / 10 {
            return Err(NotText::Utf16);
        }
    }
    match String::from_utf8(bytes) {
        Ok(text) => match text.find('\0') {
            // A stray NUL in a text is reported at its place; many mean binary data.
            Some(at) if nuls > 8 => Err(NotText::Binary { at }),
            _ => Ok(text),
        },
        Err(e) => {
            let bytes = e.as_bytes();
            let at = e.utf8_error().valid_up_to();
            if let Some(nul) = bytes.iter().position(|b| *b == 0) {
                return Err(NotText::Binary { at: nul });
            }
            let good = String::from_utf8_lossy(&bytes[..at]);
            let line_start = good.rfind('\n').map_or(0, |i| i + 1);
            Err(NotText::NotUtf8 {
                line: good.matches('\n').count() + 1,
                column: good[line_start..].chars().count() + 1,
                byte: bytes.get(at).copied().unwrap_or(0),
            })
        }
    }
}

/// Reads through [`decode`] for a [`Loader`](crate::lang::Loader): why the bytes are not text
/// travels inside an `InvalidData` error, where the language finds it again.
pub fn decode_io(bytes: Vec<u8>) -> std::io::Result<String> {
    decode(bytes).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
}

/// The text with every line ending a line feed: a carriage return on its own (old Mac
/// editors, some PDF copies) becomes `\n`, so lines are counted, shown and parsed as the
/// editor shows them. `\r\n` stays as it is. Both are one byte, so every offset stays valid.
pub fn with_line_feeds(text: &str) -> Cow<'_, str> {
    let lone_cr = |(i, _): &(usize, &str)| !text[i + 1..].starts_with('\n');
    if !text.match_indices('\r').any(|m| lone_cr(&m)) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len());
    let mut last = 0;
    for (i, _) in text.match_indices('\r').filter(lone_cr) {
        out.push_str(&text[last..i]);
        out.push('\n');
        last = i + 1;
    }
    out.push_str(&text[last..]);
    Cow::Owned(out)
}

/// Every file of one run: the root script and what it imports.
#[derive(Debug)]
pub struct SourceMap {
    files: Vec<SourceFile>,
    /// What [`SourceMap::file`] gives while no file is loaded: an empty file with no path.
    empty: SourceFile,
}

impl Default for SourceMap {
    fn default() -> SourceMap {
        SourceMap {
            files: Vec::new(),
            empty: SourceFile::new(PathBuf::new(), Arc::from("")),
        }
    }
}

impl SourceMap {
    /// An empty map.
    pub fn new() -> SourceMap {
        SourceMap::default()
    }

    /// Adds a file and returns its id.
    pub fn add(&mut self, path: impl Into<PathBuf>, text: impl Into<Arc<str>>) -> FileId {
        let id = FileId(u32::try_from(self.files.len()).unwrap_or(u32::MAX));
        self.files.push(SourceFile::new(path.into(), text.into()));
        id
    }

    /// The file with this id.
    ///
    /// Ids come only from [`SourceMap::add`] on this map; an id from elsewhere gives the last
    /// file, and any id on an empty map an empty file with an empty path, rather than a panic.
    pub fn file(&self, id: FileId) -> &SourceFile {
        let index = (id.0 as usize).min(self.files.len().saturating_sub(1));
        self.files.get(index).unwrap_or(&self.empty)
    }

    /// The id of an already loaded path.
    pub fn find(&self, path: &Path) -> Option<FileId> {
        self.files
            .iter()
            .position(|f| f.path == path)
            .and_then(|i| u32::try_from(i).ok())
            .map(FileId)
    }

    /// `file:line:column` of a span's start.
    pub fn location(&self, span: Span) -> Location {
        let file = self.file(span.file);
        let (line, column) = file.line_column(span.start as usize);
        Location {
            file: file.name(),
            line,
            column,
        }
    }

    /// The source text a span covers.
    pub fn snippet(&self, span: Span) -> &str {
        let text = &self.file(span.file).text;
        text.get(span.start as usize..span.end as usize)
            .unwrap_or("")
    }

    /// Number of files.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// Whether no file is loaded.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }
}

/// A place in a file, 1-based.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// File path for display.
    pub file: String,
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub column: usize,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_columns_are_one_based() {
        let mut map = SourceMap::new();
        let id = map.add("a.arm", "ab\ncdé\nx");
        let f = map.file(id);
        assert_eq!(f.line_column(0), (1, 1));
        assert_eq!(f.line_column(3), (2, 1));
        assert_eq!(f.line_column(7), (2, 4));
        assert_eq!(f.line_column(8), (3, 1));
        assert_eq!(map.location(Span::new(id, 4, 5)).to_string(), "a.arm:2:2");
    }

    #[test]
    fn an_id_the_map_never_gave_reads_an_empty_file_not_a_panic() {
        let empty = SourceMap::new();
        assert_eq!(empty.file(FileId(3)).text.as_ref(), "");
        assert_eq!(
            empty.location(Span::new(FileId(0), 5, 9)).to_string(),
            ":1:1"
        );
        let mut map = SourceMap::new();
        let id = map.add("a.arm", "wait 1s");
        assert_eq!(map.file(FileId(id.0 + 7)).text.as_ref(), "wait 1s");
    }

    #[test]
    fn bytes_that_are_not_a_script_say_what_they_are() {
        assert_eq!(decode(b"wait 1s\n".to_vec()).as_deref(), Ok("wait 1s\n"));
        let png = [
            &[0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a][..],
            &[0; 16],
        ]
        .concat();
        assert_eq!(decode(png), Err(NotText::Binary { at: 8 }));
        let utf16: Vec<u8> = "home\n".bytes().flat_map(|b| [b, 0]).collect();
        assert_eq!(decode(utf16), Err(NotText::Utf16));
        assert_eq!(decode(vec![0xff, 0xfe, b'h', 0]), Err(NotText::Utf16));
        // `log "等"` saved in GBK.
        let gbk = b"home\nlog \"\xb5\xc8\"\n".to_vec();
        assert_eq!(
            decode(gbk),
            Err(NotText::NotUtf8 {
                line: 2,
                column: 6,
                byte: 0xb5
            })
        );
        // One NUL in a script is the script's problem, reported at its place.
        assert!(decode(b"wait 1s\0\n".to_vec()).is_ok());
    }

    #[test]
    fn a_carriage_return_alone_ends_a_line() {
        let mut map = SourceMap::new();
        let id = map.add("cr.arm", "wait 1s\rwait 2\r\nlog \"x\"\r");
        let f = map.file(id);
        assert_eq!(&*f.text, "wait 1s\nwait 2\r\nlog \"x\"\n");
        assert_eq!(f.line_column(13), (2, 6));
        assert_eq!(f.line_column(16), (3, 1));
        assert!(matches!(with_line_feeds("a\r\nb\n"), Cow::Borrowed(_)));
    }
}
