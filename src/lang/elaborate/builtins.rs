//! Built-in functions: `p`, `j`, `offset`, `above`, `reltool`, `fk`, `top`.

use nalgebra::{Translation3, Vector3};

use crate::lang::mission::{Block, SCENE_EXTENT_MM};
use crate::source::Span;

use super::scope::{Item, NameKind};
use super::{Ctx, Elaborator, Reported};
use crate::diagnostic::short;
use crate::diagnostic::{Code, Diagnostic};
use crate::geometry::{Pose, pose_from_xyz_euler, rotation_from_euler_xyz};
use crate::lang::ast::{Call, Expr};
use crate::lang::units::Dim;
use crate::lang::value::Value;
use crate::robot::Joints;

/// A built-in function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Builtin {
    /// `p(x, y, z, rx, ry, rz)`: a pose.
    P,
    /// `j(q1, ..., q6)`: joint angles.
    J,
    /// `offset(pose, dx, dy, dz)`: a pose moved in the base frame.
    Offset,
    /// `above(pose, height)`: a pose raised along the base's z.
    Above,
    /// `reltool(pose, dx, dy, dz[, rx, ry, rz])`: a pose moved in its own frame.
    Reltool,
    /// `fk(joints)`: the tool pose of joint angles.
    Fk,
    /// `top(block)`: the cup pose on a block's top face.
    Top,
}

impl Builtin {
    /// Every built-in function.
    const ALL: [Builtin; 7] = [
        Builtin::P,
        Builtin::J,
        Builtin::Offset,
        Builtin::Above,
        Builtin::Reltool,
        Builtin::Fk,
        Builtin::Top,
    ];

    /// The built-in called `name`, if any.
    fn named(name: &str) -> Option<Builtin> {
        Builtin::ALL.into_iter().find(|b| b.name() == name)
    }

    /// The name a script calls it by.
    fn name(self) -> &'static str {
        match self {
            Builtin::P => "p",
            Builtin::J => "j",
            Builtin::Offset => "offset",
            Builtin::Above => "above",
            Builtin::Reltool => "reltool",
            Builtin::Fk => "fk",
            Builtin::Top => "top",
        }
    }

    /// Its signature, for help lines.
    fn signature(self) -> &'static str {
        match self {
            Builtin::P => "p(x, y, z, rx, ry, rz)",
            Builtin::J => "j(q1, q2, q3, q4, q5, q6)",
            Builtin::Offset => "offset(pose, dx, dy, dz)",
            Builtin::Above => "above(pose, height)",
            Builtin::Reltool => "reltool(pose, dx, dy, dz[, rx, ry, rz])",
            Builtin::Fk => "fk(joints)",
            Builtin::Top => "top(block)",
        }
    }

    /// The numbers of arguments it takes.
    fn arities(self) -> &'static [usize] {
        match self {
            Builtin::P | Builtin::J => &[6],
            Builtin::Offset => &[4],
            Builtin::Above => &[2],
            Builtin::Reltool => &[4, 7],
            Builtin::Fk | Builtin::Top => &[1],
        }
    }

    /// How many values it takes, in words: `6 values`, `4 or 7 values`.
    fn takes(self) -> String {
        let counts: Vec<String> = self.arities().iter().map(ToString::to_string).collect();
        let plural = if self.arities() == [1] {
            "value"
        } else {
            "values"
        };
        format!("{} {plural}", counts.join(" or "))
    }
}

/// The arguments of `p(...)` by name, for help lines.
const POSE_SLOTS: &[&str] = &["x", "y", "z", "rx", "ry", "rz"];

/// The offsets of `offset(...)` and `reltool(...)` by name.
const DELTA_SLOTS: &[&str] = &["dx", "dy", "dz"];

/// The arguments of `j(...)` by name.
const JOINT_SLOTS: &[&str] = &["q1", "q2", "q3", "q4", "q5", "q6"];

/// The names of the built-in functions.
pub(crate) fn names() -> impl Iterator<Item = &'static str> {
    Builtin::ALL.into_iter().map(Builtin::name)
}

/// Whether `name` is a built-in function.
pub(super) fn is_builtin(name: &str) -> bool {
    Builtin::named(name).is_some()
}

