//! The executor's machines against the simulated arm's, tick by tick on one clock, bytes
//! passed by hand: every way a stream can go wrong, deterministically. (The same machines over
//! a real pseudo-terminal are in the integration tests.)

use std::path::Path;
use std::time::Duration;

use super::Failure;
use super::connect::{Connect, DeviceInfo};
use super::machine::Machine;
use super::stream::{Setpoints, Streamed, Streamer};
use crate::lang::{MemoryLoader, load_source};
use crate::link::Link;
use crate::pipeline;
use crate::protocol::{FaultKind, State};
use crate::robot::{Joints, Robot};
use crate::sim::{Config, Device};
use crate::state::ArmState;

const MS: Duration = Duration::from_millis(1);

const SCRIPT: &str = "table z 0mm
block b1 at p(300, 60, 0, 0, 0, -90) size (30, 30, 30)
moveJ above(top(b1), 30mm)
moveL top(b1) speed 40mm/s
suction on
wait 200ms
moveL above(top(b1), 60mm)
moveJ j(40, 10, 50, 0, 30, 0)
home
";

/// What happens to the bytes between host and device at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Line {
    /// They pass.
    Clear,
    /// Bytes to the host are dropped.
    DropToHost,
    /// The host does nothing (a stalled process): it neither ticks nor reads.
    HostStalled,
    /// Nothing reaches the device.
    DeviceDeaf,
}

/// A host machine and the device, on one clock from `start`, one tick a millisecond; `line`
/// says what happens at each time. Returns the machine's output and the time it came.
fn run<M: Machine>(
    host: &mut M,
    device: &mut Device,
    start: Duration,
    line: &dyn Fn(Duration) -> Line,
) -> (M::Output, Duration) {
    let mut to_host: Vec<u8> = Vec::new();
    let mut now = start;
    loop {
        let state = line(now);
        let to_device = if state == Line::HostStalled {
            Vec::new()
        } else {
            let step = host.tick(now, &std::mem::take(&mut to_host));
            if let Some(done) = step.done {
                device.tick(now, &step.send);
                return (done, now);
            }
            step.send
        };
        let delivered = if state == Line::DeviceDeaf {
            Vec::new()
        } else {
            to_device
        };
        let back = device.tick(now, &delivered);
        if state != Line::DropToHost {
            to_host.extend(back);
        }
        now += MS;
        assert!(now < start + Duration::from_secs(60), "never finished");
    }
}

fn fixtures() -> (Device, Setpoints) {
    let robot = Robot::zju1();
    let loaded = load_source(Path::new("t.arm"), SCRIPT, &MemoryLoader::new(), &robot);
    let start = ArmState::new(&loaded.mission.scene, Joints::zeros());
    let outcome = pipeline::run(&loaded.mission, &robot, &start);
    assert!(outcome.ok(), "{:?}", outcome.diagnostics);
    let trajectory = outcome.trajectory.expect("a plan");
    let device = Device::new(
        &robot,
        &loaded.mission.scene,
        Joints::zeros(),
        Config::default(),
    );
    (device, Setpoints::new(&trajectory, 20 * MS))
}

fn connect(device: &mut Device, link: &mut Link) -> (DeviceInfo, Duration) {
    let (info, at) = run(&mut Connect::new(link), device, Duration::ZERO, &|_| {
        Line::Clear
    });
    (info.expect("a session"), at)
}

fn stream(line: &dyn Fn(Duration) -> Line) -> (Streamed, Duration, Device, Setpoints) {
    let (mut device, plan) = fixtures();
    let mut link = Link::new();
    let (info, at) = connect(&mut device, &mut link);
    assert!(info.welcome.simulated && info.blocks.as_ref().is_some_and(|b| b.len() == 1));
    let mut streamer = Streamer::new(&mut link, &plan, &info.welcome, 5f64.to_radians());
    let (streamed, end) = run(&mut streamer, &mut device, at + MS, line);
    (streamed, end, device, plan)
}

#[test]
#[allow(clippy::float_cmp)] // the simulated arm goes exactly where it is sent
fn a_clean_stream_applies_every_setpoint_exactly() {
    let (streamed, _, device, plan) = stream(&|_| Line::Clear);
    assert_eq!(streamed.failure, None);
    let n = plan.setpoints.len();
    assert_eq!((streamed.sent as usize, streamed.applied.len()), (n, n));
    for (k, a) in streamed.applied.iter().enumerate() {
        assert_eq!(a.index as usize, k);
        assert_eq!(a.measured, Some(a.commanded));
    }
    assert_eq!(streamed.max_following_error, 0.0);
    assert_eq!(device.state(), State::Ready);
    assert_eq!(
        device.joints(),
        Joints::from(plan.setpoints[n - 1].joints),
        "the arm ends where the plan does"
    );
    // The block went with the cup: it is no longer where it stood.
    assert!(device.world().held.is_some());
}

#[test]
fn a_host_stall_shorter_than_the_lead_changes_nothing() {
    // The host process stops for 80 ms in mid-motion (the lead is 100 ms).
    let (clean, ..) = stream(&|_| Line::Clear);
    let (stalled, _, device, _) = stream(&|t| {
        if t >= 1500 * MS && t < 1580 * MS {
            Line::HostStalled
        } else {
            Line::Clear
        }
    });
    assert_eq!(stalled.failure, None);
    assert_eq!(
        stalled.applied, clean.applied,
        "the same motion, setpoint by setpoint"
    );
    assert_eq!(device.state(), State::Ready);
    // The host sent the setpoints it owed late, then caught up.
    let late = stalled
        .send_lateness
        .iter()
        .max()
        .copied()
        .unwrap_or_default();
    assert!(late >= 60 * MS, "{late:?}");
    assert!(
        stalled
            .min_queue
            .is_some_and(|q| q < clean.min_queue.unwrap_or(0))
    );
}

