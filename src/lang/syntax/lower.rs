//! pest pairs to the typed AST: one `lower_*` function per grammar rule.
//!
//! The grammar guarantees the shape of a successful parse, but nothing here panics if it did
//! not: a shape mismatch is an internal diagnostic instead.

use pest::iterators::{Pair, Pairs};

use super::parser::Rule;
use super::syntax_error;
use crate::diagnostic::{Code, Diagnostic};
use crate::lang::ast::{
    Axis, BinOp, Body, Call, ExpectPlace, Expr, ExprKind, File, Ident, MotionKeyword, MotionOption,
    MotionStmt, OptionKind, Setting, Stmt, StmtKind, Triple,
};
use crate::lang::units::Unit;
use crate::source::{FileId, Span};

type Result<T> = std::result::Result<T, Diagnostic>;

/// The internal error for a parse tree of unexpected shape (a grammar/lowering mismatch).
pub(super) fn internal(span: Span) -> Diagnostic {
    Diagnostic::error(
        Code::Syntax,
        span,
        "internal error: the parse tree has an unexpected shape",
    )
    .help("please report this script; the parser and its grammar disagree")
}

/// Why a number literal has no value.
#[derive(Clone, Copy, Debug, PartialEq)]
enum BadNumber {
    /// Beyond the largest `f64` (`1e999`).
    TooLarge,
    /// Not zero as written, but below the smallest `f64` (`1e-999`): it would read as 0.
    TooSmall,
}

/// The error for a literal too large to be a number (`1e999mm`) or so small that it would
/// read as 0 (`1e-999mm`), over the whole literal, with help that fits its unit.
fn bad_number(span: Span, written: &str, unit: Option<Unit>, why: BadNumber) -> Diagnostic {
    use crate::lang::units::Dim;
    if why == BadNumber::TooSmall {
        return syntax_error(span, format!("`{written}` is too small to be a number"))
            .label("below the smallest number: it would read as 0")
            .help(
                "check the exponent: a number is at least about 5e-324 (a micrometre is \
                 `1e-3mm`); write `0` if you mean nothing",
            );
    }
    let help = match unit.map(Unit::dim) {
        Some(d) if d == Dim::LENGTH => {
            "check the exponent: the arm reaches less than a metre, and `1e3mm` is one metre"
        }
        Some(d) if d == Dim::ANGLE => "check the exponent: a turn is `360deg`",
        Some(d) if d == Dim::TIME => "check the exponent: `1e3s` is about 17 minutes",
        _ => "check the exponent: a number is at most about 1.8e308, and `1e3` is 1000",
    };
    syntax_error(span, format!("`{written}` is too large to be a number"))
        .label("beyond the largest number")
        .help(help)
}

/// Lowering for one file. A statement that cannot be lowered is reported and left out, so
/// the rest of the file still counts.
pub(super) struct Lower {
    file: FileId,
    errors: std::cell::RefCell<Vec<Diagnostic>>,
    poisoned: std::cell::RefCell<Vec<String>>,
}

impl Lower {
    pub(super) fn new(file: FileId) -> Lower {
        Lower {
            file,
            errors: std::cell::RefCell::new(Vec::new()),
            poisoned: std::cell::RefCell::new(Vec::new()),
        }
    }

    /// The statements left out, and the names they would have bound.
    pub(super) fn into_errors(self) -> (Vec<Diagnostic>, Vec<String>) {
        (self.errors.into_inner(), self.poisoned.into_inner())
    }

    /// Lowers a statement, or records why it cannot be and leaves it out.
    fn statement_or_skip(&self, pair: Pair<'_, Rule>) -> Option<Stmt> {
        let text = pair.as_str().to_string();
        match self.statement(pair) {
            Ok(s) => Some(s),
            Err(d) => {
                self.errors.borrow_mut().push(d);
                self.poisoned.borrow_mut().extend(super::bound_names(&text));
                None
            }
        }
    }

