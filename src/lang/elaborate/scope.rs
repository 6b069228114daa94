//! Names: scopes, bindings, lookup with suggestions, and unused-name warnings.

use std::cell::Cell;
use std::collections::HashMap;
use std::rc::Rc;

use super::{Elaborator, ProcId, Reported};
use crate::diagnostic::{Code, Diagnostic};
use crate::lang::ast::Ident;
use crate::lang::suggest;
use crate::lang::value::Value;
use crate::source::{FileId, Span};

/// What a name stands for.
#[derive(Clone, Debug)]
pub(super) enum Item {
    /// A value (`let`, a parameter, a block, a loop variable).
    Value(Value),
    /// A procedure.
    Proc(ProcId),
}

/// A name in a frame. The binding's bookkeeping is shared with the frames it is imported into,
/// and freed with the last of them.
#[derive(Clone, Debug)]
pub(super) struct Entry {
    pub(super) info: Rc<BindingInfo>,
    pub(super) item: Item,
}

/// One scope: the names bound in a body, or at the top of a file.
pub(super) type Frame = HashMap<String, Entry>;

/// Bookkeeping for one binding.
#[derive(Debug)]
pub(super) struct BindingInfo {
    pub(super) name: String,
    pub(super) span: Span,
    pub(super) used: Cell<bool>,
    /// Whether an unused binding deserves a warning (not for exports of a library file).
    pub(super) warn_unused: bool,
    /// `let`, `proc`, ... for messages.
    pub(super) what: &'static str,
}

/// What kind of name a place wants, so that "did you mean" offers a name that fits there.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum NameKind {
    /// A value: a `let`, a parameter, a block, a loop variable.
    Value,
    /// A procedure, called on a line of its own.
    Procedure,
    /// A function called in an expression (the built-ins, given as extra candidates).
    Function,
    /// A block of the scene.
    Block,
}

/// Where names are looked up: the body frames from innermost out, then the file's top level.
#[derive(Clone, Debug)]
pub(super) struct Env {
    pub(super) file: FileId,
    pub(super) locals: Vec<Frame>,
}

impl Env {
    /// The top level of `file`.
    pub(super) fn top(file: FileId) -> Env {
        Env {
            file,
            locals: Vec::new(),
        }
    }

    /// Whether the innermost scope is the file's top level.
    pub(super) fn at_top(&self) -> bool {
        self.locals.is_empty()
    }
}

