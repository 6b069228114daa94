//! Distances between the arm (the base cylinder, link capsules, a tool stick, a carried block)
//! and the table, the scene's obstacles, the blocks standing in it, and itself.
//!
//! Capsule against capsule is the distance of their segments less the radii (parry3d's
//! closed-form segment query, far faster than its general GJK), and anything against the table
//! is its lowest point's height above it, exact for a half-space. Pairs with a box or the base
//! cylinder in them go to parry3d's general queries.
//!
//! Some contact is the task itself: the carried block set down on the table or on another
//! block, the cup pressed onto a block to take it (straight down and up: a press that slides
//! across the face is a hit, which [`Presses`] keeps track of across probes). Those pairs may
//! touch, up to a small depth, and do not count towards the clearance; every other pair is a
//! collision when it touches.
//!
//! Every shape gets a bounding sphere and box; a pair is only measured exactly when their lower
//! bound on its distance could matter, so the minimum over all pairs is exact while far pairs
//! cost almost nothing.
//!
//! Pure, and independent of the checker: the dense check probes with it between samples, the
//! simulated arm at every setpoint it applies.

mod rules;
mod shapes;

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::math::Pose as PPose;
use parry3d_f64::shape::Cuboid;

use crate::geometry::{Solid, signed_distance, to_parry, to_vector};
use crate::lang::mission::Scene;
use crate::robot::{DOF, Joints, LinkKind, Robot};
use crate::world::BlockState;
use rules::Rule;
use shapes::{Bounds, Geometry, Placed, Thing};

/// A carried block may sink this far (mm) into the table or the block it is set on and still
/// only rest on it (what the world lets a block be set down pressed in by).
pub const RESTING_TOLERANCE: f64 = crate::world::SET_DOWN_TOLERANCE;

/// How far (mm) the cup may move across a block's top face, perpendicular to its own axis,
/// while pressed into it: pressing is for taking a block, straight down onto it and straight
/// up off it, and a cup dragged across the face while pressed in scrapes it. A millimetre is
/// more than a straight `moveL` onto the face wanders (0.01 mm) and less than any sideways
/// motion meant as one.
pub const PRESS_SLIDE: f64 = 1.0;

/// The presses of the cup onto blocks' top faces under way: where each began, so that a press
/// that slides across the face is told from one straight down and up. A probe updates it; keep
/// one across the probes of a motion (a new one for each probe allows every press).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Presses {
    /// The standing block pressed, and the cup's tip in the block's frame when the press began.
    started: Vec<(usize, Vector3<f64>)>,
}

/// One pair to measure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Pair(Thing, Thing);

/// A nearest pair: its distance (negative when the shapes overlap) and what it is.
#[derive(Clone, Debug, PartialEq)]
pub struct Nearest {
    /// Distance, mm; negative is penetration depth.
    pub distance: f64,
    /// What the two things are, in words: `forearm` and `pond`.
    pub between: (String, String),
}

/// The result of probing one joint state.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// The nearest pair that must not touch (intended contacts do not count).
    pub nearest: Option<Nearest>,
    /// How far the arm is from any hit against what does not move with it (the table,
    /// obstacles, standing blocks), mm: the nearest pair's distance, or an intended contact's
    /// distance plus the depth it may reach (for a press, the slide it has left too). What
    /// conservative advancement steps by.
    pub margin: f64,
    /// The same for the arm against itself and the block it carries, mm: two moving parts,
    /// which can close on each other at the sum of their speeds.
    pub self_margin: f64,
    /// Pairs touching where they must not, deepest first.
    pub hits: Vec<Contact>,
}

/// Two things touching where they must not.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// How far they overlap, mm.
    pub depth: f64,
    /// What the two things are, in words: the moving part first.
    pub between: (String, String),
    /// What kind of thing the moving part touches.
    pub against: Against,
}

/// What a part of the arm can run into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Against {
    /// The table.
    Table,
    /// A scene obstacle.
    Obstacle,
    /// A block standing in the scene.
    Block,
    /// Another part of the arm (or the block it carries).
    Arm,
}

/// The fixed world (table, obstacles) and the arm's shapes, ready for probing.
pub struct Collider {
    robot: Robot,
    /// Height of the table top, when the scene has a table.
    table: Option<f64>,
    obstacles: Vec<Obstacle>,
}

