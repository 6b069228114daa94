//! The elaborated mission: every statement evaluated, procedures expanded, loops unrolled.
//! This is what the checker, the planner and the executor consume.

use nalgebra::{Isometry3, Vector3};

use crate::diagnostic::Site;
use crate::geometry::{Pose, top_of};
use crate::robot::{Branch, Joints};
use crate::source::Span;

/// A whole task: the instructions in execution order and the scene they act in.
#[derive(Clone, Debug, Default)]
pub struct Mission {
    /// What the arm does, in order.
    pub instructions: Vec<Instruction>,
    /// The world: table, obstacles, blocks, expectations.
    pub scene: Scene,
}

impl Mission {
    /// The number of motions (moves and `home`).
    pub fn motion_count(&self) -> usize {
        self.instructions
            .iter()
            .filter(|i| matches!(i.kind, InstructionKind::Move(_)))
            .count()
    }
}

/// One instruction, with the statement it came from and the calls it was expanded through.
#[derive(Clone, Debug, PartialEq)]
pub struct Instruction {
    /// What to do.
    pub kind: InstructionKind,
    /// The statement's span.
    pub span: Span,
    /// The procedure calls and loop passes it came through, outermost first.
    pub calls: Vec<Site>,
}

/// The instruction kinds.
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)] // most instructions are motions; boxing them saves nothing
pub enum InstructionKind {
    /// A motion.
    Move(Move),
    /// Switch the suction on (`true`) or off.
    Suction(bool),
    /// Hold still, seconds.
    Wait(f64),
    /// Print a text when reached.
    Log(String),
}

/// Joint-space or straight-line motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MoveKind {
    /// `moveJ` (and `home`).
    Joint,
    /// `moveL`.
    Linear,
}

/// Where a motion goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// A tool pose (solved by IK when checked).
    Pose(Pose),
    /// A joint state.
    Joints(Joints),
}

/// A target with the span of the expression that gave it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Waypoint {
    /// The point.
    pub target: Target,
    /// Where it was written.
    pub span: Span,
}

/// How fast a motion may go: fractions of the arm's limits, optional absolute caps, and the
/// Cartesian limits of lines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Fraction of each joint's velocity limit.
    pub joint_speed: f64,
    /// Absolute cap on every joint's speed, rad/s.
    pub joint_speed_cap: Option<f64>,
    /// Fraction of each joint's acceleration limit.
    pub joint_accel: f64,
    /// Absolute cap on every joint's acceleration, rad/s^2.
    pub joint_accel_cap: Option<f64>,
    /// Joint jerk limit, rad/s^3.
    pub joint_jerk: f64,
    /// Tool speed along a line, mm/s.
    pub linear_speed: f64,
    /// Tool acceleration along a line, mm/s^2.
    pub linear_accel: f64,
}

impl Default for Limits {
    /// Full joint limits, jerk 2500 deg/s^3, lines at 100 mm/s and 500 mm/s^2.
    fn default() -> Limits {
        Limits {
            joint_speed: 1.0,
            joint_speed_cap: None,
            joint_accel: 1.0,
            joint_accel_cap: None,
            joint_jerk: DEFAULT_JOINT_JERK_DEG.to_radians(),
            linear_speed: DEFAULT_LINEAR_SPEED,
            linear_accel: DEFAULT_LINEAR_ACCEL,
        }
    }
}

/// Default joint jerk limit, deg/s^3: our choice, as the ZJU-I publishes none.
pub const DEFAULT_JOINT_JERK_DEG: f64 = 2500.0;
/// Default tool speed along a line, mm/s.
pub const DEFAULT_LINEAR_SPEED: f64 = 100.0;
/// Default tool acceleration along a line, mm/s^2.
pub const DEFAULT_LINEAR_ACCEL: f64 = 500.0;

/// A motion, fully evaluated.
#[derive(Clone, Debug, PartialEq)]
pub struct Move {
    /// Joint-space or line.
    pub kind: MoveKind,
    /// Where it goes.
    pub target: Waypoint,
    /// Points passed through on the way (moveJ only).
    pub via: Vec<Waypoint>,
    /// Speed and acceleration limits in effect.
    pub limits: Limits,
    /// Exact duration asked for with `in`, seconds.
    pub duration: Option<(f64, Span)>,
    /// IK branch asked for with `conf(...)`.
    pub conf: Option<(Branch, Span)>,
    /// `fly`: pass through the target without stopping (the keyword's span).
    pub fly: Option<Span>,
    /// Tool pose relative to the flange, from the `tool` setting.
    pub tool: Isometry3<f64>,
}

/// The world the mission runs in.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Height of the table surface, if declared.
    pub table: Option<(f64, Span)>,
    /// Fixed boxes the arm must not touch.
    pub obstacles: Vec<Obstacle>,
    /// Blocks the suction cup can carry.
    pub blocks: Vec<Block>,
    /// What must hold at the end of a run.
    pub expects: Vec<Expect>,
}

/// An axis-aligned box obstacle.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// Its name.
    pub name: String,
    /// Centre, base frame, mm.
    pub centre: Vector3<f64>,
    /// Full extents, mm.
    pub size: Vector3<f64>,
    /// The declaration.
    pub span: Span,
}

/// A block resting flat.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    /// Its name.
    pub name: String,
    /// Pose of the bottom-face centre (rotation about z only).
    pub pose: Pose,
    /// Full extents along its own x, y, z, mm.
    pub size: Vector3<f64>,
    /// The declaration.
    pub span: Span,
}

impl Block {
    /// The suction pose on the centre of the top face, cup pointing down, aligned with the
    /// block's yaw: `(x, y, z + height, 180 deg, 0, yaw)`.
    pub fn top(&self) -> Pose {
        top_of(&self.pose, self.size.z)
    }
}

/// Where an expectation wants a block.
#[derive(Clone, Debug, PartialEq)]
pub enum Place {
    /// Resting on top of another block (by index).
    On(usize),
    /// Bottom-face centre at a pose.
    At(Pose),
}

/// `expect BLOCK on OTHER` or `expect BLOCK at POSE`, with tolerances.
#[derive(Clone, Debug, PartialEq)]
pub struct Expect {
    /// The block (index into `Scene::blocks`).
    pub block: usize,
    /// Where it should end up.
    pub place: Place,
    /// Position tolerance, mm.
    pub tolerance_mm: f64,
    /// Yaw tolerance, rad.
    pub tolerance_rad: f64,
    /// The statement.
    pub span: Span,
}

/// How far from the base a scene may reach, mm (1 km): every coordinate and size of the table,
/// obstacles and blocks lies within it. A desktop arm's world is far smaller, and geometry
/// beyond it loses the precision the collision check needs.
pub const SCENE_EXTENT_MM: f64 = 1e6;

/// Default tolerances of `expect`: 3 mm and 3 deg.
pub const DEFAULT_EXPECT_TOLERANCE_MM: f64 = 3.0;
/// See [`DEFAULT_EXPECT_TOLERANCE_MM`].
pub const DEFAULT_EXPECT_TOLERANCE_DEG: f64 = 3.0;
