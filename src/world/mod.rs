//! The world the arm acts in: where the blocks are, which one the cup holds, and the suction
//! cup's capture and release rules; and whether a world meets the scene's `expect`s
//! ([`expect`]). Pure, shared by the static check and the simulator.

pub mod expect;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::geometry::top_of;
use crate::geometry::{Pose, Solid, hull_contains};
use crate::lang::mission::Scene;
use crate::robot::SuctionCup;

/// A block's current state.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockState {
    /// Its name.
    pub name: String,
    /// Pose of the bottom-face centre.
    pub pose: Pose,
    /// Full extents, mm.
    pub size: Vector3<f64>,
}

impl BlockState {
    /// The suction pose on top of the block (cup pointing down).
    pub fn top(&self) -> Pose {
        top_of(&self.pose, self.size.z)
    }

    /// The block's turn about the vertical: the heading of its x axis, rad.
    pub fn yaw(&self) -> f64 {
        let x_axis = self.pose.rotation * Vector3::x();
        x_axis.y.atan2(x_axis.x)
    }

    /// The centre of its top face, mm.
    pub fn top_centre(&self) -> Vector3<f64> {
        (self.pose * nalgebra::Point3::new(0.0, 0.0, self.size.z)).coords
    }
}

/// The block in the cup and where it sits relative to the tool.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Held {
    /// Index of the block.
    pub block: usize,
    /// Block bottom-face pose in the tool frame.
    pub grip: Isometry3<f64>,
}

/// Why the cup did not take a block: the nearest candidate and what it misses.
#[derive(Clone, Debug, PartialEq)]
pub struct CaptureMiss {
    /// The nearest block.
    pub block: usize,
    /// Horizontal distance from the cup to its suction centre, mm.
    pub offset: f64,
    /// Distance of the cup above its top surface (negative: below), mm.
    pub gap: f64,
    /// Angle between the cup's axis and the block's suction axis, rad.
    pub tilt: f64,
}

/// What switching the suction on does.
#[derive(Clone, Debug, PartialEq)]
pub enum Capture {
    /// The block with this index is now held.
    Took(usize),
    /// Nothing is in capture range (`None`: there are no free blocks at all).
    Nothing(Option<CaptureMiss>),
}

/// A block let go this far (mm) inside what is under it rests on it: setting a block down
/// presses it in a little, and the collision check allows as much.
pub const SET_DOWN_TOLERANCE: f64 = 0.5;

/// Where the blocks are.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// Every block, in scene order.
    pub blocks: Vec<BlockState>,
    /// The block in the cup, if any.
    pub held: Option<Held>,
    /// Height blocks fall to when nothing else is under them: the table, or without one the
    /// plane the arm stands on (z = 0), mm.
    pub floor: f64,
    /// Whether the floor is a declared table (a block cannot be below it) or only the plane
    /// the arm stands on (a block let go below it stays where it is).
    pub table: bool,
    /// The obstacles, which a block can be set down on.
    pub ledges: Vec<Solid>,
}

impl World {
    /// The world at the start of a mission.
    pub fn new(scene: &Scene) -> World {
        World {
            blocks: scene
                .blocks
                .iter()
                .map(|b| BlockState {
                    name: b.name.clone(),
                    pose: b.pose,
                    size: b.size,
                })
                .collect(),
            held: None,
            floor: scene.table.map_or(0.0, |(z, _)| z),
            table: scene.table.is_some(),
            ledges: (scene.obstacles.iter())
                .map(|o| Solid::aligned(&o.centre, &o.size))
                .collect(),
        }
    }

