//! Elaboration: the AST of a script and its imports into one flat [`Mission`].
//!
//! Imports are resolved relative to the importing file and loaded through a [`Loader`] (the
//! only I/O, supplied by the caller). `let` scopes, procedure calls (arity checked, recursion
//! refused), `repeat` and `for` are expanded; settings are applied to the motions after them;
//! every expression is evaluated with its units checked. Every error is reported with its span
//! and the chain of calls it came through, and elaboration goes on to find the next one.

mod builtins;
mod eval;
mod motion;
mod scene;
mod scope;
mod session;
mod statements;

pub use session::{Entered, Session};

use std::collections::{HashMap, HashSet};
use std::path::{Component, Path, PathBuf};
use std::rc::Rc;

use nalgebra::Isometry3;

use scope::{Env, Frame};

use super::ast::{Body, Ident};
use super::mission::{Limits, Mission};
use super::syntax;
use crate::diagnostic::{Code, Diagnostic, Diagnostics, Site};
use crate::robot::Robot;
use crate::source::{FileId, SourceMap, Span};

/// The names of the built-in functions (`p`, `j`, `top`, ...).
pub fn builtin_names() -> impl Iterator<Item = &'static str> {
    builtins::names()
}

/// Most motions a mission may have: each is planned and checked densely, about 50 us of
/// work at the least, so that no accepted mission takes the check past about 10 s.
pub const MAX_MOTIONS: usize = 100_000;

/// Largest mission elaboration will expand (instructions), against runaway loops.
pub const MAX_INSTRUCTIONS: usize = 500_000;

/// How deeply imports may nest: a file imported by a file imported by ... this many deep (each
/// level is a recursion of the elaborator).
pub const MAX_IMPORT_DEPTH: usize = 64;

/// Most source text a mission may have, in all its files (bytes): 2 MiB, some 250,000 lines.
/// The parse holds a whole file's tree at once; past this it would need more than a gigabyte.
pub const MAX_SOURCE_BYTES: usize = 2 * 1024 * 1024;

/// Most statements elaboration will run (loops that emit nothing count too).
pub const MAX_WORK: usize = 5_000_000;

/// Reads the files a script imports. The CLI reads the file system; tests use
/// [`MemoryLoader`].
pub trait Loader {
    /// The text of the file at `path`.
    fn load(&self, path: &Path) -> std::io::Result<String>;

    /// What identifies the file at `path`, so that one file reached through two spellings
    /// (relative and absolute, say) is loaded once. By default the lexically normalized path.
    fn identity(&self, path: &Path) -> PathBuf {
        normalize(path)
    }
}

/// Files held in memory, for tests and the REPL.
#[derive(Clone, Debug, Default)]
pub struct MemoryLoader {
    files: HashMap<PathBuf, String>,
}

impl MemoryLoader {
    /// No files.
    pub fn new() -> MemoryLoader {
        MemoryLoader::default()
    }

    /// Adds a file.
    #[must_use]
    pub fn with(mut self, path: impl Into<PathBuf>, text: impl Into<String>) -> MemoryLoader {
        self.files.insert(normalize(&path.into()), text.into());
        self
    }
}

impl Loader for MemoryLoader {
    fn load(&self, path: &Path) -> std::io::Result<String> {
        self.files
            .get(&normalize(path))
            .cloned()
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
    }
}

/// A script elaborated: its sources, the mission (what could be elaborated of it) and the
/// diagnostics found on the way.
#[derive(Debug)]
pub struct Loaded {
    /// Every file read.
    pub sources: SourceMap,
    /// The root file, if it could be read.
    pub root: Option<FileId>,
    /// The mission; statements with errors are left out of it.
    pub mission: Mission,
    /// Errors and warnings.
    pub diagnostics: Diagnostics,
}

/// Elaborates the script at `path`, reading it and its imports with `loader`.
pub fn load(path: &Path, loader: &dyn Loader, robot: &Robot) -> Result<Loaded, std::io::Error> {
    let text = loader.load(path)?;
    Ok(load_source(path, &text, loader, robot))
}

/// Elaborates a script whose text is given (imports still go through `loader`).
pub fn load_source(path: &Path, text: &str, loader: &dyn Loader, robot: &Robot) -> Loaded {
    let mut e = Elaborator::new(robot, loader);
    let root = e.add_file(normalize(path), text);
    e.identities.insert(loader.identity(path), root);
    e.loading.push(root);
    e.elaborate_file(root, Mode::Run);
    e.loading.pop();
    e.check_uncalled();
    Loaded {
        sources: e.sources,
        root: Some(root),
        mission: e.mission,
        diagnostics: e.diagnostics,
    }
}

