//! Kinematics speed: forward kinematics, every IK solution of a pose, the nearest solution.
//!
//! The target: all solutions of a pose in at most 1 microsecond (median) on the 2-core
//! development machine. Figures are recorded in `docs/performance.md`.

// A benchmark that cannot set up should stop loudly.
#![allow(clippy::expect_used, clippy::format_push_string)]

use std::hint::black_box;

use armscript::robot::{Joints, Robot};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A fixed set of reachable poses with their joint vectors, drawn uniformly within the limits.
fn workload(robot: &Robot, count: usize) -> Vec<(Joints, nalgebra::Isometry3<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    (0..count)
        .map(|_| {
            let q = Joints::from_iterator(
                robot
                    .limits()
                    .iter()
                    .map(|l| rng.random_range(l.min..l.max)),
            );
            (q, robot.fk(&q))
        })
        .collect()
}

fn kinematics(c: &mut Criterion) {
    let robot = Robot::zju1();
    let cases = workload(&robot, 1024);
    let mut k = 0;
    let mut next = || {
        k = (k + 1) % cases.len();
        &cases[k]
    };
    c.bench_function("fk", |b| b.iter(|| robot.fk(black_box(&next().0))));
    c.bench_function("ik_all_solutions", |b| {
        b.iter(|| robot.ik(black_box(&next().1)).map(|s| s.len()));
    });
    c.bench_function("ik_nearest", |b| {
        b.iter(|| {
            let (q, pose) = next();
            robot
                .ik_nearest(black_box(pose), black_box(q))
                .map(|s| s.joints[0])
        });
    });
    c.bench_function("jacobian", |b| {
        b.iter(|| robot.jacobian(black_box(&next().0)));
    });
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
