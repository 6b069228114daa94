//! The simulated arm driven tick by tick, with a host end made of the real link code: every
//! rule it enforces, deterministically, without a port or a clock.

use std::path::Path;
use std::time::Duration;

use super::device::{Config, Device, Event};
use crate::lang::{MemoryLoader, load_source};
use crate::link::{Link, Received};
use crate::pipeline;
use crate::protocol::{FaultKind, Message, Setpoint, State, VERSION};
use crate::robot::{Joints, Robot};
use crate::state::ArmState;

const SCENE: &str = "table z 0mm
obstacle wall box (250, -150, 100) size (40, 40, 200)
block b1 at p(300, 60, 0, 0, 0, -90) size (30, 30, 30)
";

/// A host: the protocol's client end, and the time.
struct Host {
    link: Link,
    now: Duration,
}

impl Host {
    fn new() -> Host {
        Host {
            link: Link::new(),
            now: Duration::ZERO,
        }
    }

    /// Sends `messages` and ticks the device at the current time: what it answers.
    fn send(&mut self, device: &mut Device, messages: &[Message]) -> Vec<Message> {
        let mut bytes = Vec::new();
        for m in messages {
            self.link.send(m, &mut bytes);
        }
        self.answers(device, &bytes)
    }

    /// Ticks the device with raw `bytes`.
    fn answers(&mut self, device: &mut Device, bytes: &[u8]) -> Vec<Message> {
        let out = device.tick(self.now, bytes);
        (self.link.receive(&out).into_iter())
            .filter_map(|r| match r {
                Received::Message(m) => Some(m),
                _ => None,
            })
            .collect()
    }

    /// Moves time on by `dt` and ticks the device.
    fn wait(&mut self, device: &mut Device, dt: Duration) -> Vec<Message> {
        self.now += dt;
        self.send(device, &[])
    }
}

fn device() -> Device {
    let robot = Robot::zju1();
    let loaded = load_source(Path::new("s.arm"), SCENE, &MemoryLoader::new(), &robot);
    Device::new(
        &robot,
        &loaded.mission.scene,
        Joints::zeros(),
        Config::default(),
    )
}

/// A device after hello and enable.
fn ready() -> (Device, Host) {
    let mut d = device();
    let mut host = Host::new();
    let answers = host.send(
        &mut d,
        &[
            Message::Hello { version: VERSION },
            Message::Enable { on: true },
        ],
    );
    assert!(matches!(answers[0], Message::Welcome(w) if w.simulated && w.queue == 64));
    assert_eq!(d.state(), State::Ready);
    (d, host)
}

/// The setpoints of a script planned from the zero position, every `period`.
fn setpoints(script: &str, period: Duration) -> Vec<Setpoint> {
    let robot = Robot::zju1();
    let text = format!("{SCENE}{script}");
    let loaded = load_source(Path::new("s.arm"), &text, &MemoryLoader::new(), &robot);
    let start = ArmState::new(&loaded.mission.scene, Joints::zeros());
    let outcome = pipeline::run(&loaded.mission, &robot, &start);
    assert!(outcome.ok(), "{:?}", outcome.diagnostics);
    let trajectory = outcome.trajectory.expect("a plan");
    let ticks: Vec<_> = trajectory.ticks(period.as_secs_f64()).collect();
    let n = ticks.len();
    ticks
        .into_iter()
        .enumerate()
        .map(|(k, t)| Setpoint {
            index: k as u32,
            joints: t.state.q.into(),
            suction: t.suction,
            last: k + 1 == n,
        })
        .collect()
}

fn faults(messages: &[Message]) -> Vec<FaultKind> {
    messages
        .iter()
        .filter_map(|m| match m {
            Message::Fault(f) => Some(f.kind),
            _ => None,
        })
        .collect()
}

/// Streams `sps` at `period` with `prefill`: every message the device sent.
fn stream(d: &mut Device, host: &mut Host, sps: &[Setpoint], period: Duration) -> Vec<Message> {
    let prefill = 5;
    let mut all = host.send(
        d,
        &[Message::Stream {
            period_us: period.as_micros() as u32,
            prefill,
        }],
    );
    let first: Vec<Message> = (sps.iter().take(usize::from(prefill)))
        .map(|s| Message::Setpoint(*s))
        .collect();
    all.extend(host.send(d, &first));
    for sp in sps.iter().skip(usize::from(prefill)) {
        host.now += period;
        all.extend(host.send(d, &[Message::Setpoint(*sp)]));
    }
    for _ in 0..=prefill {
        host.now += period;
        all.extend(host.send(d, &[Message::Heartbeat]));
    }
    all
}