impl Elaborator<'_> {
    /// The value of a call in an expression: a built-in function.
    pub(super) fn call_builtin(&mut self, call: &Call, ctx: &Ctx) -> Result<Value, Reported> {
        let name = call.name.name.as_str();
        let Some(builtin) = Builtin::named(name) else {
            return Err(self.not_a_function(call, ctx));
        };
        let signature = builtin.signature();
        if !builtin.arities().contains(&call.args.len()) {
            let d = Diagnostic::error(
                Code::Arity,
                call.span,
                format!(
                    "`{name}` takes {}, found {}",
                    builtin.takes(),
                    call.args.len()
                ),
            )
            .label("called here")
            .help(format!("write `{signature}`"));
            return Err(self.report_in(ctx, d));
        }
        let mut args = Vec::with_capacity(call.args.len());
        // `top` takes a block: a misspelt name there is matched against the blocks.
        let wanted = if builtin == Builtin::Top {
            NameKind::Block
        } else {
            NameKind::Value
        };
        for a in &call.args {
            args.push((self.eval_wanting(a, wanted, ctx)?, a.span));
        }
        if args.iter().any(|(v, _)| *v == Value::Unknown) {
            self.check_known_args(builtin, &args, ctx)?;
            return Ok(Value::Unknown);
        }
        let (l, a) = (Dim::LENGTH, Dim::ANGLE);
        match builtin {
            Builtin::P => {
                let v = self.bare_all(&args, &[l, l, l, a, a, a], POSE_SLOTS, signature, ctx)?;
                Ok(Value::Pose(pose_from_xyz_euler(
                    [v[0], v[1], v[2]],
                    [v[3], v[4], v[5]],
                )))
            }
            Builtin::J => {
                let v = self.bare_all(&args, &[a; 6], JOINT_SLOTS, signature, ctx)?;
                Ok(Value::Joints(Joints::from_column_slice(&v)))
            }
            Builtin::Offset => {
                let pose = self.pose_arg(&args[0], ctx)?;
                let d = self.bare_all(&args[1..], &[l; 3], DELTA_SLOTS, signature, ctx)?;
                Ok(Value::Pose(Translation3::new(d[0], d[1], d[2]) * pose))
            }
            Builtin::Above => {
                let pose = self.pose_arg(&args[0], ctx)?;
                let (v, s) = &args[1];
                let h = self.quantity(v, *s, l, ctx)?;
                Ok(Value::Pose(Translation3::new(0.0, 0.0, h) * pose))
            }
            Builtin::Reltool => {
                let pose = self.pose_arg(&args[0], ctx)?;
                let d = self.bare_all(&args[1..4], &[l; 3], DELTA_SLOTS, signature, ctx)?;
                let r = if args.len() == 7 {
                    self.bare_all(&args[4..], &[a; 3], &POSE_SLOTS[3..], signature, ctx)?
                } else {
                    vec![0.0; 3]
                };
                let local = Pose::from_parts(
                    Translation3::new(d[0], d[1], d[2]),
                    rotation_from_euler_xyz(r[0], r[1], r[2]),
                );
                Ok(Value::Pose(pose * local))
            }
            Builtin::Fk => {
                let (v, s) = &args[0];
                let Value::Joints(q) = v else {
                    return Err(self.wrong_kind(v, *s, "joints", ctx));
                };
                Ok(Value::Pose(self.robot.flange(q) * ctx.settings.tool))
            }
            Builtin::Top => {
                let (v, s) = &args[0];
                let Value::Block(b) = v else {
                    return Err(self.wrong_kind(v, *s, "a block", ctx));
                };
                let top = self.mission.scene.blocks.get(b.0).map(Block::top);
                top.map(Value::Pose).ok_or(Reported)
            }
        }
    }

    /// The arguments that are known when others are not (a parameter of a procedure no call
    /// expanded): each is checked as a call would check it, so `above(x, 10)` still asks for a
    /// unit and `p(x, 0, 0, 180mm, 0, 0)` still finds the length among the angles.
    fn check_known_args(
        &mut self,
        builtin: Builtin,
        args: &[(Value, Span)],
        ctx: &Ctx,
    ) -> Result<(), Reported> {
        let (l, a) = (Dim::LENGTH, Dim::ANGLE);
        let signature = builtin.signature();
        for (k, arg) in args.iter().enumerate() {
            if arg.0 == Value::Unknown {
                continue;
            }
            let one = std::slice::from_ref(arg);
            match (builtin, k) {
                (Builtin::P, _) => {
                    let dim = if k < 3 { l } else { a };
                    self.bare_all(one, &[dim], &POSE_SLOTS[k..], signature, ctx)?;
                }
                (Builtin::J, _) => {
                    self.bare_all(one, &[a], &JOINT_SLOTS[k..], signature, ctx)?;
                }
                (Builtin::Offset | Builtin::Above | Builtin::Reltool, 0) => {
                    self.pose_arg(arg, ctx)?;
                }
                (Builtin::Above, _) => {
                    self.quantity(&arg.0, arg.1, l, ctx)?;
                }
                (Builtin::Offset | Builtin::Reltool, 1..=3) => {
                    self.bare_all(one, &[l], &DELTA_SLOTS[k - 1..], signature, ctx)?;
                }
                (Builtin::Reltool, _) => {
                    self.bare_all(one, &[a], &POSE_SLOTS[k - 1..], signature, ctx)?;
                }
                // One argument each, so never known beside an unknown one.
                (Builtin::Offset | Builtin::Fk | Builtin::Top, _) => {}
            }
        }
        Ok(())
    }

    /// Lengths and angles where bare numbers mean mm and deg, one per argument; `slots`
    /// names each argument (`rx`) for the help when a length is given where an angle belongs
    /// or the other way round.
    fn bare_all(
        &mut self,
        args: &[(Value, Span)],
        dims: &[Dim],
        slots: &[&str],
        signature: &str,
        ctx: &Ctx,
    ) -> Result<Vec<f64>, Reported> {
        let mut out = Vec::with_capacity(args.len());
        for (k, ((v, s), d)) in args.iter().zip(dims).enumerate() {
            if let Some(diag) = self.swapped_dimension(v, *s, *d, slots.get(k).copied(), signature)
            {
                return Err(self.report_in(ctx, diag));
            }
            out.push(self.bare(v, *s, *d, ctx)?);
        }
        Ok(out)
    }

    /// A length where an angle belongs (`p(300, 0, 200, 180mm, 0, 0)`) or an angle where a
    /// length does: the error, naming the slot and what to write there.
    fn swapped_dimension(
        &self,
        v: &Value,
        span: Span,
        dim: Dim,
        slot: Option<&str>,
        signature: &str,
    ) -> Option<Diagnostic> {
        let Value::Quantity(_, given) = *v else {
            return None;
        };
        let (wanted, bare_unit, unit) = if dim == Dim::ANGLE && given == Dim::LENGTH {
            ("an angle", "degrees", "deg")
        } else if dim == Dim::LENGTH && given == Dim::ANGLE {
            ("a length", "mm", "mm")
        } else {
            return None;
        };
        // The number as written, when the argument is a literal such as `180mm`.
        let written = self.sources.snippet(span).trim();
        let number = written
            .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+')))
            .map(|end| &written[..end])
            .filter(|n| n.parse::<f64>().is_ok());
        let slot = slot.map_or_else(String::new, |s| format!("`{s}` of "));
        let help = match number {
            Some(n) => format!(
                "{slot}`{signature}` is {wanted}: write `{n}` ({bare_unit}, as a bare number \
                 is here) or `{n}{unit}`"
            ),
            None => format!(
                "{slot}`{signature}` is {wanted}: give it {wanted}, e.g. `90` ({bare_unit}) or \
                 `90{unit}`"
            ),
        };
        Some(
            Diagnostic::error(
                Code::Unit,
                span,
                format!("expected {wanted}, found {}", given.article_name()),
            )
            .label(format!("this is {v}"))
            .help(help),
        )
    }

    /// A pose argument.
    fn pose_arg(&mut self, (v, span): &(Value, Span), ctx: &Ctx) -> Result<Pose, Reported> {
        let span = *span;
        match v {
            Value::Pose(p) => Ok(*p),
            Value::Joints(_) => {
                let d = Diagnostic::error(Code::Type, span, "expected a pose, found joints")
                    .label(format!("this is {v}"))
                    .help("turn joints into their tool pose with `fk(...)`");
                Err(self.report_in(ctx, d))
            }
            other => Err(self.wrong_kind(other, span, "a pose", ctx)),
        }
    }

    /// The error for calling something that is not a built-in function.
    fn not_a_function(&mut self, call: &Call, ctx: &Ctx) -> Reported {
        let name = &call.name;
        match self.lookup(&ctx.env, &name.name) {
            Some(Item::Proc(_)) => {
                let d = Diagnostic::error(
                    Code::Type,
                    call.span,
                    format!("`{}` is a procedure; it gives no value", name.name),
                )
                .label("used as a value")
                .help(format!(
                    "call it on a line of its own: `{}(...)`",
                    name.name
                ));
                self.report_in(ctx, d)
            }
            Some(Item::Value(v)) => {
                let d = Diagnostic::error(
                    Code::Type,
                    name.span,
                    format!("`{}` is {}, not a function", name.name, v.kind()),
                )
                .label("called here")
                .help(format!(
                    "the functions are {}",
                    Builtin::ALL.map(Builtin::signature).join(", ")
                ));
                self.report_in(ctx, d)
            }
            None => {
                let names: Vec<&str> = names().collect();
                self.unknown_name(&ctx.env, name, NameKind::Function, &names)
            }
        }
    }
}