impl Elaborator<'_> {
    /// Binds `name` in the innermost scope of `env`. Rebinding in the same scope is an error;
    /// an inner scope may shadow an outer one.
    pub(super) fn bind(
        &mut self,
        env: &mut Env,
        name: &Ident,
        item: Item,
        what: &'static str,
        warn_unused: bool,
    ) -> Result<(), Reported> {
        let frame = match env.locals.last() {
            Some(frame) => frame,
            None => &self.modules[env.file.0 as usize],
        };
        if let Some(existing) = frame.get(&name.name) {
            let first = existing.info.span;
            let message = if first.file == name.span.file {
                format!("`{}` is already bound in this scope", name.name)
            } else {
                format!(
                    "`{}` is already bound: `{}`, which this file imports, binds it",
                    name.name,
                    self.sources.file(first.file).name()
                )
            };
            let d = Diagnostic::error(Code::Rebind, name.span, message)
                .label("bound again here")
                .with_secondary(first, "first bound here")
                .help("names are immutable; choose another name, or bind it in an inner body");
            return Err(self.report(d));
        }
        if super::builtins::is_builtin(&name.name) {
            let d = Diagnostic::warning(
                Code::Shadow,
                name.span,
                format!("`{}` hides the built-in function {}(...)", name.name, name.name),
            )
            .label("hides a built-in")
            .help(format!("the function `{}` cannot be called where this name is visible; choose another name", name.name));
            self.diagnostics.push(d);
        } else if let Some(param) = env
            .locals
            .iter()
            .rev()
            .skip(1)
            .find_map(|f| f.get(&name.name))
            .filter(|e| e.info.what == "parameter")
        {
            let d = Diagnostic::warning(
                Code::Shadow,
                name.span,
                format!("`{}` hides the parameter of the same name", name.name),
            )
            .label("hides a parameter")
            .with_secondary(param.info.span, "the parameter")
            .help("after this the parameter cannot be used; choose another name");
            self.diagnostics.push(d);
        }
        // A use reported as "bound later" already counts as a use.
        let used = self.early_uses.remove(&(env.file, name.name.clone()));
        let info = Rc::new(BindingInfo {
            name: name.name.clone(),
            span: name.span,
            used: Cell::new(used),
            warn_unused: warn_unused && !name.name.starts_with('_'),
            what,
        });
        let entry = Entry { info, item };
        match env.locals.last_mut() {
            Some(frame) => frame.insert(name.name.clone(), entry),
            None => self.modules[env.file.0 as usize].insert(name.name.clone(), entry),
        };
        Ok(())
    }

    /// The entry for `name`, marked used; `None` if it is not bound.
    pub(super) fn lookup(&mut self, env: &Env, name: &str) -> Option<Item> {
        let entry = env
            .locals
            .iter()
            .rev()
            .find_map(|f| f.get(name))
            .or_else(|| self.modules[env.file.0 as usize].get(name))?;
        entry.info.used.set(true);
        Some(entry.item.clone())
    }

    /// The error for a name that is not bound (or nothing, for a name whose binding had a
    /// syntax error already reported).
    pub(super) fn unknown_name(
        &mut self,
        env: &Env,
        name: &Ident,
        wanted: NameKind,
        extra: &[&str],
    ) -> Reported {
        if self.poisoned[env.file.0 as usize].contains(&name.name) {
            return Reported;
        }
        let mut d = Diagnostic::error(
            Code::Name,
            name.span,
            format!("`{}` is not bound here", name.name),
        )
        .label("unknown name");
        let later = self.top_level_bindings[env.file.0 as usize]
            .iter()
            .find(|(n, span)| *n == name.name && span.start > name.span.start)
            .map(|(_, span)| *span);
        if let Some(later) = later {
            self.early_uses.insert((env.file, name.name.clone()));
            let line = self.sources.location(later).line;
            d = d.with_secondary(later, "bound here, later").help(format!(
                "`{}` is bound at line {line}, after this use; move it before",
                name.name
            ));
        } else if let Some(other) = self.bound_elsewhere(env, &name.name) {
            d = d.help(format!(
                "`{}` is bound in {other}, which this file does not import; a file sees its own \
                 names and those of the files it imports",
                name.name
            ));
        } else if let Some(help) = per_time_word(self.sources.before(name.span), &name.name) {
            d = Diagnostic::error(
                Code::Name,
                name.span,
                format!("`{}` is not a unit, nor a name bound here", name.name),
            )
            .label("not a unit")
            .help(help);
        } else if let Some(suggestion) = self.suggest(env, &name.name, wanted, extra) {
            // The misspelt use was meant for this binding: do not also call it unused.
            let _ = self.lookup(env, &suggestion);
            d = d.help(format!("did you mean `{suggestion}`?"));
        }
        self.report(d)
    }

    /// Another loaded file whose top level binds `name` (when this one cannot see it).
    fn bound_elsewhere(&self, env: &Env, name: &str) -> Option<String> {
        self.modules
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != env.file.0 as usize)
            .find_map(|(_, frame)| frame.get(name))
            .map(|e| format!("`{}`", self.sources.file(e.info.span.file).name()))
    }

    /// The visible name (or extra candidate) closest to `name`: first among the names of the
    /// kind the place wants (innermost scope first), then among all.
    fn suggest(&self, env: &Env, name: &str, wanted: NameKind, extra: &[&str]) -> Option<String> {
        let frames = env
            .locals
            .iter()
            .rev()
            .chain(std::iter::once(&self.modules[env.file.0 as usize]));
        let mut visible: Vec<(&str, &Item)> = Vec::new();
        for frame in frames {
            let mut names: Vec<(&str, &Item)> =
                frame.iter().map(|(k, e)| (k.as_str(), &e.item)).collect();
            names.sort_by_key(|(k, _)| *k);
            visible.extend(names);
        }
        let fits = |item: &Item| match wanted {
            NameKind::Value => matches!(item, Item::Value(_)),
            NameKind::Procedure => matches!(item, Item::Proc(_)),
            NameKind::Function => false,
            NameKind::Block => matches!(item, Item::Value(Value::Block(_))),
        };
        let of_kind = visible
            .iter()
            .filter(|(_, item)| fits(item))
            .map(|(k, _)| *k)
            .chain(extra.iter().copied());
        suggest::closest(name, of_kind)
            .or_else(|| suggest::closest(name, visible.iter().map(|(k, _)| *k)))
            .map(str::to_string)
    }

    /// Warnings for the unused bindings of a frame that is being closed.
    pub(super) fn warn_unused(&mut self, frame: &Frame) {
        let mut infos: Vec<&Rc<BindingInfo>> = frame.values().map(|e| &e.info).collect();
        infos.sort_by_key(|i| (i.span.file, i.span.start));
        for info in infos {
            if info.warn_unused && !info.used.get() && !self.broken.contains(&info.span.file) {
                let d = Diagnostic::warning(
                    Code::Unused,
                    info.span,
                    format!("{} `{}` is never used", info.what, info.name),
                )
                .label("bound here")
                .help(format!(
                    "remove it, or start the name with `_` (`_{}`) to keep it quietly",
                    info.name
                ));
                self.diagnostics.push(d);
            }
        }
    }
}

