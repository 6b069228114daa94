//! The robot model: DH table, joint limits and tool, validated once.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Isometry3, SVector, UnitQuaternion, Vector3};

use super::branch::Shoulder;

/// Number of joints of the arms this crate models.
pub const DOF: usize = 6;

/// A joint vector: radians, joint 1 first.
pub type Joints = SVector<f64, DOF>;

/// Joint values within this distance (rad) of a limit count as inside it, so that a solution
/// computed exactly on a limit is not rejected for rounding.
pub const LIMIT_TOLERANCE: f64 = 1e-9;

/// One row of a standard Denavit-Hartenberg table:
/// `T(i-1 -> i) = Rz(theta) * Tz(d) * Tx(a) * Rx(alpha)` with `theta = q + theta_offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhLink {
    /// Link length along the new x axis, mm.
    pub a: f64,
    /// Link twist about the new x axis, rad.
    pub alpha: f64,
    /// Link offset along the old z axis, mm.
    pub d: f64,
    /// The DH angle when the joint reads zero, rad.
    pub theta_offset: f64,
}

/// Position, velocity and acceleration limits of one joint (rad, rad/s, rad/s^2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lowest joint position.
    pub min: f64,
    /// Highest joint position.
    pub max: f64,
    /// Largest joint speed (absolute value).
    pub max_velocity: f64,
    /// Largest joint acceleration (absolute value).
    pub max_acceleration: f64,
}

impl JointLimits {
    /// Whether `q` lies within the position limits (within [`LIMIT_TOLERANCE`]).
    #[inline]
    pub fn contains(&self, q: f64) -> bool {
        q >= self.min - LIMIT_TOLERANCE && q <= self.max + LIMIT_TOLERANCE
    }

    /// How far `q` lies outside the position limits (0 inside), rad.
    #[inline]
    pub fn excess(&self, q: f64) -> f64 {
        (self.min - q).max(q - self.max).max(0.0)
    }

    /// The limit nearest to `q` (the one it exceeds, when outside).
    #[inline]
    pub fn nearest_limit(&self, q: f64) -> f64 {
        if q - self.min < self.max - q {
            self.min
        } else {
            self.max
        }
    }
}

/// The suction cup's capture rule: a block is picked up when the suction is switched on and
/// all three hold (as the course simulator models it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SuctionCup {
    /// Largest angle between the cup's axis and the block's suction axis, rad.
    pub max_tilt: f64,
    /// Largest horizontal distance from the cup to the block's suction centre, mm.
    pub max_offset: f64,
    /// Largest distance from the cup to the block's top surface, mm.
    pub max_gap: f64,
}

/// The kind of solid around part of the arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkKind {
    /// The segment from `a` to `b` swept by a ball of the radius: round ends.
    Capsule,
    /// A cylinder of the radius with flat ends at `a` and `b`: a column standing on the table.
    Cylinder,
}

/// A solid around part of the arm: the segment from `a` to `b` (mm, in DH frame `frame`),
/// thickened by `radius` into a capsule or a cylinder (`kind`).
///
/// The radii are data of the robot model, not facts of the code: measured numbers replace
/// the guessed ones in the one table that holds them (`src/robot/zju1.rs` for the ZJU-I).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkShape {
    /// What it is, for messages: `forearm`, `suction cup`.
    pub name: &'static str,
    /// The DH frame it moves with (0 is the base).
    pub frame: usize,
    /// One end of its axis, in that frame.
    pub a: [f64; 3],
    /// The other end.
    pub b: [f64; 3],
    /// Radius, mm: conservative, so the solid contains the part.
    pub radius: f64,
    /// Capsule or cylinder.
    pub kind: LinkKind,
}

/// The arm's shape for collision checks: link capsules, which pairs of them can touch (links
/// next to each other always do, at their joint, and are not listed), and which links a block
/// held by the cup touches by design.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CollisionModel {
    /// The link capsules.
    pub links: Vec<LinkShape>,
    /// Index pairs into `links` checked against each other.
    pub pairs: Vec<(usize, usize)>,
    /// Links a carried block is not checked against (the cup it hangs from).
    pub holds: Vec<usize>,
    /// Links the stick to a `tool` point is checked against (not the cup it starts at).
    pub tool_pairs: Vec<usize>,
    /// Radius of the stick from the flange to the tool point when a `tool` offset is set, mm.
    pub tool_radius: f64,
}

/// A robot model cannot be built from these parameters.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RobotError {
    /// The DH table does not have the UR-style structure the closed-form IK solves.
    #[error("joint {joint}: {parameter} must be {expected} for the closed-form inverse kinematics")]
    UnsupportedGeometry {
        /// 1-based joint number.
        joint: usize,
        /// The DH parameter at fault.
        parameter: &'static str,
        /// What the solver needs it to be.
        expected: &'static str,
    },
    /// A joint limit is empty, not finite, or spans two full turns or more.
    #[error("joint {joint}: {problem}")]
    BadLimits {
        /// 1-based joint number.
        joint: usize,
        /// What is wrong.
        problem: &'static str,
    },
    /// More than [`MAX_FULL_TURN_JOINTS`] joints span a full turn or more.
    #[error("{count} joints span a full turn or more; at most {MAX_FULL_TURN_JOINTS} may")]
    TooManyFullTurnJoints {
        /// How many do.
        count: usize,
    },
}

