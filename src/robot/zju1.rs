//! The ZJU-I desktop arm: the only place its numbers are written.
//!
//! Source: the course material summarised in `shared/reference/zju1.md` (standard DH, suction
//! cup tip as frame 6, limits as published for the course simulator).

use std::f64::consts::FRAC_PI_2;

use nalgebra::Isometry3;

use super::model::{
    CollisionModel, DOF, DhLink, JointLimits, LinkKind, LinkShape, Robot, SuctionCup,
};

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

/// The arm's parts as solids, for collision checks.
///
/// **The radii are guesses.** The course material gives no link dimensions, so these are our
/// conservative estimates for a desktop arm of this size: each solid runs along the DH geometry
/// between joint axes and is a few millimetres wider than the servo housings it stands for.
/// Not modelled at all: the suction hose and the servo cables, which hang off the arm. With
/// measured numbers, change them here: this table is the only place they are written, and the
/// dense check, the simulator, the scene check and the 3D view all read it.
///
/// The last one, the suction cup, ends exactly at the tip.
#[rustfmt::skip]
const LINKS: [LinkShape; 8] = [
    // Fixed column holding joint 1, and the turret on it up to joint 2's axis: a cylinder with
    // a flat foot on the table (a capsule's round foot would leave a ring near the table where a
    // block could hide under it), up to the shoulder's axis so that the ring where the column
    // meets the shoulder is covered too. It stands on the table, so it is not checked against it.
    LinkShape { name: "base", frame: 0, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 230.0], radius: 50.0, kind: LinkKind::Cylinder },
    // Shoulder housing: along joint 2's axis from the column to the upper arm.
    LinkShape { name: "shoulder", frame: 1, a: [0.0, 0.0, 20.0], b: [0.0, 0.0, -54.0], radius: 38.0, kind: LinkKind::Capsule },
    // Upper arm: joint 2's axis to joint 3's (frame 2 origin), in its plane.
    LinkShape { name: "upper arm", frame: 2, a: [-185.0, 0.0, 0.0], b: [0.0, 0.0, 0.0], radius: 30.0, kind: LinkKind::Capsule },
    // Forearm: joint 3's axis to joint 4's.
    LinkShape { name: "forearm", frame: 3, a: [-170.0, 0.0, 0.0], b: [0.0, 0.0, 0.0], radius: 27.0, kind: LinkKind::Capsule },
    // Joint 4's housing: across from the forearm plane to the wrist plane.
    LinkShape { name: "wrist", frame: 3, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 77.0], radius: 27.0, kind: LinkKind::Capsule },
    // Joint 5's housing.
    LinkShape { name: "wrist 2", frame: 4, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 77.0], radius: 24.0, kind: LinkKind::Capsule },
    // Joint 6's housing, stopping short of the cup.
    LinkShape { name: "wrist 3", frame: 5, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 50.0], radius: 20.0, kind: LinkKind::Capsule },
    // The suction cup, its cap ending at the tip (85.5 mm from joint 6's housing base).
    LinkShape { name: "suction cup", frame: 5, a: [0.0, 0.0, 50.0], b: [0.0, 0.0, 75.5], radius: 10.0, kind: LinkKind::Capsule },
];

/// Link pairs checked against each other. Every other pair is left out for a reason that holds
/// in every pose (`tests/collision.rs` checks each over random poses):
///
/// - neighbours share a joint, and their solids overlap round it in every pose: base and
///   shoulder (joint 1), shoulder and upper arm (2), upper arm and forearm (3), wrist and
///   wrist 2 (joint 4), wrist 2 and wrist 3 (5); forearm and wrist, wrist 3 and
///   the cup are each one rigid part;
/// - base and upper arm overlap at joint 2 in every pose, and nowhere else can meet: joint 2's
///   range (±90 deg from upright) keeps the upper arm at or above the shoulder's height, on
///   top of the column;
/// - wrist and wrist 3 can never touch: only joint 5 changes their distance (joint 4 turns
///   wrist 3 about the wrist's own axis), and over its whole range they stay 16 mm or more
///   apart;
/// - wrist 2 and the cup can never touch: joint 5 turns the cup about wrist 2's own axis,
///   which keeps their distance fixed, 16 mm or more;
/// - forearm and wrist 2: the joint-4 housing keeps them 10 mm or more apart.
#[rustfmt::skip]
const SELF_PAIRS: [(usize, usize); 17] = [
    (0, 3), (0, 4), (0, 5), (0, 6), (0, 7),
    (1, 3), (1, 4), (1, 5), (1, 6), (1, 7),
    (2, 4), (2, 5), (2, 6), (2, 7),
    (3, 6), (3, 7),
    (4, 7),
];

/// Links the tool stick is checked against: every one but the cup, whose tip the stick starts
/// at. A long tool folded back reaches wrist 2 and wrist 3 (and a carried block, checked by
/// the collision rules).
const TOOL_PAIRS: [usize; 7] = [0, 1, 2, 3, 4, 5, 6];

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
            tool_pairs: TOOL_PAIRS.to_vec(),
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