/// A scene obstacle: an axis-aligned box.
struct Obstacle {
    name: String,
    pose: PPose,
    cuboid: Cuboid,
    bounds: Bounds,
}

impl Collider {
    /// The world of a scene, for a robot with its collision model.
    pub fn new(robot: &Robot, scene: &Scene) -> Collider {
        let obstacles = scene
            .obstacles
            .iter()
            .map(|o| {
                let Solid { centre, half } = Solid::aligned(&o.centre, &o.size);
                Obstacle {
                    name: o.name.clone(),
                    pose: to_parry(&centre),
                    cuboid: Cuboid::new(to_vector(&half)),
                    bounds: Bounds::of(&[o.centre - half, o.centre + half], 0.0),
                }
            })
            .collect();
        Collider {
            robot: robot.clone(),
            table: scene.table.map(|(z, _)| z),
            obstacles,
        }
    }

    /// The arm's parts at `q`, and the block it holds.
    fn place(
        &self,
        q: &Joints,
        tool: &Isometry3<f64>,
        held: Option<(usize, &BlockState)>,
    ) -> Vec<Placed> {
        let frames = self.robot.link_frames(q).frames;
        let model = self.robot.collision();
        let mut moving: Vec<Placed> = Vec::with_capacity(model.links.len() + 2);
        for (k, link) in model.links.iter().enumerate() {
            let frame = frames[link.frame.min(DOF)];
            let a = frame * Point3::from(link.a);
            let b = frame * Point3::from(link.b);
            moving.push(match link.kind {
                LinkKind::Capsule => {
                    Placed::capsule(Thing::Link(k), a.coords, b.coords, link.radius)
                }
                LinkKind::Cylinder => {
                    Placed::cylinder(Thing::Link(k), a.coords, b.coords, link.radius)
                }
            });
        }
        let flange = frames[DOF];
        let reach = tool.translation.vector;
        let length = reach.norm();
        if length > 1e-9 && model.tool_radius > 0.0 {
            // The capsule's cap ends at the tool point, as a pen's tip does; a tool shorter
            // than the stick is thick is a ball reaching just to its point.
            let radius = model.tool_radius.min(length / 2.0);
            let end = reach * (1.0 - radius / length);
            let tip = flange * Point3::from(end);
            moving.push(Placed::capsule(
                Thing::Tool,
                flange.translation.vector,
                tip.coords,
                radius,
            ));
        }
        if let Some((k, b)) = held {
            moving.push(Placed::block(Thing::Held(k), b));
        }
        moving
    }

    /// Probes the arm at `q` with `tool` (the `tool` setting) among `blocks`, of which the cup
    /// holds the one at index `held`, taking every press of the cup onto a block as just begun.
    pub fn probe(
        &self,
        q: &Joints,
        tool: &Isometry3<f64>,
        blocks: &[BlockState],
        held: Option<usize>,
    ) -> Probe {
        self.probe_pressing(q, tool, blocks, held, &mut Presses::default())
    }

