//! The scene as declared: every block stands on something, inside nothing, and nothing stands
//! where the arm's base is.
//!
//! A block sunk into the table, into another block or into an obstacle, or anything inside
//! the arm's base column, is an error (the dense check would otherwise measure the arm against
//! a world that cannot be); a block with nothing under it, or with its centre outside what
//! holds it up, is a warning, since it is almost always a top face given where the bottom
//! face belongs. Contact up to [`SET_DOWN_TOLERANCE`] is resting, as when a block is set down.

use crate::diagnostic::short;
use crate::diagnostic::{Code, Diagnostic, Diagnostics};
use crate::geometry::Solid;
use crate::lang::mission::Scene;
use crate::robot::{LinkKind, Robot};
use crate::source::Span;
use crate::world::{SET_DOWN_TOLERANCE, World};
use nalgebra::Vector3;

/// The scene's boxes, once.
struct Solids<'s> {
    scene: &'s Scene,
    robot: &'s Robot,
    /// The scene as the world at the start of the mission.
    world: World,
    blocks: Vec<Solid>,
    obstacles: Vec<Solid>,
}

/// Checks the blocks of `scene` against the table, the obstacles and each other, and both
/// against the parts of `robot` fixed to its base.
pub(super) fn check(scene: &Scene, robot: &Robot, diagnostics: &mut Diagnostics) {
    let solids = Solids {
        scene,
        robot,
        world: World::new(scene),
        blocks: (scene.blocks.iter())
            .map(|b| Solid::block(&b.pose, &b.size))
            .collect(),
        obstacles: (scene.obstacles.iter())
            .map(|o| Solid::aligned(&o.centre, &o.size))
            .collect(),
    };
    let named = (scene.blocks.iter())
        .map(|b| (format!("block `{}`", b.name), b.span))
        .chain((scene.obstacles.iter()).map(|o| (format!("obstacle `{}`", o.name), o.span)));
    for ((name, span), solid) in named.zip(solids.blocks.iter().chain(&solids.obstacles)) {
        if let Some(d) = solids.on_the_base(&name, span, solid) {
            diagnostics.push(d);
        }
    }
    for i in 0..scene.blocks.len() {
        if let Some(d) = solids.sunk(i) {
            diagnostics.push(d);
            continue;
        }
        let inside = solids.overlaps(i);
        if inside.is_empty() {
            if let Some(d) = solids.floating(i) {
                diagnostics.push(d);
            }
        }
        for d in inside {
            diagnostics.push(d);
        }
    }
}

