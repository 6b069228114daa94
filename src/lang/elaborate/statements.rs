//! Statements: dispatch, `let`, procedures and calls, loops, and what an imported file may do.

use std::rc::Rc;

use super::scope::{Frame, Item, NameKind};
use super::{Ctx, Elaborator, MAX_MOTIONS, Mode, ProcDef, ProcId};
use crate::diagnostic::short;
use crate::diagnostic::{Code, Diagnostic, Site};
use crate::lang::ast::{Body, Call, Expr, File, Ident, Stmt, StmtKind};
use crate::lang::mission::{Instruction, InstructionKind};
use crate::lang::value::Value;
use crate::source::Span;

/// Names bound at the top level of a file, with their spans (for "bound later" help).
pub(super) fn top_level_names(file: &File) -> Vec<(String, Span)> {
    file.statements
        .iter()
        .filter_map(|s| match &s.kind {
            StmtKind::Let { name, .. }
            | StmtKind::Proc { name, .. }
            | StmtKind::Block { name, .. } => Some((name.name.clone(), name.span)),
            _ => None,
        })
        .collect()
}

/// Whether a file does anything when run (as opposed to only declaring).
pub(super) fn runs_something(file: &File) -> bool {
    file.statements.iter().any(|s| runs(&s.kind))
}

fn runs(kind: &StmtKind) -> bool {
    matches!(
        kind,
        StmtKind::Motion(_)
            | StmtKind::Suction { .. }
            | StmtKind::Wait { .. }
            | StmtKind::Log { .. }
            | StmtKind::Call(_)
            | StmtKind::Repeat { .. }
            | StmtKind::For { .. }
            | StmtKind::Setting(_)
    )
}

/// How many iterations a loop may have.
const MAX_LOOP_COUNT: f64 = 1e7;

/// How deeply procedure calls may nest (each level is a recursion of the elaborator).
const MAX_CALL_DEPTH: usize = 64;

