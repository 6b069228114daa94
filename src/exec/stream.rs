//! Streaming a plan: the setpoints of the verified trajectory, every control period on
//! absolute deadlines, a fixed lead ahead of the device so that its queue rides out a host
//! hiccup (and topped up from its feedback, so that a device clock faster than the host's
//! cannot drain it); the device's feedback read as it comes, and every way a run can go wrong
//! watched for: device faults, silence, lost frames, a device that reports what it was not
//! sent, following error, Ctrl-C.

use std::io;
use std::time::Duration;

use super::Failure;
use super::machine::{Machine, MachineStep};
use crate::link::{Link, Received};
use crate::plan::trajectory::{EventKind, Trajectory};
use crate::protocol::{Feedback, Message, Setpoint, State, Welcome};
use crate::robot::Joints;

/// How far ahead of the device the host streams: the device's queue holds this much of the
/// motion, which is how long a host stall can be without changing anything.
pub const LEAD: Duration = Duration::from_millis(100);

/// The link counts as lost after this many periods without a word from the device, or the
/// device's own watchdog time if that is longer (but never less than [`MIN_SILENCE`]): the
/// host gives the device the patience the device gives the host. A desktop system can hold a
/// process up for tens of milliseconds (seen here: 50 ms), which must not end a run that the
/// device's queue rides out; lost and damaged frames, a device's fault and a port that hangs
/// up are all found at once, by other means.
pub const SILENT_PERIODS: u32 = 2;
/// The shortest silence taken for a lost link.
pub const MIN_SILENCE: Duration = Duration::from_millis(40);

/// How long the device has to switch its drives on, and then to play the first setpoint once
/// the stream opens: the prefill has to cross the line first (64 setpoints take 360 ms at
/// 115200 baud).
pub const STARTUP: Duration = Duration::from_secs(1);

/// The most setpoints one run streams: what the host keeps of a stream (the setpoints, and a
/// record of each applied) stays well under half a gigabyte. 11 hours at 20 ms, 33 minutes at
/// 1 ms.
pub const MAX_SETPOINTS: usize = 2_000_000;

/// The trajectory sampled for streaming: one setpoint per control period, and the statement
/// each comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct Setpoints {
    /// The setpoints, numbered from 0; the last says so.
    pub setpoints: Vec<Setpoint>,
    /// The mission instruction running at each (its statement).
    pub instructions: Vec<Option<usize>>,
    /// The control period.
    pub period: Duration,
    /// The `log` texts, each with the setpoint it is reached at.
    pub logs: Vec<(u32, String)>,
}

impl Setpoints {
    /// `trajectory` every `period` (the core sampler's ticks), the suction as its events
    /// leave it at each tick.
    pub fn new(trajectory: &Trajectory, period: Duration) -> Setpoints {
        let ticks = trajectory.ticks(period.as_secs_f64());
        let n = ticks.len();
        let mut logs = Vec::new();
        let (setpoints, instructions) = ticks
            .enumerate()
            .map(|(k, tick)| {
                for e in tick.events {
                    if let EventKind::Log(text) = &e.kind {
                        logs.push((k as u32, text.clone()));
                    }
                }
                let setpoint = Setpoint {
                    index: k as u32,
                    joints: tick.state.q.into(),
                    suction: tick.suction,
                    last: k + 1 == n,
                };
                let instruction = (tick.segment)
                    .and_then(|s| trajectory.segments.get(s))
                    .map(|s| s.instruction);
                (setpoint, instruction)
            })
            .unzip();
        Setpoints {
            setpoints,
            instructions,
            period,
            logs,
        }
    }

    /// The time of setpoint `index` in the plan.
    pub fn time(&self, index: u32) -> Duration {
        self.period * index
    }
}

/// One setpoint the device applied, as the log records it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Applied {
    /// Its index.
    pub index: u32,
    /// What was sent, rad.
    pub commanded: Joints,
    /// What the device measured once it applied it (none when that feedback was lost).
    pub measured: Option<Joints>,
    /// The suction as the device reported it.
    pub suction: Option<bool>,
}

