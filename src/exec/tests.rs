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
    // The device's queue and watchdog run out at the same 100 ms; its report reaches the host
    // (only the host's frames are lost).
    let Some((Failure::Device { fault }, _)) = &streamed.failure else {
        panic!("{:?}", streamed.failure);
    };
    assert!(
        matches!(fault.kind, FaultKind::Underrun | FaultKind::Watchdog),
        "{fault:?}"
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

/// A streamer on `plan`, past its start (drives on, the device ready): the bytes it sent, and
/// a device-side link to answer it with.
fn opened<'a>(link: &'a mut Link, plan: &'a Setpoints) -> (Streamer<'a>, Link, Vec<u8>) {
    let mut streamer = Streamer::new(link, plan, &welcome(), 0.1);
    let mut device = Link::new();
    assert!(streamer.tick(Duration::ZERO, &[]).done.is_none(), "enables");
    let ready = feedback(&mut device, State::Ready, None, &plan.setpoints[0].joints);
    let sent = streamer.tick(MS, &ready).send;
    (streamer, device, sent)
}

/// What the simulated arm says of itself.
fn welcome() -> crate::protocol::Welcome {
    crate::protocol::Welcome {
        version: crate::protocol::VERSION,
        dof: 6,
        queue: 64,
        watchdog_ms: 100,
        min_period_us: 1_000,
        max_period_us: 100_000,
        simulated: true,
    }
}

/// A feedback frame from `device`.
fn feedback(device: &mut Link, state: State, applied: Option<u32>, joints: &[f64; 6]) -> Vec<u8> {
    let mut bytes = Vec::new();
    let f = crate::protocol::Feedback {
        time_us: 0,
        applied,
        joints: *joints,
        suction: false,
        state,
        fault: None,
        queue: 0,
    };
    device.send(&crate::protocol::Message::Feedback(f), &mut bytes);
    bytes
}

/// The setpoint indices in `bytes` from the host.
fn setpoints_in(bytes: &[u8]) -> Vec<u32> {
    (Link::new().receive(bytes).into_iter())
        .filter_map(|r| match r {
            crate::link::Received::Message(crate::protocol::Message::Setpoint(s)) => Some(s.index),
            _ => None,
        })
        .collect()
}

#[test]
fn the_stream_waits_for_the_drives_and_a_ctrl_c_before_it_sends_nothing() {
    let (_, plan) = fixtures();
    let mut link = Link::new();
    let (_, _, sent) = opened(&mut link, &plan);
    // Ready: the stream opens, and the prefill (100 ms) goes at once.
    assert_eq!(setpoints_in(&sent), (0..5).collect::<Vec<_>>());
    // Interrupted before it starts, it ends at once and sends nothing at all.
    let mut link = Link::new();
    let mut streamer = Streamer::new(&mut link, &plan, &welcome(), 0.1);
    let step = streamer.interrupt(Duration::ZERO);
    assert!(step.send.is_empty());
    let streamed = step.done.expect("done at once");
    assert_eq!(streamed.failure.map(|f| f.0), Some(Failure::Interrupted));
    assert_eq!(streamed.sent, 0);
}

#[test]
fn a_device_that_reports_what_it_was_not_sent_fails_the_run() {
    let (_, plan) = fixtures();
    let q = plan.setpoints[0].joints;
    for (claimed, first) in [(u32::MAX, None), (5, None), (1, Some(3))] {
        let mut link = Link::new();
        let (mut streamer, mut device, _) = opened(&mut link, &plan);
        let mut now = 2 * MS;
        if let Some(first) = first {
            // Setpoints 0 to 3 applied, as it goes.
            for k in 0..=first {
                let bytes = feedback(
                    &mut device,
                    State::Streaming,
                    Some(k),
                    &plan.setpoints[k as usize].joints,
                );
                assert!(streamer.tick(now, &bytes).done.is_none());
                now += 20 * MS;
            }
        }
        // Then: setpoint u32::MAX, or 5 of the 5 sent (0 to 4), or back to 1.
        let bytes = feedback(&mut device, State::Streaming, Some(claimed), &q);
        streamer.tick(now, &bytes);
        let done = streamer.tick(now + 200 * MS, &[]).done.expect("stopped");
        let Some((Failure::Link { reason }, _)) = &done.failure else {
            panic!("{claimed}: {:?}", done.failure);
        };
        assert!(
            reason.contains(&format!("setpoint {claimed} applied")),
            "{reason}"
        );
    }
}

