//! Whatever arrives on the link, neither end panics, and the simulated arm never leaves its
//! limits: random noise, and random well-formed messages with values at and past every edge
//! (NaN joints, huge indices and counts, periods of 0 and of hours), at random times, into the
//! simulated arm and into each of the executor's machines.

use std::path::Path;
use std::time::Duration;

use armscript::exec::connect::Connect;
use armscript::exec::machine::Machine;
use armscript::exec::stream::{Setpoints, Streamer};
use armscript::lang::{MemoryLoader, load_source};
use armscript::link::Link;
use armscript::pipeline;
use armscript::protocol::{
    Block, Fault, FaultKind, Feedback, Message, Setpoint, State, Welcome, text,
};
use armscript::robot::{Joints, Robot};
use armscript::sim::{Config, Device};
use armscript::state::ArmState;
use proptest::prelude::*;

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        -4.0..4.0f64,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-1e300),
        Just(0.0),
    ]
}

fn joints() -> impl Strategy<Value = [f64; 6]> {
    prop::array::uniform6(number())
}

fn state() -> impl Strategy<Value = State> {
    prop_oneof![
        Just(State::Disabled),
        Just(State::Ready),
        Just(State::Streaming),
        Just(State::Faulted),
    ]
}

/// Any message, in either direction, with values at their edges.
fn message() -> impl Strategy<Value = Message> {
    prop_oneof![
        (0u16..3).prop_map(|version| Message::Hello { version }),
        any::<bool>().prop_map(|on| Message::Enable { on }),
        (
            prop_oneof![Just(0u32), Just(20_000), Just(2_000), any::<u32>()],
            prop_oneof![1u16..4, any::<u16>()]
        )
            .prop_map(|(period_us, prefill)| Message::Stream { period_us, prefill }),
        // Setpoints the arm can take: still, or a hair from the zero position.
        (0u32..12, 0.0..1e-4f64, any::<bool>(), any::<bool>()).prop_map(
            |(index, q, suction, last)| Message::Setpoint(Setpoint {
                index,
                joints: [q; 6],
                suction,
                last,
            })
        ),
        (
            prop_oneof![0u32..40, any::<u32>()],
            joints(),
            any::<bool>(),
            any::<bool>()
        )
            .prop_map(
                |(index, joints, suction, last)| Message::Setpoint(Setpoint {
                    index,
                    joints,
                    suction,
                    last,
                })
            ),
        Just(Message::Stop),
        Just(Message::Heartbeat),
        Just(Message::QueryWorld),
        (any::<u16>(), any::<u16>(), any::<u32>(), any::<bool>()).prop_map(
            |(queue, watchdog_ms, period, simulated)| Message::Welcome(Welcome {
                version: 1,
                dof: 6,
                queue,
                watchdog_ms,
                min_period_us: period,
                max_period_us: period,
                simulated,
            })
        ),
        (any::<Option<u32>>(), joints(), state(), any::<u16>()).prop_map(
            |(applied, joints, state, queue)| Message::Feedback(Feedback {
                time_us: 0,
                applied,
                joints,
                suction: false,
                state,
                fault: None,
                queue,
            })
        ),
        (any::<Option<u32>>(), number()).prop_map(|(index, value)| Message::Fault(Fault {
            kind: FaultKind::Collision,
            index,
            joint: Some(200),
            value,
            limit: value,
            detail: text("boom"),
        })),
        any::<u16>().prop_map(|count| Message::World { count }),
        (any::<u16>(), number()).prop_map(|(index, v)| Message::Block(Block {
            index,
            name: text("b1"),
            position: [v; 3],
            yaw: v,
            size: [v; 3],
            held: true,
        })),
    ]
}

/// What arrives in one step: noise, or frames of a sender, after some time.
#[derive(Clone, Debug)]
enum Arrival {
    Noise(Vec<u8>),
    Frames(Vec<Message>),
}

fn arrivals() -> impl Strategy<Value = Vec<(u64, Arrival)>> {
    let arrival = prop_oneof![
        prop::collection::vec(any::<u8>(), 0..80).prop_map(Arrival::Noise),
        prop::collection::vec(message(), 1..6).prop_map(Arrival::Frames),
    ];
    let dt = prop_oneof![0u64..30, Just(1_000), Just(3_600_000)];
    prop::collection::vec((dt, arrival), 1..60)
}

/// The bytes of `arrival` as `sender` puts them on the wire.
fn bytes(sender: &mut Link, arrival: &Arrival) -> Vec<u8> {
    match arrival {
        Arrival::Noise(b) => b.clone(),
        Arrival::Frames(messages) => {
            let mut out = Vec::new();
            for m in messages {
                sender.send(m, &mut out);
            }
            out
        }
    }
}

