//! Diagnostics as text (miette's graphical report) and as JSON records.

use std::borrow::Cow;
use std::fmt;

use miette::{
    GraphicalReportHandler, GraphicalTheme, LabeledSpan, MietteError, MietteSpanContents,
    NamedSource, SourceCode, SourceSpan, SpanContents,
};
use serde::Serialize;

use super::shown::Shown;
use super::{Diagnostic, Severity, Site};
use crate::source::{SourceMap, Span};

/// How to draw reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Unicode boxes and colour, for a terminal.
    Colour,
    /// Unicode boxes, no escape codes: for pipes, files, `NO_COLOR` and snapshots.
    Plain,
}

/// Renders every diagnostic as miette's graphical report, `width` columns wide.
pub fn render(
    diagnostics: &[&Diagnostic],
    sources: &SourceMap,
    style: Style,
    width: usize,
) -> String {
    let theme = match style {
        Style::Colour => GraphicalTheme::unicode(),
        Style::Plain => GraphicalTheme::unicode_nocolor(),
    };
    let handler = GraphicalReportHandler::new_themed(theme)
        .with_width(width)
        .with_links(false)
        .without_syntax_highlighting();
    let mut out = String::new();
    for d in diagnostics {
        let report = Report::new(d, sources);
        if handler.render_report(&mut out, &report).is_err() {
            // Rendering into a String cannot fail; fall back to one line if it ever does.
            out.push_str(&one_line(d, sources));
        }
        out.push('\n');
    }
    out
}

/// `file:line:col: error[arm::unit]: message`, for logs and fallbacks.
pub fn one_line(d: &Diagnostic, sources: &SourceMap) -> String {
    format!(
        "{}: {}[{}]: {}",
        sources.location(d.primary.span),
        d.severity.as_str(),
        d.code,
        bounded(&d.message)
    )
}

/// Words (runs without spaces) longer than this are cut in messages, labels and help: they
/// quote the source, which may be a line of any length.
const MAX_WORD_CHARS: usize = 60;

/// `text` with every word longer than [`MAX_WORD_CHARS`] cut in its middle, so a report never
/// echoes a huge piece of the source.
pub fn bounded(text: &str) -> Cow<'_, str> {
    let long = |w: &str| w.chars().count() > MAX_WORD_CHARS;
    if !text.split(char::is_whitespace).any(long) {
        return Cow::Borrowed(text);
    }
    let mut out = String::new();
    for piece in text.split_inclusive(char::is_whitespace) {
        let word = piece.trim_end_matches(char::is_whitespace);
        if long(word) {
            let count = word.chars().count();
            let at = |n: usize| word.char_indices().nth(n).map_or(word.len(), |(b, _)| b);
            out.push_str(&word[..at(MAX_WORD_CHARS * 2 / 3)]);
            out.push('…');
            out.push_str(&word[at(count - MAX_WORD_CHARS / 6)..]);
            out.push_str(&piece[word.len()..]);
        } else {
            out.push_str(piece);
        }
    }
    Cow::Owned(out)
}

/// The JSON record of one diagnostic (the `arm check --format json` contract).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JsonDiagnostic {
    /// `error` or `warning`.
    pub severity: &'static str,
    /// Stable code, e.g. `arm::reach`.
    pub code: &'static str,
    /// What is wrong.
    pub message: String,
    /// File of the primary label.
    pub file: String,
    /// 1-based line of the primary label.
    pub line: usize,
    /// 1-based column of the primary label.
    pub column: usize,
    /// How to fix it (empty when there is no advice).
    pub help: String,
    /// The procedure calls it was reached through, outermost first, as `file:line:column`.
    pub calls: Vec<String>,
    /// The calls and loop passes it was reached through, outermost first.
    pub chain: Vec<JsonSite>,
    /// How many more findings like it at its place were left out.
    pub more: usize,
    /// The other places that explain it (what a report draws beside the primary label, and
    /// what a help's "(marked)" points at).
    pub labels: Vec<JsonLabel>,
}

/// One of [`JsonDiagnostic::labels`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JsonLabel {
    /// `file:line:column` of the place.
    pub at: String,
    /// What about it.
    pub text: String,
}

/// One step of [`JsonDiagnostic::chain`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JsonSite {
    /// `call` or `pass`.
    pub kind: &'static str,
    /// `file:line:column` of the call, or of the loop's variable or count.
    pub at: String,
    /// For a pass: which (`k = 3`, `pass 2 of 5`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pass: Option<String>,
}

/// The JSON record of a diagnostic.
pub fn to_json(d: &Diagnostic, sources: &SourceMap) -> JsonDiagnostic {
    let at = sources.location(d.primary.span);
    JsonDiagnostic {
        severity: d.severity.as_str(),
        code: d.code.as_str(),
        message: bounded(&d.message).into_owned(),
        file: at.file,
        line: at.line,
        column: at.column,
        help: d
            .help
            .as_deref()
            .map(bounded)
            .unwrap_or_default()
            .into_owned(),
        calls: d
            .call_sites
            .iter()
            .filter_map(Site::call)
            .map(|s| sources.location(s).to_string())
            .collect(),
        chain: d
            .call_sites
            .iter()
            .map(|site| JsonSite {
                kind: if site.call().is_some() {
                    "call"
                } else {
                    "pass"
                },
                at: sources.location(site.span()).to_string(),
                pass: match site {
                    Site::Call(_) => None,
                    Site::Pass { pass, .. } => Some(pass.clone()),
                },
            })
            .collect(),
        more: d.more,
        labels: (d.secondary.iter())
            .map(|l| JsonLabel {
                at: sources.location(l.span).to_string(),
                text: bounded(&l.text).into_owned(),
            })
            .collect(),
    }
}