#[test]
fn a_hello_in_another_version_is_refused() {
    let mut d = device();
    let mut host = Host::new();
    let answers = host.send(
        &mut d,
        &[Message::Hello {
            version: VERSION + 1,
        }],
    );
    assert_eq!(faults(&answers), vec![FaultKind::Version]);
    // Not connected: nothing else is answered.
    assert!(host.send(&mut d, &[Message::Heartbeat]).is_empty());
}

#[test]
fn a_planned_stream_plays_one_setpoint_a_period_and_ends_where_it_was_planned() {
    let (mut d, mut host) = ready();
    let period = Duration::from_millis(20);
    let sps = setpoints(
        "moveJ j(30, 20, 40, 0, 30, 0)\nmoveJ j(-10, 0, 60, 20, 0, 45)\n",
        period,
    );
    let answers = stream(&mut d, &mut host, &sps, period);
    assert_eq!(faults(&answers), Vec::new());
    let mut applied: Vec<u32> = answers
        .iter()
        .filter_map(|m| match m {
            Message::Feedback(f) => f.applied,
            _ => None,
        })
        .collect();
    // Heartbeats are answered too, with the same count: each setpoint applied once, in turn.
    applied.dedup();
    let n = sps.len() as u32;
    assert_eq!(applied, (0..n).collect::<Vec<_>>());
    assert_eq!(d.state(), State::Ready);
    let end = Joints::from(sps[sps.len() - 1].joints);
    assert_eq!(d.joints(), end);
    let events = d.take_events();
    assert!(
        events.contains(&Event::Finished { setpoints: n }),
        "{events:?}"
    );
    // Ready and fed by heartbeats, it stays so.
    for _ in 0..10 {
        host.now += Duration::from_millis(50);
        host.send(&mut d, &[Message::Heartbeat]);
    }
    assert_eq!(d.state(), State::Ready);
}

#[test]
fn setpoints_past_a_joint_limit_halt_the_arm_where_it_is() {
    let period = Duration::from_millis(20);
    let sps = setpoints("moveJ j(30, 20, 40, 0, 30, 0)\n", period);
    // From the second setpoint on, joint 2 is at 95 deg (past its limit of 90), or 3 deg ahead
    // (a step of 150 deg/s from rest), or 1.6 deg ahead (80 deg/s, within the speed limit, but
    // reached in one period: 4000 deg/s^2).
    let cases = [
        (95f64, FaultKind::PositionLimit),
        (3.0, FaultKind::VelocityLimit),
        (1.6, FaultKind::AccelerationLimit),
    ];
    for (deg, kind) in cases {
        let (mut d, mut host) = ready();
        let mut bad = sps.clone();
        for sp in bad.iter_mut().skip(1) {
            sp.joints[1] = if kind == FaultKind::PositionLimit {
                deg.to_radians()
            } else {
                sp.joints[1] + deg.to_radians()
            };
        }
        let before = Joints::from(sps[0].joints);
        let answers = stream(&mut d, &mut host, &bad, period);
        assert_eq!(faults(&answers), vec![kind], "{deg}");
        assert_eq!(d.state(), State::Faulted);
        assert_eq!(d.joints(), before, "held at the last good setpoint");
        // Faulted, setpoints are ignored; enabling clears the fault.
        host.send(&mut d, &[Message::Setpoint(sps[0])]);
        assert_eq!(d.joints(), before);
        host.send(&mut d, &[Message::Enable { on: true }]);
        assert_eq!(d.state(), State::Ready);
    }
}

