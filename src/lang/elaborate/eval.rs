//! Expressions: evaluation with dimension checking, and the conversions slots need.

use super::scope::{Item, NameKind};
use super::{Ctx, Elaborator, Reported};
use crate::diagnostic::short;
use crate::diagnostic::{Code, Diagnostic};
use crate::lang::ast::{BinOp, Expr, ExprKind};
use crate::lang::units::{Dim, Unit};
use crate::lang::value::Value;
use crate::source::Span;

impl Elaborator<'_> {
    /// The value of an expression.
    pub(super) fn eval(&mut self, e: &Expr, ctx: &Ctx) -> Result<Value, Reported> {
        match &e.kind {
            ExprKind::Number(v) => Ok(Value::Number(*v)),
            ExprKind::Quantity(v, unit) => Ok(if *unit == Unit::Percent {
                Value::Ratio(v * unit.scale())
            } else {
                Value::Quantity(v * unit.scale(), unit.dim())
            }),
            ExprKind::Pi => Ok(Value::Quantity(std::f64::consts::PI, Dim::ANGLE)),
            ExprKind::Text(t) => Ok(Value::Text(t.clone())),
            ExprKind::Name(name) => match self.lookup(&ctx.env, &name.name) {
                Some(Item::Value(v)) => Ok(v),
                Some(Item::Proc(_)) => {
                    let d = Diagnostic::error(
                        Code::Type,
                        name.span,
                        format!("`{}` is a procedure, not a value", name.name),
                    )
                    .label("used as a value")
                    .help(format!(
                        "call it on a line of its own: `{}(...)`; procedures give no value",
                        name.name
                    ));
                    Err(self.report_in(ctx, d))
                }
                None => Err(self.unknown_name(&ctx.env, name, NameKind::Value, &[])),
            },
            ExprKind::Neg(inner) => {
                let v = self.eval(inner, ctx)?;
                match v {
                    Value::Unknown => Ok(Value::Unknown),
                    Value::Number(x) => Ok(Value::Number(-x)),
                    Value::Quantity(x, d) => Ok(Value::Quantity(-x, d)),
                    Value::Ratio(x) => Ok(Value::Ratio(-x)),
                    other => {
                        let d = Diagnostic::error(
                            Code::Type,
                            e.span,
                            format!("cannot negate {}", other.kind()),
                        )
                        .label(format!("this is {}", other.kind()))
                        .help("only numbers and quantities have a sign");
                        Err(self.report_in(ctx, d))
                    }
                }
            }
            ExprKind::Binary(op, a, b) => {
                let x = self.eval(a, ctx)?;
                let y = self.eval(b, ctx)?;
                self.binary(*op, (x, a.span), (y, b.span), ctx)
            }
            ExprKind::Call(call) => self.call_builtin(call, ctx),
        }
    }

    fn binary(
        &mut self,
        op: BinOp,
        (x, xs): (Value, Span),
        (y, ys): (Value, Span),
        ctx: &Ctx,
    ) -> Result<Value, Reported> {
        use Value::{Number, Quantity, Ratio};
        if x == Value::Unknown || y == Value::Unknown {
            return Ok(Value::Unknown);
        }
        let result = match (op, &x, &y) {
            (BinOp::Add | BinOp::Sub, Number(a), Number(b)) => Some(Number(add(op, *a, *b))),
            (BinOp::Add | BinOp::Sub, Ratio(a), Ratio(b)) => Some(Ratio(add(op, *a, *b))),
            (BinOp::Add | BinOp::Sub, Quantity(a, da), Quantity(b, db)) if da == db => {
                Some(Quantity(add(op, *a, *b), *da))
            }
            (BinOp::Mul | BinOp::Div, _, _) if numeric(&x).is_some() && numeric(&y).is_some() => {
                let (Some((a, da, ra)), Some((b, db, rb))) = (numeric(&x), numeric(&y)) else {
                    return Err(Reported);
                };
                if op == BinOp::Div && b == 0.0 {
                    let d = Diagnostic::error(Code::Range, ys, "division by zero")
                        .label("this is zero")
                        .help("divide by a value that is not zero");
                    return Err(self.report_in(ctx, d));
                }
                let (v, dim) = if op == BinOp::Mul {
                    (a * b, da.times(db))
                } else {
                    (a / b, da.over(db))
                };
                // A ratio times a plain number stays a ratio; against a quantity it scales it.
                Some(if dim != Dim::NONE {
                    Quantity(v, dim)
                } else if (ra || rb) && !(op == BinOp::Div && ra && rb) {
                    Ratio(v)
                } else {
                    Number(v)
                })
            }
            _ => None,
        };
        if let Some(v) = result {
            let finite = match v {
                Number(x) | Quantity(x, _) | Ratio(x) => x.is_finite(),
                _ => true,
            };
            if !finite {
                let d = Diagnostic::error(Code::Range, ys, "this calculation overflows")
                    .with_secondary(xs, "this side")
                    .label("the result is too large to be a number")
                    .help("numbers must stay below about 1.8e308; check the values");
                return Err(self.report_in(ctx, d));
            }
            return Ok(v);
        }
        // Two kinds the operator does not combine.
        let (xk, yk) = (x.kind(), y.kind());
        let message = match op {
            BinOp::Add => format!("cannot add {xk} and {yk}"),
            BinOp::Sub => format!("cannot subtract {yk} from {xk}"),
            BinOp::Mul => format!("cannot multiply {xk} by {yk}"),
            BinOp::Div => format!("cannot divide {xk} by {yk}"),
        };
        let code = if numeric(&x).is_some() && numeric(&y).is_some() {
            Code::Unit
        } else {
            Code::Type
        };
        // The right operand is the one that does not fit what came before it.
        let mut d = Diagnostic::error(code, ys, message)
            .label(format!("this is {yk}"))
            .with_secondary(xs, format!("this is {xk}"));
        let help = match (&x, &y) {
            (Number(n), Quantity(_, dim)) | (Quantity(_, dim), Number(n)) => {
                let units = dim.likely_units(*n);
                let written: Vec<String> = (units.iter())
                    .map(|u| format!("`{}{u}`", short(*n)))
                    .collect();
                (!written.is_empty())
                    .then(|| format!("give the number a unit: write {}", written.join(" or ")))
            }
            _ => None,
        };
        d = d.help(help.unwrap_or_else(|| {
            if matches!(op, BinOp::Add | BinOp::Sub) {
                "both sides of `+` and `-` must be the same kind of quantity".to_string()
            } else {
                "poses, joints and blocks have no arithmetic; use offset(...), above(...) or \
                 reltool(...) to move a pose"
                    .to_string()
            }
        }));
        Err(self.report_in(ctx, d))
    }

    /// The value of `e`, where a name of the kind `wanted` belongs: a name that is not bound
    /// gets a "did you mean" among names of that kind first.
    pub(super) fn eval_wanting(
        &mut self,
        e: &Expr,
        wanted: NameKind,
        ctx: &Ctx,
    ) -> Result<Value, Reported> {
        if let ExprKind::Name(name) = &e.kind {
            if wanted != NameKind::Value && self.lookup(&ctx.env, &name.name).is_none() {
                let blocks: Vec<String> = self
                    .mission
                    .scene
                    .blocks
                    .iter()
                    .map(|b| b.name.clone())
                    .collect();
                let extra: Vec<&str> = blocks.iter().map(String::as_str).collect();
                return Err(self.unknown_name(&ctx.env, name, wanted, &extra));
            }
        }
        self.eval(e, ctx)
    }

    /// A quantity of dimension `dim`, which must carry its unit (`wait 2` is an error whose
    /// help says `write 2s`).
    pub(super) fn quantity(
        &mut self,
        v: &Value,
        span: Span,
        dim: Dim,
        ctx: &Ctx,
    ) -> Result<f64, Reported> {
        match *v {
            Value::Quantity(x, d) if d == dim => Ok(x),
            Value::Number(n) => {
                let wanted = dim.article_name();
                let mut d = Diagnostic::error(
                    Code::Unit,
                    span,
                    format!("expected {wanted}, found a number without a unit"),
                )
                .label("no unit");
                let units = dim.likely_units(n);
                if !units.is_empty() {
                    // A literal gets its unit written on; a computed number is multiplied by one.
                    let text = self.sources.snippet(span).trim();
                    let literal = text.parse::<f64>().is_ok();
                    let written: Vec<String> = (units.iter())
                        .map(|u| {
                            if literal {
                                format!("`{}{u}`", short(n))
                            } else {
                                format!("`({text}) * 1{u}`")
                            }
                        })
                        .collect();
                    d = d.help(if literal {
                        format!("write {}", written.join(" or "))
                    } else {
                        format!(
                            "this is a plain number; give it a unit where it is bound, or \
                             multiply: {}",
                            written.join(" or ")
                        )
                    });
                }
                Err(self.report_in(ctx, d))
            }
            _ => Err(self.wrong_kind(v, span, &dim.article_name(), ctx)),
        }
    }

    /// A length or angle in a slot where a bare number means mm or deg (inside `p(...)`,
    /// `j(...)`, `offset(...)`, `reltool(...)` and the scene forms).
    pub(super) fn bare(
        &mut self,
        v: &Value,
        span: Span,
        dim: Dim,
        ctx: &Ctx,
    ) -> Result<f64, Reported> {
        match *v {
            Value::Number(n) if dim == Dim::ANGLE => Ok(n.to_radians()),
            Value::Number(n) => Ok(n),
            _ => self.quantity(v, span, dim, ctx),
        }
    }

    /// The error for a value of the wrong kind where `wanted` belongs.
    pub(super) fn wrong_kind(
        &mut self,
        v: &Value,
        span: Span,
        wanted: &str,
        ctx: &Ctx,
    ) -> Reported {
        if *v == Value::Unknown {
            // Known only in a call: nothing to say yet.
            return Reported;
        }
        let numeric = matches!(v, Value::Quantity(..) | Value::Number(_) | Value::Ratio(_));
        let code = if numeric && !wanted.contains("pose") && !wanted.contains("joints") {
            Code::Unit
        } else {
            Code::Type
        };
        let d = Diagnostic::error(code, span, format!("expected {wanted}, found {}", v.kind()));
        let d = match v {
            // A block by its name, and the pose on it that was likely meant.
            Value::Block(b) => {
                let name = (self.mission.scene.blocks.get(b.0)).map_or("?", |b| b.name.as_str());
                let help = if wanted.contains("pose") {
                    format!(
                        "a block is not a pose: `top({name})` is the cup on its top face, \
                         `above(top({name}), 50mm)` 50 mm above it"
                    )
                } else {
                    kind_help(wanted)
                };
                d.label(format!("this is block `{name}`")).help(help)
            }
            _ => d.label(format!("this is {v}")).help(kind_help(wanted)),
        };
        self.report_in(ctx, d)
    }

    /// A duration (`wait`, `in`), positive.
    pub(super) fn duration(&mut self, e: &Expr, ctx: &Ctx) -> Result<f64, Reported> {
        let v = self.eval(e, ctx)?;
        let d = self.quantity(&v, e.span, Dim::TIME, ctx)?;
        if d < 0.0 {
            let diag = Diagnostic::error(Code::Range, e.span, "a duration cannot be negative")
                .label(format!("this is {v}"))
                .help("write a duration of 0s or more");
            return Err(self.report_in(ctx, diag));
        }
        Ok(d)
    }
}

fn add(op: BinOp, a: f64, b: f64) -> f64 {
    if op == BinOp::Add { a + b } else { a - b }
}

/// `(value, dimension, is a ratio)` of a numeric value.
fn numeric(v: &Value) -> Option<(f64, Dim, bool)> {
    match *v {
        Value::Number(x) => Some((x, Dim::NONE, false)),
        Value::Quantity(x, d) => Some((x, d, false)),
        Value::Ratio(x) => Some((x, Dim::NONE, true)),
        _ => None,
    }
}

fn kind_help(wanted: &str) -> String {
    match wanted {
        w if w.contains("pose") && w.contains("joints") => {
            "write a pose `p(x, y, z, rx, ry, rz)` or joints `j(q1, ..., q6)`".to_string()
        }
        w if w.contains("pose") => "write a pose `p(x, y, z, rx, ry, rz)`".to_string(),
        w if w.contains("joints") => "write joints `j(q1, q2, q3, q4, q5, q6)`".to_string(),
        "a block" => "name a block declared with `block NAME at ... size ...`".to_string(),
        w => format!("write {w}"),
    }
}
