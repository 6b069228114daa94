//! Names: scopes, bindings, lookup with suggestions, and unused-name warnings.

use std::collections::HashMap;

use super::{Elaborator, ProcId, Reported};
use crate::diagnostic::{Code, Diagnostic};
use crate::lang::ast::Ident;
use crate::lang::source::{FileId, Span};
use crate::lang::value::Value;

/// Index of a binding in `Elaborator::bindings`.
pub(super) type BindingId = usize;

/// What a name stands for.
#[derive(Clone, Debug)]
pub(super) enum Item {
    /// A value (`let`, a parameter, a block, a loop variable).
    Value(Value),
    /// A procedure.
    Proc(ProcId),
}

/// A name in a frame.
#[derive(Clone, Debug)]
pub(super) struct Entry {
    pub(super) id: BindingId,
    pub(super) item: Item,
}

/// One scope: the names bound in a body, or at the top of a file.
pub(super) type Frame = HashMap<String, Entry>;

/// Bookkeeping for one binding.
#[derive(Clone, Debug)]
pub(super) struct BindingInfo {
    pub(super) name: String,
    pub(super) span: Span,
    pub(super) used: bool,
    /// Whether an unused binding deserves a warning (not for exports of a library file).
    pub(super) warn_unused: bool,
    /// `let`, `proc`, ... for messages.
    pub(super) what: &'static str,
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
    ) -> Result<BindingId, Reported> {
        let frame = match env.locals.last() {
            Some(frame) => frame,
            None => &self.modules[env.file.0 as usize],
        };
        if let Some(existing) = frame.get(&name.name) {
            let first = self.bindings[existing.id].span;
            let d = Diagnostic::error(
                Code::Rebind,
                name.span,
                format!("`{}` is already bound in this scope", name.name),
            )
            .label("bound again here")
            .with_secondary(first, "first bound here")
            .help("names are immutable; choose another name, or bind it in an inner body");
            return Err(self.report(d));
        }
        let id = self.bindings.len();
        // A use reported as "bound later" already counts as a use.
        let used = self.early_uses.remove(&(env.file, name.name.clone()));
        self.bindings.push(BindingInfo {
            name: name.name.clone(),
            span: name.span,
            used,
            warn_unused: warn_unused && !name.name.starts_with('_'),
            what,
        });
        let entry = Entry { id, item };
        match env.locals.last_mut() {
            Some(frame) => frame.insert(name.name.clone(), entry),
            None => self.modules[env.file.0 as usize].insert(name.name.clone(), entry),
        };
        Ok(id)
    }

    /// The entry for `name`, marked used; `None` if it is not bound.
    pub(super) fn lookup(&mut self, env: &Env, name: &str) -> Option<Item> {
        let entry = env
            .locals
            .iter()
            .rev()
            .find_map(|f| f.get(name))
            .or_else(|| self.modules[env.file.0 as usize].get(name))?;
        let (id, item) = (entry.id, entry.item.clone());
        self.bindings[id].used = true;
        Some(item)
    }

    /// The error for a name that is not bound (or nothing, for a name whose binding had a
    /// syntax error already reported).
    pub(super) fn unknown_name(&mut self, env: &Env, name: &Ident, extra: &[&str]) -> Reported {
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
        } else if let Some(suggestion) = self.suggest(env, &name.name, extra) {
            // The misspelt use was meant for this binding: do not also call it unused.
            let _ = self.lookup(env, &suggestion);
            d = d.help(format!("did you mean `{suggestion}`?"));
        }
        self.report(d)
    }

    /// The visible name (or extra candidate) closest to `name`.
    fn suggest(&self, env: &Env, name: &str, extra: &[&str]) -> Option<String> {
        let visible = env
            .locals
            .iter()
            .flat_map(|f| f.keys())
            .chain(self.modules[env.file.0 as usize].keys())
            .map(String::as_str)
            .chain(extra.iter().copied());
        visible
            .map(|c| (strsim::levenshtein(name, c), c))
            .filter(|(d, c)| *d <= 2.max(name.len() / 4) && *d < c.len().max(2))
            .min_by_key(|(d, _)| *d)
            .map(|(_, c)| c.to_string())
    }

    /// Warnings for the unused bindings of a frame that is being closed.
    pub(super) fn warn_unused(&mut self, frame: &Frame) {
        let mut ids: Vec<BindingId> = frame.values().map(|e| e.id).collect();
        ids.sort_unstable();
        for id in ids {
            let info = &self.bindings[id];
            if info.warn_unused && !info.used {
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
