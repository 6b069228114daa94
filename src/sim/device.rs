//! The simulated ZJU-I as a pure state machine: [`Device::tick`] takes the time and the bytes
//! that arrived, and returns the bytes to send. What firmware on the arm would do, and nothing
//! it could not know: it plays a queue of setpoints on its own clock, checks each against the
//! joint limits as the course simulator does, runs the suction and the world by the same rules
//! as the checker, probes every setpoint for collisions, halts on a silent host, and reports.

use std::collections::VecDeque;
use std::time::Duration;

use nalgebra::Isometry3;

use crate::collision::{Collider, Presses};
use crate::lang::mission::Scene;
use crate::link::{Link, Received};
use crate::protocol::{
    Block, DOF, Fault, FaultKind, Feedback, Message, Setpoint, State, VERSION, Welcome, text,
};
use crate::robot::{Joints, LIMIT_TOLERANCE, Robot};
use crate::world::World;

/// How the simulated arm is set up.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Setpoints its queue holds.
    pub queue: u16,
    /// It halts when no frame arrives for this long while its drives are on.
    pub watchdog: Duration,
    /// The shortest control period it plays.
    pub min_period: Duration,
    /// The longest control period it accepts.
    pub max_period: Duration,
    /// The share by which a setpoint's speed or acceleration may exceed the limit and still be
    /// taken (rounding in the finite differences of exact samples).
    pub slack: f64,
}

impl Default for Config {
    /// A queue of 64, a 100 ms watchdog, periods from 1 ms to 100 ms, a slack of 1e-6.
    fn default() -> Config {
        Config {
            queue: 64,
            watchdog: Duration::from_millis(100),
            min_period: Duration::from_millis(1),
            max_period: Duration::from_millis(100),
            slack: 1e-6,
        }
    }
}

/// Something that happened on the device, for its log and for tests.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// A host opened a session.
    Connected,
    /// A stream began.
    Streaming {
        /// Its period.
        period: Duration,
    },
    /// A stream's last setpoint was applied.
    Finished {
        /// Setpoints applied.
        setpoints: u32,
    },
    /// The host stopped the arm.
    Stopped,
    /// The device halted.
    Halted {
        /// Why.
        kind: FaultKind,
        /// When, device time.
        at: Duration,
        /// In words.
        detail: String,
    },
}

/// A setpoint stream being played.
#[derive(Clone, Debug)]
struct Stream {
    period: Duration,
    prefill: usize,
    queue: VecDeque<Setpoint>,
    /// The index the next setpoint received must have.
    next_index: u32,
    /// The last setpoint has arrived.
    complete: bool,
    /// When setpoint 0 was played.
    started: Option<Duration>,
    /// When the next setpoint is due.
    next_play: Duration,
}

/// The simulated arm.
pub struct Device {
    robot: Robot,
    collider: Collider,
    /// The presses of the cup onto blocks under way, across setpoints.
    presses: Presses,
    world: World,
    config: Config,
    link: Link,
    connected: bool,
    state: State,
    fault: Option<FaultKind>,
    joints: Joints,
    /// The velocity of the last step (zero at rest).
    velocity: Joints,
    suction: bool,
    stream: Option<Stream>,
    /// The last setpoint applied of the current (or last) stream.
    applied: Option<u32>,
    last_heard: Duration,
    events: Vec<Event>,
    /// When each setpoint was applied and when it was due, when recording.
    timing: Option<Vec<(Duration, Duration)>>,
}

/// A fault's particulars.
struct Report {
    kind: FaultKind,
    index: Option<u32>,
    joint: Option<usize>,
    value: f64,
    limit: f64,
    detail: String,
}

impl Report {
    fn new(kind: FaultKind, detail: impl Into<String>) -> Report {
        Report {
            kind,
            index: None,
            joint: None,
            value: 0.0,
            limit: 0.0,
            detail: detail.into(),
        }
    }
}

