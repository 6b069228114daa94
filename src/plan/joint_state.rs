//! A joint motion's state at one time ([`JointState`]) and at the end of a motion that another
//! continues from ([`Boundary`]): the values every joint motion of the planner (S-curves, fly
//! pieces, lines) is sampled as and joined by.

use crate::robot::Joints;

/// Velocity and acceleration at one end of a motion: where it starts from or hands over.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Boundary {
    /// Joint velocities, rad/s.
    pub velocity: Joints,
    /// Joint accelerations, rad/s^2.
    pub acceleration: Joints,
}

impl Boundary {
    /// At rest.
    pub fn rest() -> Boundary {
        Boundary {
            velocity: Joints::zeros(),
            acceleration: Joints::zeros(),
        }
    }
}

/// Joint state and its derivatives at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointState {
    /// Position, rad.
    pub q: Joints,
    /// Velocity, rad/s.
    pub qd: Joints,
    /// Acceleration, rad/s^2.
    pub qdd: Joints,
    /// Jerk, rad/s^3.
    pub qddd: Joints,
}