/// How a stream ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Streamed {
    /// Why it stopped before its end, and at which setpoint (the one due, or the one the
    /// device names).
    pub failure: Option<(Failure, Option<u32>)>,
    /// Every setpoint the device applied, in order.
    pub applied: Vec<Applied>,
    /// Setpoints sent.
    pub sent: u32,
    /// The largest difference between a commanded and a measured joint, rad.
    pub max_following_error: f64,
    /// The fewest setpoints the device's queue held while it was playing and the host still
    /// had setpoints to send: how close it came to running empty.
    pub min_queue: Option<u16>,
    /// How late each setpoint after the first `lead` was sent, against its deadline.
    pub send_lateness: Vec<Duration>,
    /// The device's last feedback.
    pub last_feedback: Option<Feedback>,
    /// How long the stream ran on the host's clock.
    pub duration: Duration,
    /// When the failure was found and the stop sent, on the host's clock from the stream's
    /// start.
    pub found_at: Option<Duration>,
    /// After a failure, whether the device said it had halted (none when the port failed).
    pub halt_confirmed: Option<bool>,
}

impl Streamed {
    /// A stream that never started, for `failure`.
    pub fn failed(failure: Failure) -> Streamed {
        Streamed {
            failure: Some((failure, None)),
            ..Streamed::nothing()
        }
    }

    /// Nothing streamed yet.
    fn nothing() -> Streamed {
        Streamed {
            failure: None,
            applied: Vec::new(),
            sent: 0,
            max_following_error: 0.0,
            min_queue: None,
            send_lateness: Vec::new(),
            last_feedback: None,
            duration: Duration::ZERO,
            found_at: None,
            halt_confirmed: None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// Nothing sent yet.
    Start,
    /// Drives switched on at `since`; the device's word that it is ready is awaited.
    Enabling {
        since: Duration,
    },
    /// The stream is open.
    Streaming,
    /// Stop sent after a failure (again every period): the device's word that it halted is
    /// awaited, so that the record is complete up to where the arm stands.
    Stopping {
        until: Duration,
        stopped: Duration,
    },
    Done,
}

/// How long, after sending stop, the host waits for the device to say it halted (at least;
/// three periods if that is longer).
pub const STOP_CONFIRMATION: Duration = Duration::from_millis(50);

/// The streaming machine.
pub struct Streamer<'a> {
    link: &'a mut Link,
    plan: &'a Setpoints,
    /// Setpoints streamed ahead of the device.
    lead: u32,
    /// The device's queue.
    capacity: u32,
    /// The longest the device may be silent once it plays.
    silence: Duration,
    /// The longest the host stays silent: a heartbeat goes out when nothing else did.
    keepalive: Duration,
    max_following_error: f64,
    phase: Phase,
    /// When the stream opened.
    t0: Duration,
    /// When setpoint 0 was played, by the device's first feedback: the schedule's start.
    anchor: Option<Duration>,
    /// The time of the last tick.
    now: Duration,
    /// The device has said it streams.
    streaming: bool,
    last_heard: Duration,
    last_sent: Duration,
    result: Streamed,
}

impl<'a> Streamer<'a> {
    /// Streams `plan` on `link` to the device that sent `welcome` (its queue and watchdog); a
    /// following error above `max_following_error` (rad) stops the run.
    pub fn new(
        link: &'a mut Link,
        plan: &'a Setpoints,
        welcome: &Welcome,
        max_following_error: f64,
    ) -> Streamer<'a> {
        let period = plan.period.max(Duration::from_micros(1));
        let wanted = LEAD.as_nanos().div_ceil(period.as_nanos()).max(1);
        let capacity = u32::from(welcome.queue).max(1);
        let lead = (wanted.min(u128::from(capacity)) as u32).max(1);
        let watchdog = Duration::from_millis(u64::from(welcome.watchdog_ms));
        let keepalive = if watchdog.is_zero() {
            period
        } else {
            period.min(watchdog / 2)
        };
        Streamer {
            link,
            plan,
            lead,
            capacity,
            silence: (period * SILENT_PERIODS).max(watchdog).max(MIN_SILENCE),
            keepalive,
            max_following_error,
            phase: Phase::Start,
            t0: Duration::ZERO,
            anchor: None,
            now: Duration::ZERO,
            streaming: false,
            last_heard: Duration::ZERO,
            last_sent: Duration::ZERO,
            result: Streamed::nothing(),
        }
    }

    /// What has happened so far: the setpoints applied.
    pub fn progress(&self) -> &Streamed {
        &self.result
    }

    /// Setpoints in the plan.
    fn count(&self) -> u32 {
        self.plan.setpoints.len() as u32
    }