impl Device {
    /// The arm at `joints`, at rest, the suction off, in the world of `scene`.
    pub fn new(robot: &Robot, scene: &Scene, joints: Joints, config: Config) -> Device {
        Device {
            robot: robot.clone(),
            collider: Collider::new(robot, scene),
            presses: Presses::default(),
            world: World::new(scene),
            config,
            link: Link::new(),
            connected: false,
            state: State::Disabled,
            fault: None,
            joints,
            velocity: Joints::zeros(),
            suction: false,
            stream: None,
            applied: None,
            last_heard: Duration::ZERO,
            events: Vec::new(),
            timing: None,
        }
    }

    /// Records, from now on, when each setpoint is applied and when it was due.
    pub fn record_timing(&mut self) {
        self.timing = Some(Vec::new());
    }

    /// `(applied, due)` for each setpoint applied since [`Device::record_timing`].
    pub fn timing(&self) -> &[(Duration, Duration)] {
        self.timing.as_deref().unwrap_or_default()
    }

    /// The joints, rad.
    pub fn joints(&self) -> Joints {
        self.joints
    }

    /// The world: where the blocks are.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The mode.
    pub fn state(&self) -> State {
        self.state
    }

    /// The link's counts (frames received, damaged, lost).
    pub fn link(&self) -> &Link {
        &self.link
    }

    /// What happened since the last call.
    pub fn take_events(&mut self) -> Vec<Event> {
        std::mem::take(&mut self.events)
    }

    /// The latest time the device must be ticked again, if nothing arrives before: the next
    /// setpoint due, or the watchdog's deadline.
    pub fn next_wake(&self) -> Option<Duration> {
        let play = self
            .stream
            .as_ref()
            .and_then(|s| s.started.map(|_| s.next_play));
        let watchdog = matches!(self.state, State::Ready | State::Streaming)
            .then(|| self.last_heard + self.config.watchdog);
        play.into_iter().chain(watchdog).min()
    }

    /// One step: handles what arrived, then the watchdog, then plays what is due by `now`.
    /// Returns the bytes to send.
    pub fn tick(&mut self, now: Duration, arrived: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        let received = self.link.receive(arrived);
        for (k, r) in received.iter().enumerate() {
            match r {
                Received::Damaged => {}
                // A new host's hello follows whatever the last one left: not a loss.
                Received::Lost(_)
                    if matches!(
                        received.get(k + 1),
                        Some(Received::Message(Message::Hello { .. }))
                    ) => {}
                Received::Lost(n) => {
                    if self.connected && self.state != State::Faulted {
                        let s = if *n == 1 { "" } else { "s" };
                        let report = Report::new(
                            FaultKind::FrameLost,
                            format!("{n} frame{s} from the host lost or damaged"),
                        );
                        self.halt(now, report, &mut out);
                    }
                }
                Received::Message(m) => self.handle(now, m, &mut out),
            }
        }
        self.watch(now, &mut out);
        self.play(now, &mut out);
        out
    }

    fn handle(&mut self, now: Duration, message: &Message, out: &mut Vec<u8>) {
        if let Message::Hello { version } = message {
            self.hello(now, *version, out);
            return;
        }
        if !self.connected {
            return;
        }
        self.last_heard = now;
        match message {
            Message::Enable { on } => {
                self.stream = None;
                self.applied = None;
                self.velocity = Joints::zeros();
                if *on {
                    self.state = State::Ready;
                    self.fault = None;
                } else if self.state != State::Faulted {
                    // Switching the drives off leaves a fault latched until they come on.
                    self.state = State::Disabled;
                }
                self.feedback(now, out);
            }
            Message::Stream { period_us, prefill } => self.start(now, *period_us, *prefill, out),
            Message::Setpoint(sp) => self.queue(now, sp, out),
            Message::Stop => {
                if self.state == State::Streaming {
                    self.state = State::Ready;
                }
                self.stream = None;
                self.velocity = Joints::zeros();
                self.events.push(Event::Stopped);
                self.feedback(now, out);
            }
            Message::Heartbeat => self.feedback(now, out),
            Message::QueryWorld => {
                let count = self.world.blocks.len().min(usize::from(u16::MAX)) as u16;
                self.link.send(&Message::World { count }, out);
                for (i, b) in self
                    .world
                    .blocks
                    .iter()
                    .enumerate()
                    .take(usize::from(count))
                {
                    let p = b.pose.translation.vector;
                    let block = Block {
                        index: i as u16,
                        name: text(&b.name),
                        position: [p.x, p.y, p.z],
                        yaw: b.yaw(),
                        size: b.size.into(),
                        held: self.world.held.is_some_and(|h| h.block == i),
                    };
                    self.link.send(&Message::Block(block), out);
                }
            }
            // The device's own messages, echoed back: nothing to do.
            Message::Hello { .. }
            | Message::Welcome(_)
            | Message::Feedback(_)
            | Message::Fault(_)
            | Message::World { .. }
            | Message::Block(_) => {}
        }
    }

