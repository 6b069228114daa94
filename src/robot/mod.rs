//! The arm: its model (DH table, limits, tool) and exact kinematics on it.
//!
//! - [`Robot`] holds every number of the arm; [`Robot::zju1`] is the ZJU-I.
//! - Forward kinematics: [`Robot::fk`], [`Robot::link_frames`].
//! - Closed-form inverse kinematics: [`Robot::ik`] (every solution, with its [`Branch`]),
//!   [`Robot::ik_nearest`], [`Robot::ik_on_branch`].
//! - Where the tool can be with one orientation, and the reachable pose nearest a target:
//!   [`Robot::reach_at`], [`Robot::reach_grid`], [`Robot::nearest_reachable`] (`reach.rs`).
//! - Differential kinematics: [`Robot::jacobian`], [`Robot::singularity_measure`],
//!   [`Robot::joint_velocities`]; which singularity a state is nearest,
//!   [`Robot::nearest_singularity`] (`singularity.rs`).
//!
//! Everything here is pure: no I/O, no clocks, no allocation in the hot paths.

mod branch;
mod fk;
mod ik;
mod jacobian;
mod model;
mod reach;
mod singularity;
mod zju1;

pub use branch::{Branch, Elbow, Shoulder, Singularities, Wrist};
pub use fk::LinkFrames;
pub use ik::{
    BranchMiss, IkError, IkReport, IkSolution, IkSolutions, MAX_SOLUTIONS, MAX_TARGET_DISTANCE_MM,
    ReachFailure, mm_text,
};
pub use jacobian::{DAMPING_THRESHOLD, DampedVelocities, MAX_DAMPING, Twist};
pub use model::{
    CollisionModel, DOF, DhLink, JointLimits, Joints, LIMIT_TOLERANCE, LinkKind, LinkShape,
    MAX_FULL_TURN_JOINTS, Robot, RobotError, SuctionCup,
};
pub use reach::{GridPlane, Nearest, Reach, ReachBall, Wanted};
pub use singularity::{Singularity, SingularityDistances};
