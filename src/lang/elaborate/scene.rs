//! Scene declarations: table, obstacles, blocks, expectations.

use super::scope::{Item, NameKind};
use super::{Ctx, Elaborator};
use crate::diagnostic::{Code, Diagnostic};
use crate::lang::ast::{ExpectPlace, Expr, Ident, Triple};
use crate::lang::mission::{
    Block, DEFAULT_EXPECT_TOLERANCE_DEG, DEFAULT_EXPECT_TOLERANCE_MM, Expect, Obstacle, Place,
};
use crate::lang::units::Dim;
use crate::lang::value::{BlockId, Value};
use crate::source::Span;

/// Tolerance on a block's tilt (rad): a block must rest flat.
const FLAT: f64 = 1e-6;

impl Elaborator<'_> {
    pub(super) fn table(&mut self, z: &Expr, span: Span, ctx: &Ctx) {
        let Ok(v) = self.eval(z, ctx) else { return };
        let Ok(height) = self.bare(&v, z.span, Dim::LENGTH, ctx) else {
            return;
        };
        if self.within_scene(height, z.span, ctx).is_err() {
            return;
        }
        if let Some((at, first)) = self.mission.scene.table {
            // In a REPL session, scripts loaded one after the other may each declare the same
            // table: the same height again changes nothing.
            if self.session && (at - height).abs() < 1e-9 {
                return;
            }
            let d = Diagnostic::error(Code::Scene, span, "the table is declared twice")
                .label("again")
                .with_secondary(first, "first here")
                .help("keep one `table z ...`");
            self.report(d);
            return;
        }
        self.mission.scene.table = Some((height, span));
    }

    pub(super) fn obstacle(
        &mut self,
        name: &Ident,
        centre: &Triple,
        size: &Triple,
        span: Span,
        ctx: &Ctx,
    ) {
        let (Ok(c), Ok(s)) = (
            self.triple_lengths(&centre.items, ctx),
            self.triple_lengths(&size.items, ctx),
        ) else {
            return;
        };
        if !self.positive_size(s, size.span) {
            return;
        }
        if let Some(first) = self
            .mission
            .scene
            .obstacles
            .iter()
            .find(|o| o.name == name.name)
        {
            let d = Diagnostic::error(
                Code::Scene,
                name.span,
                format!("obstacle `{}` is declared twice", name.name),
            )
            .label("again")
            .with_secondary(first.span, "first here")
            .help("give each obstacle its own name");
            self.report(d);
            return;
        }
        self.mission.scene.obstacles.push(Obstacle {
            name: name.name.clone(),
            centre: c,
            size: s,
            span,
        });
    }

    pub(super) fn block(
        &mut self,
        name: &Ident,
        at: &Expr,
        size: &Triple,
        span: Span,
        ctx: &mut Ctx,
    ) {
        let before = self.mission.scene.blocks.len();
        self.declare_block(name, at, size, span, ctx);
        if self.mission.scene.blocks.len() == before {
            // Later uses of the name would only repeat this error.
            self.poisoned[ctx.env.file.0 as usize].insert(name.name.clone());
        }
    }

    fn declare_block(&mut self, name: &Ident, at: &Expr, size: &Triple, span: Span, ctx: &mut Ctx) {
        let Ok(v) = self.eval(at, ctx) else { return };
        let pose = match v {
            Value::Pose(p) => p,
            other => {
                self.wrong_kind(&other, at.span, "a pose", ctx);
                return;
            }
        };
        if pose
            .translation
            .vector
            .iter()
            .any(|&c| self.within_scene(c, at.span, ctx).is_err())
        {
            return;
        }
        let Ok(s) = self.triple_lengths(&size.items, ctx) else {
            return;
        };
        // The angle between the block's z axis and the vertical.
        let tilt = (pose.rotation * nalgebra::Vector3::z()).z;
        if 1.0 - tilt > 0.5 * FLAT * FLAT {
            let d = Diagnostic::error(
                Code::Scene,
                at.span,
                "a block rests flat: its rx and ry must be 0",
            )
            .label(format!(
                "this pose is tilted by {:.1} deg",
                tilt.clamp(-1.0, 1.0).acos().to_degrees()
            ))
            .help("write the block's pose as `p(x, y, z, 0, 0, yaw)`, z being its bottom face");
            self.report(d);
            return;
        }
        if !self.positive_size(s, size.span) {
            return;
        }
        let id = BlockId(self.mission.scene.blocks.len());
        if self
            .bind(
                &mut ctx.env,
                name,
                Item::Value(Value::Block(id)),
                "block",
                false,
            )
            .is_err()
        {
            return;
        }
        self.mission.scene.blocks.push(Block {
            name: name.name.clone(),
            pose,
            size: s,
            span,
        });
    }

    pub(super) fn expect(
        &mut self,
        block: &Ident,
        place: &ExpectPlace,
        within: &[Expr],
        span: Span,
        ctx: &Ctx,
    ) {
        let Ok(subject) = self.block_named(block, ctx) else {
            return;
        };
        let place = match place {
            ExpectPlace::On(other) => match self.block_named(other, ctx) {
                Ok(b) if b == subject => {
                    let d =
                        Diagnostic::error(Code::Scene, other.span, "a block cannot rest on itself")
                            .label("the same block")
                            .help("name the block it should rest on");
                    self.report(d);
                    return;
                }
                Ok(b) => Place::On(b),
                Err(()) => return,
            },
            ExpectPlace::At(e) => match self.eval(e, ctx) {
                Ok(Value::Pose(p))
                    if 1.0 - (p.rotation * nalgebra::Vector3::z()).z > 0.5 * FLAT * FLAT =>
                {
                    let d = Diagnostic::error(
                        Code::Scene,
                        e.span,
                        "a block rests flat, so it can never be at a tilted pose",
                    )
                    .label("rx or ry is not 0")
                    .help(
                        "expect the block's bottom-face pose, `p(x, y, z, 0, 0, yaw)`; a cup pose \
                         such as `top(...)` points down, the block does not",
                    );
                    self.report(d);
                    return;
                }
                Ok(Value::Pose(p)) => Place::At(p),
                Ok(other) => {
                    self.wrong_kind(&other, e.span, "a pose", ctx);
                    return;
                }
                Err(_) => return,
            },
        };
        let mut tolerance_mm = DEFAULT_EXPECT_TOLERANCE_MM;
        let mut tolerance_rad = DEFAULT_EXPECT_TOLERANCE_DEG.to_radians();
        let (mut got_mm, mut got_rad) = (false, false);
        for t in within {
            let Ok(v) = self.eval(t, ctx) else { return };
            let problem = match v {
                Value::Quantity(x, _) if x < 0.0 => Some("a tolerance cannot be negative"),
                Value::Quantity(x, d) if d == Dim::LENGTH && !got_mm => {
                    tolerance_mm = x;
                    got_mm = true;
                    None
                }
                Value::Quantity(x, d) if d == Dim::ANGLE && !got_rad => {
                    tolerance_rad = x;
                    got_rad = true;
                    None
                }
                Value::Quantity(_, d) if d == Dim::LENGTH || d == Dim::ANGLE => {
                    Some("this tolerance is given twice")
                }
                _ => Some("expected a length or an angle tolerance"),
            };
            if let Some(problem) = problem {
                let d = Diagnostic::error(Code::Unit, t.span, format!("{problem}: {v}"))
                    .label(format!("this is {}", v.kind()))
                    .help("write `within 3mm`, `within 3deg` or `within 3mm, 3deg`: at most one of each, not negative");
                self.report(d);
                return;
            }
        }
        self.mission.scene.expects.push(Expect {
            block: subject,
            place,
            tolerance_mm,
            tolerance_rad,
            span,
        });
    }

    /// The block a name refers to.
    fn block_named(&mut self, name: &Ident, ctx: &Ctx) -> Result<usize, ()> {
        let blocks: Vec<&str> = self
            .mission
            .scene
            .blocks
            .iter()
            .map(|b| b.name.as_str())
            .collect();
        let blocks: Vec<String> = blocks.iter().map(|s| (*s).to_string()).collect();
        match self.lookup(&ctx.env, &name.name) {
            Some(Item::Value(Value::Block(b))) => Ok(b.0),
            Some(Item::Value(other)) => {
                self.wrong_kind(&other, name.span, "a block", ctx);
                Err(())
            }
            Some(Item::Proc(_)) => {
                let d = Diagnostic::error(
                    Code::Type,
                    name.span,
                    format!("`{}` is a procedure, not a block", name.name),
                )
                .label("not a block")
                .help("name a block declared with `block NAME at ... size ...`");
                self.report(d);
                Err(())
            }
            None => {
                let extra: Vec<&str> = blocks.iter().map(String::as_str).collect();
                self.unknown_name(&ctx.env, name, NameKind::Block, &extra);
                Err(())
            }
        }
    }

    fn positive_size(&mut self, size: nalgebra::Vector3<f64>, span: Span) -> bool {
        if size.iter().all(|v| *v > 0.0) {
            return true;
        }
        let d = Diagnostic::error(Code::Scene, span, "every extent of a size must be positive")
            .label("a size below or at zero")
            .help("sizes are full extents along x, y and z, in mm");
        self.report(d);
        false
    }
}