    /// Switches the suction on with the cup at `tool`: takes the nearest block whose suction
    /// point is in capture range.
    pub fn suction_on(&mut self, tool: &Pose, cup: &SuctionCup) -> Capture {
        if let Some(held) = self.held {
            return Capture::Took(held.block);
        }
        let mut nearest: Option<(f64, CaptureMiss)> = None;
        let mut best: Option<(f64, usize)> = None;
        for (i, b) in self.blocks.iter().enumerate() {
            let top = b.top();
            let d = top.translation.vector - tool.translation.vector;
            let offset = d.x.hypot(d.y);
            let gap = -d.z;
            let axis_cup = tool.rotation * Vector3::z();
            let axis_block = top.rotation * Vector3::z();
            let tilt = axis_cup.angle(&axis_block);
            let distance = d.norm();
            let miss = CaptureMiss {
                block: i,
                offset,
                gap,
                tilt,
            };
            if tilt < cup.max_tilt && offset < cup.max_offset && gap.abs() <= cup.max_gap {
                if best.is_none_or(|(bd, _)| distance < bd) {
                    best = Some((distance, i));
                }
            } else if nearest.as_ref().is_none_or(|(nd, _)| distance < *nd) {
                nearest = Some((distance, miss));
            }
        }
        match best {
            Some((_, i)) => {
                self.held = Some(Held {
                    block: i,
                    grip: tool.inverse() * self.blocks[i].pose,
                });
                Capture::Took(i)
            }
            None => Capture::Nothing(nearest.map(|(_, m)| m)),
        }
    }

    /// Switches the suction on or off with the cup at `tool`, what happens is said by
    /// [`World::suction_on`] and [`World::suction_off`]; the outcome is dropped (the static
    /// check reports it).
    pub fn switch_suction(&mut self, on: bool, tool: &Pose, cup: &SuctionCup) {
        if on {
            let _ = self.suction_on(tool, cup);
        } else {
            let _ = self.suction_off(tool);
        }
    }

    /// Moves the held block with the cup.
    pub fn carry(&mut self, tool: &Pose) {
        // A held index that names no block (set from outside) carries nothing.
        if let Some(b) = (self.held).and_then(|h| self.blocks.get_mut(h.block).map(|b| (b, h))) {
            b.0.pose = tool * b.1.grip;
        }
    }

    /// Switches the suction off: the held block is let go, turns flat about its yaw and falls
    /// onto the highest thing under its footprint (another block, an obstacle, or the floor).
    /// A support it was let go pressed into holds it on its top (within
    /// [`SET_DOWN_TOLERANCE`] that is resting; deeper, the collision check reports it). A
    /// block let go below everything (below z = 0 with no table) stays where it is. Returns
    /// the block and how far it fell (mm).
    pub fn suction_off(&mut self, tool: &Pose) -> Option<(usize, f64)> {
        let held = self.held.take()?;
        let i = held.block;
        let released = tool * held.grip;
        let x_axis = released.rotation * Vector3::x();
        let yaw = x_axis.y.atan2(x_axis.x);
        let centre = released.translation.vector;
        let flat = Isometry3::from_parts(
            Translation3::from(centre),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        );
        let solid = Solid::block(&flat, &self.blocks.get(i)?.size);
        let reach = centre.z + SET_DOWN_TOLERANCE + 1e-9;
        // What is under it, or what it was pressed into from above; not what hangs over it.
        let floor = Some(self.floor).filter(|z| self.table || *z <= reach);
        let support = self
            .supports(i, &solid)
            .filter(|s| s.top() <= reach || s.bottom() < centre.z)
            .map(|s| s.top())
            .chain(floor)
            .fold(f64::NEG_INFINITY, f64::max);
        let support = if support.is_finite() {
            support
        } else {
            centre.z
        };
        let fall = (centre.z - support).max(0.0);
        self.blocks.get_mut(i)?.pose = Isometry3::from_parts(
            Translation3::new(centre.x, centre.y, support),
            flat.rotation,
        );
        Some((i, fall))
    }

    /// The blocks (other than `i`) and obstacles whose footprints `solid` overlaps.
    fn supports<'w>(&'w self, i: usize, solid: &'w Solid) -> impl Iterator<Item = Solid> + 'w {
        (self.blocks.iter().enumerate())
            .filter(move |(k, _)| *k != i)
            .map(|(_, b)| b.solid())
            .chain(self.ledges.iter().copied())
            .filter(move |s| solid.over(s))
    }

