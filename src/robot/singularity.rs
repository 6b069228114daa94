//! Which of the arm's three singularities a joint state is nearest, as a value: the shoulder
//! (the wrist centre over the base axis), the elbow (stretched or folded flat) and the wrist
//! (joint 5 at ±90 deg, where joints 4 and 6 line up).
//!
//! [`Robot::singularity_measure`] says how far a state is from any singularity; this says
//! which one, from one measure per singularity ([`SingularityDistances`]), so that a report
//! can name it.

use std::fmt;

use nalgebra::Vector3;

use super::model::{Joints, Robot};

/// One of the arm's singularities.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Singularity {
    /// The wrist centre over joint 1's axis: the two shoulder solutions meet.
    Shoulder,
    /// The elbow stretched straight or folded flat: `up` and `down` meet.
    Elbow,
    /// Joint 5 where joints 4 and 6 turn about one axis: `noflip` and `flip` meet.
    Wrist,
}

impl fmt::Display for Singularity {
    /// `shoulder`, `elbow` or `wrist`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Singularity::Shoulder => "shoulder",
            Singularity::Elbow => "elbow",
            Singularity::Wrist => "wrist",
        })
    }
}

/// How far a joint state is from each singularity, each a sine between 0 (on it) and 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingularityDistances {
    /// The sine of the angle between the upper arm's plane and the line from the base axis to
    /// the wrist centre (0 with the wrist centre on the base axis, as far as the offset allows).
    pub shoulder: f64,
    /// `|sin|` of the elbow's DH angle (0 stretched or folded).
    pub elbow: f64,
    /// `|sin|` of joint 5's DH angle (0 with joints 4 and 6 aligned).
    pub wrist: f64,
}

impl SingularityDistances {
    /// The singularity with the smallest distance (the wrist first, then the elbow, on a tie).
    pub fn nearest(&self) -> Singularity {
        if self.wrist <= self.elbow && self.wrist <= self.shoulder {
            Singularity::Wrist
        } else if self.elbow <= self.shoulder {
            Singularity::Elbow
        } else {
            Singularity::Shoulder
        }
    }
}

impl Robot {
    /// How far `q` is from each of the singularities.
    pub fn singularity_distances(&self, q: &Joints) -> SingularityDistances {
        let dh = self.dh();
        let frames = self.link_frames(q).frames;
        let p5 = frames[5].translation.vector;
        let x1 = frames[1].rotation * Vector3::x();
        let r = p5.x.hypot(p5.y).max(1e-12);
        SingularityDistances {
            shoulder: (x1.x * p5.x + x1.y * p5.y).abs() / r,
            elbow: (q[2] + dh[2].theta_offset).sin().abs(),
            wrist: (q[4] + dh[4].theta_offset).sin().abs(),
        }
    }

    /// The singularity `q` is nearest.
    pub fn nearest_singularity(&self, q: &Joints) -> Singularity {
        self.singularity_distances(q).nearest()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_singularity_is_named_where_it_is() {
        let robot = Robot::zju1();
        let dh = robot.dh();
        // Joint 5 on its DH zero: the wrist.
        let mut q = Joints::from([0.3, 0.4, 0.9, 0.1, 0.0, 0.2]);
        q[4] = -dh[4].theta_offset;
        assert_eq!(robot.nearest_singularity(&q), Singularity::Wrist);
        // The elbow stretched straight, the wrist well bent.
        let mut q = Joints::from([0.3, 0.4, 0.0, 0.1, 0.8, 0.2]);
        q[2] = -dh[2].theta_offset;
        let d = robot.singularity_distances(&q);
        assert!(d.elbow < 1e-12, "{d:?}");
        assert_eq!(d.nearest(), Singularity::Elbow);
        assert_eq!(Singularity::Shoulder.to_string(), "shoulder");
    }
}