    fn hello(&mut self, now: Duration, version: u16, out: &mut Vec<u8>) {
        self.link.restart();
        if version != VERSION {
            self.connected = false;
            let report = Report {
                value: f64::from(version),
                limit: f64::from(VERSION),
                ..Report::new(
                    FaultKind::Version,
                    format!("this device speaks protocol version {VERSION}, not {version}"),
                )
            };
            self.send_fault(&report, out);
            return;
        }
        // A new session: drives off, nothing queued, any fault of the last one forgotten.
        self.connected = true;
        self.state = State::Disabled;
        self.fault = None;
        self.stream = None;
        self.applied = None;
        self.velocity = Joints::zeros();
        self.last_heard = now;
        self.events.push(Event::Connected);
        let welcome = Welcome {
            version: VERSION,
            dof: DOF as u8,
            queue: self.config.queue,
            watchdog_ms: self.config.watchdog.as_millis().min(u128::from(u16::MAX)) as u16,
            min_period_us: micros(self.config.min_period),
            max_period_us: micros(self.config.max_period),
            simulated: true,
        };
        self.link.send(&Message::Welcome(welcome), out);
    }

    fn start(&mut self, now: Duration, period_us: u32, prefill: u16, out: &mut Vec<u8>) {
        if self.state != State::Ready {
            return self.refuse_when_off(now, "a stream", out);
        }
        let period = Duration::from_micros(u64::from(period_us));
        if period < self.config.min_period || period > self.config.max_period {
            let report = Report {
                value: f64::from(period_us),
                limit: f64::from(micros(self.config.min_period)),
                ..Report::new(
                    FaultKind::BadRequest,
                    format!(
                        "a period of {period_us} us is outside {}..{} us",
                        micros(self.config.min_period),
                        micros(self.config.max_period)
                    ),
                )
            };
            return self.halt(now, report, out);
        }
        if prefill == 0 || prefill > self.config.queue {
            let report = Report::new(
                FaultKind::BadRequest,
                format!("a prefill of {prefill} is outside 1..{}", self.config.queue),
            );
            return self.halt(now, report, out);
        }
        self.stream = Some(Stream {
            period,
            prefill: usize::from(prefill),
            queue: VecDeque::with_capacity(usize::from(self.config.queue)),
            next_index: 0,
            complete: false,
            started: None,
            next_play: now,
        });
        self.applied = None;
        self.state = State::Streaming;
        self.events.push(Event::Streaming { period });
        self.feedback(now, out);
    }

    fn queue(&mut self, now: Duration, sp: &Setpoint, out: &mut Vec<u8>) {
        match self.state {
            State::Faulted => return,
            State::Disabled | State::Ready => {
                return self.refuse_when_off(now, "a setpoint", out);
            }
            State::Streaming => {}
        }
        let capacity = usize::from(self.config.queue);
        let Some(stream) = self.stream.as_mut() else {
            return;
        };
        let report = if sp.index != stream.next_index || stream.complete {
            Some(Report {
                index: Some(sp.index),
                ..Report::new(
                    FaultKind::OutOfOrder,
                    format!(
                        "setpoint {} arrived where {} was due",
                        sp.index, stream.next_index
                    ),
                )
            })
        } else if stream.queue.len() >= capacity {
            Some(Report {
                index: Some(sp.index),
                ..Report::new(
                    FaultKind::Overflow,
                    format!("setpoint {} found the queue of {capacity} full", sp.index),
                )
            })
        } else if let Some(j) = sp.joints.iter().position(|v| !v.is_finite()) {
            Some(Report {
                index: Some(sp.index),
                joint: Some(j),
                ..Report::new(
                    FaultKind::BadRequest,
                    format!("setpoint {} gives joint {} no number", sp.index, j + 1),
                )
            })
        } else {
            stream.next_index = sp.index.wrapping_add(1);
            stream.complete = sp.last;
            stream.queue.push_back(*sp);
            None
        };
        if let Some(report) = report {
            self.halt(now, report, out);
        }
    }