    /// When setpoint `k` is due to be sent: the first `lead` at once, then one a period from
    /// when the device began to play, on the device's pace: the prefill's time on the line does
    /// not eat into the lead.
    fn due(&self, k: u32) -> Duration {
        if k < self.lead {
            return self.t0;
        }
        match self.anchor {
            Some(anchor) => anchor + self.plan.period * (k - self.lead),
            None => Duration::MAX,
        }
    }

    /// The index of the last setpoint applied, if any.
    fn applied(&self) -> Option<u32> {
        self.result.applied.last().map(|a| a.index)
    }

    /// The setpoint after the last one applied: where a failure found the stream.
    fn next_to_apply(&self) -> u32 {
        self.applied().map_or(0, |a| a + 1)
    }

    /// The setpoint the device should be playing at `now`.
    fn playing(&self, now: Duration) -> u32 {
        let Some(anchor) = self.anchor else {
            return 0;
        };
        let elapsed = now.saturating_sub(anchor).as_nanos();
        let k = elapsed / self.plan.period.as_nanos().max(1);
        (k.min(u128::from(u32::MAX)) as u32).min(self.count().saturating_sub(1))
    }

    /// How long the device may be silent: a few periods once it plays, [`STARTUP`] before.
    fn silence_allowed(&self) -> Duration {
        if self.applied().is_some() {
            self.silence
        } else {
            STARTUP
        }
    }

    /// Whether setpoint `sent` may go now: it is due on the schedule, or the device's queue
    /// holds less than the lead (its clock runs ahead of the host's); and the queue has room.
    fn may_send(&self, now: Duration) -> bool {
        let k = self.result.sent;
        let behind = k < self.next_to_apply().saturating_add(self.lead) && self.anchor.is_some();
        let in_flight = k.saturating_sub(self.next_to_apply());
        k < self.count() && in_flight < self.capacity && (self.due(k) <= now || behind)
    }

    /// Ends the stream: what happened.
    fn finish(&mut self, now: Duration) -> Streamed {
        self.phase = Phase::Done;
        let mut result = self.result.clone();
        result.duration = now.saturating_sub(self.t0);
        result
    }

    /// Stops the arm for `failure` at setpoint `index`, and waits for the device to say so.
    fn fail(&mut self, now: Duration, out: &mut Vec<u8>, failure: Failure, index: Option<u32>) {
        self.link.send(&Message::Stop, out);
        self.result.failure = Some((failure, index));
        self.result.found_at = Some(now.saturating_sub(self.t0));
        self.result.halt_confirmed = Some(false);
        let until = now + (self.plan.period * 3).max(STOP_CONFIRMATION);
        self.phase = Phase::Stopping {
            until,
            stopped: now,
        };
    }

    /// A feedback: the setpoints it says were applied, recorded; a failure if it says what
    /// cannot be.
    fn feedback(&mut self, f: &Feedback) -> Option<(Failure, Option<u32>)> {
        self.result.last_feedback = Some(*f);
        // Until the device says it streams, a count it gives is from an earlier stream.
        self.streaming |= f.state == State::Streaming;
        let index = f.applied.filter(|_| self.streaming)?;
        let from = self.next_to_apply();
        if index >= self.result.sent || index.saturating_add(1) < from {
            let reason = format!(
                "the device reports setpoint {index} applied, with {} sent and {} applied before",
                self.result.sent, from
            );
            return Some((Failure::Link { reason }, Some(from)));
        }
        let measured = Joints::from(f.joints);
        for k in from..=index {
            let commanded = Joints::from(self.plan.setpoints[k as usize].joints);
            let this = k == index;
            self.result.applied.push(Applied {
                index: k,
                commanded,
                measured: this.then_some(measured),
                suction: this.then_some(f.suction),
            });
        }
        if self.anchor.is_none() {
            // The device played setpoint 0 `index` periods before this.
            self.anchor = Some(self.now.saturating_sub(self.plan.period * index));
        }
        // A joint that is not a number is as far from where it was sent as can be.
        let commanded = Joints::from(self.plan.setpoints[index as usize].joints);
        let error = (measured - commanded).map(|e| if e.is_finite() { e } else { f64::INFINITY });
        let joint = error.iamax();
        let worst = error[joint].abs();
        self.result.max_following_error = self.result.max_following_error.max(worst);
        if worst > self.max_following_error {
            return Some((
                Failure::Following {
                    joint,
                    error: worst,
                },
                Some(index),
            ));
        }
        // The queue's depth while the host still has setpoints to send (at the end it drains).
        if f.state == State::Streaming && self.result.sent < self.count() {
            let q = self.result.min_queue.get_or_insert(f.queue);
            *q = (*q).min(f.queue);
        }
        None
    }