    /// Whether block `i`, standing above the floor on other blocks or obstacles, has its
    /// centre outside their footprints' convex hull: a real block would tip off.
    pub fn tips(&self, i: usize) -> bool {
        let Some(block) = self.blocks.get(i) else {
            return false;
        };
        let bottom = block.pose.translation.vector;
        if (bottom.z - self.floor).abs() <= SET_DOWN_TOLERANCE {
            return false;
        }
        let solid = block.solid();
        let corners: Vec<(f64, f64)> = self
            .supports(i, &solid)
            .filter(|s| (s.top() - bottom.z).abs() <= SET_DOWN_TOLERANCE)
            .flat_map(|s| s.footprint())
            .collect();
        !corners.is_empty() && !hull_contains(&corners, (bottom.x, bottom.y))
    }

    /// A block resting on block `i`, which would ride along or fall if `i` were taken.
    pub fn resting_on(&self, i: usize) -> Option<usize> {
        let below = self.blocks.get(i)?.solid();
        (self.blocks.iter().enumerate()).find_map(|(k, b)| {
            let bottom = b.pose.translation.vector.z;
            let on = k != i
                && (bottom - below.top()).abs() <= SET_DOWN_TOLERANCE
                && b.solid().over(&below);
            on.then_some(k)
        })
    }
}