/// A file's text for miette as the report shows it ([`Shown`]: long lines cut, invisible
/// characters drawn), reporting columns in characters of the original line (miette counts
/// bytes of what it is given), so the `file:line:column` it prints agrees with the JSON and
/// with editors on non-ASCII and cut lines.
#[derive(Debug)]
struct ShownSource(Shown);

impl SourceCode for ShownSource {
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        let inner = (*self.0.text).read_span(span, context_lines_before, context_lines_after)?;
        let start = self.0.original(inner.span().offset());
        let original = &self.0.original;
        let column = original.get(..start).map_or_else(
            || inner.column(),
            |before| {
                let line_start = before.rfind('\n').map_or(0, |i| i + 1);
                before[line_start..].chars().count()
            },
        );
        Ok(Box::new(MietteSpanContents::new(
            inner.data(),
            *inner.span(),
            inner.line(),
            column,
            inner.line_count(),
        )))
    }
}

/// The text of `file` as a report pointing at `spans` shows it.
fn shown(sources: &SourceMap, file: crate::source::FileId, spans: &[Span]) -> Shown {
    let points: Vec<usize> = spans
        .iter()
        .filter(|s| s.file == file)
        .flat_map(|s| [s.start as usize, s.end as usize])
        .collect();
    Shown::new(&sources.file(file).text, &points)
}

/// A diagnostic as miette sees it: the primary file as source, labels in that file, and every
/// span in another file (a call site, an import) as a related note with its own source.
struct Report {
    severity: Severity,
    code: &'static str,
    message: String,
    help: Option<String>,
    source: NamedSource<ShownSource>,
    labels: Vec<LabeledSpan>,
    related: Vec<Note>,
}

impl Report {
    fn new(d: &Diagnostic, sources: &SourceMap) -> Report {
        let file = d.primary.span.file;
        let spans: Vec<Span> = std::iter::once(d.primary.span)
            .chain(d.secondary.iter().map(|l| l.span))
            .chain(d.call_sites.iter().map(Site::span))
            .collect();
        let text = shown(sources, file, &spans);
        let mut labels = vec![labeled(&text, d.primary.span, &d.primary.text, true)];
        let mut related = Vec::new();
        for l in &d.secondary {
            if l.span.file == file {
                labels.push(labeled(&text, l.span, &l.text, false));
            } else {
                related.push(Note::new(l.span, &l.text, sources));
            }
        }
        let shown_text = text;
        let mut calls = 0;
        for site in d.call_sites.iter().rev() {
            let text = match site {
                Site::Call(_) => {
                    calls += 1;
                    if calls == 1 {
                        "called here".to_string()
                    } else {
                        "which is called here".to_string()
                    }
                }
                Site::Pass { pass, .. } => pass.clone(),
            };
            let span = site.span();
            if span.file == file {
                labels.push(labeled(&shown_text, span, &text, false));
            } else {
                related.push(Note::new(span, &text, sources));
            }
        }
        Report {
            severity: d.severity,
            code: d.code.as_str(),
            message: bounded(&d.message).into_owned(),
            help: match (d.help.as_deref().map(bounded), d.more) {
                (help, 0) => help.map(std::borrow::Cow::into_owned),
                (Some(help), more) => Some(format!("{help}\nand {more} more like this here")),
                (None, more) => Some(format!("and {more} more like this here")),
            },
            source: NamedSource::new(sources.file(file).name(), ShownSource(shown_text)),
            labels,
            related,
        }
    }
}

/// A label at `span`, placed in the shown text.
fn labeled(shown: &Shown, span: Span, text: &str, primary: bool) -> LabeledSpan {
    let label = (!text.is_empty()).then(|| bounded(text).into_owned());
    let start = shown.start(span.start as usize);
    let at = SourceSpan::new(start.into(), shown.end(span.end as usize) - start);
    if primary {
        LabeledSpan::new_primary_with_span(label, at)
    } else {
        LabeledSpan::new_with_span(label, at)
    }
}

impl fmt::Debug for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Report {}

impl miette::Diagnostic for Report {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(self.code))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        Some(&self.source)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        Some(Box::new(self.labels.iter().cloned()))
    }

    fn related<'a>(&'a self) -> Option<Box<dyn Iterator<Item = &'a dyn miette::Diagnostic> + 'a>> {
        if self.related.is_empty() {
            None
        } else {
            Some(Box::new(
                self.related.iter().map(|n| n as &dyn miette::Diagnostic),
            ))
        }
    }
}

/// A span in another file shown beside the main report.
struct Note {
    text: String,
    source: NamedSource<ShownSource>,
    span: SourceSpan,
}

impl Note {
    fn new(span: Span, text: &str, sources: &SourceMap) -> Note {
        let shown = shown(sources, span.file, &[span]);
        let start = shown.start(span.start as usize);
        let at = SourceSpan::new(start.into(), shown.end(span.end as usize) - start);
        Note {
            text: bounded(text).into_owned(),
            source: NamedSource::new(sources.file(span.file).name(), ShownSource(shown)),
            span: at,
        }
    }
}

impl fmt::Debug for Note {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl fmt::Display for Note {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl std::error::Error for Note {}

impl miette::Diagnostic for Note {
    fn severity(&self) -> Option<miette::Severity> {
        Some(miette::Severity::Advice)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        Some(&self.source)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        Some(Box::new(std::iter::once(LabeledSpan::new_with_span(
            Some(self.text.clone()),
            self.span,
        ))))
    }
}
