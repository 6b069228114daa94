//! Helpers shared by the integration tests.

use armscript::robot::{Joints, Robot};
use nalgebra::Isometry3;
use rand::RngExt;

/// A joint vector drawn uniformly within the robot's position limits.
pub(crate) fn random_joints(robot: &Robot, rng: &mut impl rand::Rng) -> Joints {
    Joints::from_iterator(
        robot
            .limits()
            .iter()
            .map(|l| rng.random_range(l.min..l.max)),
    )
}

/// Distance between two poses: translation in mm and rotation angle in rad, both computed
/// without `acos` so that tiny errors are not lost to rounding.
pub(crate) fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let mm = (a.translation.vector - b.translation.vector).norm();
    let rel = a.rotation.inverse() * b.rotation;
    let rad = 2.0 * rel.imag().norm().atan2(rel.scalar().abs());
    (mm, rad)
}
