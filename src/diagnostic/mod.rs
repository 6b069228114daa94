//! Diagnostics: what every stage reports, pointing at the exact span and saying how to fix it.
//!
//! Stages build [`Diagnostic`] values (pure data); [`render`] turns them into miette's graphical
//! report or into the JSON the CLI prints.

mod number;
pub mod render;
mod shown;

pub use number::short;
pub use shown::printable;

use std::fmt;

use crate::source::Span;

/// How bad a finding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// Something a user may want to know; the mission still runs.
    Warning,
    /// The mission cannot run as written.
    Error,
}

impl Severity {
    /// `error` or `warning`.
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        }
    }
}

/// Stable diagnostic codes: tools and tests match on these, so they never change meaning.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Code {
    /// The text does not parse.
    Syntax,
    /// A quantity has no unit, or the wrong one.
    Unit,
    /// A value of the wrong kind (a length where a pose belongs).
    Type,
    /// A name that is not bound here.
    Name,
    /// A name bound twice in one scope.
    Rebind,
    /// A call with the wrong number of arguments.
    Arity,
    /// A procedure that calls itself.
    Recursion,
    /// An import that is missing, cyclic, or not a declaration file.
    Import,
    /// A value outside what it may be (a negative duration, a fractional count).
    Range,
    /// A motion option that does not apply, or is given twice.
    Option,
    /// A scene declaration that cannot be (a tilted block, a negative size).
    Scene,
    /// A pose the arm cannot reach.
    Reach,
    /// A joint beyond its limit.
    Limit,
    /// A requested or required IK branch that has no solution.
    Branch,
    /// `fly` where the arm cannot fly through.
    Fly,
    /// `suction on` with no block in reach of the cup.
    Suction,
    /// A line through a singularity.
    Singularity,
    /// `in D` shorter than the motion can be.
    Duration,
    /// The arm would hit the table, an obstacle or itself.
    Collision,
    /// A line that leaves its ideal path or changes IK branch.
    Line,
    /// A name bound and never used.
    Unused,
    /// A name that hides a built-in function or a parameter.
    Shadow,
    /// A file that cannot be read.
    Io,
    /// The mission is larger than the tool will expand.
    TooLarge,
    /// An `expect` the world does not meet at the end of the mission.
    Expect,
    /// A plan that breaks a limit of the arm though every input was valid: the dense check
    /// caught a fault of the planner, not of the script.
    Planner,
}

impl Code {
    /// The code as printed, e.g. `arm::unit`.
    pub fn as_str(self) -> &'static str {
        match self {
            Code::Syntax => "arm::syntax",
            Code::Unit => "arm::unit",
            Code::Type => "arm::type",
            Code::Name => "arm::name",
            Code::Rebind => "arm::rebind",
            Code::Arity => "arm::arity",
            Code::Recursion => "arm::recursion",
            Code::Import => "arm::import",
            Code::Range => "arm::range",
            Code::Option => "arm::option",
            Code::Scene => "arm::scene",
            Code::Reach => "arm::reach",
            Code::Limit => "arm::limit",
            Code::Branch => "arm::branch",
            Code::Fly => "arm::fly",
            Code::Suction => "arm::suction",
            Code::Singularity => "arm::singularity",
            Code::Duration => "arm::duration",
            Code::Collision => "arm::collision",
            Code::Line => "arm::line",
            Code::Unused => "arm::unused",
            Code::Shadow => "arm::shadow",
            Code::Io => "arm::io",
            Code::TooLarge => "arm::too-large",
            Code::Expect => "arm::expect",
            Code::Planner => "arm::planner",
        }
    }
}

impl fmt::Display for Code {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A span with a short text shown under it.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    /// Where.
    pub span: Span,
    /// What about it (may be empty).
    pub text: String,
}

/// One finding: a code, a message, the span it is about, and how to fix it.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// Stable code.
    pub code: Code,
    /// One sentence saying what is wrong.
    pub message: String,
    /// The span the finding is about, with its label.
    pub primary: Label,
    /// Other spans that explain it (in the same or another file).
    pub secondary: Vec<Label>,
    /// How to fix it.
    pub help: Option<String>,
    /// The procedure calls and loop passes the finding was reached through, outermost first.
    pub call_sites: Vec<Site>,
    /// How many more findings like it at its place were left out (a loop's later passes).
    pub more: usize,
}

/// One step of the way to a finding: a procedure call, or a pass of a loop.
#[derive(Clone, Debug, PartialEq)]
pub enum Site {
    /// A call, at the call's span.
    Call(Span),
    /// A pass of a loop: the loop's variable (or count) and which pass, in words
    /// (`k = 3`, `pass 2 of 5`).
    Pass {
        /// The loop variable of a `for`, the count of a `repeat`.
        span: Span,
        /// Which pass.
        pass: String,
    },
}

impl Site {
    /// Where it is.
    pub fn span(&self) -> Span {
        match self {
            Site::Call(span) | Site::Pass { span, .. } => *span,
        }
    }

    /// The call's span, for a call.
    pub fn call(&self) -> Option<Span> {
        match self {
            Site::Call(span) => Some(*span),
            Site::Pass { .. } => None,
        }
    }
}

impl Diagnostic {
    /// An error at `span`.
    pub fn error(code: Code, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(Severity::Error, code, span, message)
    }

