//! Motion statements, their options, and the settings that shape them.

use super::{Ctx, Elaborator, Reported};
use crate::diagnostic::short;
use crate::diagnostic::{Code, Diagnostic};
use crate::lang::ast::{self, Axis, Expr, MotionOption, OptionKind, Setting};
use crate::lang::mission::{InstructionKind, Limits, Move, MoveKind, Target, Waypoint};
use crate::lang::units::Dim;
use crate::lang::value::Value;
use crate::robot::{Branch, Elbow, Joints, Shoulder, Wrist};
use crate::source::Span;

/// A speed or acceleration as written: a ratio, or an absolute quantity.
enum Rate {
    Ratio(f64),
    Absolute(f64),
}

impl Elaborator<'_> {
    pub(super) fn motion(&mut self, m: &ast::MotionStmt, span: Span, ctx: &Ctx) {
        let kind = match m.kind {
            ast::MotionKeyword::Linear => MoveKind::Linear,
            ast::MotionKeyword::Joint | ast::MotionKeyword::Home => MoveKind::Joint,
        };
        let home = Waypoint {
            target: Target::Joints(Joints::zeros()),
            span: m.keyword,
        };
        // A target known only in a call (a parameter, in a procedure no call expanded) stands
        // in as home, so that the options are still checked; nothing is emitted then.
        let (target, known) = match &m.target {
            Some(e) => match self.target(e, ctx) {
                Ok(Some(t)) => (t, true),
                Ok(None) => (home, false),
                Err(_) => return,
            },
            None => (home, true),
        };
        let mut mv = Move {
            kind,
            target,
            via: Vec::new(),
            limits: ctx.settings.limits,
            duration: None,
            conf: None,
            fly: None,
            tool: ctx.settings.tool,
        };
        let mut ok = true;
        for (k, option) in m.options.iter().enumerate() {
            if let Some(first) = m.options[..k]
                .iter()
                .find(|o| o.kind.keyword() == option.kind.keyword())
            {
                let d = Diagnostic::error(
                    Code::Option,
                    option.span,
                    format!("`{}` is given twice", option.kind.keyword()),
                )
                .label("again")
                .with_secondary(first.span, "first here")
                .help("give each option once");
                self.report_in(ctx, d);
                ok = false;
                continue;
            }
            ok &= self.option(m.kind, option, &mut mv, ctx).is_ok();
        }
        if ok && known {
            let fly = mv.fly;
            self.emit(InstructionKind::Move(mv), span, ctx);
            if !ctx.dry {
                self.fly_pending = fly;
            }
        }
    }

    /// A target: a pose or joints; `None` when it is known only in a call.
    fn target(&mut self, e: &Expr, ctx: &Ctx) -> Result<Option<Waypoint>, Reported> {
        let v = self.eval(e, ctx)?;
        let target = match v {
            Value::Pose(p) => Target::Pose(p),
            Value::Joints(q) => Target::Joints(q),
            Value::Unknown => return Ok(None),
            other => {
                return Err(self.wrong_kind(&other, e.span, "a target (a pose or joints)", ctx));
            }
        };
        Ok(Some(Waypoint {
            target,
            span: e.span,
        }))
    }

    fn option(
        &mut self,
        kind: ast::MotionKeyword,
        option: &MotionOption,
        mv: &mut Move,
        ctx: &Ctx,
    ) -> Result<(), Reported> {
        let statement = match kind {
            ast::MotionKeyword::Joint => "moveJ",
            ast::MotionKeyword::Linear => "moveL",
            ast::MotionKeyword::Home => "home",
        };
        let not_for = |this: &mut Self, why: &str| {
            let d = Diagnostic::error(
                Code::Option,
                option.span,
                format!(
                    "`{}` does not apply to `{statement}`",
                    option.kind.keyword()
                ),
            )
            .label("not an option here")
            .help(why.to_string());
            Err(this.report_in(ctx, d))
        };
        match &option.kind {
            OptionKind::Via(points) => {
                if kind == ast::MotionKeyword::Linear {
                    return not_for(
                        self,
                        "a line goes straight to its target; pass points with `moveJ T via P1, P2`",
                    );
                }
                if kind == ast::MotionKeyword::Home {
                    return not_for(
                        self,
                        "write `moveJ j(0, 0, 0, 0, 0, 0) via ...` to reach the zero position \
                         through points",
                    );
                }
                for p in points {
                    if let Some(point) = self.target(p, ctx)? {
                        mv.via.push(point);
                    }
                }
            }
            OptionKind::Speed(e) => self.rate_option(kind, e, true, &mut mv.limits, ctx)?,
            OptionKind::Accel(e) => self.rate_option(kind, e, false, &mut mv.limits, ctx)?,
            OptionKind::In(e) => {
                let v = self.eval(e, ctx)?;
                let d = self.quantity(&v, e.span, Dim::TIME, ctx)?;
                if d <= 0.0 {
                    let diag = Diagnostic::error(Code::Range, e.span, "a motion needs time")
                        .label(format!("{v} is not a positive duration"))
                        .help("give a duration above 0s, or leave `in` out for the fastest motion");
                    return Err(self.report_in(ctx, diag));
                }
                mv.duration = Some((d, e.span));
            }
            OptionKind::Conf(labels) => {
                if kind != ast::MotionKeyword::Joint {
                    let why = if kind == ast::MotionKeyword::Linear {
                        "a line stays on the branch it starts on; choose the branch with the \
                         `moveJ` before it"
                    } else {
                        "`home` goes to joints, which have no branch to choose"
                    };
                    return not_for(self, why);
                }
                let branch = self.branch(labels, ctx)?;
                mv.conf = Some((branch, option.span));
            }
            OptionKind::Fly => mv.fly = Some(option.span),
        }
        Ok(())
    }

    /// `speed X` or `accel X` on a motion: a ratio scales the arm's joint limits (joint moves)
    /// or the script's linear setting (lines); a quantity replaces it.
    fn rate_option(
        &mut self,
        kind: ast::MotionKeyword,
        e: &Expr,
        speed: bool,
        limits: &mut Limits,
        ctx: &Ctx,
    ) -> Result<(), Reported> {
        let linear = kind == ast::MotionKeyword::Linear;
        let (dim, example) = match (linear, speed) {
            (true, true) => (Dim::LINEAR_SPEED, "`50%` or `60mm/s`"),
            (false, true) => (Dim::ANGULAR_SPEED, "`50%` or `60deg/s`"),
            (true, false) => (Dim::LINEAR_ACCEL, "`50%` or `500mm/s^2`"),
            (false, false) => (Dim::ANGULAR_ACCEL, "`50%` or `300deg/s^2`"),
        };
        let rate = self.rate(e, dim, example, ctx)?;
        let (line, joint, cap) = if speed {
            (
                &mut limits.linear_speed,
                &mut limits.joint_speed,
                &mut limits.joint_speed_cap,
            )
        } else {
            (
                &mut limits.linear_accel,
                &mut limits.joint_accel,
                &mut limits.joint_accel_cap,
            )
        };
        match rate {
            Rate::Ratio(r) if linear => *line *= r,
            Rate::Absolute(v) if linear => *line = v,
            Rate::Ratio(r) => {
                *joint = r;
                *cap = None;
            }
            Rate::Absolute(v) => {
                *joint = 1.0;
                *cap = Some(v);
            }
        }
        Ok(())
    }

    /// A ratio in (0, 100%] or a positive quantity of `dim`.
    fn rate(&mut self, e: &Expr, dim: Dim, example: &str, ctx: &Ctx) -> Result<Rate, Reported> {
        let v = self.eval(e, ctx)?;
        match v {
            Value::Unknown => Err(Reported),
            Value::Ratio(r) if r > 0.0 && r <= 1.0 + 1e-12 => Ok(Rate::Ratio(r.min(1.0))),
            Value::Ratio(r) => {
                let message = if r <= 0.0 {
                    format!("{v} leaves nothing to move with: a ratio must be more than 0%")
                } else {
                    format!("{v} is more than the arm can: a ratio is at most 100%")
                };
                let d = Diagnostic::error(Code::Range, e.span, message)
                    .label("not a fraction of the limit")
                    .help("a ratio scales the limits: give more than 0% and at most 100%");
                Err(self.report_in(ctx, d))
            }
            Value::Quantity(x, d) if d == dim && x > 0.0 => {
                let arm = self.robot.limits();
                let top = if dim == Dim::ANGULAR_SPEED {
                    arm.iter().map(|l| l.max_velocity).fold(0.0, f64::max)
                } else if dim == Dim::ANGULAR_ACCEL {
                    arm.iter().map(|l| l.max_acceleration).fold(0.0, f64::max)
                } else {
                    f64::INFINITY
                };
                if x > top * (1.0 + 1e-9) {
                    let limit = Value::Quantity(top, dim);
                    let d = Diagnostic::warning(
                        Code::Range,
                        e.span,
                        format!("{v} is above the arm's limit of {limit}"),
                    )
                    .label("the arm's limit applies")
                    .help(format!("give at most {limit}, or a ratio such as `100%`"));
                    self.report_in(ctx, d);
                }
                Ok(Rate::Absolute(x))
            }
            Value::Quantity(_, d) if d == dim => {
                let diag = Diagnostic::error(Code::Range, e.span, format!("{v} is not positive"))
                    .label("must be above zero")
                    .help(format!("write e.g. {example}"));
                Err(self.report_in(ctx, diag))
            }
            Value::Number(n) => {
                let d = Diagnostic::error(
                    Code::Unit,
                    e.span,
                    format!(
                        "expected a ratio or {}, found a number without a unit",
                        dim.article_name()
                    ),
                )
                .label("no unit");
                let help = rate_help(n, dim, example);
                let d = d.help(help);
                Err(self.report_in(ctx, d))
            }
            other => {
                let wanted = format!("a ratio or {}", dim.article_name());
                let d = Diagnostic::error(
                    Code::Unit,
                    e.span,
                    format!("expected {wanted}, found {}", other.kind()),
                )
                .label(format!("this is {other}"))
                .help(format!("write e.g. {example}"));
                Err(self.report_in(ctx, d))
            }
        }
    }

    /// `conf(shoulder, elbow, wrist)` labels.
    fn branch(&mut self, labels: &[ast::Ident; 3], ctx: &Ctx) -> Result<Branch, Reported> {
        const PARTS: [(&str, [&str; 2]); 3] = [
            ("a shoulder", ["left", "right"]),
            ("an elbow", ["up", "down"]),
            ("a wrist", ["noflip", "flip"]),
        ];
        let mut picks = [0; 3];
        let mut failed = None;
        for (k, ident) in labels.iter().enumerate() {
            let (part, options) = PARTS[k];
            if let Some(i) = options.iter().position(|o| *o == ident.name) {
                picks[k] = i;
                continue;
            }
            let elsewhere = PARTS
                .iter()
                .enumerate()
                .find(|(j, (_, opts))| *j != k && opts.contains(&ident.name.as_str()));
            let d = if let Some((_, (other, _))) = elsewhere {
                Diagnostic::error(
                    Code::Option,
                    ident.span,
                    format!("`{}` is {other} label, written where {part} label belongs", ident.name),
                )
                .label("in the wrong place")
                .help("conf takes (shoulder, elbow, wrist) in that order, e.g. `conf(right, up, noflip)`")
            } else {
                let guess =
                    crate::lang::suggest::nearest(&ident.name, options).unwrap_or(options[0]);
                Diagnostic::error(
                    Code::Option,
                    ident.span,
                    format!("`{}` is not {part} label", ident.name),
                )
                .label(format!("expected `{}` or `{}`", options[0], options[1]))
                .help(format!(
                    "conf takes (shoulder, elbow, wrist): `left|right`, `up|down`, \
                     `noflip|flip`; did you mean `{guess}`?"
                ))
            };
            failed = Some(self.report_in(ctx, d));
        }
        if let Some(r) = failed {
            return Err(r);
        }
        Ok(Branch {
            shoulder: [Shoulder::Left, Shoulder::Right][picks[0]],
            elbow: [Elbow::Up, Elbow::Down][picks[1]],
            wrist: [Wrist::NoFlip, Wrist::Flip][picks[2]],
        })
    }

    /// A setting: changes the settings for the rest of the body.
    pub(super) fn setting(&mut self, setting: &Setting, span: Span, ctx: &mut Ctx) {
        if let (Some(fly), false) = (self.fly_pending, ctx.dry) {
            let d = Diagnostic::error(
                Code::Fly,
                span,
                "a setting changes while the arm flies through a target",
            )
            .label("between `fly` and the next motion")
            .with_secondary(fly, "flies through here")
            .help("move the setting before the motion with `fly`, or remove `fly`; only `suction` and `log` may come between");
            self.report_in(ctx, d);
        }
        let mut next: Limits = ctx.settings.limits;
        let result = match setting {
            Setting::Speed(Axis::Joint, e) => self
                .rate(e, Dim::ANGULAR_SPEED, "`80%` or `60deg/s`", ctx)
                .map(|r| match r {
                    Rate::Ratio(r) => {
                        next.joint_speed = r;
                        next.joint_speed_cap = None;
                    }
                    Rate::Absolute(v) => {
                        next.joint_speed = 1.0;
                        next.joint_speed_cap = Some(v);
                    }
                }),
            Setting::Accel(Axis::Joint, e) => self
                .rate(e, Dim::ANGULAR_ACCEL, "`80%` or `300deg/s^2`", ctx)
                .map(|r| match r {
                    Rate::Ratio(r) => {
                        next.joint_accel = r;
                        next.joint_accel_cap = None;
                    }
                    Rate::Absolute(v) => {
                        next.joint_accel = 1.0;
                        next.joint_accel_cap = Some(v);
                    }
                }),
            Setting::Speed(Axis::Linear, e) => self
                .positive(e, Dim::LINEAR_SPEED, "`100mm/s`", ctx)
                .map(|v| next.linear_speed = v),
            Setting::Accel(Axis::Linear, e) => self
                .positive(e, Dim::LINEAR_ACCEL, "`500mm/s^2`", ctx)
                .map(|v| next.linear_accel = v),
            Setting::Jerk(Axis::Joint, e) => self
                .positive(e, Dim::ANGULAR_JERK, "`2500deg/s^3`", ctx)
                .map(|v| next.joint_jerk = v),
            Setting::Jerk(Axis::Linear, e) => {
                let d = Diagnostic::error(Code::Option, e.span, "only `jerk joint` is a setting")
                    .label("lines are limited by speed and acceleration")
                    .help("write `jerk joint 2500deg/s^3`");
                Err(self.report_in(ctx, d))
            }
            Setting::Tool(e) => {
                let v = self.eval(e, ctx);
                match v {
                    Ok(Value::Pose(p)) => {
                        if let Some(d) = self.tool_beyond_reach(&p, e.span) {
                            Err(self.report_in(ctx, d))
                        } else {
                            ctx.settings.tool = p;
                            Ok(())
                        }
                    }
                    Ok(other) => Err(self.wrong_kind(&other, e.span, "a pose", ctx)),
                    Err(r) => Err(r),
                }
            }
        };
        if result.is_ok() {
            ctx.settings.limits = next;
        }
    }

    /// A positive quantity of `dim`, unit required.
    fn positive(&mut self, e: &Expr, dim: Dim, example: &str, ctx: &Ctx) -> Result<f64, Reported> {
        let v = self.eval(e, ctx)?;
        let x = self.quantity(&v, e.span, dim, ctx)?;
        if x <= 0.0 {
            let d = Diagnostic::error(Code::Range, e.span, format!("{v} is not positive"))
                .label("must be above zero")
                .help(format!("write e.g. {example}"));
            return Err(self.report_in(ctx, d));
        }
        Ok(x)
    }
}