/// The value of one expression on its own (no names bound), e.g. a `--from` joint state.
/// The error is the first diagnostic, in words, with its help.
pub fn evaluate(text: &str, robot: &Robot) -> Result<super::value::Value, String> {
    let loader = MemoryLoader::new();
    let mut e = Elaborator::new(robot, &loader);
    let file = e.add_file(PathBuf::from("<argument>"), text);
    let described = |d: &Diagnostic| match &d.help {
        Some(h) => format!("{} ({h})", d.message),
        None => d.message.clone(),
    };
    let expr = syntax::parse_expr(file, text).map_err(|d| described(&d))?;
    let ctx = Ctx {
        env: Env::top(file),
        settings: Settings::default(),
        calls: Vec::new(),
        active: Vec::new(),
        mode: Mode::Run,
        dry: false,
    };
    e.eval(&expr, &ctx).map_err(|_| {
        e.diagnostics
            .iter()
            .next()
            .map_or_else(|| "the value cannot be evaluated".to_string(), described)
    })
}

/// A diagnostic has been pushed; the caller skips what it was doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Reported;

/// Index of a procedure in `Elaborator::procs`.
type ProcId = usize;

/// A procedure definition.
#[derive(Debug)]
struct ProcDef {
    name: Ident,
    params: Vec<Ident>,
    body: Body,
    file: FileId,
    /// Whether a call has expanded it (otherwise it is checked dry at the end).
    expanded: std::cell::Cell<bool>,
}

/// Settings in effect: they apply to the statements after them, within their body.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Settings {
    limits: Limits,
    tool: Isometry3<f64>,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            limits: Limits::default(),
            tool: Isometry3::identity(),
        }
    }
}

/// Whether a file's statements run (the root) or only declare (an import).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Run,
    Declare,
    /// A script loaded into a REPL session: its declarations are taken, and what it would
    /// run is left out without a word.
    Load,
}

/// Where elaboration is: names, settings, the calls it came through.
#[derive(Clone, Debug)]
struct Ctx {
    env: Env,
    settings: Settings,
    /// Call sites and loop passes, outermost first.
    calls: Vec<Site>,
    /// Procedures being expanded, outermost first.
    active: Vec<ProcId>,
    mode: Mode,
    /// Checking a procedure no call expanded: parameters are unknown, nothing is emitted,
    /// calls are not expanded.
    dry: bool,
}

/// The elaborator's state for one run.
struct Elaborator<'a> {
    robot: &'a Robot,
    loader: &'a dyn Loader,
    sources: SourceMap,
    diagnostics: Diagnostics,
    /// Per file: the names bound at its top level.
    modules: Vec<Frame>,
    /// Per file: names whose binding statement had a syntax error.
    poisoned: Vec<HashSet<String>>,
    /// Files with a syntax error: a statement left out may have used any name, so none of
    /// theirs is called unused.
    broken: HashSet<FileId>,
    /// Per file: names bound at its top level anywhere in it, for "bound later" help.
    top_level_bindings: Vec<Vec<(String, Span)>>,
    /// Names used before their `let`, per file: the later binding counts as used.
    early_uses: HashSet<(FileId, String)>,
    procs: Vec<Rc<ProcDef>>,
    /// Files being elaborated, importer first (for cycles).
    loading: Vec<FileId>,
    /// Every file loaded, by its identity (see [`Loader::identity`]).
    identities: HashMap<PathBuf, FileId>,
    mission: Mission,
    /// The mission hit [`MAX_INSTRUCTIONS`]; nothing more is expanded.
    too_large: bool,
    /// Source bytes read so far, against [`MAX_SOURCE_BYTES`].
    source_bytes: usize,
    /// Motions emitted so far, against [`MAX_MOTIONS`].
    motions: usize,
    /// The last motion emitted flies through its target (the `fly` keyword): until the next
    /// motion, only suction and log may happen.
    fly_pending: Option<Span>,
    /// Statements elaborated so far, against [`MAX_WORK`].
    work: usize,
    /// Elaborating for a REPL [`Session`]: a table declared again at the same height is taken.
    session: bool,
}