    /// What arrived while streaming: a failure found, or the end of the stream.
    fn received(&mut self, now: Duration, received: Received, out: &mut Vec<u8>) -> bool {
        let at = self.next_to_apply();
        match received {
            Received::Damaged => {}
            Received::Lost(n) => {
                let s = if n == 1 { "" } else { "s" };
                let reason = format!("{n} frame{s} from the device lost or damaged");
                self.fail(now, out, Failure::Link { reason }, Some(at));
            }
            Received::Message(Message::Fault(fault)) => {
                let index = fault.index.filter(|i| *i < self.count()).or(Some(at));
                // The device has halted already; stop all the same.
                self.fail(now, out, Failure::Device { fault }, index);
            }
            Received::Message(Message::Feedback(f)) => {
                self.last_heard = now;
                if let Some((failure, index)) = self.feedback(&f) {
                    self.fail(now, out, failure, index);
                } else if f.state == State::Faulted {
                    let reason = "the device reports a fault it did not send".to_string();
                    self.fail(now, out, Failure::Link { reason }, Some(at));
                } else if f.state == State::Ready
                    && self.applied() == Some(self.count().saturating_sub(1))
                {
                    return true;
                }
            }
            Received::Message(_) => self.last_heard = now,
        }
        false
    }

    /// Enabling: what arrived, until the device says its drives are on.
    fn enabling(&mut self, now: Duration, since: Duration, arrived: &[u8], out: &mut Vec<u8>) {
        for received in self.link.receive(arrived) {
            match received {
                Received::Message(Message::Feedback(f)) if f.state == State::Ready => {
                    // Ready: the stream opens, and the prefill goes at once.
                    self.last_heard = now;
                    self.t0 = now;
                    let period_us = self.plan.period.as_micros().min(u128::from(u32::MAX)) as u32;
                    let prefill = self.lead.min(self.count()).max(1) as u16;
                    self.link.send(&Message::Stream { period_us, prefill }, out);
                    self.phase = Phase::Streaming;
                    return;
                }
                Received::Message(Message::Fault(fault)) => {
                    return self.fail(now, out, Failure::Device { fault }, Some(0));
                }
                Received::Lost(n) => {
                    let reason = format!("{n} frames from the device lost as it enabled");
                    return self.fail(now, out, Failure::Link { reason }, Some(0));
                }
                _ => {}
            }
        }
        if now > since + STARTUP {
            let reason = "the device did not switch its drives on within 1 s".to_string();
            self.fail(now, out, Failure::Link { reason }, Some(0));
        }
    }

    /// Stopping: what arrived is recorded, until the device says it halted; stop again every
    /// period.
    fn stopping(&mut self, now: Duration, arrived: &[u8], out: &mut Vec<u8>) -> bool {
        let Phase::Stopping { until, stopped } = self.phase else {
            return false;
        };
        for received in self.link.receive(arrived) {
            if let Received::Message(Message::Feedback(f)) = received {
                let _ = self.feedback(&f);
                if f.state != State::Streaming {
                    self.result.halt_confirmed = Some(true);
                    return true;
                }
            }
        }
        if now >= until {
            return true;
        }
        if now >= stopped + self.plan.period {
            self.link.send(&Message::Stop, out);
            self.phase = Phase::Stopping {
                until,
                stopped: now,
            };
        }
        false
    }
}

