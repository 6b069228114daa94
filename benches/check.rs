//! `arm check` speed: the lab task, and a generated 10,000-motion script (parse, elaborate,
//! resolve every target, check). Targets: well under 50 ms and under 1 s.

// A benchmark that cannot set up should stop loudly.
#![allow(clippy::expect_used, clippy::format_push_string)]

use std::hint::black_box;
use std::path::Path;

use armscript::check::check;
use armscript::lang::{MemoryLoader, load_source};
use armscript::robot::{Joints, Robot};
use criterion::{Criterion, criterion_group, criterion_main};

/// A script of `n` motions: joint moves and short lines around a ring of reachable poses,
/// the yaw stepping through -30..30 deg.
pub fn generated_script(n: usize) -> String {
    let mut text = String::from("table z 0mm\nspeed linear 80mm/s\nhome\n");
    for k in 1..n {
        let a = (k % 36) as f64 * 10.0;
        let (s, c) = a.to_radians().sin_cos();
        let (x, y) = (300.0 + 30.0 * c, 30.0 * s);
        let yaw = (k % 7) as f64 * 10.0 - 30.0;
        if k % 2 == 0 {
            text.push_str(&format!("moveJ p({x:.1}, {y:.1}, 180, 180, 0, {yaw})\n"));
        } else {
            text.push_str(&format!("moveL p({x:.1}, {y:.1}, 160, 180, 0, {yaw})\n"));
        }
    }
    text
}

fn run(robot: &Robot, loader: &MemoryLoader, path: &str, text: &str) -> usize {
    let loaded = load_source(Path::new(path), text, loader, robot);
    let checked = check(&loaded.mission, robot, &Joints::zeros());
    loaded.diagnostics.len() + checked.diagnostics.len()
}

fn benches(c: &mut Criterion) {
    let robot = Robot::zju1();
    let scene = std::fs::read_to_string("scripts/lab5_scene.arm").expect("the lab scene");
    let stack = std::fs::read_to_string("scripts/lab5_stack.arm").expect("the lab task");
    let loader = MemoryLoader::new().with("scripts/lab5_scene.arm", scene);
    assert_eq!(run(&robot, &loader, "scripts/lab5_stack.arm", &stack), 0);
    c.bench_function("check_lab5_stack", |b| {
        b.iter(|| run(&robot, &loader, "scripts/lab5_stack.arm", black_box(&stack)));
    });

    let big = generated_script(10_000);
    assert_eq!(
        run(&robot, &loader, "big.arm", &big),
        0,
        "the generated script checks clean"
    );
    let mut group = c.benchmark_group("check_generated");
    group.sample_size(20);
    group.bench_function("10000_motions", |b| {
        b.iter(|| run(&robot, &loader, "big.arm", black_box(&big)));
    });
    group.finish();
}

criterion_group!(check_benches, benches);
criterion_main!(check_benches);