/// `30mm/min`: a speed per a time word that is not a unit (the parse reads `30mm / min`).
/// `before` is the source text before the word. The help converts the speed to one per second
/// when the quantity is a literal: `30mm/min` is `0.5mm/s`.
fn per_time_word(before: &str, word: &str) -> Option<String> {
    const PER_SECOND: &str = "speeds are per second (`s`)";
    const WORDS: &[(&[&str], f64, &str)] = &[
        (
            &["sec", "secs", "second", "seconds"],
            1.0,
            "write `s` for seconds",
        ),
        (&["min", "mins", "minute", "minutes"], 60.0, PER_SECOND),
        (&["h", "hr", "hrs", "hour", "hours"], 3600.0, PER_SECOND),
    ];
    if word == "s" {
        // `500mm/s/s`: an acceleration written as a speed per second.
        let before = before.trim_end().strip_suffix('/')?.trim_end();
        let literal = before
            .rsplit(|c: char| c.is_whitespace() || c == '(' || c == ',')
            .next()?;
        let speed = literal.strip_suffix("/s")?;
        return Some(format!("an acceleration is written `{speed}/s^2`"));
    }
    let (seconds, what) = WORDS
        .iter()
        .find(|(words, ..)| words.contains(&word.to_ascii_lowercase().as_str()))
        .map(|(_, s, what)| (*s, *what))?;
    let before = before.trim_end().strip_suffix('/')?.trim_end();
    // The literal before the `/`: `30mm`, `2.5deg` (after any character, ASCII or not).
    let start = before
        .char_indices()
        .rev()
        .find(|&(_, c)| !(c.is_ascii_alphanumeric() || c == '.'))
        .map_or(0, |(i, c)| i + c.len_utf8());
    let literal = &before[start..];
    let split = literal
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(literal.len());
    let (number, unit) = literal.split_at(split);
    // Lengths per second in mm, the unit lines are usually given in.
    let (scale, per_unit) = match unit {
        "mm" => (1.0, "mm"),
        "cm" => (10.0, "mm"),
        "m" => (1000.0, "mm"),
        "deg" => (1.0, "deg"),
        "rad" => (1.0, "rad"),
        _ => (0.0, ""),
    };
    let per_second = number.parse::<f64>().ok().filter(|_| scale > 0.0).map(|n| {
        let v = crate::diagnostic::short(n * scale / seconds);
        format!(": `{literal}/{word}` is `{v}{per_unit}/s`")
    });
    Some(format!("{what}{}", per_second.unwrap_or_default()))
}