    fn span(&self, pair: &Pair<'_, Rule>) -> Span {
        let s = pair.as_span();
        Span::new(self.file, s.start(), s.end())
    }

    /// A statement's span without the whitespace and comment pest lets it end with.
    fn statement_span(&self, pair: &Pair<'_, Rule>) -> Span {
        let text = pair.as_str();
        let code_end = super::code_chars(text)
            .filter(|(_, c)| !c.is_whitespace())
            .last()
            .map_or(0, |(i, c)| i + c.len_utf8());
        let start = pair.as_span().start();
        Span::new(self.file, start, start + code_end)
    }

    /// The next child, or an internal error at `parent`.
    #[allow(clippy::unused_self)] // kept a method so every lowering step reads `self.x(...)`
    fn next<'i>(&self, pairs: &mut Pairs<'i, Rule>, parent: Span) -> Result<Pair<'i, Rule>> {
        pairs.next().ok_or_else(|| internal(parent))
    }

    /// The next child that is not a keyword token.
    fn next_content<'i>(
        &self,
        pairs: &mut Pairs<'i, Rule>,
        parent: Span,
    ) -> Result<Pair<'i, Rule>> {
        loop {
            let pair = self.next(pairs, parent)?;
            if !is_keyword(pair.as_rule()) {
                return Ok(pair);
            }
        }
    }

    pub(super) fn file(&self, pair: Pair<'_, Rule>) -> File {
        let statements = pair
            .into_inner()
            .filter(|p| p.as_rule() != Rule::EOI)
            .filter_map(|p| self.statement_or_skip(p))
            .collect();
        File { statements }
    }

    pub(super) fn lone_expr(&self, pair: Pair<'_, Rule>) -> Result<Expr> {
        let span = self.span(&pair);
        let mut inner = pair.into_inner();
        let e = self.next(&mut inner, span)?;
        self.expr(e)
    }

    fn body(&self, pair: Pair<'_, Rule>) -> Body {
        let span = self.span(&pair);
        let statements = pair
            .into_inner()
            .filter_map(|p| self.statement_or_skip(p))
            .collect();
        Body { statements, span }
    }

    fn statement(&self, pair: Pair<'_, Rule>) -> Result<Stmt> {
        let span = self.statement_span(&pair);
        let kind = match pair.as_rule() {
            Rule::import_stmt => self.lower_import(pair, span)?,
            Rule::let_stmt => self.lower_let(pair, span)?,
            Rule::proc_def => self.lower_proc(pair, span)?,
            Rule::repeat_stmt => self.lower_repeat(pair, span)?,
            Rule::for_stmt => self.lower_for(pair, span)?,
            Rule::motion => StmtKind::Motion(self.lower_motion(pair, span)?),
            Rule::home_stmt => StmtKind::Motion(self.lower_home(pair, span)?),
            Rule::suction_stmt => self.lower_suction(pair, span)?,
            Rule::wait_stmt => {
                let mut inner = pair.into_inner();
                let d = self.next_content(&mut inner, span)?;
                StmtKind::Wait {
                    duration: self.slot(d)?,
                }
            }
            Rule::log_stmt => {
                let mut inner = pair.into_inner();
                let t = self.next_content(&mut inner, span)?;
                let (text, _) = self.lower_string_slot(t)?;
                StmtKind::Log { text }
            }
            Rule::speed_setting | Rule::accel_setting | Rule::jerk_setting | Rule::tool_setting => {
                StmtKind::Setting(self.lower_setting(pair, span)?)
            }
            Rule::table_stmt => {
                let mut inner = pair.into_inner();
                let h = self.next_content(&mut inner, span)?;
                StmtKind::Table { z: self.slot(h)? }
            }
            Rule::obstacle_stmt => self.lower_obstacle(pair, span)?,
            Rule::block_stmt => self.lower_block(pair, span)?,
            Rule::expect_stmt => self.lower_expect(pair, span)?,
            Rule::call_stmt => {
                let mut inner = pair.into_inner();
                let c = self.next(&mut inner, span)?;
                StmtKind::Call(self.lower_call(c)?)
            }
            _ => return Err(internal(span)),
        };
        Ok(Stmt { kind, span })
    }

    fn lower_import(&self, pair: Pair<'_, Rule>, span: Span) -> Result<StmtKind> {
        let mut inner = pair.into_inner();
        let p = self.next_content(&mut inner, span)?;
        let (path, path_span) = self.lower_string_slot(p)?;
        Ok(StmtKind::Import { path, path_span })
    }

    fn lower_let(&self, pair: Pair<'_, Rule>, span: Span) -> Result<StmtKind> {
        let mut inner = pair.into_inner();
        let name = self.ident(self.next_content(&mut inner, span)?);
        let value = self.slot(self.next_content(&mut inner, span)?)?;
        Ok(StmtKind::Let { name, value })
    }

    fn lower_proc(&self, pair: Pair<'_, Rule>, span: Span) -> Result<StmtKind> {
        let mut inner = pair.into_inner();
        let name = self.ident(self.next_content(&mut inner, span)?);
        let mut params = Vec::new();
        let mut next = self.next_content(&mut inner, span)?;
        if next.as_rule() == Rule::params {
            params = next.into_inner().map(|p| self.ident(p)).collect();
            next = self.next_content(&mut inner, span)?;
        }
        let body = self.body(next);
        Ok(StmtKind::Proc { name, params, body })
    }

    fn lower_repeat(&self, pair: Pair<'_, Rule>, span: Span) -> Result<StmtKind> {
        let mut inner = pair.into_inner();
        let count = self.slot(self.next_content(&mut inner, span)?)?;
        let body = self.body(self.next_content(&mut inner, span)?);
        Ok(StmtKind::Repeat { count, body })
    }

    fn lower_for(&self, pair: Pair<'_, Rule>, span: Span) -> Result<StmtKind> {
        let mut inner = pair.into_inner();
        let var = self.ident(self.next_content(&mut inner, span)?);
        let start = self.slot(self.next_content(&mut inner, span)?)?;
        let end = self.slot(self.next_content(&mut inner, span)?)?;
        let body = self.body(self.next_content(&mut inner, span)?);
        Ok(StmtKind::For {
            var,
            start,
            end,
            body,
        })
    }

    fn lower_motion(&self, pair: Pair<'_, Rule>, span: Span) -> Result<MotionStmt> {
        let mut inner = pair.into_inner();
        let kind_pair = self.next(&mut inner, span)?;
        let kind = match kind_pair.as_str() {
            "moveJ" => MotionKeyword::Joint,
            "moveL" => MotionKeyword::Linear,
            _ => return Err(internal(span)),
        };
        let keyword = self.span(&kind_pair);
        let target = self.slot(self.next(&mut inner, span)?)?;
        let options = inner
            .map(|p| self.lower_option(p))
            .collect::<Result<Vec<_>>>()?;
        Ok(MotionStmt {
            kind,
            keyword,
            target: Some(target),
            options,
        })
    }

    fn lower_home(&self, pair: Pair<'_, Rule>, span: Span) -> Result<MotionStmt> {
        let mut inner = pair.into_inner();
        let keyword = self.span(&self.next(&mut inner, span)?);
        let options = inner
            .map(|p| self.lower_option(p))
            .collect::<Result<Vec<_>>>()?;
        Ok(MotionStmt {
            kind: MotionKeyword::Home,
            keyword,
            target: None,
            options,
        })
    }

    fn lower_option(&self, pair: Pair<'_, Rule>) -> Result<MotionOption> {
        let span = self.span(&pair);
        let rule = pair.as_rule();
        let kind = if rule == Rule::fly_opt {
            OptionKind::Fly
        } else {
            let mut inner = pair.into_inner().filter(|p| !is_keyword(p.as_rule()));
            match rule {
                Rule::via_opt => {
                    OptionKind::Via(inner.map(|p| self.slot(p)).collect::<Result<Vec<_>>>()?)
                }
                Rule::speed_opt | Rule::accel_opt | Rule::in_opt => {
                    let value = self.slot(inner.next().ok_or_else(|| internal(span))?)?;
                    match rule {
                        Rule::speed_opt => OptionKind::Speed(value),
                        Rule::accel_opt => OptionKind::Accel(value),
                        _ => OptionKind::In(value),
                    }
                }
                Rule::conf_opt => {
                    let labels: Vec<Ident> = inner.map(|p| self.ident(p)).collect();
                    match <[Ident; 3]>::try_from(labels) {
                        Ok(labels) => OptionKind::Conf(labels),
                        Err(labels) => {
                            return Err(syntax_error(
                                span,
                                format!(
                                    "`conf` takes three labels (shoulder, elbow, wrist), found {}",
                                    labels.len()
                                ),
                            )
                            .label("here")
                            .help("write e.g. `conf(right, up, noflip)`"));
                        }
                    }
                }
                _ => return Err(internal(span)),
            }
        };
        Ok(MotionOption { kind, span })
    }

    fn lower_suction(&self, pair: Pair<'_, Rule>, span: Span) -> Result<StmtKind> {
        let mut inner = pair.into_inner();
        let state = self.next_content(&mut inner, span)?;
        Ok(StmtKind::Suction {
            on: state.as_str() == "on",
        })
    }

    fn lower_setting(&self, pair: Pair<'_, Rule>, span: Span) -> Result<Setting> {
        let rule = pair.as_rule();
        let mut inner = pair.into_inner();
        if rule == Rule::tool_setting {
            let pose = self.slot(self.next_content(&mut inner, span)?)?;
            return Ok(Setting::Tool(pose));
        }
        let axis = match self.next_content(&mut inner, span)?.as_str() {
            "joint" => Axis::Joint,
            "linear" => Axis::Linear,
            _ => return Err(internal(span)),
        };
        let value = self.slot(self.next_content(&mut inner, span)?)?;
        Ok(match rule {
            Rule::speed_setting => Setting::Speed(axis, value),
            Rule::accel_setting => Setting::Accel(axis, value),
            _ => Setting::Jerk(axis, value),
        })
    }

    fn lower_obstacle(&self, pair: Pair<'_, Rule>, span: Span) -> Result<StmtKind> {
        let mut inner = pair.into_inner();
        let name = self.ident(self.next_content(&mut inner, span)?);
        let centre = self.lower_triple(self.next_content(&mut inner, span)?)?;
        let size = self.lower_triple(self.next_content(&mut inner, span)?)?;
        Ok(StmtKind::Obstacle { name, centre, size })
    }

    fn lower_block(&self, pair: Pair<'_, Rule>, span: Span) -> Result<StmtKind> {
        let mut inner = pair.into_inner();
        let name = self.ident(self.next_content(&mut inner, span)?);
        let at = self.slot(self.next_content(&mut inner, span)?)?;
        let size = self.lower_triple(self.next_content(&mut inner, span)?)?;
        Ok(StmtKind::Block { name, at, size })
    }

    fn lower_expect(&self, pair: Pair<'_, Rule>, span: Span) -> Result<StmtKind> {
        let mut inner = pair.into_inner();
        let block = self.ident(self.next_content(&mut inner, span)?);
        let place_pair = self.next_content(&mut inner, span)?;
        let place_span = self.span(&place_pair);
        let place_rule = place_pair.as_rule();
        let mut place_inner = place_pair.into_inner();
        let value = self.next_content(&mut place_inner, place_span)?;
        let place = match place_rule {
            Rule::expect_on => ExpectPlace::On(self.ident(value)),
            Rule::expect_at => ExpectPlace::At(self.slot(value)?),
            _ => return Err(internal(place_span)),
        };
        let mut within = Vec::new();
        if let Some(w) = inner.next() {
            for t in w.into_inner().filter(|p| !is_keyword(p.as_rule())) {
                within.push(self.slot(t)?);
            }
        }
        Ok(StmtKind::Expect {
            block,
            place,
            within,
        })
    }

    fn lower_triple(&self, pair: Pair<'_, Rule>) -> Result<Triple> {
        let span = self.span(&pair);
        let items = pair
            .into_inner()
            .map(|p| self.expr(p))
            .collect::<Result<Vec<_>>>()?;
        match <[Expr; 3]>::try_from(items) {
            Ok(items) => Ok(Triple { items, span }),
            Err(items) => Err(syntax_error(
                span,
                format!("expected three values (x, y, z), found {}", items.len()),
            )
            .label("here")
            .help("write e.g. `(30, 30, 30)`; bare numbers are mm")),
        }
    }

    /// A slot rule (`target`, `duration`, ...) wraps one `expr`.
    fn slot(&self, pair: Pair<'_, Rule>) -> Result<Expr> {
        if pair.as_rule() == Rule::expr {
            return self.expr(pair);
        }
        let span = self.span(&pair);
        let mut inner = pair.into_inner();
        self.expr(self.next(&mut inner, span)?)
    }

    /// A slot holding a string (`path`, `text`): the text without quotes, and the span.
    fn lower_string_slot(&self, pair: Pair<'_, Rule>) -> Result<(String, Span)> {
        let span = self.span(&pair);
        let string = if pair.as_rule() == Rule::string {
            pair
        } else {
            let mut inner = pair.into_inner();
            self.next(&mut inner, span)?
        };
        Ok((self.lower_string(string)?, span))
    }

    fn lower_string(&self, pair: Pair<'_, Rule>) -> Result<String> {
        let span = self.span(&pair);
        let raw = pair.into_inner().next().map_or("", |inner| inner.as_str());
        let mut out = String::with_capacity(raw.len());
        let mut chars = raw.chars();
        while let Some(c) = chars.next() {
            if c == '\\' {
                match chars.next() {
                    Some('n') => out.push('\n'),
                    Some('t') => out.push('\t'),
                    Some(other) => out.push(other),
                    None => return Err(internal(span)),
                }
            } else {
                out.push(c);
            }
        }
        Ok(out)
    }

    fn expr(&self, pair: Pair<'_, Rule>) -> Result<Expr> {
        let span = self.span(&pair);
        match pair.as_rule() {
            Rule::expr | Rule::product => {
                let mut inner = pair.into_inner();
                let mut left = self.expr(self.next(&mut inner, span)?)?;
                while let Some(op) = inner.next() {
                    let op = match op.as_str() {
                        "+" => BinOp::Add,
                        "-" => BinOp::Sub,
                        "*" => BinOp::Mul,
                        "/" => BinOp::Div,
                        _ => return Err(internal(span)),
                    };
                    let right = self.expr(self.next(&mut inner, span)?)?;
                    let joined = left.span.to(right.span);
                    left = Expr {
                        kind: ExprKind::Binary(op, Box::new(left), Box::new(right)),
                        span: joined,
                    };
                }
                Ok(left)
            }
            Rule::unary => {
                let children: Vec<Pair<'_, Rule>> = pair.into_inner().collect();
                let Some((atom, negs)) = children.split_last() else {
                    return Err(internal(span));
                };
                let mut e = self.expr(atom.clone())?;
                for neg in negs.iter().rev() {
                    let neg_span = self.span(neg);
                    e = Expr {
                        span: neg_span.to(e.span),
                        kind: ExprKind::Neg(Box::new(e)),
                    };
                }
                Ok(e)
            }
            Rule::paren => {
                let mut inner = pair.into_inner();
                let e = self.expr(self.next(&mut inner, span)?)?;
                Ok(Expr { kind: e.kind, span })
            }
            Rule::quantity => {
                let written = pair.as_str();
                let mut inner = pair.into_inner();
                let number = self.next(&mut inner, span)?;
                let unit_pair = self.next(&mut inner, span)?;
                let unit = Unit::from_symbol(unit_pair.as_str()).ok_or_else(|| internal(span))?;
                let value = Self::number(&number)
                    .map_err(|why| bad_number(span, written, Some(unit), why))?;
                Ok(Expr {
                    kind: ExprKind::Quantity(value, unit),
                    span,
                })
            }
            Rule::number => {
                let written = pair.as_str();
                let mut inner = pair.into_inner();
                let value = Self::number(&self.next(&mut inner, span)?)
                    .map_err(|why| bad_number(span, written, None, why))?;
                Ok(Expr {
                    kind: ExprKind::Number(value),
                    span,
                })
            }
            Rule::pi => Ok(Expr {
                kind: ExprKind::Pi,
                span,
            }),
            Rule::name => {
                let mut inner = pair.into_inner();
                let ident = self.ident(self.next(&mut inner, span)?);
                Ok(Expr {
                    kind: ExprKind::Name(ident),
                    span,
                })
            }
            Rule::call => Ok(Expr {
                kind: ExprKind::Call(self.lower_call(pair)?),
                span,
            }),
            Rule::string => Ok(Expr {
                kind: ExprKind::Text(self.lower_string(pair)?),
                span,
            }),
            _ => Err(internal(span)),
        }
    }

    fn lower_call(&self, pair: Pair<'_, Rule>) -> Result<Call> {
        let span = self.span(&pair);
        let mut inner = pair.into_inner();
        let name = self.ident(self.next(&mut inner, span)?);
        let args = inner.map(|p| self.expr(p)).collect::<Result<Vec<_>>>()?;
        Ok(Call { name, args, span })
    }

    /// The value of a number literal, unless it is too large to be one (`1e999`) or not 0 as
    /// written but too small to be told from 0 (`1e-999`).
    fn number(pair: &Pair<'_, Rule>) -> std::result::Result<f64, BadNumber> {
        let written = pair.as_str();
        let value = written.parse::<f64>().map_err(|_| BadNumber::TooLarge)?;
        if !value.is_finite() {
            return Err(BadNumber::TooLarge);
        }
        let mantissa = written.split(['e', 'E']).next().unwrap_or("");
        if value == 0.0 && mantissa.chars().any(|c| matches!(c, '1'..='9')) {
            return Err(BadNumber::TooSmall);
        }
        Ok(value)
    }

    fn ident(&self, pair: Pair<'_, Rule>) -> Ident {
        let span = self.span(&pair);
        // `conf_label` and `name` wrap an `ident`.
        let text = match pair.as_rule() {
            Rule::ident => pair.as_str().to_string(),
            _ => pair
                .into_inner()
                .next()
                .map_or_else(String::new, |p| p.as_str().to_string()),
        };
        Ident { name: text, span }
    }
}

/// Keyword tokens kept for their spans but carrying no content.
fn is_keyword(rule: Rule) -> bool {
    matches!(
        rule,
        Rule::kw_import
            | Rule::kw_let
            | Rule::kw_proc
            | Rule::kw_repeat
            | Rule::kw_for
            | Rule::kw_in
            | Rule::kw_home
            | Rule::kw_via
            | Rule::kw_speed
            | Rule::kw_accel
            | Rule::kw_jerk
            | Rule::kw_conf
            | Rule::kw_suction
            | Rule::kw_wait
            | Rule::kw_log
            | Rule::kw_tool
            | Rule::kw_table
            | Rule::kw_obstacle
            | Rule::kw_block
            | Rule::kw_expect
            | Rule::kw_z
            | Rule::kw_box
            | Rule::kw_size
            | Rule::kw_at
            | Rule::kw_on
            | Rule::kw_within
    )
}