    /// [`Collider::probe`], with the presses of the cup under way since earlier probes of the
    /// same motion: a press that has slid more than [`PRESS_SLIDE`] across the face since it
    /// began is a hit.
    pub fn probe_pressing(
        &self,
        q: &Joints,
        tool: &Isometry3<f64>,
        blocks: &[BlockState],
        held: Option<usize>,
        presses: &mut Presses,
    ) -> Probe {
        let mut pressing = Presses::default();
        let moving = self.place(q, tool, held.and_then(|k| Some((k, blocks.get(k)?))));
        let standing: Vec<Placed> = blocks
            .iter()
            .enumerate()
            .filter(|(k, _)| Some(*k) != held)
            .map(|(k, b)| Placed::block(Thing::Block(k), b))
            .collect();
        let pairs = self.pairs(&moving, &standing);
        let mut pairs: Vec<(f64, f64, Pair, usize, Other, Rule)> = pairs
            .into_iter()
            .map(|(bound, pair, i, other)| {
                let block = match other {
                    Other::Block(k) => standing.get(k),
                    _ => None,
                };
                let rule = self.rule(pair, &moving[i], block);
                // A press's allowance starts with the press, which needs an overlap.
                let reach = if matches!(rule, Rule::Press(_)) {
                    bound
                } else {
                    bound + rule.allowance()
                };
                (reach, bound, pair, i, other, rule)
            })
            .collect();
        // Nearest to a hit first, so that the margin drops early and prunes the rest.
        pairs.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
        let mut probe = Probe {
            nearest: None,
            margin: f64::INFINITY,
            self_margin: f64::INFINITY,
            hits: Vec::new(),
        };
        let mut nearest = f64::INFINITY;
        for (reach, bound, pair, i, other, rule) in pairs {
            let allowance = rule.allowance();
            let moving_pair = matches!(other, Other::Moving(_));
            let margin = if moving_pair {
                probe.self_margin
            } else {
                probe.margin
            };
            // Skip what cannot lower the margin, be a hit, or (for pairs kept apart) be nearer.
            let needed = reach < margin.max(0.0) || (rule == Rule::Apart && bound < nearest);
            if !needed {
                continue;
            }
            let a = &moving[i];
            let Some(distance) = self.measure(a, other, pair.1, &moving, &standing) else {
                continue;
            };
            let (left, hit) = match rule {
                Rule::Apart => (distance, distance <= 0.0),
                Rule::Rests(depth) => (distance + depth, distance < -depth),
                Rule::Press(_) if distance >= 0.0 => (distance, false),
                Rule::Press(_) => {
                    let slide = match other {
                        Other::Block(j) => slide(a, &standing[j], presses, &mut pressing),
                        _ => 0.0,
                    };
                    (
                        (distance + allowance).min(PRESS_SLIDE - slide),
                        slide > PRESS_SLIDE,
                    )
                }
            };
            if moving_pair {
                probe.self_margin = probe.self_margin.min(left);
            } else {
                probe.margin = probe.margin.min(left);
            }
            if hit || (rule == Rule::Apart && distance < nearest) {
                let between = (self.name(pair.0, blocks), self.name(pair.1, blocks));
                if hit {
                    let against = match pair.1 {
                        Thing::Table => Against::Table,
                        Thing::Obstacle(_) => Against::Obstacle,
                        Thing::Block(_) => Against::Block,
                        _ => Against::Arm,
                    };
                    probe.hits.push(Contact {
                        depth: -distance,
                        between: between.clone(),
                        against,
                    });
                }
                if rule == Rule::Apart && distance < nearest {
                    nearest = distance;
                    probe.nearest = Some(Nearest { distance, between });
                }
            }
        }
        probe.hits.sort_by(|x, y| y.depth.total_cmp(&x.depth));
        // Presses not seen pressing now have ended.
        *presses = pressing;
        probe
    }

    /// The signed distance from the moving part `a` to the other member of its pair (none
    /// for a pair that names nothing measurable).
    fn measure(
        &self,
        a: &Placed,
        other: Other,
        thing: Thing,
        moving: &[Placed],
        standing: &[Placed],
    ) -> Option<f64> {
        Some(match (other, thing) {
            (Other::Moving(j), _) => a.distance_to(&moving[j]),
            (Other::Block(j), _) => a.distance_to(&standing[j]),
            // The table is the half-space below its top: exact from the lowest point.
            (Other::World, Thing::Table) => a.bottom() - self.table.unwrap_or(0.0),
            (Other::World, Thing::Obstacle(j)) => {
                let o = &self.obstacles[j];
                let (pose, shape) = a.parry();
                signed_distance(&pose, shape.as_ref(), &o.pose, &o.cuboid)
            }
            (Other::World, _) => return None,
        })
    }

    /// Every pair that could touch, with a lower bound on its distance: `(bound, pair, the
    /// moving part, the other moving part or block)`.
    fn pairs(&self, moving: &[Placed], standing: &[Placed]) -> Vec<(f64, Pair, usize, Other)> {
        let model = self.robot.collision();
        let mut pairs: Vec<(f64, Pair, usize, Other)> = Vec::new();
        for (i, m) in moving.iter().enumerate() {
            // Parts fixed to the base stand on the table; an obstacle or block can still be
            // put where they are.
            let fixed = matches!(m.thing, Thing::Link(k) if model.links[k].frame == 0);
            if let Some(z) = self.table.filter(|_| !fixed) {
                pairs.push((
                    m.bounds.lo.z - z,
                    Pair(m.thing, Thing::Table),
                    i,
                    Other::World,
                ));
            }
            for (k, o) in self.obstacles.iter().enumerate() {
                let bound = m.bounds.gap(&o.bounds);
                pairs.push((bound, Pair(m.thing, Thing::Obstacle(k)), i, Other::World));
            }
            for (k, b) in standing.iter().enumerate() {
                let bound = m.bounds.gap(&b.bounds);
                pairs.push((bound, Pair(m.thing, b.thing), i, Other::Block(k)));
            }
        }
        for (i, a) in moving.iter().enumerate() {
            for (j, b) in moving.iter().enumerate().skip(i + 1) {
                if self.may_touch(a.thing, b.thing) {
                    let bound = a.bounds.gap(&b.bounds);
                    // The part further out along the arm is the one that hits.
                    pairs.push((bound, Pair(b.thing, a.thing), j, Other::Moving(i)));
                }
            }
        }
        pairs
    }

