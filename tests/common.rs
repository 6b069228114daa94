//! Helpers shared by the integration tests.

use std::process::{Command, Output};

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

/// Runs the `arm` binary with `args`.
pub(crate) fn arm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_arm"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("the arm binary runs")
}

/// The exit code of a finished `arm` run.
pub(crate) fn code(output: &Output) -> i32 {
    output.status.code().expect("arm exited normally")
}

/// stdout of a run parsed as one JSON value.
pub(crate) fn json(output: &Output) -> serde_json::Value {
    serde_json::from_slice(&output.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not one JSON value ({e}): {}",
            String::from_utf8_lossy(&output.stdout)
        )
    })
}
