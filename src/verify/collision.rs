//! Distances between the arm (link capsules, a tool stick, a carried block) and the table, the
//! scene's obstacles and itself.
//!
//! Capsule against capsule is the distance of their segments less the radii (parry3d's
//! closed-form segment query, far faster than its general GJK), and anything against the table
//! is its lowest point's height above it, exact for a half-space. Pairs with a box in them (the
//! carried block, obstacles) go to parry3d's general queries.
//!
//! Every shape gets a bounding sphere; a pair is only measured exactly when its lower bound
//! (centre distance minus radii) could beat the nearest pair found so far, so the minimum over
//! all pairs is exact while far pairs cost almost nothing.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::math::{Pose as PPose, Rotation, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::{Capsule, Cuboid, Segment, Shape};

use crate::geometry::Pose;
use crate::lang::mission::Scene;
use crate::robot::{DOF, Joints, Robot};

/// A carried block may sink this far into the table (mm) and still only rest on it.
pub const RESTING_TOLERANCE: f64 = 0.5;

/// What can be hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Thing {
    /// Link capsule `k` of the robot's collision model.
    Link(usize),
    /// The stick from the flange to a `tool` point.
    Tool,
    /// The block in the cup.
    Block,
    /// The table.
    Table,
    /// Scene obstacle `k`.
    Obstacle(usize),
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
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Probe {
    /// The nearest counted pair (the carried block resting on the table does not count).
    pub nearest: Option<Nearest>,
    /// Pairs in contact or overlapping: `(depth mm, between)`.
    pub hits: Vec<(f64, (String, String))>,
}

/// The block in the cup, for probing.
#[derive(Clone, Debug, PartialEq)]
pub struct HeldBlock {
    /// Its name.
    pub name: String,
    /// Pose of its bottom-face centre.
    pub pose: Pose,
    /// Full extents, mm.
    pub size: Vector3<f64>,
}

/// The fixed world and the arm's shapes, ready for probing.
pub struct World {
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
    centre: Vector3<f64>,
    radius: f64,
}

/// The shape of a moving part, placed in the world.
enum Geometry {
    /// A segment swept by a sphere: links and the tool stick.
    Capsule {
        a: Vector3<f64>,
        b: Vector3<f64>,
        radius: f64,
    },
    /// A box: the carried block.
    Cuboid {
        pose: PPose,
        cuboid: Cuboid,
        /// Height of its lowest corner.
        bottom: f64,
    },
}

/// A moving part with its bounding sphere.
struct Placed {
    thing: Thing,
    geometry: Geometry,
    centre: Vector3<f64>,
    radius: f64,
}

fn to_parry(p: &Isometry3<f64>) -> PPose {
    let t = p.translation.vector;
    let q = p.rotation.coords;
    PPose::from_parts(
        Vector::new(t.x, t.y, t.z),
        Rotation::from_xyzw(q.x, q.y, q.z, q.w),
    )
}

fn to_vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

impl Placed {
    fn capsule(thing: Thing, a: Vector3<f64>, b: Vector3<f64>, radius: f64) -> Placed {
        Placed {
            thing,
            centre: (a + b) / 2.0,
            radius: (a - b).norm() / 2.0 + radius,
            geometry: Geometry::Capsule { a, b, radius },
        }
    }

    /// Height of the lowest point.
    fn bottom(&self) -> f64 {
        match &self.geometry {
            Geometry::Capsule { a, b, radius } => a.z.min(b.z) - radius,
            Geometry::Cuboid { bottom, .. } => *bottom,
        }
    }

    /// The part as a parry shape with its pose.
    fn parry(&self) -> (PPose, Box<dyn Shape>) {
        match &self.geometry {
            Geometry::Capsule { a, b, radius } => (
                PPose::IDENTITY,
                Box::new(Capsule::new(to_vector(a), to_vector(b), *radius)),
            ),
            Geometry::Cuboid { pose, cuboid, .. } => (*pose, Box::new(*cuboid)),
        }
    }

    /// Signed distance to another moving part.
    fn distance_to(&self, other: &Placed) -> f64 {
        if let (
            Geometry::Capsule { a, b, radius },
            Geometry::Capsule {
                a: c,
                b: d,
                radius: r,
            },
        ) = (&self.geometry, &other.geometry)
        {
            let one = Segment::new(to_vector(a), to_vector(b));
            let two = Segment::new(to_vector(c), to_vector(d));
            return query::details::distance_segment_segment(&PPose::IDENTITY, &one, &two)
                - radius
                - r;
        }
        let (p1, s1) = self.parry();
        let (p2, s2) = other.parry();
        signed_distance(&p1, s1.as_ref(), &p2, s2.as_ref())
    }
}