/// Evaluates arguments of a scene triple `(a, b, c)` (bare numbers are mm).
impl Elaborator<'_> {
    pub(super) fn triple_lengths(
        &mut self,
        items: &[Expr; 3],
        ctx: &Ctx,
    ) -> Result<Vector3<f64>, Reported> {
        let mut out = Vector3::zeros();
        for (k, e) in items.iter().enumerate() {
            let v = self.eval(e, ctx)?;
            out[k] = self.bare(&v, e.span, Dim::LENGTH, ctx)?;
            self.within_scene(out[k], e.span, ctx)?;
        }
        Ok(out)
    }

    /// A scene length within [`SCENE_EXTENT_MM`].
    pub(super) fn within_scene(&mut self, mm: f64, span: Span, ctx: &Ctx) -> Result<(), Reported> {
        if mm.abs() <= SCENE_EXTENT_MM {
            return Ok(());
        }
        let d = Diagnostic::error(
            Code::Range,
            span,
            format!("{} mm is beyond the scene's reach", short(mm)),
        )
        .label(format!(
            "scene coordinates and sizes stay within {} mm",
            short(SCENE_EXTENT_MM)
        ))
        .help("scene lengths are in mm: give the table, obstacles and blocks where the arm works");
        Err(self.report_in(ctx, d))
    }
}
