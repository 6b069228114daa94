//! Planning and the dense checks: the lab task, and generated missions of 1,000 and 10,000
//! motions (to show the cost grows linearly with the mission). Target: the lab task's plan and
//! dense check under 50 ms.

// A benchmark that cannot set up should stop loudly.
#![allow(clippy::expect_used, clippy::format_push_string)]

mod generated;

use std::hint::black_box;
use std::path::Path;

use armscript::check::check;
use armscript::lang::{Loaded, MemoryLoader, load_source};
use armscript::pipeline;
use armscript::plan::plan;
use armscript::robot::{Joints, Robot};
use armscript::state::ArmState;
use armscript::verify::verify;
use criterion::{Criterion, criterion_group, criterion_main};
use generated::generated_script;

fn loaded(robot: &Robot, path: &str, text: &str) -> Loaded {
    let scene = std::fs::read_to_string("scripts/lab5_scene.arm").expect("the lab scene");
    let loader = MemoryLoader::new().with("scripts/lab5_scene.arm", scene);
    let loaded = load_source(Path::new(path), text, &loader, robot);
    assert!(loaded.diagnostics.is_empty(), "{:?}", loaded.diagnostics);
    loaded
}

fn benches(c: &mut Criterion) {
    let robot = Robot::zju1();
    let stack = std::fs::read_to_string("scripts/lab5_stack.arm").expect("the lab task");
    let lab = loaded(&robot, "scripts/lab5_stack.arm", &stack);
    let start = ArmState::new(&lab.mission.scene, Joints::zeros());
    assert!(pipeline::run(&lab.mission, &robot, &start).ok());

    let checked = check(&lab.mission, &robot, &start);
    let steps = checked.complete_steps().expect("the lab task checks");
    c.bench_function("plan_lab5_stack", |b| {
        b.iter(|| plan(black_box(&lab.mission), &steps, &robot, &start).expect("plans"));
    });
    let trajectory = plan(&lab.mission, &steps, &robot, &start).expect("plans");
    c.bench_function("verify_lab5_stack", |b| {
        b.iter(|| verify(black_box(&trajectory), &lab.mission, &robot, &start));
    });
    // What `arm check` does after parsing: static checks, plan, dense checks.
    c.bench_function("check_plan_verify_lab5_stack", |b| {
        b.iter(|| pipeline::run(black_box(&lab.mission), &robot, &start));
    });

    // A fly chain of four joint moves: the passing velocities' search is most of its cost.
    let chain = loaded(
        &robot,
        "fly.arm",
        "moveJ j(0, 0, 0, 0, 0, 0)\nmoveJ j(40, 20, -30, 10, 20, 0) fly\n\
         moveJ j(90, 40, -60, 30, 10, 20) fly\nmoveJ j(120, 10, -20, 60, 40, 10) fly\n\
         moveJ j(60, -20, 10, 20, 0, 0)\n",
    );
    let chain_start = ArmState::new(&chain.mission.scene, Joints::zeros());
    let checked = check(&chain.mission, &robot, &chain_start);
    let chain_steps = checked.complete_steps().expect("the chain checks");
    c.bench_function("plan_fly_chain_of_four", |b| {
        b.iter(|| {
            plan(
                black_box(&chain.mission),
                &chain_steps,
                &robot,
                &chain_start,
            )
            .expect("plans")
        });
    });

    let mut group = c.benchmark_group("check_plan_verify_generated");
    group.sample_size(10);
    for n in [1_000, 10_000] {
        let big = loaded(&robot, "big.arm", &generated_script(n));
        let start = ArmState::new(&big.mission.scene, Joints::zeros());
        let outcome = pipeline::run(&big.mission, &robot, &start);
        assert!(outcome.ok(), "{:?}", outcome.diagnostics);
        group.bench_function(format!("{n}_motions"), |b| {
            b.iter(|| pipeline::run(black_box(&big.mission), &robot, &start));
        });
    }
    group.finish();
}

criterion_group!(plan_benches, benches);
criterion_main!(plan_benches);
