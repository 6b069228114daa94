//! The link's figures (docs/performance.md): the lab task streamed in real time to the
//! simulated arm over pseudo-terminals, through the proxy pacing both directions to a baud
//! rate as a UART would, at 500 Hz over 1,000,000 baud and at 50 Hz over 115200; then the
//! highest rate each baud rate sustains (with `tests/fixtures/run_short.arm`, 4 s); then
//! `arm run --fast` of the lab task, in process.
//!
//! Host side: how late each setpoint was sent against its absolute deadline. Device side: how
//! late each setpoint was applied against its schedule, and the spread of the intervals
//! between applications. Frames lost and faults are counted: the targets are none.
//!
//! `cargo bench --bench link` (about two minutes); `-- quick` streams the short task instead
//! of the lab task.

// A benchmark that cannot set up should stop loudly.
#![allow(clippy::expect_used, clippy::print_stdout)]

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use armscript::clock::Clock;
use armscript::exec::connect::Connect;
use armscript::exec::drive::drive;
use armscript::exec::run::{Options, Run, run};
use armscript::exec::stream::{Setpoints, Streamer};
use armscript::lang::{Loaded, MemoryLoader, load_source};
use armscript::link::Link;
use armscript::link::port::Serial;
use armscript::link::proxy::{Proxy, ProxyConfig};
use armscript::pipeline::{self, Outcome};
use armscript::plan::trajectory::Trajectory;
use armscript::robot::{Joints, Robot};
use armscript::sim::{Config, Device, Running};
use armscript::state::ArmState;

fn script(path: &str) -> Loaded {
    let robot = Robot::zju1();
    let scene = std::fs::read_to_string("scripts/lab5_scene.arm").expect("the lab scene");
    let text = std::fs::read_to_string(path).expect("the script");
    let loader = MemoryLoader::new().with("scripts/lab5_scene.arm", scene);
    load_source(Path::new(path), &text, &loader, &robot)
}

fn checked(loaded: &Loaded) -> Outcome {
    let start = ArmState::new(&loaded.mission.scene, Joints::zeros());
    let outcome = pipeline::run(&loaded.mission, &Robot::zju1(), &start);
    assert!(outcome.ok(), "{:?}", outcome.diagnostics);
    outcome
}