/// Signs and lengths of the kinematic structure, derived once from the DH table for the IK.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Structure {
    /// `sin(alpha_1)`, `sin(alpha_4)`, `sin(alpha_5)`: each ±1.
    pub(crate) s_alpha1: f64,
    pub(crate) s_alpha4: f64,
    pub(crate) s_alpha5: f64,
    /// Offset of the wrist plane from joint 1's axis along the parallel axes: `d2 + d3 + d4`.
    pub(crate) wrist_offset: f64,
    /// The shoulder label of the solution whose arm faces the wrist centre.
    pub(crate) facing: Shoulder,
}

/// A 6-DoF arm: the DH table, per-joint limits and the tool, the one source of truth for every
/// stage. Build the ZJU-I with [`Robot::zju1`]; change the tool or limits with
/// [`Robot::with_tool`] and [`Robot::with_limits`].
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    name: String,
    dh: [DhLink; DOF],
    limits: [JointLimits; DOF],
    tool: Isometry3<f64>,
    suction: SuctionCup,
    collision: CollisionModel,
    /// `Rx(alpha_i)` for each link, cached for forward kinematics.
    pub(crate) twist: [UnitQuaternion<f64>; DOF],
    /// `(cos alpha_i, sin alpha_i)` for each link, cached for inverse kinematics.
    pub(crate) alpha_cs: [(f64, f64); DOF],
    /// The tool is the flange itself (no transform to undo in the IK).
    pub(crate) tool_is_identity: bool,
    /// Per joint: the range reaches past ±π, so a joint value can have a copy a turn away.
    pub(crate) wraps: [bool; DOF],
    pub(crate) structure: Structure,
}

impl Robot {
    /// A robot from its DH table, limits and tool (the tool pose relative to frame 6).
    ///
    /// The closed-form IK needs the UR-style structure: `a1 = a4 = a5 = a6 = 0`,
    /// `alpha2 = alpha3 = alpha6 = 0`, `alpha1, alpha4, alpha5 = ±π/2`, `a2, a3 > 0`.
    pub fn new(
        name: impl Into<String>,
        dh: [DhLink; DOF],
        limits: [JointLimits; DOF],
        tool: Isometry3<f64>,
        suction: SuctionCup,
    ) -> Result<Robot, RobotError> {
        let structure = validate_structure(&dh)?;
        validate_limits(&limits)?;
        let name = name.into();
        let twist = dh.map(|l| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), l.alpha));
        let alpha_cs = dh.map(|l| (l.alpha.cos(), l.alpha.sin()));
        Ok(Robot {
            name,
            dh,
            limits,
            tool,
            suction,
            collision: CollisionModel::default(),
            twist,
            alpha_cs,
            tool_is_identity: tool == Isometry3::identity(),
            wraps: wrapping_joints(&limits),
            structure,
        })
    }

    /// The same robot with another tool (pose of the tool point relative to frame 6).
    #[must_use]
    pub fn with_tool(mut self, tool: Isometry3<f64>) -> Robot {
        self.tool = tool;
        self.tool_is_identity = tool == Isometry3::identity();
        self
    }

    /// The same robot with other joint limits.
    pub fn with_limits(self, limits: [JointLimits; DOF]) -> Result<Robot, RobotError> {
        validate_limits(&limits)?;
        Ok(Robot {
            limits,
            wraps: wrapping_joints(&limits),
            ..self
        })
    }

    /// The model's name, e.g. `ZJU-I`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The DH table, joint 1 first.
    pub fn dh(&self) -> &[DhLink; DOF] {
        &self.dh
    }

    /// The joint limits, joint 1 first.
    pub fn limits(&self) -> &[JointLimits; DOF] {
        &self.limits
    }

    /// An upper bound on the distance from the base frame to the flange in any pose: the sum
    /// of every link's length and offset, mm.
    pub fn span(&self) -> f64 {
        self.dh.iter().map(|l| l.a.abs() + l.d.abs()).sum()
    }

    /// The tool pose relative to frame 6.
    pub fn tool(&self) -> &Isometry3<f64> {
        &self.tool
    }

    /// The suction cup's capture rule.
    pub fn suction(&self) -> &SuctionCup {
        &self.suction
    }

    /// The arm's shape for collision checks (empty unless set with
    /// [`Robot::with_collision`]).
    pub fn collision(&self) -> &CollisionModel {
        &self.collision
    }

    /// The same robot with this collision model.
    #[must_use]
    pub fn with_collision(mut self, collision: CollisionModel) -> Robot {
        self.collision = collision;
        self
    }

    /// Whether every joint of `q` is within its position limits.
    pub fn within_limits(&self, q: &Joints) -> bool {
        self.limits
            .iter()
            .zip(q.iter())
            .all(|(l, &v)| l.contains(v))
    }

    /// The first joint outside its position limits: `(index 0-based, value, limit it exceeds)`.
    pub fn first_limit_violation(&self, q: &Joints) -> Option<(usize, f64, f64)> {
        self.limits
            .iter()
            .zip(q.iter())
            .enumerate()
            .find(|(_, (l, v))| !l.contains(**v))
            .map(|(i, (l, &v))| (i, v, l.nearest_limit(v)))
    }

    /// The time a joint needs at full speed to move by `dq`, the largest over all joints (s).
    /// This is the distance used to pick the IK solution nearest a joint state: it tracks the
    /// duration of a synchronized joint move, where summed joint distance does not.
    pub fn joint_move_time(&self, from: &Joints, to: &Joints) -> f64 {
        self.limits
            .iter()
            .zip(from.iter().zip(to.iter()))
            .map(|(l, (a, b))| (b - a).abs() / l.max_velocity)
            .fold(0.0, f64::max)
    }
}