impl BlockState {
    /// The block as a box.
    fn solid(&self) -> Solid {
        Solid::block(&self.pose, &self.size)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose_from_xyz_euler;
    use crate::lang::mission::Block;
    use crate::source::{FileId, Span};

    fn scene() -> Scene {
        let span = Span::new(FileId(0), 0, 0);
        let block = |name: &str, x: f64| Block {
            name: name.to_string(),
            pose: pose_from_xyz_euler([x, 0.0, 0.0], [0.0, 0.0, 0.3]),
            size: Vector3::new(30.0, 30.0, 30.0),
            span,
        };
        Scene {
            table: Some((0.0, span)),
            blocks: vec![block("a", 300.0), block("b", 200.0)],
            ..Scene::default()
        }
    }

    fn cup() -> SuctionCup {
        *crate::robot::Robot::zju1().suction()
    }

    #[test]
    fn takes_the_block_under_the_cup_and_stacks_it() {
        let mut w = World::new(&scene());
        let over_a = w.blocks[0].top() * Translation3::new(0.0, 0.0, -2.0);
        assert_eq!(w.suction_on(&over_a, &cup()), Capture::Took(0));
        // Carry the cup 40 mm above b's top and let go: the block, hanging 2 mm below the cup
        // as it was taken, falls 38 - 30 = 8 mm onto b.
        let over_b = Translation3::new(0.0, 0.0, 40.0) * w.blocks[1].top();
        w.carry(&over_b);
        let (block, fall) = w.suction_off(&over_b).expect("a block was held");
        assert_eq!(block, 0);
        assert!((fall - 8.0).abs() < 1e-9, "{fall}");
        assert!((w.blocks[0].pose.translation.vector.z - 30.0).abs() < 1e-9);
    }

    #[test]
    fn misses_say_by_how_much() {
        let mut w = World::new(&scene());
        let beside = Translation3::new(25.0, 0.0, 0.0) * w.blocks[0].top();
        match w.suction_on(&beside, &cup()) {
            Capture::Nothing(Some(m)) => assert!((m.offset - 25.0).abs() < 1e-9),
            other => panic!("{other:?}"),
        }
        let tilted = w.blocks[0].top() * UnitQuaternion::from_euler_angles(0.2, 0.0, 0.0);
        assert!(matches!(w.suction_on(&tilted, &cup()), Capture::Nothing(_)));
    }

    #[test]
    fn a_block_set_down_pressed_in_rests_on_what_it_is_pressed_into() {
        // Found in review: let go 0.3 mm inside the block below, it fell through to the table.
        let mut w = World::new(&scene());
        let over_a = w.blocks[0].top();
        assert_eq!(w.suction_on(&over_a, &cup()), Capture::Took(0));
        let pressed = Translation3::new(0.0, 0.0, 30.0 - 0.3) * w.blocks[1].top();
        w.carry(&pressed);
        let (_, fall) = w.suction_off(&pressed).expect("a block was held");
        assert!(fall.abs() < 1e-9, "{fall}");
        assert!((w.blocks[0].pose.translation.vector.z - 30.0).abs() < 1e-9);
        // Pressed deeper than the tolerance (the collision check reports that), it still ends
        // on top, not through it on the table, and it fell nowhere.
        let mut w = World::new(&scene());
        assert_eq!(w.suction_on(&over_a, &cup()), Capture::Took(0));
        let sunk = Translation3::new(0.0, 0.0, 30.0 - 2.0) * w.blocks[1].top();
        w.carry(&sunk);
        assert_eq!(w.suction_off(&sunk).map(|(_, fall)| fall), Some(0.0));
        assert!((w.blocks[0].pose.translation.vector.z - 30.0).abs() < 1e-9);
    }

    #[test]
    fn a_block_lands_on_what_its_footprint_overlaps_and_never_rises() {
        let mut w = World::new(&scene());
        let over_a = w.blocks[0].top();
        assert_eq!(w.suction_on(&over_a, &cup()), Capture::Took(0));
        // Let go 20 mm off `b`'s centre and 10 mm above it: its centre is over the table, but
        // its footprint is over `b`, so it lands on `b`, with its centre past `b`'s edge.
        let beside_b = Translation3::new(-80.0, 0.0, 40.0) * over_a;
        w.carry(&beside_b);
        let (_, fall) = w.suction_off(&beside_b).expect("a block was held");
        assert!((fall - 10.0).abs() < 1e-9, "{fall}");
        assert!((w.blocks[0].pose.translation.vector.z - 30.0).abs() < 1e-9);
        assert!(w.tips(0) && !w.tips(1));
        assert_eq!(w.resting_on(1), Some(0));
        // With no table, a block let go below z = 0 stays there.
        let mut no_table = scene();
        no_table.table = None;
        no_table.blocks[0].pose = pose_from_xyz_euler([300.0, 0.0, -40.0], [0.0, 0.0, 0.3]);
        let mut w = World::new(&no_table);
        let on_a = w.blocks[0].top();
        assert_eq!(w.suction_on(&on_a, &cup()), Capture::Took(0));
        assert_eq!(w.suction_off(&on_a).map(|(_, fall)| fall), Some(0.0));
        assert!((w.blocks[0].pose.translation.vector.z + 40.0).abs() < 1e-9);
        assert_eq!(w.resting_on(0), None);
    }

    #[test]
    fn a_block_let_go_over_an_obstacle_lands_on_it() {
        let span = Span::new(FileId(0), 0, 0);
        let mut with_pond = scene();
        with_pond.obstacles.push(crate::lang::mission::Obstacle {
            name: "pond".to_string(),
            centre: Vector3::new(300.0, 200.0, 25.0),
            size: Vector3::new(100.0, 100.0, 50.0),
            span,
        });
        let mut w = World::new(&with_pond);
        let over_a = w.blocks[0].top();
        assert_eq!(w.suction_on(&over_a, &cup()), Capture::Took(0));
        let above_pond = Translation3::new(0.0, 200.0, 51.0) * over_a;
        w.carry(&above_pond);
        let (_, fall) = w.suction_off(&above_pond).expect("a block was held");
        assert!((fall - 1.0).abs() < 1e-9, "{fall}");
        assert!((w.blocks[0].pose.translation.vector.z - 50.0).abs() < 1e-9);
    }
}