#[test]
fn the_schedule_starts_when_setpoint_0_was_played_and_feedback_tops_the_queue_up() {
    let (_, plan) = fixtures();
    let mut link = Link::new();
    let (mut streamer, mut device, _) = opened(&mut link, &plan);
    // The first feedback read late, at 50 ms, says setpoint 2 is applied: setpoint 0 was played
    // at 10 ms, so 5 was due at 10, 6 at 30 and 7 at 50: all three go now.
    let q = plan.setpoints[2].joints;
    let sent = streamer
        .tick(
            50 * MS,
            &feedback(&mut device, State::Streaming, Some(2), &q),
        )
        .send;
    assert_eq!(setpoints_in(&sent), vec![5, 6, 7]);
    // A device whose clock runs ahead: applied 7 at 60 ms (due: 150 ms). The host tops the
    // queue up to the lead at once instead of waiting for its deadlines.
    let q = plan.setpoints[7].joints;
    let sent = streamer
        .tick(
            60 * MS,
            &feedback(&mut device, State::Streaming, Some(7), &q),
        )
        .send;
    assert_eq!(setpoints_in(&sent), vec![8, 9, 10, 11, 12]);
}

#[test]
fn a_welcome_to_a_hello_asked_again_does_not_break_the_handshake() {
    let (mut device, _) = fixtures();
    let mut link = Link::new();
    let mut connect = Connect::new(&mut link);
    // The first hello goes unanswered for 500 ms; then both reach the device together.
    let first = connect.tick(Duration::ZERO, &[]).send;
    let second = connect.tick(600 * MS, &[]).send;
    let mut both = first;
    both.extend(second);
    let answer = device.tick(600 * MS, &both);
    let mut now = 600 * MS;
    let mut to_device = connect.tick(now, &answer).send;
    let info = loop {
        now += MS;
        let back = device.tick(now, &std::mem::take(&mut to_device));
        let step = connect.tick(now, &back);
        if let Some(done) = step.done {
            break done;
        }
        to_device = step.send;
        assert!(now < 5000 * MS, "never done");
    };
    let info = info.expect("a session, though the device numbered its frames twice from 0");
    assert_eq!(info.blocks.map(|b| b.len()), Some(1));
}

#[test]
fn a_world_asked_again_is_counted_afresh() {
    let mut link = Link::new();
    let mut device = Link::new();
    let (welcome, feedback) = {
        let (mut d, _) = fixtures();
        let mut l = Link::new();
        let (info, _) = connect(&mut d, &mut l);
        (info.welcome, info.feedback)
    };
    let mut query = Connect::world(&mut link, welcome, feedback);
    assert!(query.tick(Duration::ZERO, &[]).done.is_none(), "asks");
    let block = |index: u16, name: &str| {
        crate::protocol::Message::Block(crate::protocol::Block {
            index,
            name: crate::protocol::text(name),
            position: [0.0; 3],
            yaw: 0.0,
            size: [30.0; 3],
            held: false,
        })
    };
    // The first answer stops after one block of two; the question is asked again.
    let mut bytes = Vec::new();
    device.send(&crate::protocol::Message::World { count: 2 }, &mut bytes);
    device.send(&block(0, "b1"), &mut bytes);
    assert!(query.tick(MS, &bytes).done.is_none());
    assert!(query.tick(600 * MS, &[]).done.is_none(), "asks again");
    let mut bytes = Vec::new();
    device.send(&crate::protocol::Message::World { count: 2 }, &mut bytes);
    device.send(&block(0, "b1"), &mut bytes);
    device.send(&block(1, "b2"), &mut bytes);
    let info = query
        .tick(601 * MS, &bytes)
        .done
        .expect("answered")
        .expect("a world");
    let names: Vec<String> = info
        .blocks
        .iter()
        .flatten()
        .map(|b| b.name.to_string())
        .collect();
    assert_eq!(names, ["b1", "b2"]);
}
