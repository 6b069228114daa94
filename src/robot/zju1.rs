//! The ZJU-I desktop arm: the only place its numbers are written.
//!
//! Source: the course material summarised in `shared/reference/zju1.md` (standard DH, suction
//! cup tip as frame 6, limits as published for the course simulator).

use std::f64::consts::FRAC_PI_2;

use nalgebra::Isometry3;

use super::model::{DOF, DhLink, JointLimits, Robot, SuctionCup};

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
        match Robot::new("ZJU-I", DH, limits, Isometry3::identity(), SUCTION) {
            Ok(robot) => robot,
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
}