#[test]
fn a_stall_past_the_lead_is_caught_by_the_device_and_reported() {
    let (streamed, end, device, plan) = stream(&|t| {
        if t >= 1500 * MS && t < 1800 * MS {
            Line::HostStalled
        } else {
            Line::Clear
        }
    });
    let Some((Failure::Device { fault }, Some(index))) = &streamed.failure else {
        panic!("{:?}", streamed.failure);
    };
    // The queue runs empty as the watchdog's 100 ms run out: whichever the device finds first.
    assert!(
        matches!(fault.kind, FaultKind::Underrun | FaultKind::Watchdog),
        "{fault:?}"
    );
    assert!(
        Failure::Device {
            fault: fault.clone()
        }
        .is_link()
    );
    assert_eq!(device.state(), State::Faulted);
    // Found when the host came back, and the arm halted at the last setpoint applied.
    assert!(
        end >= 1800 * MS && end <= 1800 * MS + 2 * plan.period,
        "{end:?}"
    );
    let last = streamed.applied.last().expect("some applied");
    assert_eq!(device.joints(), last.commanded);
    assert!(*index >= last.index, "{index} {}", last.index);
}

#[test]
fn lost_feedback_is_found_within_two_periods_and_silence_after_the_watchdog_time() {
    let from = 2000 * MS;
    // One period's feedback lost: the next frame shows the gap.
    let (lost, at, device, plan) = stream(&|t| {
        if t >= from && t < from + 20 * MS {
            Line::DropToHost
        } else {
            Line::Clear
        }
    });
    assert!(
        matches!(&lost.failure, Some((Failure::Link { reason }, _)) if reason.contains("lost")),
        "{:?}",
        lost.failure
    );
    let found = |s: &Streamed| s.found_at.map(|f| f + at_stream_start());
    assert!(
        found(&lost).is_some_and(|f| f <= from + 2 * plan.period),
        "{:?}",
        lost.found_at
    );
    assert!(
        at < from + 3 * plan.period,
        "stopped, and the stop confirmed, at {at:?}"
    );
    // The host stopped the arm: the device holds still, ready.
    assert_eq!(device.state(), State::Ready);
    // The device goes quiet (its answers all lost): silence.
    let (silent, ..) = stream(&|t| {
        if t >= from {
            Line::DropToHost
        } else {
            Line::Clear
        }
    });
    assert!(
        matches!(&silent.failure, Some((Failure::Link { reason }, _)) if reason.contains("no word")),
        "{:?}",
        silent.failure
    );
    // Silence counts after the device's watchdog time (100 ms), longer than two periods: the
    // last feedback was heard at most a period before `from`.
    let silence = found(&silent).expect("found");
    assert!(silence <= from + 102 * MS, "found at {silence:?}");
    assert!(
        silence >= from + 60 * MS,
        "not before the device's patience: {silence:?}"
    );
}

/// When `stream` starts its streamer: a millisecond after the handshake, which takes the
/// same time every run.
fn at_stream_start() -> Duration {
    let (mut device, _) = fixtures();
    connect(&mut device, &mut Link::new()).1 + MS
}

#[test]
fn a_deaf_device_halts_on_its_watchdog_and_the_host_hears_it() {
    // Nothing reaches the device for 150 ms: its queue and watchdog run out, and it says so.
    let (streamed, _, device, _) = stream(&|t| {
        if t >= 1000 * MS && t < 1150 * MS {
            Line::DeviceDeaf
        } else {
            Line::Clear
        }
    });
    let kind = match &streamed.failure {
        Some((Failure::Device { fault }, _)) => Some(fault.kind),
        Some((Failure::Link { .. }, _)) => None,
        other => panic!("{other:?}"),
    };
    // Either the device's report arrives, or the host finds the lost frames first.
    assert!(
        kind.is_none_or(|k| matches!(
            k,
            FaultKind::Underrun | FaultKind::Watchdog | FaultKind::FrameLost
        )),
        "{kind:?}"
    );
    assert_eq!(device.state(), State::Faulted);
}

#[test]
fn an_interrupt_stops_the_arm_at_once() {
    let (mut device, plan) = fixtures();
    let mut link = Link::new();
    let (info, at) = connect(&mut device, &mut link);
    let mut streamer = Streamer::new(&mut link, &plan, &info.welcome, 1.0);
    let mut now = at + MS;
    let mut to_host = Vec::new();
    while now < at + 1000 * MS {
        let step = streamer.tick(now, &std::mem::take(&mut to_host));
        to_host = device.tick(now, &step.send);
        now += MS;
    }
    let moving = device.joints();
    // The stop goes out at once; the stream ends when the device says it has halted.
    let step = streamer.interrupt(now);
    assert!(step.done.is_none());
    let answer = device.tick(now, &step.send);
    assert_eq!(device.state(), State::Ready, "halted by the first tick");
    let step = streamer.tick(now + MS, &answer);
    let streamed = step.done.expect("done once the device confirms");
    assert_eq!(streamed.failure.map(|f| f.0), Some(Failure::Interrupted));
    assert_eq!(device.state(), State::Ready);
    // Nothing more is played.
    for _ in 0..50 {
        now += MS;
        device.tick(now, &[]);
    }
    assert_eq!(device.joints(), moving);
    assert_ne!(moving, Joints::zeros());
}