/// `(p50, p99, max)` of `values`, ms.
fn spread(values: &mut [f64]) -> (f64, f64, f64) {
    if values.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    values.sort_by(f64::total_cmp);
    let at = |q: f64| values[((values.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.99), at(1.0))
}

struct Figures {
    setpoints: usize,
    applied: usize,
    lost: u64,
    damaged: u64,
    failure: Option<String>,
    host_late: (f64, f64, f64),
    device_late: (f64, f64, f64),
    device_interval: (f64, f64, f64),
    rate: f64,
}

/// Streams `trajectory` every `period` through a proxy paced to `baud`.
fn stream(trajectory: &Trajectory, loaded: &Loaded, period: Duration, baud: u32) -> Figures {
    let robot = Robot::zju1();
    let mut device = Device::new(
        &robot,
        &loaded.mission.scene,
        Joints::zeros(),
        Config::default(),
    );
    device.record_timing();
    let sim = Running::start(device, Clock::wall(), Box::new(|_| {})).expect("a pty");
    let proxy = Proxy::start(
        &sim.path,
        ProxyConfig {
            baud: Some(baud),
            faults: Vec::new(),
        },
    )
    .expect("the proxy");
    let mut port = Serial::open(&proxy.path, baud).expect("the proxy's pty");
    let clock = Clock::wall();
    let stop = AtomicBool::new(false);
    let mut link = Link::new();
    let info = drive(
        &mut Connect::new(&mut link),
        &mut port,
        &clock,
        &stop,
        &mut |_| {},
    )
    .expect("a session");
    let plan = Setpoints::new(trajectory, period);
    let started = Instant::now();
    let streamed = {
        let mut streamer = Streamer::new(&mut link, &plan, &info.welcome, 1.0);
        drive(&mut streamer, &mut port, &clock, &stop, &mut |_| {})
    };
    let elapsed = started.elapsed().as_secs_f64();
    drop(port);
    drop(proxy);
    let device = sim.stop().expect("the simulator");
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let mut host: Vec<f64> = streamed.send_lateness.iter().map(|d| ms(*d)).collect();
    let timing = device.timing();
    let mut late: Vec<f64> = timing
        .iter()
        .map(|(at, due)| ms(at.saturating_sub(*due)))
        .collect();
    let mut interval: Vec<f64> = timing
        .windows(2)
        .map(|w| (ms(w[1].0.saturating_sub(w[0].0)) - ms(period)).abs())
        .collect();
    Figures {
        setpoints: plan.setpoints.len(),
        applied: streamed.applied.len(),
        lost: link.lost + device.link().lost,
        damaged: link.damaged + device.link().damaged,
        failure: streamed.failure.map(|(f, _)| f.describe()),
        host_late: spread(&mut host),
        device_late: spread(&mut late),
        device_interval: spread(&mut interval),
        rate: streamed.applied.len() as f64 / elapsed,
    }
}

fn show(name: &str, f: &Figures) {
    let t = |x: (f64, f64, f64)| format!("{:.3} / {:.3} / {:.3}", x.0, x.1, x.2);
    println!("{name}");
    println!(
        "  {} of {} setpoints applied, sustained {:.1} Hz, {} frames lost, {} damaged, {}",
        f.applied,
        f.setpoints,
        f.rate,
        f.lost,
        f.damaged,
        f.failure.as_deref().unwrap_or("no fault")
    );
    println!(
        "  host send lateness     p50 / p99 / max ms: {}",
        t(f.host_late)
    );
    println!(
        "  device apply lateness  p50 / p99 / max ms: {}",
        t(f.device_late)
    );
    println!(
        "  device period jitter   p50 / p99 / max ms: {}",
        t(f.device_interval)
    );
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let lab = script("scripts/lab5_stack.arm");
    let short = script("tests/fixtures/run_short.arm");
    let (loaded, name) = if quick {
        (&short, "tests/fixtures/run_short.arm")
    } else {
        (&lab, "the lab task")
    };
    let outcome = checked(loaded);
    let trajectory = outcome.trajectory.as_ref().expect("a plan");
    println!(
        "{name}, {:.1} s, over pseudo-terminals paced to the baud rate\n",
        trajectory.duration()
    );
    for (name, period, baud) in [
        (
            "500 Hz at 1,000,000 baud",
            Duration::from_millis(2),
            1_000_000,
        ),
        ("50 Hz at 115200 baud", Duration::from_millis(20), 115_200),
    ] {
        show(name, &stream(trajectory, loaded, period, baud));
    }
    println!("\nthe highest rates, tests/fixtures/run_short.arm each:");
    let outcome = checked(&short);
    let trajectory = outcome.trajectory.as_ref().expect("a plan");
    for (period_us, baud) in [
        (1_000, 1_000_000),
        (8_000, 115_200),
        (7_000, 115_200),
        (6_000, 115_200),
    ] {
        let period = Duration::from_micros(period_us);
        let f = stream(trajectory, &short, period, baud);
        println!(
            "  {:>6.1} Hz at {baud:>9} baud: {:>4} of {:>4} applied, {} lost, device p99 {:.3} ms, \
             host latest {:.1} ms, {}",
            1e6 / period_us as f64,
            f.applied,
            f.setpoints,
            f.lost,
            f.device_late.1,
            f.host_late.2,
            f.failure.as_deref().unwrap_or("no fault")
        );
    }
    println!("\narm run --fast of the lab task, in process (5 runs):");
    let mut times = Vec::new();
    for _ in 0..5 {
        let robot = Robot::zju1();
        let clock = Clock::simulated();
        let device = Device::new(
            &robot,
            &lab.mission.scene,
            Joints::zeros(),
            Config::default(),
        );
        let started = Instant::now();
        let checked = checked(&lab);
        let sim = Running::start(device, clock.clone(), Box::new(|_| {})).expect("a pty");
        let mut port = Serial::open(&sim.path, 115_200).expect("the pty");
        let options = Options {
            period: Duration::from_millis(20),
            max_following_error: 0.1,
        };
        let stop = AtomicBool::new(false);
        let ran = run(
            &lab.mission,
            &robot,
            checked,
            &mut port,
            &clock,
            &stop,
            &options,
            &mut |_| {},
        );
        let ok = matches!(&ran, Run::Ran(r) if r.ok());
        times.push(started.elapsed().as_secs_f64());
        assert!(ok, "the lab task runs");
        drop(port);
        drop(sim);
    }
    let (p50, _, max) = spread(&mut times);
    println!("  median {p50:.3} s, slowest {max:.3} s (target: under 5 s)");
}