#[test]
fn silence_underruns_and_lost_frames_halt_the_arm() {
    let period = Duration::from_millis(20);
    let sps = setpoints("moveJ j(30, 20, 40, 0, 30, 0)\n", period);
    // The watchdog: ready, then nothing for longer than 100 ms.
    let (mut d, mut host) = ready();
    assert!(faults(&host.wait(&mut d, Duration::from_millis(100))).is_empty());
    let answers = host.wait(&mut d, Duration::from_millis(1));
    assert_eq!(faults(&answers), vec![FaultKind::Watchdog]);
    // An underrun: five setpoints queued, then none.
    let (mut d, mut host) = ready();
    let stream_open = Message::Stream {
        period_us: 20_000,
        prefill: 5,
    };
    let first: Vec<Message> = std::iter::once(stream_open)
        .chain(sps.iter().take(5).map(|s| Message::Setpoint(*s)))
        .collect();
    host.send(&mut d, &first);
    let mut found = Vec::new();
    for _ in 0..5 {
        host.now += period;
        found.extend(faults(&host.send(&mut d, &[Message::Heartbeat])));
    }
    assert_eq!(found, vec![FaultKind::Underrun]);
    // A lost frame: setpoint 6 never arrives; the device halts when 7 shows the gap.
    let (mut d, mut host) = ready();
    host.send(&mut d, &first);
    let mut lost = Vec::new();
    host.link.send(&Message::Setpoint(sps[5]), &mut lost);
    let answers = host.send(&mut d, &[Message::Setpoint(sps[6])]);
    assert_eq!(faults(&answers), vec![FaultKind::FrameLost]);
    // Damage alone (noise between frames) loses nothing.
    let (mut d, mut host) = ready();
    let answers = host.answers(&mut d, &[0x13, 0x37, 0x00]);
    assert!(answers.is_empty());
    assert!(faults(&host.send(&mut d, &[Message::Heartbeat])).is_empty());
    assert_eq!((d.link().damaged, d.state()), (1, State::Ready));
}

#[test]
fn the_cup_takes_a_block_carries_it_and_the_world_reports_it() {
    let (mut d, mut host) = ready();
    let period = Duration::from_millis(20);
    let sps = setpoints(
        "moveJ above(top(b1), 30mm)\nmoveL top(b1)\nsuction on\nwait 300ms\n\
         moveL above(top(b1), 80mm)\nmoveJ above(p(200, 200, 30, 180, 0, 0), 50mm)\n",
        period,
    );
    let answers = stream(&mut d, &mut host, &sps, period);
    assert_eq!(faults(&answers), Vec::new());
    let held = d.world().held.expect("b1 in the cup");
    let b1 = d.world().blocks[held.block].pose.translation.vector;
    assert!(
        (b1.x - 200.0).abs() < 1e-6 && (b1.y - 200.0).abs() < 1e-6,
        "{b1}"
    );
    let answers = host.send(&mut d, &[Message::QueryWorld]);
    assert_eq!(answers[0], Message::World { count: 1 });
    let Message::Block(block) = &answers[1] else {
        panic!("{answers:?}");
    };
    assert!(block.held && block.name.as_str() == "b1");
    assert!((block.position[2] - 50.0).abs() < 1e-6, "{block:?}");
}

#[test]
fn a_setpoint_into_an_obstacle_is_a_collision() {
    let (mut d, mut host) = ready();
    let period = Duration::from_millis(20);
    // The checker knows no wall here, the device's world has one: a straight line through it.
    let robot = Robot::zju1();
    let text = "moveJ p(250, -100, 120, 180, 0, 0)\nmoveL p(250, -200, 120, 180, 0, 0)\n";
    let loaded = load_source(Path::new("s.arm"), text, &MemoryLoader::new(), &robot);
    let start = ArmState::new(&loaded.mission.scene, Joints::zeros());
    let outcome = pipeline::run(&loaded.mission, &robot, &start);
    assert!(outcome.ok(), "{:?}", outcome.diagnostics);
    let trajectory = outcome.trajectory.expect("a plan");
    let ticks: Vec<_> = trajectory.ticks(period.as_secs_f64()).collect();
    let sps: Vec<Setpoint> = (ticks.iter().enumerate())
        .map(|(k, t)| Setpoint {
            index: k as u32,
            joints: t.state.q.into(),
            suction: false,
            last: k + 1 == ticks.len(),
        })
        .collect();
    let answers = stream(&mut d, &mut host, &sps, period);
    assert_eq!(faults(&answers), vec![FaultKind::Collision]);
    // It stopped short of the wall: where it stands, nothing touches.
    let fault = answers.iter().find_map(|m| match m {
        Message::Fault(f) => f.index,
        _ => None,
    });
    let before = fault
        .and_then(|k| k.checked_sub(1))
        .expect("a setpoint before the contact");
    assert_eq!(d.joints(), Joints::from(sps[before as usize].joints));
    let wall_scene = load_source(Path::new("s.arm"), SCENE, &MemoryLoader::new(), &robot);
    let walled = crate::collision::Collider::new(&robot, &wall_scene.mission.scene);
    let here = walled.probe(&d.joints(), &nalgebra::Isometry3::identity(), &[], None);
    assert!(here.hits.is_empty(), "{here:?}");
    let detail = answers.iter().find_map(|m| match m {
        Message::Fault(f) => Some(f.detail.to_string()),
        _ => None,
    });
    assert!(
        detail
            .as_deref()
            .is_some_and(|d| d.contains("obstacle `wall`")),
        "{detail:?}"
    );
}
