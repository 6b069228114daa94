//! `arm check` speed: the lab task, and a generated 10,000-motion script (parse, elaborate,
//! resolve every target, check). Targets: well under 50 ms and under 1 s.

// A benchmark that cannot set up should stop loudly.
#![allow(clippy::expect_used, clippy::format_push_string)]

use std::hint::black_box;
use std::path::Path;

use armscript::check::check;
use armscript::lang::{MemoryLoader, load_source};
use armscript::robot::{Joints, Robot};
use armscript::state::ArmState;
use criterion::{Criterion, criterion_group, criterion_main};

mod generated;

use generated::generated_script;

fn run(robot: &Robot, loader: &MemoryLoader, path: &str, text: &str) -> usize {
    let loaded = load_source(Path::new(path), text, loader, robot);
    let start = ArmState::new(&loaded.mission.scene, Joints::zeros());
    let checked = check(&loaded.mission, robot, &start);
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
