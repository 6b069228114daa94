//! Which pairs of things are checked, and how they may touch: intended contact (a block set
//! down, the cup pressed onto a block it takes) is allowed up to a small depth; everything
//! else is kept apart.

use nalgebra::{Point3, Vector3};

use super::shapes::{Geometry, Placed, Thing};
use super::{Collider, Pair, RESTING_TOLERANCE};

/// How a pair may touch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Rule {
    /// Not at all: touching is a collision, and the distance is clearance.
    Apart,
    /// By design, up to this depth (mm); not counted as clearance.
    Rests(f64),
    /// The cup pressed onto a block's top face: up to the depth the cup can take a block from,
    /// (mm), and only while it has slid no more than [`super::PRESS_SLIDE`] across the face since
    /// the press began; not counted as clearance.
    Press(f64),
}

impl Rule {
    /// How much overlap is allowed, mm.
    pub(super) fn allowance(self) -> f64 {
        match self {
            Rule::Apart => 0.0,
            Rule::Rests(depth) | Rule::Press(depth) => depth,
        }
    }
}

impl Collider {
    /// Whether two moving things are checked against each other.
    pub(super) fn may_touch(&self, a: Thing, b: Thing) -> bool {
        let model = self.robot.collision();
        match (a, b) {
            (Thing::Link(i), Thing::Link(j)) => model.pairs.contains(&(i.min(j), i.max(j))),
            (Thing::Link(i), Thing::Tool) | (Thing::Tool, Thing::Link(i)) => {
                model.tool_pairs.contains(&i)
            }
            (Thing::Link(i), Thing::Held(_)) | (Thing::Held(_), Thing::Link(i)) => {
                !model.holds.contains(&i)
            }
            // A tool stick pointing into the block the cup holds.
            (Thing::Tool, Thing::Held(_)) | (Thing::Held(_), Thing::Tool) => true,
            _ => false,
        }
    }

    /// How a pair may touch: the carried block rests on the table, on blocks and on
    /// obstacles, a tool's tip touches them, and the cup, pointing down onto a block's top
    /// face, presses onto it as far as it can take a block (while it slides no more than
    /// [`super::PRESS_SLIDE`] across the face: the probe keeps that count). A tool stick lies
    /// on the top face of the block the cup holds. The base column may stand against
    /// what stands beside it (the scene check reports anything inside it); its distance to
    /// what never moves says nothing about the motion, so it is no clearance. Nothing else
    /// touches.
    pub(super) fn rule(&self, pair: Pair, part: &Placed, block: Option<&Placed>) -> Rule {
        let model = self.robot.collision();
        let cup = model.links.len().checked_sub(1);
        match pair {
            // A block is set down; a pen's tip draws on the table, a block or an obstacle.
            Pair(
                Thing::Held(_) | Thing::Tool,
                Thing::Table | Thing::Block(_) | Thing::Obstacle(_),
            ) => Rule::Rests(RESTING_TOLERANCE),
            // The stick starts at the cup's tip, on the top face of the block the cup holds: it
            // may lie on it as deep as its own radius and the cup's press; deeper, it points
            // into the block.
            Pair(Thing::Held(_), Thing::Tool) => {
                Rule::Rests(model.tool_radius + self.robot.suction().max_gap)
            }
            Pair(Thing::Link(i), Thing::Block(_) | Thing::Obstacle(_))
                if model.links.get(i).is_some_and(|l| l.frame == 0) =>
            {
                Rule::Rests(RESTING_TOLERANCE)
            }
            Pair(Thing::Link(i), Thing::Block(_))
                if Some(i) == cup && block.is_some_and(|b| self.presses_on(part, b)) =>
            {
                Rule::Press(self.robot.suction().max_gap)
            }
            _ => Rule::Apart,
        }
    }

    /// Whether the cup points down onto the block's top face, its tip over the face and no
    /// deeper than the cup gives: as when taking the block.
    fn presses_on(&self, cup: &Placed, block: &Placed) -> bool {
        let (Geometry::Capsule { a, b, radius }, Geometry::Cuboid { frame, half, .. }) =
            (&cup.geometry, &block.geometry)
        else {
            return false;
        };
        let rules = self.robot.suction();
        let Some(axis) = (b - a).try_normalize(1e-12) else {
            return false;
        };
        let tip = frame.inverse_transform_point(&Point3::from(b + axis * *radius));
        let up = frame.rotation * Vector3::z();
        let pointing_down = (-axis).dot(&up) >= rules.max_tilt.cos();
        pointing_down
            && tip.x.abs() <= half.x
            && tip.y.abs() <= half.y
            && tip.z >= half.z - rules.max_gap
    }
}