fn scene() -> armscript::lang::mission::Scene {
    let text = "table z 0mm\nblock b1 at p(300, 60, 0, 0, 0, -90) size (30, 30, 30)\n";
    let robot = Robot::zju1();
    load_source(Path::new("s.arm"), text, &MemoryLoader::new(), &robot)
        .mission
        .scene
}

fn plan() -> Setpoints {
    let robot = Robot::zju1();
    let text = "moveJ j(20, 10, 30, 0, 20, 0)\n";
    let loaded = load_source(Path::new("s.arm"), text, &MemoryLoader::new(), &robot);
    let start = ArmState::new(&loaded.mission.scene, Joints::zeros());
    let outcome = pipeline::run(&loaded.mission, &robot, &start);
    Setpoints::new(
        &outcome.trajectory.expect("a plan"),
        Duration::from_millis(20),
    )
}

/// Drives a host machine with `arrivals`, until it is done or they run out.
fn feed<M: Machine>(machine: &mut M, arrivals: &[(u64, Arrival)]) {
    let mut device = Link::new();
    let mut now = Duration::ZERO;
    for (dt, arrival) in arrivals {
        now += Duration::from_millis(*dt);
        if machine
            .tick(now, &bytes(&mut device, arrival))
            .done
            .is_some()
        {
            return;
        }
        let _ = (machine.next_wake(), machine.awaiting());
    }
    let _ = machine.interrupt(now);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn the_simulated_arm_takes_anything_and_never_leaves_its_limits(input in arrivals()) {
        let robot = Robot::zju1();
        let mut device = Device::new(&robot, &scene(), Joints::zeros(), Config::default());
        let mut host = Link::new();
        let mut now = Duration::ZERO;
        for (dt, arrival) in &input {
            now += Duration::from_millis(*dt);
            let out = device.tick(now, &bytes(&mut host, arrival));
            // Whatever it sends is well-formed.
            let back = Link::new().receive(&out);
            prop_assert!(back.iter().all(|r| !matches!(r, armscript::link::Received::Damaged)));
            prop_assert!(robot.within_limits(&device.joints()), "{:?}", device.joints());
            let _ = device.next_wake();
        }
    }

    #[test]
    fn a_stream_of_random_setpoints_never_takes_the_arm_past_a_limit(
        steps in prop::collection::vec((0usize..6, -4e-5..4e-5f64, prop::bool::weighted(0.03)), 1..150),
        spike in -5.0..5.0f64,
        noise in arrivals(),
    ) {
        // A session and a stream, then setpoints in turn: a random walk of small accelerations
        // (which the arm takes), with now and then one joint sent `spike` rad away.
        let robot = Robot::zju1();
        let mut device = Device::new(&robot, &scene(), Joints::zeros(), Config::default());
        let mut host = Link::new();
        let mut now = Duration::ZERO;
        let open = [
            Message::Hello { version: 1 },
            Message::Enable { on: true },
            Message::Stream { period_us: 20_000, prefill: 2 },
        ];
        device.tick(now, &bytes(&mut host, &Arrival::Frames(open.to_vec())));
        let (mut q, mut v) = ([0.0f64; 6], [0.0f64; 6]);
        for (k, &(joint, accel, jump)) in steps.iter().enumerate() {
            v[joint] += accel;
            q[joint] += v[joint];
            let mut joints = q;
            if jump {
                joints[joint] = spike;
            }
            let setpoint = Setpoint { index: k as u32, joints, suction: false, last: k + 1 == steps.len() };
            device.tick(now, &bytes(&mut host, &Arrival::Frames(vec![Message::Setpoint(setpoint)])));
            now += Duration::from_millis(20);
            if let Some((_, Arrival::Noise(b))) = noise.get(k) {
                device.tick(now, b);
            }
            device.tick(now, &[]);
            prop_assert!(robot.within_limits(&device.joints()), "{:?}", device.joints());
        }
    }

    #[test]
    fn the_executor_takes_anything_a_device_may_send(input in arrivals()) {
        let mut link = Link::new();
        feed(&mut Connect::new(&mut link), &input);
        let plan = plan();
        let welcome = Welcome {
            version: 1,
            dof: 6,
            queue: 64,
            watchdog_ms: 100,
            min_period_us: 1_000,
            max_period_us: 100_000,
            simulated: true,
        };
        for queue in [0, 1, 64] {
            let mut link = Link::new();
            let welcome = Welcome { queue, ..welcome };
            feed(&mut Streamer::new(&mut link, &plan, &welcome, 0.1), &input);
        }
    }
}