impl Elaborator<'_> {
    pub(super) fn statements(&mut self, statements: &[Stmt], ctx: &mut Ctx) {
        for stmt in statements {
            if self.too_large {
                return;
            }
            self.statement(stmt, ctx);
        }
    }

    fn statement(&mut self, stmt: &Stmt, ctx: &mut Ctx) {
        self.work += 1;
        if self.work > super::MAX_WORK {
            self.work_exhausted(stmt.span, ctx);
            return;
        }
        if ctx.mode == Mode::Load && runs(&stmt.kind) {
            return;
        }
        if ctx.mode == Mode::Declare && runs(&stmt.kind) {
            let d = Diagnostic::error(
                Code::Import,
                stmt.span,
                "an imported file may only declare names and the scene",
            )
            .label("this would run when imported")
            .help("move it into a procedure, or into the file that imports this one");
            self.report(d);
            return;
        }
        let top_only = matches!(
            stmt.kind,
            StmtKind::Import { .. }
                | StmtKind::Proc { .. }
                | StmtKind::Table { .. }
                | StmtKind::Obstacle { .. }
                | StmtKind::Block { .. }
                | StmtKind::Expect { .. }
        );
        if top_only && !(ctx.env.at_top() && ctx.calls.iter().all(|s| s.call().is_none())) {
            let what = match stmt.kind {
                StmtKind::Import { .. } => "imports",
                StmtKind::Proc { .. } => "procedures",
                _ => "scene declarations",
            };
            let d = Diagnostic::error(
                Code::Syntax,
                stmt.span,
                format!("{what} belong at the top level of a file"),
            )
            .label("inside a body")
            .help("move it out of the `{ ... }` body");
            self.report_in(ctx, d);
            return;
        }
        match &stmt.kind {
            StmtKind::Import { path, path_span } => self.import(path, *path_span, ctx),
            StmtKind::Let { name, value } => {
                if let Ok(v) = self.eval(value, ctx) {
                    let warn = true;
                    let _ = self.bind(&mut ctx.env, name, Item::Value(v), "let", warn);
                } else {
                    // Later uses of the name would only repeat the error.
                    self.poisoned[ctx.env.file.0 as usize].insert(name.name.clone());
                }
            }
            StmtKind::Proc { name, params, body } => {
                self.define_proc(name, params, body, ctx);
            }
            StmtKind::Call(call) => self.call_statement(call, ctx),
            StmtKind::Repeat { count, body } => self.repeat(count, body, stmt.span, ctx),
            StmtKind::For {
                var,
                start,
                end,
                body,
            } => self.for_loop(var, (start, end), body, stmt.span, ctx),
            StmtKind::Motion(m) => self.motion(m, stmt.span, ctx),
            StmtKind::Suction { on } => self.emit(InstructionKind::Suction(*on), stmt.span, ctx),
            StmtKind::Wait { duration } => {
                if let Ok(d) = self.duration(duration, ctx) {
                    self.emit(InstructionKind::Wait(d), stmt.span, ctx);
                    if !ctx.dry {
                        self.fly_pending = None;
                    }
                }
            }
            StmtKind::Log { text } => {
                self.emit(InstructionKind::Log(text.clone()), stmt.span, ctx);
            }
            StmtKind::Setting(setting) => self.setting(setting, stmt.span, ctx),
            StmtKind::Table { z } => self.table(z, stmt.span, ctx),
            StmtKind::Obstacle { name, centre, size } => {
                self.obstacle(name, centre, size, stmt.span, ctx);
            }
            StmtKind::Block { name, at, size } => self.block(name, at, size, stmt.span, ctx),
            StmtKind::Expect {
                block,
                place,
                within,
            } => self.expect(block, place, within, stmt.span, ctx),
        }
    }

    fn repeat(&mut self, count: &Expr, body: &Body, span: Span, ctx: &mut Ctx) {
        let Ok(n) = self.loop_count(count, ctx, "repeat") else {
            return;
        };
        if n == 0 {
            // As a `for` over an empty range: most likely a slip, never an error.
            let d = Diagnostic::warning(Code::Range, count.span, "this `repeat` runs no times")
                .label("the count is 0")
                .help("give a count of 1 or more, or remove the loop");
            self.report_in(ctx, d);
        }
        for k in 0..n {
            if !self.room_left(span) {
                return;
            }
            ctx.calls.push(Site::Pass {
                span: count.span,
                pass: format!("pass {} of {n}", k + 1),
            });
            self.body(body, ctx);
            ctx.calls.pop();
        }
    }

    fn for_loop(
        &mut self,
        var: &Ident,
        (start, end): (&Expr, &Expr),
        body: &Body,
        span: Span,
        ctx: &mut Ctx,
    ) {
        let (Ok(a), Ok(b)) = (self.loop_bound(start, ctx), self.loop_bound(end, ctx)) else {
            return;
        };
        if b <= a {
            let d = Diagnostic::warning(
                Code::Range,
                end.span,
                format!("`for {} in {a}..{b}` runs no times", var.name),
            )
            .label("the end is not above the start")
            .help("the range runs from the start up to one below the end; swap them to count up");
            self.report_in(ctx, d);
        }
        if b - a > MAX_LOOP_COUNT as i64 {
            let d = Diagnostic::error(Code::Range, end.span, "the loop runs too many times")
                .label(format!("{} iterations", b - a))
                .help(format!(
                    "a loop runs at most {} times",
                    short(MAX_LOOP_COUNT)
                ));
            self.report_in(ctx, d);
            return;
        }
        for i in a..b {
            if !self.room_left(span) {
                return;
            }
            ctx.env.locals.push(Frame::new());
            let value = Item::Value(Value::Number(i as f64));
            let _ = self.bind(&mut ctx.env, var, value, "loop variable", false);
            ctx.calls.push(Site::Pass {
                span: var.span,
                pass: format!("{} = {i}", var.name),
            });
            self.body(body, ctx);
            ctx.calls.pop();
            ctx.env.locals.pop();
        }
    }

    /// Reports, once, that elaboration has run out of work.
    pub(super) fn work_exhausted(&mut self, span: Span, ctx: &Ctx) {
        if !self.too_large {
            self.too_large = true;
            let d = Diagnostic::error(
                Code::TooLarge,
                span,
                format!("elaboration runs more than {} statements", super::MAX_WORK),
            )
            .label("still running here")
            .help(
                "check the loop counts: every loop is expanded before the arm moves, even one \
                 that does nothing",
            );
            self.report_in(ctx, d);
        }
    }

    /// Appends an instruction to the mission (not when checking a procedure dry).
    pub(super) fn emit(&mut self, kind: InstructionKind, span: Span, ctx: &Ctx) {
        if ctx.dry || !self.room_left(span) {
            return;
        }
        if matches!(kind, InstructionKind::Move(_)) {
            self.motions += 1;
            if self.motions > MAX_MOTIONS {
                self.too_many_motions(span);
                return;
            }
        }
        self.mission.instructions.push(Instruction {
            kind,
            span,
            calls: ctx.calls.clone(),
        });
    }

    fn define_proc(&mut self, name: &Ident, params: &[Ident], body: &Body, ctx: &mut Ctx) {
        for (k, p) in params.iter().enumerate() {
            if let Some(first) = params[..k].iter().find(|q| q.name == p.name) {
                let d = Diagnostic::error(
                    Code::Rebind,
                    p.span,
                    format!("parameter `{}` is listed twice", p.name),
                )
                .label("again")
                .with_secondary(first.span, "first here")
                .help("give each parameter its own name");
                self.report(d);
                self.poisoned[ctx.env.file.0 as usize].insert(name.name.clone());
                return;
            }
        }
        let id = self.procs.len();
        self.procs.push(Rc::new(ProcDef {
            name: name.clone(),
            params: params.to_vec(),
            body: body.clone(),
            file: ctx.env.file,
            expanded: std::cell::Cell::new(false),
        }));
        let warn = ctx.mode == Mode::Run;
        let _ = self.bind(&mut ctx.env, name, Item::Proc(id), "procedure", warn);
    }

    fn call_statement(&mut self, call: &Call, ctx: &mut Ctx) {
        match self.lookup(&ctx.env, &call.name.name) {
            Some(Item::Proc(id)) => self.call_proc(call, id, ctx),
            Some(Item::Value(v)) => {
                let d = Diagnostic::error(
                    Code::Type,
                    call.name.span,
                    format!("`{}` is {}, not a procedure", call.name.name, v.kind()),
                )
                .label("called here")
                .help("only procedures (`proc name(...) { ... }`) can be called as statements");
                self.report_in(ctx, d);
            }
            None if super::builtins::is_builtin(&call.name.name) => {
                let d = Diagnostic::error(
                    Code::Type,
                    call.span,
                    format!(
                        "`{}(...)` gives a value; it is not a statement",
                        call.name.name
                    ),
                )
                .label("its value is not used")
                .help(format!(
                    "use it where a value belongs, e.g. `moveJ {}(...)` or `let x = {}(...)`",
                    call.name.name, call.name.name
                ));
                self.report_in(ctx, d);
            }
            None => {
                let _ = self.unknown_name(&ctx.env, &call.name, NameKind::Procedure, &[]);
            }
        }
    }

    fn call_proc(&mut self, call: &Call, id: ProcId, ctx: &mut Ctx) {
        let def = Rc::clone(&self.procs[id]);
        if let Some(pos) = ctx.active.iter().position(|p| *p == id) {
            let through: Vec<String> = ctx.active[pos + 1..]
                .iter()
                .map(|p| format!("`{}`", self.procs[*p].name.name))
                .collect();
            let message = if through.is_empty() {
                format!("`{}` calls itself", def.name.name)
            } else {
                format!(
                    "`{}` calls itself through {}",
                    def.name.name,
                    through.join(", ")
                )
            };
            let d = Diagnostic::error(Code::Recursion, call.span, message)
                .label("recursive call")
                .with_secondary(def.name.span, "defined here")
                .help(
                    "procedures are expanded before the arm moves, so they cannot recurse; use \
                     `repeat` or `for` to do something several times",
                );
            self.report_in(ctx, d);
            return;
        }
        if ctx.active.len() >= MAX_CALL_DEPTH {
            let d = Diagnostic::error(
                Code::TooLarge,
                call.span,
                format!("procedure calls nest more than {MAX_CALL_DEPTH} deep here"),
            )
            .label("one call too deep")
            .help(
                "flatten the procedures: call them one after another instead of inside each other",
            );
            self.report_in(ctx, d);
            return;
        }
        if call.args.len() != def.params.len() {
            let names: Vec<&str> = def.params.iter().map(|p| p.name.as_str()).collect();
            let d = Diagnostic::error(
                Code::Arity,
                call.span,
                format!(
                    "`{}` takes {} argument{}, found {}",
                    def.name.name,
                    def.params.len(),
                    if def.params.len() == 1 { "" } else { "s" },
                    call.args.len()
                ),
            )
            .label("called here")
            .with_secondary(def.name.span, "defined here")
            .help(format!(
                "call it as `{}({})`",
                def.name.name,
                names.join(", ")
            ));
            self.report_in(ctx, d);
            return;
        }
        let mut args = Vec::with_capacity(call.args.len());
        for a in &call.args {
            match self.eval(a, ctx) {
                Ok(v) => args.push(v),
                Err(_) => return,
            }
        }
        if ctx.dry {
            // Checked dry, the callee is checked on its own.
            return;
        }
        def.expanded.set(true);
        let mut params = Frame::new();
        let mut inner = Ctx {
            env: super::scope::Env {
                file: def.file,
                locals: Vec::new(),
            },
            settings: ctx.settings,
            calls: ctx
                .calls
                .iter()
                .cloned()
                .chain(std::iter::once(Site::Call(call.span)))
                .collect(),
            active: ctx
                .active
                .iter()
                .copied()
                .chain(std::iter::once(id))
                .collect(),
            mode: Mode::Run,
            dry: false,
        };
        inner.env.locals.push(std::mem::take(&mut params));
        for (p, v) in def.params.iter().zip(args) {
            let _ = self.bind(&mut inner.env, p, Item::Value(v), "parameter", false);
        }
        self.body(&def.body, &mut inner);
    }

    /// A `repeat` count: a whole number, not negative.
    fn loop_count(&mut self, count: &Expr, ctx: &Ctx, what: &str) -> Result<u64, super::Reported> {
        let v = self.eval(count, ctx)?;
        if v == Value::Unknown {
            return Ok(1);
        }
        let Some(n) = v.as_number() else {
            let d = Diagnostic::error(
                Code::Type,
                count.span,
                format!("`{what}` needs a number of times, found {}", v.kind()),
            )
            .label(format!("this is {v}"))
            .help("write a whole number such as `3`");
            return Err(self.report_in(ctx, d));
        };
        let problem = if n < 0.0 {
            Some((
                "cannot run a negative number of times",
                "write a whole number, 0 or more".to_string(),
            ))
        } else if n > MAX_LOOP_COUNT {
            Some((
                "runs too many times",
                format!("a loop runs at most {} times", short(MAX_LOOP_COUNT)),
            ))
        } else if n.fract() != 0.0 {
            Some((
                "needs a whole number of times",
                "write a whole number such as `3`".to_string(),
            ))
        } else {
            None
        };
        if let Some((what_wrong, help)) = problem {
            let d = Diagnostic::error(
                Code::Range,
                count.span,
                format!("`{what}` {what_wrong}: {v}"),
            )
            .label("not a count")
            .help(help);
            return Err(self.report_in(ctx, d));
        }
        Ok(n as u64)
    }

    /// A `for` bound: a whole number.
    fn loop_bound(&mut self, e: &Expr, ctx: &Ctx) -> Result<i64, super::Reported> {
        let v = self.eval(e, ctx)?;
        if v == Value::Unknown {
            return Ok(0);
        }
        match v.as_number() {
            Some(n) if n.fract() == 0.0 && n.abs() <= MAX_LOOP_COUNT => Ok(n as i64),
            // Too large whatever its fraction: at 1e11 a fraction is not even printed.
            Some(n) if n.abs() > MAX_LOOP_COUNT => {
                let d = Diagnostic::error(
                    Code::Range,
                    e.span,
                    format!("a `for` bound is too large: {v}"),
                )
                .label("beyond the loop limit")
                .help(format!(
                    "a loop runs at most {} times",
                    short(MAX_LOOP_COUNT)
                ));
                Err(self.report_in(ctx, d))
            }
            _ => {
                let d = Diagnostic::error(
                    Code::Range,
                    e.span,
                    format!("a `for` range needs whole numbers, found {v}"),
                )
                .label(format!("this is {}", v.kind()))
                .help("write e.g. `for i in 0..3`");
                Err(self.report_in(ctx, d))
            }
        }
    }
}
