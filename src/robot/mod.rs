//! The arm: its model (DH table, limits, tool) and exact kinematics on it.
//!
//! - [`Robot`] holds every number of the arm; [`Robot::zju1`] is the ZJU-I.
//! - Forward kinematics: [`Robot::fk`], [`Robot::link_frames`].
//! - Closed-form inverse kinematics: [`Robot::ik`] (every solution, with its [`Branch`]),
//!   [`Robot::ik_nearest`], [`Robot::ik_on_branch`].
//! - Differential kinematics: [`Robot::jacobian`], [`Robot::singularity_measure`],
//!   [`Robot::joint_velocities`].
//!
//! Everything here is pure: no I/O, no clocks, no allocation in the hot paths.

mod branch;
mod fk;
mod ik;
mod jacobian;
mod model;
mod zju1;

pub use branch::{Branch, Elbow, Shoulder, Singularities, Wrist};
pub use fk::LinkFrames;
pub use ik::{BranchMiss, IkError, IkReport, IkSolution, IkSolutions, MAX_SOLUTIONS, ReachFailure};
pub use jacobian::{DAMPING_THRESHOLD, DampedVelocities, MAX_DAMPING, Twist};
pub use model::{
    CollisionModel, DOF, DhLink, JointLimits, Joints, LIMIT_TOLERANCE, LinkShape,
    MAX_FULL_TURN_JOINTS, Robot, RobotError, SuctionCup,
};