impl<'a> Elaborator<'a> {
    fn new(robot: &'a Robot, loader: &'a dyn Loader) -> Elaborator<'a> {
        Elaborator {
            robot,
            loader,
            sources: SourceMap::new(),
            diagnostics: Diagnostics::new(),
            modules: Vec::new(),
            poisoned: Vec::new(),
            broken: HashSet::new(),
            top_level_bindings: Vec::new(),
            early_uses: HashSet::new(),
            procs: Vec::new(),
            loading: Vec::new(),
            identities: HashMap::new(),
            mission: Mission::default(),
            too_large: false,
            source_bytes: 0,
            motions: 0,
            fly_pending: None,
            work: 0,
            session: false,
        }
    }

    fn add_file(&mut self, path: PathBuf, text: &str) -> FileId {
        let id = self.sources.add(path, text);
        self.modules.push(Frame::new());
        self.poisoned.push(HashSet::new());
        self.top_level_bindings.push(Vec::new());
        id
    }

    /// Pushes a diagnostic, with the current call chain when there is one.
    fn report(&mut self, d: Diagnostic) -> Reported {
        self.diagnostics.push(d);
        Reported
    }

    /// Pushes a diagnostic found while expanding the calls in `ctx`.
    fn report_in(&mut self, ctx: &Ctx, d: Diagnostic) -> Reported {
        let d = if ctx.calls.is_empty() {
            d
        } else {
            d.called_from(&ctx.calls)
        };
        self.report(d)
    }

    fn elaborate_file(&mut self, file: FileId, mode: Mode) {
        let text = std::sync::Arc::clone(&self.sources.file(file).text);
        self.source_bytes += text.len();
        if self.source_bytes > MAX_SOURCE_BYTES {
            self.too_long(file, text.len());
            return;
        }
        let parsed = syntax::parse_file(file, &text);
        if !parsed.errors.is_empty() {
            self.broken.insert(file);
        }
        self.diagnostics.extend_from(parsed.errors);
        self.poisoned[file.0 as usize].extend(parsed.poisoned);
        self.top_level_bindings[file.0 as usize] = statements::top_level_names(&parsed.file);
        let mut ctx = Ctx {
            env: Env::top(file),
            settings: Settings::default(),
            calls: Vec::new(),
            active: Vec::new(),
            mode,
            dry: false,
        };
        self.statements(&parsed.file.statements, &mut ctx);
        // The top-level names of a file that runs nothing are its exports: no warnings.
        if mode == Mode::Run && statements::runs_something(&parsed.file) {
            // Only the file's own names: imported ones are another file's exports.
            let own: Frame = self.modules[file.0 as usize]
                .iter()
                .filter(|(_, e)| e.info.span.file == file)
                .map(|(k, e)| (k.clone(), e.clone()))
                .collect();
            self.warn_unused(&own);
        }
    }

    /// `import "path"`: loads and elaborates the file (once), then brings its names in.
    fn import(&mut self, path: &str, path_span: Span, ctx: &mut Ctx) {
        self.import_as(path, path_span, ctx, Mode::Declare);
    }

    /// Loads and elaborates the file at `path` (once) in `mode`, then brings its names in.
    fn import_as(&mut self, path: &str, path_span: Span, ctx: &mut Ctx, mode: Mode) {
        let importer = self.sources.file(ctx.env.file).path.clone();
        let resolved = normalize(&importer.parent().unwrap_or(Path::new("")).join(path));
        let identity = self.loader.identity(&resolved);
        let file = match self.identities.get(&identity).copied() {
            Some(file) if self.loading.contains(&file) => {
                let chain: Vec<String> = self
                    .loading
                    .iter()
                    .map(|f| self.sources.file(*f).name())
                    .chain(std::iter::once(resolved.display().to_string()))
                    .collect();
                let d = Diagnostic::error(Code::Import, path_span, "import cycle")
                    .label("imports a file that is already being imported")
                    .help(format!(
                        "the imports form a cycle: {}; move the shared declarations into a \
                         file that both import",
                        chain.join(" -> ")
                    ));
                self.report(d);
                return;
            }
            Some(file) => file,
            None if self.loading.len() > MAX_IMPORT_DEPTH => {
                let d = Diagnostic::error(
                    Code::TooLarge,
                    path_span,
                    format!("imports nest more than {MAX_IMPORT_DEPTH} files deep here"),
                )
                .label("one import too deep")
                .help("import the files from one place instead of each from the one before");
                self.report(d);
                return;
            }
            None => match self.loader.load(&resolved) {
                Ok(text) => {
                    let file = self.add_file(resolved.clone(), &text);
                    self.identities.insert(identity, file);
                    self.loading.push(file);
                    self.elaborate_file(file, mode);
                    self.loading.pop();
                    file
                }
                Err(e) => {
                    let d = Self::unreadable_import(&e, path, &resolved, &importer, path_span, ctx);
                    self.report(d);
                    return;
                }
            },
        };
        let exported: Vec<(String, scope::Entry)> = self.modules[file.0 as usize]
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        let poisoned: Vec<String> = self.poisoned[file.0 as usize].iter().cloned().collect();
        self.poisoned[ctx.env.file.0 as usize].extend(poisoned);
        let target = ctx.env.file.0 as usize;
        let mut names: Vec<(String, scope::Entry)> = exported;
        names.sort_by(|a, b| a.0.cmp(&b.0));
        for (name, entry) in names {
            if let Some(existing) = self.modules[target].get(&name) {
                if std::rc::Rc::ptr_eq(&existing.info, &entry.info) {
                    continue;
                }
                let first = existing.info.span;
                let d = if first.file == ctx.env.file {
                    Diagnostic::error(
                        Code::Rebind,
                        path_span,
                        format!("`{name}` is imported, but already bound in this file"),
                    )
                    .label(format!("brings in another `{name}`"))
                    .with_secondary(first, "bound here")
                    .help("rename one of them")
                } else {
                    // Both come from imports: say which two files bind it.
                    let a = self.sources.file(first.file).name();
                    let b = self.sources.file(entry.info.span.file).name();
                    bound_twice(&name, (&a, first), (&b, entry.info.span), path_span)
                };
                self.report(d);
                continue;
            }
            self.modules[target].insert(name, entry);
        }
    }

    /// The error for an import that cannot be read: a folder, a file that is not text, one
    /// that does not exist.
    fn unreadable_import(
        e: &std::io::Error,
        written: &str,
        resolved: &Path,
        importer: &Path,
        path_span: Span,
        ctx: &Ctx,
    ) -> Diagnostic {
        let shown = resolved.display();
        let not_text = e
            .get_ref()
            .and_then(|inner| inner.downcast_ref::<crate::source::NotText>());
        let relative = || {
            let dir = importer
                .parent()
                .map_or_else(String::new, |p| p.display().to_string());
            if ctx.env.file.0 as usize == 0 && importer == Path::new("<repl>") {
                "paths typed at the prompt are relative to the directory the session was started \
                 in"
                .to_string()
            } else if dir.is_empty() {
                "import paths are relative to the importing file".to_string()
            } else {
                format!("import paths are relative to the importing file, here `{dir}/`")
            }
        };
        let (message, help) = match (e.kind(), not_text) {
            (_, Some(why)) => (
                format!("`{shown}` is not a script: {why}"),
                why.help().to_string(),
            ),
            (std::io::ErrorKind::IsADirectory, _) => (
                format!("`{shown}` is a folder, not a script"),
                format!(
                    "import a script in it, e.g. `import \"{}/scene.arm\"`",
                    written.trim_end_matches('/')
                ),
            ),
            (std::io::ErrorKind::InvalidData, None) => (
                format!("`{shown}` is not a script: it is not UTF-8 text"),
                "a script is a text file saved as UTF-8; check the path, or save it as UTF-8"
                    .to_string(),
            ),
            (std::io::ErrorKind::NotFound, _) => (
                format!("cannot read `{shown}`: there is no such file"),
                relative(),
            ),
            (std::io::ErrorKind::PermissionDenied, _) => (
                format!("cannot read `{shown}`: permission denied"),
                "check the file's permissions".to_string(),
            ),
            _ => (format!("cannot read `{shown}`: {e}"), relative()),
        };
        Diagnostic::error(Code::Import, path_span, message)
            .label("imported here")
            .help(help)
    }

    /// A `{ ... }` body: a new scope, and settings that end with it.
    fn body(&mut self, body: &Body, ctx: &mut Ctx) {
        // An empty body run many times is work too.
        self.work += 1;
        if self.work > MAX_WORK {
            self.work_exhausted(body.span, ctx);
            return;
        }
        ctx.env.locals.push(Frame::new());
        let saved = ctx.settings;
        self.statements(&body.statements, ctx);
        ctx.settings = saved;
        if let Some(frame) = ctx.env.locals.pop() {
            self.warn_unused(&frame);
        }
    }

    /// Checks, without values, the bodies of procedures no call expanded: everything that does
    /// not depend on the parameters is checked as it would be in a call.
    fn check_uncalled(&mut self) {
        self.check_uncalled_from(0);
    }

    /// [`Elaborator::check_uncalled`] for the procedures from `first` on.
    fn check_uncalled_from(&mut self, first: ProcId) {
        for id in first..self.procs.len() {
            let def = Rc::clone(&self.procs[id]);
            if def.expanded.get() {
                continue;
            }
            let mut ctx = Ctx {
                env: Env::top(def.file),
                settings: Settings::default(),
                calls: Vec::new(),
                active: vec![id],
                mode: Mode::Run,
                dry: true,
            };
            ctx.env.locals.push(Frame::new());
            for p in &def.params {
                let _ = self.bind(
                    &mut ctx.env,
                    p,
                    scope::Item::Value(super::value::Value::Unknown),
                    "parameter",
                    false,
                );
            }
            self.body(&def.body, &mut ctx);
        }
    }

    /// The error for a file that takes the mission's source past [`MAX_SOURCE_BYTES`]; the
    /// file is not parsed.
    fn too_long(&mut self, file: FileId, bytes: usize) {
        let name = self.sources.file(file).name();
        let mb = |b: usize| b as f64 / (1024.0 * 1024.0);
        let whole = bytes == self.source_bytes;
        let message = if whole {
            format!(
                "`{name}` is {:.1} MB of text, past the {:.0} MB a mission may have",
                mb(bytes),
                mb(MAX_SOURCE_BYTES)
            )
        } else {
            format!(
                "with `{name}` ({:.1} MB), the mission's files hold {:.1} MB of text, past the \
                 {:.0} MB a mission may have",
                mb(bytes),
                mb(self.source_bytes),
                mb(MAX_SOURCE_BYTES)
            )
        };
        let d = Diagnostic::error(Code::TooLarge, Span::new(file, 0, 0), message)
            .label("not read past here")
            .help(
                "a script this long is likely generated: write what repeats as a `repeat` or \
                 `for` loop over a procedure, or split the task into several missions",
            );
        self.report(d);
    }

    /// The error for the motion past [`MAX_MOTIONS`]; the mission grows no further.
    fn too_many_motions(&mut self, span: Span) {
        self.too_large = true;
        let d = Diagnostic::error(
            Code::TooLarge,
            span,
            format!("the mission grows past {MAX_MOTIONS} motions here"),
        )
        .label("one motion too many")
        .help(
            "check the loop counts (armscript plans and checks every motion before the arm \
             moves), or split the task into several missions",
        );
        self.report(d);
    }

    /// Whether the mission may still grow; reports the limit once, at `span`.
    fn room_left(&mut self, span: Span) -> bool {
        if self.too_large {
            return false;
        }
        if self.mission.instructions.len() >= MAX_INSTRUCTIONS {
            self.too_large = true;
            let d = Diagnostic::error(
                Code::TooLarge,
                span,
                format!("the mission grows past {MAX_INSTRUCTIONS} instructions here"),
            )
            .label("expanded too many times")
            .help(
                "check the loop counts (armscript expands every loop before the arm moves), or \
                 split the task into several missions",
            );
            self.report(d);
            return false;
        }
        true
    }
}