impl World {
    /// The world of a scene, for a robot with its collision model.
    pub fn new(robot: &Robot, scene: &Scene) -> World {
        let obstacles = scene
            .obstacles
            .iter()
            .map(|o| {
                let half = o.size / 2.0;
                Obstacle {
                    name: o.name.clone(),
                    pose: PPose::from_translation(to_vector(&o.centre)),
                    cuboid: Cuboid::new(to_vector(&half)),
                    centre: o.centre,
                    radius: half.norm(),
                }
            })
            .collect();
        World {
            robot: robot.clone(),
            table: scene.table.map(|(z, _)| z),
            obstacles,
        }
    }

    /// The moving parts at `q`.
    fn place(&self, q: &Joints, tool: &Isometry3<f64>, block: Option<&HeldBlock>) -> Vec<Placed> {
        let frames = self.robot.link_frames(q).frames;
        let model = self.robot.collision();
        let mut moving: Vec<Placed> = Vec::with_capacity(model.links.len() + 2);
        for (k, link) in model.links.iter().enumerate() {
            let frame = frames[link.frame.min(DOF)];
            let a = frame * Point3::from(link.a);
            let b = frame * Point3::from(link.b);
            moving.push(Placed::capsule(
                Thing::Link(k),
                a.coords,
                b.coords,
                link.radius,
            ));
        }
        let flange = frames[DOF];
        let reach = tool.translation.vector;
        if reach.norm() > 1e-9 && model.tool_radius > 0.0 {
            let tip = flange * Point3::from(reach);
            moving.push(Placed::capsule(
                Thing::Tool,
                flange.translation.vector,
                tip.coords,
                model.tool_radius,
            ));
        }
        if let Some(b) = block {
            let half = b.size / 2.0;
            let centre_pose = b.pose * Isometry3::translation(0.0, 0.0, half.z);
            let bottom = (0..8)
                .map(|i| {
                    let sign = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
                    let corner = Point3::new(sign(1) * half.x, sign(2) * half.y, sign(4) * half.z);
                    (centre_pose * corner).z
                })
                .fold(f64::INFINITY, f64::min);
            moving.push(Placed {
                thing: Thing::Block,
                geometry: Geometry::Cuboid {
                    pose: to_parry(&centre_pose),
                    cuboid: Cuboid::new(to_vector(&half)),
                    bottom,
                },
                centre: centre_pose.translation.vector,
                radius: half.norm(),
            });
        }
        moving
    }

    /// Probes the arm at `q` with `tool` (the `tool` setting) and an optional held block.
    pub fn probe(&self, q: &Joints, tool: &Isometry3<f64>, block: Option<&HeldBlock>) -> Probe {
        let model = self.robot.collision();
        let moving = self.place(q, tool, block);
        let mut pairs: Vec<(f64, Pair, usize, Option<usize>)> = Vec::new();
        for (i, m) in moving.iter().enumerate() {
            // Parts fixed to the base stand on the table.
            let fixed = matches!(m.thing, Thing::Link(k) if model.links[k].frame == 0);
            if fixed {
                continue;
            }
            if let Some(z) = self.table {
                pairs.push((
                    m.centre.z - m.radius - z,
                    Pair(m.thing, Thing::Table),
                    i,
                    None,
                ));
            }
            for (k, o) in self.obstacles.iter().enumerate() {
                let bound = (m.centre - o.centre).norm() - m.radius - o.radius;
                pairs.push((bound, Pair(m.thing, Thing::Obstacle(k)), i, None));
            }
        }
        for (i, a) in moving.iter().enumerate() {
            for (j, b) in moving.iter().enumerate().skip(i + 1) {
                if self.may_touch(a.thing, b.thing) {
                    let bound = (a.centre - b.centre).norm() - a.radius - b.radius;
                    pairs.push((bound, Pair(a.thing, b.thing), i, Some(j)));
                }
            }
        }
        pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut probe = Probe::default();
        let mut best = f64::INFINITY;
        for (bound, pair, i, j) in pairs {
            let resting = pair == Pair(Thing::Block, Thing::Table);
            if bound > best && !(resting && bound <= RESTING_TOLERANCE) && bound > 0.0 {
                continue;
            }
            let a = &moving[i];
            let distance = match (j, pair.1) {
                (Some(j), _) => a.distance_to(&moving[j]),
                // The table is the half-space below its top: exact from the lowest point.
                (None, Thing::Table) => a.bottom() - self.table.unwrap_or(0.0),
                (None, Thing::Obstacle(k)) => {
                    let o = &self.obstacles[k];
                    let (pose, shape) = a.parry();
                    signed_distance(&pose, shape.as_ref(), &o.pose, &o.cuboid)
                }
                _ => continue,
            };
            let between = (self.name(pair.0, block), self.name(pair.1, block));
            if resting {
                if distance < -RESTING_TOLERANCE {
                    probe.hits.push((-distance, between));
                }
                continue;
            }
            if distance <= 0.0 {
                probe.hits.push((-distance, between.clone()));
            }
            if distance < best {
                best = distance;
                probe.nearest = Some(Nearest { distance, between });
            }
        }
        probe
    }