    /// A stream or setpoint with the drives off: refused, and nothing moves.
    fn refuse_when_off(&mut self, now: Duration, what: &str, out: &mut Vec<u8>) {
        let report = Report::new(
            FaultKind::NotEnabled,
            format!("{what} while the drives are off or no stream was opened"),
        );
        self.halt(now, report, out);
    }

    fn watch(&mut self, now: Duration, out: &mut Vec<u8>) {
        let on = matches!(self.state, State::Ready | State::Streaming);
        if self.connected && on && now > self.last_heard + self.config.watchdog {
            let silent = now.saturating_sub(self.last_heard);
            let report = Report {
                value: silent.as_secs_f64(),
                limit: self.config.watchdog.as_secs_f64(),
                ..Report::new(
                    FaultKind::Watchdog,
                    format!("nothing from the host for {} ms", silent.as_millis()),
                )
            };
            self.halt(now, report, out);
        }
    }

    /// Plays every setpoint due by `now`.
    fn play(&mut self, now: Duration, out: &mut Vec<u8>) {
        loop {
            let Some(stream) = self.stream.as_mut() else {
                return;
            };
            if stream.started.is_none() {
                let ready = stream.queue.len() >= stream.prefill || stream.complete;
                if !ready {
                    return;
                }
                stream.started = Some(now);
                stream.next_play = now;
            }
            if now < stream.next_play {
                return;
            }
            let due = stream.next_play;
            let period = stream.period;
            let Some(sp) = stream.queue.pop_front() else {
                let report = Report {
                    index: Some(stream.next_index),
                    ..Report::new(
                        FaultKind::Underrun,
                        format!(
                            "the queue ran empty: setpoint {} had not arrived",
                            stream.next_index
                        ),
                    )
                };
                return self.halt(now, report, out);
            };
            stream.next_play += period;
            if !self.apply(now, &sp, period, out) {
                return;
            }
            if let Some(timing) = self.timing.as_mut() {
                timing.push((now, due));
            }
            if sp.last {
                self.finish(now, &sp, period, out);
                return;
            }
        }
    }

    /// Moves the arm to a setpoint, after checking it: false when the device halted.
    fn apply(&mut self, now: Duration, sp: &Setpoint, period: Duration, out: &mut Vec<u8>) -> bool {
        let q = Joints::from(sp.joints);
        let dt = period.as_secs_f64();
        let velocity = (q - self.joints) / dt;
        let acceleration = (velocity - self.velocity) / dt;
        if let Some(report) = self.beyond_limits(sp.index, &q, &velocity, &acceleration) {
            self.halt(now, report, out);
            return false;
        }
        // The world as it would be there: what the cup carries, takes or lets go.
        let flange = self.robot.flange(&q);
        let mut world = self.world.clone();
        world.carry(&flange);
        if sp.suction != self.suction {
            world.switch_suction(sp.suction, &flange, self.robot.suction());
        }
        let held = world.held.map(|h| h.block);
        let probe = self.collider.probe_pressing(
            &q,
            &Isometry3::identity(),
            &world.blocks,
            held,
            &mut self.presses,
        );
        if let Some(hit) = probe.hits.first() {
            // The arm stops short of the contact, where it was, as for a limit.
            let report = Report {
                index: Some(sp.index),
                value: -hit.depth,
                ..Report::new(
                    FaultKind::Collision,
                    format!(
                        "the {} would hit the {} ({:.1} mm deep)",
                        hit.between.0, hit.between.1, hit.depth
                    ),
                )
            };
            self.halt(now, report, out);
            return false;
        }
        self.joints = q;
        self.velocity = velocity;
        self.applied = Some(sp.index);
        self.world = world;
        self.suction = sp.suction;
        self.feedback(now, out);
        true
    }