    /// A warning at `span`.
    pub fn warning(code: Code, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(Severity::Warning, code, span, message)
    }

    fn new(severity: Severity, code: Code, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity,
            code,
            message: message.into(),
            primary: Label {
                span,
                text: String::new(),
            },
            secondary: Vec::new(),
            help: None,
            call_sites: Vec::new(),
            more: 0,
        }
    }

    /// Sets the text under the primary span.
    #[must_use]
    pub fn label(mut self, text: impl Into<String>) -> Diagnostic {
        self.primary.text = text.into();
        self
    }

    /// Adds an explaining span.
    #[must_use]
    pub fn with_secondary(mut self, span: Span, text: impl Into<String>) -> Diagnostic {
        self.secondary.push(Label {
            span,
            text: text.into(),
        });
        self
    }

    /// Sets the help line.
    #[must_use]
    pub fn help(mut self, text: impl Into<String>) -> Diagnostic {
        self.help = Some(text.into());
        self
    }

    /// Records the procedure calls and loop passes the finding came through.
    #[must_use]
    pub fn called_from(mut self, calls: &[Site]) -> Diagnostic {
        self.call_sites = calls.to_vec();
        self
    }

    /// Whether this is an error.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// At most this many findings are kept for one place (code and span): a statement in a loop
/// would otherwise report once per pass. The last one kept says how many more there were.
pub const MAX_PER_PLACE: usize = 3;

/// Where a finding is: its code and primary span.
type PlaceKey = (Code, u32, u32, u32);

/// What tells two findings at one place apart: what they say (message and help) and the calls
/// they were reached through (each call's file and start).
type Said = (String, Option<String>, Vec<(u32, u32)>);

/// Diagnostics gathered by one run: de-duplicated, and capped per place.
#[derive(Clone, Debug, Default)]
pub struct Diagnostics {
    items: Vec<Diagnostic>,
    seen: std::collections::HashSet<(PlaceKey, Said)>,
    /// Findings at each place so far, and the index of the last one kept.
    per_place: std::collections::HashMap<PlaceKey, (usize, usize)>,
}

impl Diagnostics {
    /// No findings yet.
    pub fn new() -> Diagnostics {
        Diagnostics::default()
    }

    /// Adds a finding unless the same one (message, help and the way it was reached) is
    /// already there, or its place already has [`MAX_PER_PLACE`]: then it is counted, on the
    /// last one kept there (its `more`; see [`Diagnostics::suppressed`]).
    pub fn push(&mut self, d: Diagnostic) {
        let span = d.primary.span;
        let place = (d.code, span.file.0, span.start, span.end);
        // The passes a finding came through do not tell it apart: one that says the same in
        // every pass is one finding (the first pass shown).
        let way = d.call_sites.iter().filter_map(Site::call);
        let way = way.map(|at| (at.file.0, at.start));
        let said = (d.message.clone(), d.help.clone(), way.collect());
        if !self.seen.insert((place, said)) {
            return;
        }
        let more = d.more;
        let index = self.items.len();
        let (count, last) = self.per_place.entry(place).or_insert((0, index));
        *count += 1;
        if *count > MAX_PER_PLACE {
            if let Some(kept) = self.items.get_mut(*last) {
                kept.more += 1 + more;
            }
            return;
        }
        *last = index;
        self.items.push(d);
    }

    /// How many findings were left out because their place already had enough.
    pub fn suppressed(&self) -> usize {
        self.items.iter().map(|d| d.more).sum()
    }

    /// Adds every finding of `other` (with the counts of those it left out).
    pub fn extend(&mut self, other: Diagnostics) {
        for d in other.items {
            self.push(d);
        }
    }

    /// Adds findings from a list.
    pub fn extend_from(&mut self, other: impl IntoIterator<Item = Diagnostic>) {
        for d in other {
            self.push(d);
        }
    }

    /// Whether any finding is an error.
    pub fn has_errors(&self) -> bool {
        self.items.iter().any(Diagnostic::is_error)
    }

    /// Number of errors.
    pub fn error_count(&self) -> usize {
        self.items.iter().filter(|d| d.is_error()).count()
    }

    /// Number of warnings.
    pub fn warning_count(&self) -> usize {
        self.items.len() - self.error_count()
    }

    /// The findings, in the order found.
    pub fn iter(&self) -> std::slice::Iter<'_, Diagnostic> {
        self.items.iter()
    }

    /// The findings sorted by file and position (errors and warnings interleaved).
    pub fn sorted(&self) -> Vec<&Diagnostic> {
        let mut v: Vec<&Diagnostic> = self.items.iter().collect();
        v.sort_by_key(|d| (d.primary.span.file, d.primary.span.start));
        v
    }

    /// Number of findings.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}

impl<'a> IntoIterator for &'a Diagnostics {
    type Item = &'a Diagnostic;
    type IntoIter = std::slice::Iter<'a, Diagnostic>;
    fn into_iter(self) -> Self::IntoIter {
        self.items.iter()
    }
}

impl IntoIterator for Diagnostics {
    type Item = Diagnostic;
    type IntoIter = std::vec::IntoIter<Diagnostic>;
    fn into_iter(self) -> Self::IntoIter {
        self.items.into_iter()
    }
}