    /// Whether two moving things are checked against each other.
    fn may_touch(&self, a: Thing, b: Thing) -> bool {
        let model = self.robot.collision();
        match (a, b) {
            (Thing::Link(i), Thing::Link(j)) => model.pairs.contains(&(i.min(j), i.max(j))),
            // The tool stick continues the cup: it meets what the cup can meet.
            (Thing::Link(i), Thing::Tool) | (Thing::Tool, Thing::Link(i)) => {
                let cup = model.links.len().saturating_sub(1);
                model.pairs.contains(&(i.min(cup), i.max(cup)))
            }
            (Thing::Link(i), Thing::Block) | (Thing::Block, Thing::Link(i)) => {
                !model.holds.contains(&i)
            }
            _ => false,
        }
    }

    fn name(&self, thing: Thing, block: Option<&HeldBlock>) -> String {
        match thing {
            Thing::Link(k) => self.robot.collision().links[k].name.to_string(),
            Thing::Tool => "tool".to_string(),
            Thing::Block => {
                block.map_or_else(|| "block".to_string(), |b| format!("block `{}`", b.name))
            }
            Thing::Table => "table".to_string(),
            Thing::Obstacle(k) => format!("`{}`", self.obstacles[k].name),
        }
    }
}

/// Distance between two shapes, negative (the penetration depth) when they overlap.
fn signed_distance(p1: &PPose, s1: &dyn Shape, p2: &PPose, s2: &dyn Shape) -> f64 {
    match query::distance(p1, s1, p2, s2) {
        Ok(d) if d.distance > 0.0 => d.distance,
        _ => match query::contact(p1, s1, p2, s2, 0.0) {
            Ok(Some(c)) => c.dist.min(0.0),
            _ => 0.0,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::mission::Scene;
    use crate::lang::source::{FileId, Span};

    fn world() -> World {
        let scene = Scene {
            table: Some((0.0, Span::new(FileId(0), 0, 0))),
            ..Scene::default()
        };
        World::new(&Robot::zju1(), &scene)
    }

    fn block_at(z: f64) -> HeldBlock {
        HeldBlock {
            name: "b".to_string(),
            pose: Isometry3::translation(300.0, 0.0, z),
            size: Vector3::new(30.0, 30.0, 30.0),
        }
    }

    #[test]
    fn a_block_resting_on_the_table_is_no_hit_but_one_sinking_is() {
        let w = world();
        let q = Joints::from([0.0, 0.5, 1.0, 0.5, 0.0, 0.0]);
        let tool = Isometry3::identity();
        assert!(w.probe(&q, &tool, Some(&block_at(0.0))).hits.is_empty());
        assert!(w.probe(&q, &tool, Some(&block_at(0.4))).hits.is_empty());
        let sunk = w.probe(&q, &tool, Some(&block_at(-2.0)));
        assert_eq!(sunk.hits.len(), 1, "{sunk:?}");
        assert!((sunk.hits[0].0 - 2.0).abs() < 1e-6, "{sunk:?}");
        // The block resting on the table is not the nearest thing; the arm's parts are.
        let rest = w.probe(&q, &tool, Some(&block_at(0.0)));
        assert!(
            rest.nearest
                .is_some_and(|n| n.distance > 1.0 && !n.between.0.contains("block"))
        );
    }

    #[test]
    fn a_link_through_an_obstacle_is_a_hit_with_its_depth() {
        use crate::lang::mission::Obstacle;
        let span = Span::new(FileId(0), 0, 0);
        let robot = Robot::zju1();
        let q = Joints::from([0.0, 0.5, 1.0, 0.5, 0.0, 0.0]);
        let tip = robot.fk(&q).translation.vector;
        // A 20 mm cube around the tip: the cup (radius 10) is inside it.
        let scene = Scene {
            obstacles: vec![Obstacle {
                name: "cube".to_string(),
                centre: tip,
                size: Vector3::new(20.0, 20.0, 20.0),
                span,
            }],
            ..Scene::default()
        };
        let probe = World::new(&robot, &scene).probe(&q, &Isometry3::identity(), None);
        assert!(
            probe
                .hits
                .iter()
                .any(|(_, (a, b))| a == "suction cup" && b == "`cube`"),
            "{probe:?}"
        );
        assert!(probe.nearest.is_some_and(|n| n.distance < 0.0));
    }
}