/// A path with `.` and `..` resolved lexically (no file-system access), so one file imported
/// through two spellings is one file.
pub fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if out.file_name().is_some() {
                    out.pop();
                } else {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// `name` brought in by an import at `path_span` while already bound: the two places, each
/// with the name of its source (`<repl N>` for an input typed at a REPL's prompt, which is no
/// file to import from another).
fn bound_twice(
    name: &str,
    (a, first): (&str, Span),
    (b, second): (&str, Span),
    path_span: Span,
) -> Diagnostic {
    let typed = session::is_typed_input;
    let (message, help) = if typed(a) || typed(b) {
        (
            format!(
                "`{name}` is bound at the prompt and by `{}`",
                if typed(a) { b } else { a }
            ),
            format!(
                "a name is bound once in a session: rename `{name}` in the file, or use another \
                 name at the prompt"
            ),
        )
    } else {
        (
            format!("`{name}` is bound by two imported files, `{a}` and `{b}`"),
            format!(
                "rename one of them, or keep `{name}` in one file and import that file from the \
                 other"
            ),
        )
    };
    Diagnostic::error(Code::Rebind, path_span, message)
        .label(format!("brings in a second `{name}`"))
        .with_secondary(first, format!("`{name}` from `{a}`"))
        .with_secondary(second, format!("`{name}` from `{b}`"))
        .help(help)
}