impl Machine for Streamer<'_> {
    type Output = Streamed;

    fn tick(&mut self, now: Duration, arrived: &[u8]) -> MachineStep<Streamed> {
        let mut out = Vec::new();
        self.now = now;
        let mut arrived = arrived;
        match self.phase {
            Phase::Start => {
                self.link.send(&Message::Enable { on: true }, &mut out);
                self.phase = Phase::Enabling { since: now };
                self.last_sent = now;
                return MachineStep::send(out);
            }
            Phase::Enabling { since } => {
                self.enabling(now, since, arrived, &mut out);
                if self.phase != Phase::Streaming {
                    return MachineStep::send(out);
                }
                // Ready: on to the stream, whose prefill goes out with it.
                arrived = &[];
            }
            Phase::Stopping { .. } => {
                if self.stopping(now, arrived, &mut out) {
                    return MachineStep::done(out, self.finish(now));
                }
                return MachineStep::send(out);
            }
            Phase::Done => return MachineStep::done(out, self.finish(now)),
            Phase::Streaming => {}
        }
        for received in self.link.receive(arrived) {
            if matches!(self.phase, Phase::Stopping { .. }) {
                // The rest of what arrived counts towards the confirmation.
                if let Received::Message(Message::Feedback(f)) = &received {
                    let _ = self.feedback(f);
                    if f.state != State::Streaming {
                        self.result.halt_confirmed = Some(true);
                        return MachineStep::done(out, self.finish(now));
                    }
                }
                continue;
            }
            if self.received(now, received, &mut out) {
                return MachineStep::done(out, self.finish(now));
            }
        }
        if matches!(self.phase, Phase::Stopping { .. }) {
            return MachineStep::send(out);
        }
        if now > self.last_heard + self.silence_allowed() {
            let silent = now.saturating_sub(self.last_heard);
            let reason = format!("no word from the device for {} ms", silent.as_millis());
            let at = self.next_to_apply();
            self.fail(now, &mut out, Failure::Link { reason }, Some(at));
            return MachineStep::send(out);
        }
        let before = self.result.sent;
        while self.may_send(now) {
            let k = self.result.sent;
            if k >= self.lead {
                self.result
                    .send_lateness
                    .push(now.saturating_sub(self.due(k)));
            }
            self.link.send(
                &Message::Setpoint(self.plan.setpoints[k as usize]),
                &mut out,
            );
            self.result.sent += 1;
        }
        if self.result.sent > before {
            self.last_sent = now;
        } else if now >= self.last_sent + self.keepalive {
            // Nothing went out for a while: the watchdog is fed all the same.
            self.link.send(&Message::Heartbeat, &mut out);
            self.last_sent = now;
        }
        MachineStep::send(out)
    }

    fn next_wake(&self) -> Duration {
        match self.phase {
            Phase::Stopping { until, stopped } => return until.min(stopped + self.plan.period),
            Phase::Enabling { since } => {
                return (since + STARTUP).min(self.last_sent + self.keepalive);
            }
            Phase::Start | Phase::Done => return self.now,
            Phase::Streaming => {}
        }
        let k = self.result.sent;
        let room = k < self.count() && k.saturating_sub(self.next_to_apply()) < self.capacity;
        let send = if room { self.due(k) } else { Duration::MAX };
        send.min(self.last_heard + self.silence_allowed() + Duration::from_micros(1))
            .min(self.last_sent + self.keepalive)
    }

    fn awaiting(&self) -> bool {
        // The feedback of the setpoint due by now, or the end of the stream.
        let last = self.count().saturating_sub(1);
        match self.phase {
            Phase::Streaming => {
                (self.applied()).is_none_or(|a| a < self.playing(self.now) || a == last)
            }
            Phase::Enabling { .. } | Phase::Stopping { .. } => true,
            Phase::Start | Phase::Done => false,
        }
    }

    fn interrupt(&mut self, now: Duration) -> MachineStep<Streamed> {
        let mut out = Vec::new();
        match self.phase {
            // Nothing has moved: nothing to stop.
            Phase::Start => {
                self.result.failure = Some((Failure::Interrupted, Some(0)));
                return MachineStep::done(out, self.finish(now));
            }
            Phase::Enabling { .. } | Phase::Streaming => {
                let at = self.next_to_apply();
                self.fail(now, &mut out, Failure::Interrupted, Some(at));
            }
            Phase::Stopping { .. } | Phase::Done => {}
        }
        MachineStep::send(out)
    }

    fn link_failed(&mut self, now: Duration, error: &io::Error) -> Streamed {
        // A failure found before the port failed is the one to report.
        if self.result.failure.is_none() {
            let reason = super::port_words(error);
            self.result.failure = Some((Failure::Link { reason }, Some(self.next_to_apply())));
            self.result.found_at = Some(now.saturating_sub(self.t0));
        }
        self.result.halt_confirmed = None;
        self.finish(now)
    }
}