    fn name(&self, thing: Thing, blocks: &[BlockState]) -> String {
        match thing {
            Thing::Link(k) => self.robot.collision().links[k].name.to_string(),
            Thing::Tool => "tool".to_string(),
            Thing::Held(k) | Thing::Block(k) => blocks
                .get(k)
                .map_or_else(|| "block".to_string(), |b| format!("block `{}`", b.name)),
            Thing::Table => "table".to_string(),
            Thing::Obstacle(k) => format!("obstacle `{}`", self.obstacles[k].name),
        }
    }
}

/// How far the cup has slid across `block`'s face since its press began, perpendicular to
/// its own axis, mm; records the press in `now` (begun here when `before` has none).
fn slide(cup: &Placed, block: &Placed, before: &Presses, now: &mut Presses) -> f64 {
    let (Thing::Block(k), Geometry::Capsule { a, b, radius }, Geometry::Cuboid { frame, .. }) =
        (block.thing, &cup.geometry, &block.geometry)
    else {
        return 0.0;
    };
    let Some(axis) = (b - a).try_normalize(1e-12) else {
        return 0.0;
    };
    let tip = frame.inverse_transform_point(&Point3::from(b + axis * *radius));
    let start = before
        .started
        .iter()
        .find(|(j, _)| *j == k)
        .map_or(tip.coords, |(_, start)| *start);
    let moved = tip.coords - start;
    let along = frame.inverse_transform_vector(&axis);
    let slide = (moved - along * moved.dot(&along)).norm();
    // A slide is reported once, where it passes the allowance: from there on the press is
    // measured afresh (lifting the cup off afterwards is no second collision).
    now.started.push((
        k,
        if slide > PRESS_SLIDE {
            tip.coords
        } else {
            start
        },
    ));
    slide
}

