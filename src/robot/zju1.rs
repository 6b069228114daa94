//! The ZJU-I desktop arm: the only place its numbers are written.
//!
//! Source: the course material summarised in `shared/reference/zju1.md` (standard DH, suction
//! cup tip as frame 6, limits as published for the course simulator).

use std::f64::consts::FRAC_PI_2;

use nalgebra::Isometry3;

use super::model::{CollisionModel, DOF, DhLink, JointLimits, LinkShape, Robot, SuctionCup};

/// Max joint speed of every ZJU-I joint, deg/s.
const MAX_SPEED_DEG: f64 = 100.0;
/// Max joint acceleration of every ZJU-I joint, deg/s^2.
const MAX_ACCEL_DEG: f64 = 500.0;

/// Standard DH table, mm and rad.
#[rustfmt::skip]
const DH: [DhLink; DOF] = [
    DhLink { a: 0.0, alpha: -FRAC_PI_2, d: 230.0, theta_offset: 0.0 },
    DhLink { a: 185.0, alpha: 0.0, d: -54.0, theta_offset: -FRAC_PI_2 },
    DhLink { a: 170.0, alpha: 0.0, d: 0.0, theta_offset: 0.0 },
    DhLink { a: 0.0, alpha: FRAC_PI_2, d: 77.0, theta_offset: FRAC_PI_2 },
    DhLink { a: 0.0, alpha: FRAC_PI_2, d: 77.0, theta_offset: FRAC_PI_2 },
    DhLink { a: 0.0, alpha: 0.0, d: 85.5, theta_offset: 0.0 },
];

/// The course simulator's capture rule: cup axis within 5 deg of the block's suction axis,
/// within 20 mm of its centre horizontally, at most 5 mm from its top surface.
const SUCTION: SuctionCup = SuctionCup {
    max_tilt: 5.0 * std::f64::consts::PI / 180.0,
    max_offset: 20.0,
    max_gap: 5.0,
};

/// The arm's parts as capsules, for collision checks. The course material gives no link
/// dimensions, so these are our conservative estimates for a desktop arm of this size: each
/// capsule runs along the DH geometry between joint axes and is a few millimetres wider than the
/// servo housings it stands for. The last one, the suction cup, ends exactly at the tip.
#[rustfmt::skip]
const LINKS: [LinkShape; 8] = [
    // Fixed column holding joint 1, from the table up to just below the shoulder (it stands on
    // the table, so it is not checked against it).
    LinkShape { name: "base", frame: 0, a: [0.0, 0.0, 50.0], b: [0.0, 0.0, 180.0], radius: 50.0 },
    // Shoulder housing: along joint 2's axis from the column to the upper arm.
    LinkShape { name: "shoulder", frame: 1, a: [0.0, 0.0, 20.0], b: [0.0, 0.0, -54.0], radius: 38.0 },
    // Upper arm: joint 2's axis to joint 3's (frame 2 origin), in its plane.
    LinkShape { name: "upper arm", frame: 2, a: [-185.0, 0.0, 0.0], b: [0.0, 0.0, 0.0], radius: 30.0 },
    // Forearm: joint 3's axis to joint 4's.
    LinkShape { name: "forearm", frame: 3, a: [-170.0, 0.0, 0.0], b: [0.0, 0.0, 0.0], radius: 27.0 },
    // Joint 4's housing: across from the forearm plane to the wrist plane.
    LinkShape { name: "wrist", frame: 3, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 77.0], radius: 27.0 },
    // Joint 5's housing.
    LinkShape { name: "wrist 2", frame: 4, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 77.0], radius: 24.0 },
    // Joint 6's housing, stopping short of the cup.
    LinkShape { name: "wrist 3", frame: 5, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 50.0], radius: 20.0 },
    // The suction cup, its cap ending at the tip (85.5 mm from joint 6's housing base).
    LinkShape { name: "suction cup", frame: 5, a: [0.0, 0.0, 50.0], b: [0.0, 0.0, 75.5], radius: 10.0 },
];

/// Link pairs checked against each other: every pair that can touch but need not. Left out are
/// neighbours in the chain and the pairs that overlap in every pose because a joint housing
/// joins them (base and upper arm, wrist and wrist 3, wrist 2 and the cup), and forearm and
/// wrist 2, which the joint-4 housing always keeps apart. `tests/collision.rs` checks all three
/// claims over random poses.
#[rustfmt::skip]
const SELF_PAIRS: [(usize, usize); 17] = [
    (0, 3), (0, 4), (0, 5), (0, 6), (0, 7),
    (1, 3), (1, 4), (1, 5), (1, 6), (1, 7),
    (2, 4), (2, 5), (2, 6), (2, 7),
    (3, 6), (3, 7),
    (4, 7),
];

/// Radius of a tool stick (pen, nozzle) from the flange to a `tool` point, mm.
const TOOL_RADIUS: f64 = 6.0;

/// Position limits, deg, joint 1 first.
const RANGE_DEG: [f64; DOF] = [200.0, 90.0, 120.0, 150.0, 150.0, 180.0];

impl Robot {
    /// The ZJU-I with its published limits and the suction-cup tip as the tool point.
    pub fn zju1() -> Robot {
        let limits = RANGE_DEG.map(|range| JointLimits {
            min: -range.to_radians(),
            max: range.to_radians(),
            max_velocity: MAX_SPEED_DEG.to_radians(),
            max_acceleration: MAX_ACCEL_DEG.to_radians(),
        });
        let collision = CollisionModel {
            links: LINKS.to_vec(),
            pairs: SELF_PAIRS.to_vec(),
            // A held block touches the cup and the housing above it.
            holds: vec![6, 7],
            tool_radius: TOOL_RADIUS,
        };
        match Robot::new("ZJU-I", DH, limits, Isometry3::identity(), SUCTION) {
            Ok(robot) => robot.with_collision(collision),
            // The table above is a constant that `zju1_model_is_valid` builds in every test run.
            Err(e) => unreachable!("the ZJU-I model is invalid: {e}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zju1_model_is_valid() {
        let robot = Robot::zju1();
        assert_eq!(robot.name(), "ZJU-I");
        assert!((robot.structure.wrist_offset - 23.0).abs() < 1e-12);
    }

    #[test]
    fn the_cup_capsule_ends_at_the_tip() {
        let cup = LINKS[LINKS.len() - 1];
        assert_eq!(cup.frame, DOF - 1);
        assert!((cup.b[2] + cup.radius - DH[DOF - 1].d).abs() < 1e-12);
    }
}