/// Joints whose range reaches past ±π (within the limit tolerance): only they can hold a joint
/// value and its copy a turn away.
fn wrapping_joints(limits: &[JointLimits; DOF]) -> [bool; DOF] {
    let pi = std::f64::consts::PI;
    limits.map(|l| l.max + LIMIT_TOLERANCE >= pi || l.min - LIMIT_TOLERANCE < -pi)
}

fn close(value: f64, target: f64) -> bool {
    (value - target).abs() < 1e-12
}

fn validate_structure(dh: &[DhLink; DOF]) -> Result<Structure, RobotError> {
    let unsupported = |joint, parameter, expected| RobotError::UnsupportedGeometry {
        joint,
        parameter,
        expected,
    };
    for (i, link) in dh.iter().enumerate() {
        if ![link.a, link.alpha, link.d, link.theta_offset]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(unsupported(i + 1, "every parameter", "finite"));
        }
    }
    for &(i, name) in &[(0, "a"), (3, "a"), (4, "a"), (5, "a")] {
        if !close(dh[i].a, 0.0) {
            return Err(unsupported(i + 1, name, "0"));
        }
    }
    for &i in &[1, 2, 5] {
        if !close(dh[i].alpha, 0.0) {
            return Err(unsupported(i + 1, "alpha", "0"));
        }
    }
    let quarter = |i: usize| -> Result<f64, RobotError> {
        let alpha = dh[i].alpha;
        if close(alpha.abs(), FRAC_PI_2) {
            Ok(alpha.signum())
        } else {
            Err(unsupported(i + 1, "alpha", "+pi/2 or -pi/2"))
        }
    };
    let s_alpha1 = quarter(0)?;
    let wrist_offset = dh[1].d + dh[2].d + dh[3].d;
    // Facing its wrist centre, the upper arm sits at `d2` along z1, which points to the left of
    // the facing direction when sin(alpha1) = -1. With no upper-arm offset, the wrist plane's
    // offset decides.
    let side = -s_alpha1
        * if dh[1].d == 0.0 {
            wrist_offset
        } else {
            dh[1].d
        };
    let structure = Structure {
        s_alpha1,
        s_alpha4: quarter(3)?,
        s_alpha5: quarter(4)?,
        wrist_offset,
        facing: if side > 0.0 {
            Shoulder::Left
        } else {
            Shoulder::Right
        },
    };
    for &i in &[1, 2] {
        if dh[i].a <= 0.0 {
            return Err(unsupported(i + 1, "a", "positive"));
        }
    }
    Ok(structure)
}

/// How many joints may span a full turn or more: each doubles the wrapped copies of every IK
/// branch, and the solution set has a fixed capacity.
pub const MAX_FULL_TURN_JOINTS: usize = 2;

fn validate_limits(limits: &[JointLimits; DOF]) -> Result<(), RobotError> {
    let full_turn = limits
        .iter()
        .filter(|l| l.max - l.min >= std::f64::consts::TAU)
        .count();
    if full_turn > MAX_FULL_TURN_JOINTS {
        return Err(RobotError::TooManyFullTurnJoints { count: full_turn });
    }
    for (i, l) in limits.iter().enumerate() {
        let bad = |problem| RobotError::BadLimits {
            joint: i + 1,
            problem,
        };
        if ![l.min, l.max, l.max_velocity, l.max_acceleration]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(bad("every limit must be finite"));
        }
        if l.min >= l.max {
            return Err(bad("the position range is empty"));
        }
        if l.max - l.min >= 4.0 * std::f64::consts::PI {
            return Err(bad("the position range must be less than two full turns"));
        }
        if l.max_velocity <= 0.0 || l.max_acceleration <= 0.0 {
            return Err(bad("velocity and acceleration limits must be positive"));
        }
    }
    Ok(())
}