/// The second member of a pair, for measuring.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Other {
    /// Another moving part, by index.
    Moving(usize),
    /// A standing block, by index.
    Block(usize),
    /// The table or an obstacle: named by the pair.
    World,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::mission::{Obstacle, Scene};
    use crate::source::{FileId, Span};
    use nalgebra::Vector3;
    use std::f64::consts::PI;

    fn span() -> Span {
        Span::new(FileId(0), 0, 0)
    }

    fn world() -> Collider {
        let scene = Scene {
            table: Some((0.0, span())),
            ..Scene::default()
        };
        Collider::new(&Robot::zju1(), &scene)
    }

    fn cube(name: &str, x: f64, y: f64, z: f64) -> BlockState {
        BlockState {
            name: name.to_string(),
            pose: Isometry3::translation(x, y, z),
            size: Vector3::new(30.0, 30.0, 30.0),
        }
    }

    /// A pose with the cup pointing straight down, 120 mm above the table, and its tip.
    fn down() -> (Joints, Vector3<f64>) {
        let robot = Robot::zju1();
        let pose = crate::geometry::pose_from_xyz_euler([300.0, 0.0, 120.0], [PI, 0.0, 0.0]);
        let q = robot.ik_nearest(&pose, &Joints::zeros()).map(|s| s.joints);
        assert!(q.is_ok(), "{q:?}");
        let q = q.unwrap_or_default();
        (q, robot.fk(&q).translation.vector)
    }

    #[test]
    fn a_carried_block_resting_on_the_table_is_no_hit_but_one_sinking_is() {
        let w = world();
        let q = Joints::from([0.0, 0.5, 1.0, 0.5, 0.0, 0.0]);
        let tool = Isometry3::identity();
        for (z, hit) in [(0.0, false), (0.4, false), (-0.4, false), (-2.0, true)] {
            let probe = w.probe(&q, &tool, &[cube("b", 300.0, 0.0, z)], Some(0));
            assert_eq!(!probe.hits.is_empty(), hit, "{z}: {probe:?}");
            // Resting is not clearance: the nearest pair is one of the arm's own.
            assert!(
                probe
                    .nearest
                    .as_ref()
                    .is_some_and(|n| !n.between.0.contains("block"))
            );
            if hit {
                assert!((probe.hits[0].depth - 2.0).abs() < 1e-6, "{probe:?}");
            } else {
                // The margin to a hit is the tolerance left.
                assert!(
                    (probe.margin - (z + RESTING_TOLERANCE)).abs() < 1e-6,
                    "{probe:?}"
                );
            }
        }
    }

    #[test]
    fn a_link_through_an_obstacle_is_a_hit_with_its_depth() {
        let robot = Robot::zju1();
        let q = Joints::from([0.0, 0.5, 1.0, 0.5, 0.0, 0.0]);
        let tip = robot.fk(&q).translation.vector;
        // A 20 mm cube around the tip: the cup (radius 10) is inside it.
        let scene = Scene {
            obstacles: vec![Obstacle {
                name: "cube".to_string(),
                centre: tip,
                size: Vector3::new(20.0, 20.0, 20.0),
                span: span(),
            }],
            ..Scene::default()
        };
        let probe = Collider::new(&robot, &scene).probe(&q, &Isometry3::identity(), &[], None);
        assert!(
            probe
                .hits
                .iter()
                .any(|h| h.between == ("suction cup".into(), "obstacle `cube`".into())),
            "{probe:?}"
        );
        assert!(probe.nearest.as_ref().is_some_and(|n| n.distance < 0.0));
    }

    #[test]
    fn the_cup_may_press_onto_a_standing_block_but_not_through_it() {
        let w = world();
        let (q, tip) = down();
        let tool = Isometry3::identity();
        let robot = Robot::zju1();
        let press = robot.suction().max_gap;
        // The block's top at the tip, then 1 mm short of the cup's limit, then past it.
        for (sink, hit) in [(0.0, false), (press - 1.0, false), (press + 3.0, true)] {
            let top = tip.z + sink;
            let block = cube("b", tip.x, tip.y, top - 30.0);
            let probe = w.probe(&q, &tool, &[block], None);
            assert_eq!(!probe.hits.is_empty(), hit, "{sink}: {probe:?}");
            // The cup on the block is contact by design, not clearance; through it, a hit.
            let nearest = probe.nearest.as_ref().map(|n| n.between.clone());
            let cup_on_block = ("suction cup".to_string(), "block `b`".to_string());
            assert_eq!(
                nearest.is_some_and(|pair| pair == cup_on_block),
                hit,
                "{probe:?}"
            );
        }
    }

    #[test]
    fn the_cup_beside_a_block_or_tilted_onto_it_is_a_hit() {
        let w = world();
        let (q, tip) = down();
        let tool = Isometry3::identity();
        // Pressed 3 mm into a block whose edge is under the tip: half the cup is over the side.
        let beside = cube("b", tip.x + 20.0, tip.y, tip.z + 3.0 - 30.0);
        assert!(!w.probe(&q, &tool, &[beside], None).hits.is_empty());
        // A block turned on its side is not pressed from above.
        let tilted = BlockState {
            pose: Isometry3::from_parts(
                nalgebra::Translation3::new(tip.x, tip.y, tip.z + 3.0 - 15.0),
                nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.5, 0.0),
            ) * Isometry3::translation(0.0, 0.0, -15.0),
            ..cube("b", 0.0, 0.0, 0.0)
        };
        assert!(!w.probe(&q, &tool, &[tilted], None).hits.is_empty());
    }

    #[test]
    fn a_press_that_slides_across_the_face_is_a_hit() {
        let w = world();
        let (q, tip) = down();
        let tool = Isometry3::identity();
        // A wide block, its top 3 mm above the tip: the cup is pressed 3 mm into it.
        let wide = |dx: f64| BlockState {
            name: "b".to_string(),
            pose: Isometry3::translation(tip.x + dx, tip.y, tip.z + 3.0 - 30.0),
            size: Vector3::new(100.0, 100.0, 30.0),
        };
        let mut presses = Presses::default();
        // Moving the block under the cup is the cup moving across it: a straight press first,
        // then half the allowed slide, then past it.
        for (dx, hit) in [(0.0, false), (-0.5 * PRESS_SLIDE, false), (-2.0, true)] {
            let probe = w.probe_pressing(&q, &tool, &[wide(dx)], None, &mut presses);
            assert_eq!(!probe.hits.is_empty(), hit, "{dx}: {probe:?}");
            if hit {
                assert!((probe.hits[0].depth - 3.0).abs() < 1e-6, "{probe:?}");
            } else {
                // The margin is the slide left, less than the depth left.
                let left = PRESS_SLIDE + dx;
                assert!((probe.margin - left).abs() < 1e-6, "{probe:?}");
            }
        }
        // Lifted off, the press is over; a new one starts afresh wherever it is.
        let above = BlockState {
            pose: Isometry3::translation(tip.x, tip.y, tip.z - 40.0),
            ..wide(0.0)
        };
        assert!(
            w.probe_pressing(&q, &tool, &[above], None, &mut presses)
                .hits
                .is_empty()
        );
        let probe = w.probe_pressing(&q, &tool, &[wide(-2.0)], None, &mut presses);
        assert!(probe.hits.is_empty(), "{probe:?}");
        // Without a record of where it began, every press is new (the simple probe).
        assert!(w.probe(&q, &tool, &[wide(-20.0)], None).hits.is_empty());
    }

    #[test]
    fn a_tool_folded_back_onto_the_wrist_is_a_hit() {
        let w = world();
        let q = Joints::from([0.0, 0.5, 1.0, 0.5, 0.0, 0.0]);
        // 70 mm back from the flange along the cup: through wrist 3.
        let back = Isometry3::translation(0.0, 0.0, -70.0);
        let probe = w.probe(&q, &back, &[], None);
        assert!(
            probe
                .hits
                .iter()
                .any(|h| h.between == ("tool".into(), "wrist 3".into())),
            "{probe:?}"
        );
        // Straight out, it is clear of the arm.
        let out = Isometry3::translation(0.0, 0.0, 70.0);
        assert!(w.probe(&q, &out, &[], None).hits.is_empty());
    }

    #[test]
    fn a_tool_pointing_into_the_carried_block_is_a_hit() {
        let w = world();
        let robot = Robot::zju1();
        let q = Joints::from([0.0, 0.5, 1.0, 0.5, 0.0, 0.0]);
        let flange = robot.flange(&q);
        // A block hanging from the cup, its top face at the flange.
        let block = BlockState {
            name: "b".to_string(),
            pose: flange
                * Isometry3::from_parts(
                    nalgebra::Translation3::new(0.0, 0.0, 30.0),
                    nalgebra::UnitQuaternion::from_euler_angles(PI, 0.0, 0.0),
                ),
            size: Vector3::new(30.0, 30.0, 30.0),
        };
        let through = Isometry3::translation(0.0, 0.0, 60.0);
        let probe = w.probe(&q, &through, std::slice::from_ref(&block), Some(0));
        assert!(
            probe.hits.iter().any(|h| h.between.1 == "tool"),
            "{probe:?}"
        );
        // Sideways along the top face, it only lies on the block.
        let sideways = Isometry3::translation(60.0, 0.0, 0.0);
        let probe = w.probe(&q, &sideways, &[block], Some(0));
        assert!(
            !probe.hits.iter().any(|h| h.between.1 == "tool"),
            "{probe:?}"
        );
    }

    #[test]
    fn a_link_through_a_standing_block_is_a_hit() {
        let w = world();
        let robot = Robot::zju1();
        let (q, _) = down();
        // A block around the middle of the forearm.
        let frames = robot.link_frames(&q).frames;
        let mid = frames[3] * Point3::new(-85.0, 0.0, 0.0);
        let block = cube("b9", mid.x, mid.y, mid.z - 15.0);
        let probe = w.probe(&q, &Isometry3::identity(), &[block], None);
        assert!(
            probe
                .hits
                .iter()
                .any(|h| h.between == ("forearm".into(), "block `b9`".into())),
            "{probe:?}"
        );
    }
}