/// What to write for a bare number `n` where a ratio or a quantity of `dim` belongs
/// (`speed 50`): both readings, each with what it means.
fn rate_help(n: f64, dim: Dim, example: &str) -> String {
    let unit = dim.example_unit().unwrap_or("");
    let linear = dim == Dim::LINEAR_SPEED || dim == Dim::LINEAR_ACCEL;
    let (ratio_of, quantity) = match (
        linear,
        dim == Dim::LINEAR_SPEED || dim == Dim::ANGULAR_SPEED,
    ) {
        (true, true) => (
            "of the linear speed setting",
            "for the tool's speed along the line",
        ),
        (true, false) => (
            "of the linear acceleration setting",
            "for the tool's acceleration",
        ),
        (false, true) => (
            "of the arm's joint speed limits",
            "to cap every joint's speed",
        ),
        (false, false) => (
            "of the arm's joint acceleration limits",
            "to cap every joint's acceleration",
        ),
    };
    let short = crate::diagnostic::short;
    if n > 0.0 && n <= 100.0 {
        let percent = short(if n <= 1.0 { n * 100.0 } else { n });
        format!(
            "write `{percent}%` for {percent}% {ratio_of}, or `{}{unit}` {quantity}",
            short(n)
        )
    } else if n > 100.0 {
        format!(
            "write `{}{unit}` {quantity} (a ratio is at most 100%)",
            short(n)
        )
    } else {
        format!("write a value above zero, e.g. {example}")
    }
}

impl Elaborator<'_> {
    /// A `tool` point farther from the cup than the arm reaches: a unit slip, not a tool.
    fn tool_beyond_reach(&self, tool: &crate::geometry::Pose, span: Span) -> Option<Diagnostic> {
        // Scaled first: the norm of (1e300, 0, 0) would overflow.
        let v = tool.translation.vector;
        let scale = v.amax();
        let length = if scale > 0.0 {
            scale * (v / scale).norm()
        } else {
            0.0
        };
        let reach = self.robot.span();
        (length > reach).then(|| {
            Diagnostic::error(
                Code::Range,
                span,
                format!(
                    "a tool point {} mm from the cup is beyond the arm's {} mm reach",
                    short(length),
                    short(reach)
                ),
            )
            .label("the tool point, relative to the suction tip")
            .help(
                "give the tool point's offset from the suction tip in mm, e.g. \
                 `tool p(0, 0, 40, 0, 0, 0)` for a 40 mm pen",
            )
        })
    }
}