    /// The stream's last setpoint applied: the arm holds still, which its speed must allow.
    fn finish(&mut self, now: Duration, sp: &Setpoint, period: Duration, out: &mut Vec<u8>) {
        let stop = -self.velocity / period.as_secs_f64();
        let still = self.joints;
        if let Some(report) = self.beyond_limits(sp.index, &still, &Joints::zeros(), &stop) {
            let report = Report {
                detail: format!("the stream ends with the arm moving: {}", report.detail),
                ..report
            };
            return self.halt(now, report, out);
        }
        self.velocity = Joints::zeros();
        self.stream = None;
        self.state = State::Ready;
        self.events.push(Event::Finished {
            setpoints: sp.index.wrapping_add(1),
        });
        self.feedback(now, out);
    }

    /// The first limit a step breaks, if any.
    fn beyond_limits(
        &self,
        index: u32,
        q: &Joints,
        velocity: &Joints,
        acceleration: &Joints,
    ) -> Option<Report> {
        let keep = 1.0 + self.config.slack;
        for (j, l) in self.robot.limits().iter().enumerate() {
            let found = if l.excess(q[j]) > LIMIT_TOLERANCE {
                Some((FaultKind::PositionLimit, q[j], l.nearest_limit(q[j]), "deg"))
            } else if velocity[j].abs() > l.max_velocity * keep {
                Some((
                    FaultKind::VelocityLimit,
                    velocity[j],
                    l.max_velocity,
                    "deg/s",
                ))
            } else if acceleration[j].abs() > l.max_acceleration * keep {
                let limit = l.max_acceleration;
                Some((
                    FaultKind::AccelerationLimit,
                    acceleration[j],
                    limit,
                    "deg/s^2",
                ))
            } else {
                None
            };
            if let Some((kind, value, limit, unit)) = found {
                return Some(Report {
                    kind,
                    index: Some(index),
                    joint: Some(j),
                    value,
                    limit,
                    detail: format!(
                        "setpoint {index} needs joint {} at {:.3} {unit}; its limit is {:.3} {unit}",
                        j + 1,
                        value.to_degrees(),
                        limit.abs().to_degrees()
                    ),
                });
            }
        }
        None
    }

    /// Halts: the queue dropped, the joints held where they are, the fault latched and sent.
    fn halt(&mut self, now: Duration, report: Report, out: &mut Vec<u8>) {
        self.stream = None;
        self.velocity = Joints::zeros();
        self.state = State::Faulted;
        self.fault = Some(report.kind);
        self.send_fault(&report, out);
        self.events.push(Event::Halted {
            kind: report.kind,
            at: now,
            detail: report.detail,
        });
        self.feedback(now, out);
    }

    fn send_fault(&mut self, report: &Report, out: &mut Vec<u8>) {
        let fault = Fault {
            kind: report.kind,
            index: report.index,
            joint: report.joint.map(|j| j as u8),
            value: report.value,
            limit: report.limit,
            detail: text(&report.detail),
        };
        self.link.send(&Message::Fault(fault), out);
    }

    fn feedback(&mut self, now: Duration, out: &mut Vec<u8>) {
        let queue = self.stream.as_ref().map_or(0, |s| s.queue.len());
        let feedback = Feedback {
            time_us: now.as_micros().min(u128::from(u64::MAX)) as u64,
            applied: self.applied,
            joints: self.joints.into(),
            suction: self.suction,
            state: self.state,
            fault: self.fault,
            queue: queue.min(usize::from(u16::MAX)) as u16,
        };
        self.link.send(&Message::Feedback(feedback), out);
    }
}

fn micros(d: Duration) -> u32 {
    d.as_micros().min(u128::from(u32::MAX)) as u32
}
