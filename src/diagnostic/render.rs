//! Diagnostics as text (miette's graphical report) and as JSON records.

use std::fmt;
use std::sync::Arc;

use miette::{
    GraphicalReportHandler, GraphicalTheme, LabeledSpan, MietteError, MietteSpanContents,
    NamedSource, SourceCode, SourceSpan, SpanContents,
};
use serde::Serialize;

use super::{Diagnostic, Severity, Site};
use crate::lang::source::{SourceMap, Span};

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
        d.message
    )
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
        message: d.message.clone(),
        file: at.file,
        line: at.line,
        column: at.column,
        help: d.help.clone().unwrap_or_default(),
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
    }
}

/// A file's text for miette, reporting columns in characters (miette counts bytes), so the
/// `file:line:column` it prints agrees with the JSON and with editors on non-ASCII lines.
#[derive(Debug)]
struct CharColumns(Arc<str>);

impl SourceCode for CharColumns {
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        let inner = (*self.0).read_span(span, context_lines_before, context_lines_after)?;
        let start = inner.span().offset();
        let column = self.0.get(..start).map_or_else(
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

/// A diagnostic as miette sees it: the primary file as source, labels in that file, and every
/// span in another file (a call site, an import) as a related note with its own source.
struct Report {
    severity: Severity,
    code: &'static str,
    message: String,
    help: Option<String>,
    source: NamedSource<CharColumns>,
    labels: Vec<LabeledSpan>,
    related: Vec<Note>,
}

impl Report {
    fn new(d: &Diagnostic, sources: &SourceMap) -> Report {
        let file = d.primary.span.file;
        let mut labels = vec![labeled(d.primary.span, &d.primary.text, true)];
        let mut related = Vec::new();
        for l in &d.secondary {
            if l.span.file == file {
                labels.push(labeled(l.span, &l.text, false));
            } else {
                related.push(Note::new(l.span, &l.text, sources));
            }
        }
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
                labels.push(labeled(span, &text, false));
            } else {
                related.push(Note::new(span, &text, sources));
            }
        }
        let f = sources.file(file);
        Report {
            severity: d.severity,
            code: d.code.as_str(),
            message: d.message.clone(),
            help: match (&d.help, d.more) {
                (help, 0) => help.clone(),
                (Some(help), more) => Some(format!("{help}\nand {more} more like this here")),
                (None, more) => Some(format!("and {more} more like this here")),
            },
            source: NamedSource::new(f.name(), CharColumns(Arc::clone(&f.text))),
            labels,
            related,
        }
    }
}

fn labeled(span: Span, text: &str, primary: bool) -> LabeledSpan {
    let label = (!text.is_empty()).then(|| text.to_string());
    let at = SourceSpan::new((span.start as usize).into(), span.len());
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
    source: NamedSource<CharColumns>,
    span: SourceSpan,
}

impl Note {
    fn new(span: Span, text: &str, sources: &SourceMap) -> Note {
        let f = sources.file(span.file);
        Note {
            text: text.to_string(),
            source: NamedSource::new(f.name(), CharColumns(Arc::clone(&f.text))),
            span: SourceSpan::new((span.start as usize).into(), span.len()),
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