impl Solids<'_> {
    /// A box where a part fixed to the arm's base (its column) stands.
    fn on_the_base(&self, name: &str, span: Span, solid: &Solid) -> Option<Diagnostic> {
        let fixed = self.robot.collision().links.iter().filter(|l| l.frame == 0);
        let (link, depth) = fixed
            .map(|l| {
                let (a, b) = (Vector3::from(l.a), Vector3::from(l.b));
                let distance = match l.kind {
                    LinkKind::Capsule => solid.distance_to_capsule(&a, &b, l.radius),
                    LinkKind::Cylinder => solid.distance_to_cylinder(&a, &b, l.radius),
                };
                (l, -distance)
            })
            .max_by(|x, y| x.1.total_cmp(&y.1))?;
        let top = link.a[2].max(link.b[2])
            + match link.kind {
                LinkKind::Capsule => link.radius,
                LinkKind::Cylinder => 0.0,
            };
        (depth > SET_DOWN_TOLERANCE).then(|| {
            Diagnostic::error(
                Code::Scene,
                span,
                format!(
                    "{name} is {} mm inside the arm's {}",
                    short(depth),
                    link.name
                ),
            )
            .label(format!("where the arm's {} stands", link.name))
            .help(format!(
                "move it {} mm or more away: the arm's {} fills {} mm around its axis, up to \
                 {} mm above the base",
                short(depth),
                link.name,
                short(link.radius),
                short(top)
            ))
        })
    }

    /// Block `i` sunk into the table.
    fn sunk(&self, i: usize) -> Option<Diagnostic> {
        let block = &self.scene.blocks[i];
        let bottom = block.pose.translation.vector.z;
        let (table, _) = self.scene.table?;
        if table - bottom <= SET_DOWN_TOLERANCE {
            return None;
        }
        let d = Diagnostic::error(
            Code::Scene,
            block.span,
            format!(
                "block `{}` sinks {} mm into the table",
                block.name,
                short(table - bottom)
            ),
        )
        .label("below the table surface")
        .help(format!(
            "a block's pose is its bottom face: give z = {} to set it on the table",
            short(table)
        ));
        Some(d)
    }

    /// Block `i` inside a block declared before it, or inside an obstacle.
    fn overlaps(&self, i: usize) -> Vec<Diagnostic> {
        let (block, solid) = (&self.scene.blocks[i], &self.blocks[i]);
        let earlier = (self.scene.blocks.iter().zip(&self.blocks).take(i))
            .map(|(b, s)| (format!("block `{}`", b.name), b.span, s));
        let obstacles = (self.scene.obstacles.iter().zip(&self.obstacles))
            .map(|(o, s)| (format!("obstacle `{}`", o.name), o.span, s));
        earlier
            .chain(obstacles)
            .filter_map(|(name, span, other)| {
                let depth = -solid.distance_to(other);
                (depth > SET_DOWN_TOLERANCE).then(|| {
                    Diagnostic::error(
                        Code::Scene,
                        block.span,
                        format!(
                            "block `{}` is {} mm inside {name}",
                            block.name,
                            short(depth)
                        ),
                    )
                    .label(format!("inside {name}"))
                    .with_secondary(span, format!("{name} is here"))
                    .help(format!(
                        "move it clear of {name}, or set it on top with z = {}",
                        short(other.top())
                    ))
                })
            })
            .collect()
    }

    /// Block `i` with nothing under it: the table, or the highest block or obstacle under its
    /// footprint, is more than the tolerance below it.
    fn floating(&self, i: usize) -> Option<Diagnostic> {
        let (block, solid) = (&self.scene.blocks[i], &self.blocks[i]);
        let bottom = block.pose.translation.vector.z;
        let other_blocks = (self.scene.blocks.iter().zip(&self.blocks).enumerate())
            .filter(|(k, _)| *k != i)
            .map(|(_, (b, s))| (b.name.as_str(), s));
        let obstacles =
            (self.scene.obstacles.iter().zip(&self.obstacles)).map(|(o, s)| (o.name.as_str(), s));
        let (top, name) = other_blocks
            .chain(obstacles)
            .filter(|(_, s)| solid.over(s))
            .map(|(name, s)| (s.top(), format!("`{name}`")))
            // The world's floor: the table, or with none the arm's own plane (a block below it
            // is left be).
            .chain(std::iter::once(if self.world.table {
                (self.world.floor, "the table".to_string())
            } else {
                (self.world.floor, "the floor (z = 0)".to_string())
            }))
            .filter(|(top, _)| *top <= bottom + SET_DOWN_TOLERANCE)
            .max_by(|a, b| a.0.total_cmp(&b.0))?;
        let gap = bottom - top;
        if gap <= SET_DOWN_TOLERANCE && self.world.tips(i) {
            return Some(
                Diagnostic::warning(
                    Code::Scene,
                    block.span,
                    format!(
                        "block `{}` stands on {name} with its centre over nothing that holds it",
                        block.name
                    ),
                )
                .label("it would tip off")
                .help("move the block so that its centre is over what it stands on"),
            );
        }
        (gap > SET_DOWN_TOLERANCE).then(|| {
            Diagnostic::warning(
                Code::Scene,
                block.span,
                format!(
                    "block `{}` floats {} mm above {name}",
                    block.name,
                    short(gap)
                ),
            )
            .label("nothing holds it up")
            .help(format!(
                "a block's pose is its bottom face: give z = {} to rest it on {name}",
                short(top)
            ))
        })
    }
}
