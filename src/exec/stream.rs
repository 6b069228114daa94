//! Streaming a plan: the setpoints of the verified trajectory, every control period on
//! absolute deadlines, a fixed lead ahead of the device so that its queue rides out a host
//! hiccup; the device's feedback read as it comes, and every way a run can go wrong watched
//! for: device faults, silence, lost frames, following error, Ctrl-C.

use std::io;
use std::time::Duration;

use super::Failure;
use super::machine::{Machine, Step};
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

/// How long the device has to play the first setpoint once the stream opens: the prefill has
/// to cross the line first (64 setpoints take 360 ms at 115200 baud).
pub const STARTUP: Duration = Duration::from_secs(1);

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
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Start,
    Streaming,
    /// Stop sent after a failure: the device's word that it halted is awaited, so that the
    /// record is complete up to where the arm stands.
    Stopping {
        until: Duration,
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
    silence: Duration,
    max_following_error: f64,
    phase: Phase,
    /// When the stream opened.
    t0: Duration,
    /// When the device's first feedback of a setpoint applied arrived: the schedule's start.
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
        let watchdog = Duration::from_millis(u64::from(welcome.watchdog_ms));
        let lead = (wanted.min(u128::from(capacity)) as u32).max(1);
        Streamer {
            link,
            plan,
            lead,
            capacity,
            silence: (period * SILENT_PERIODS).max(watchdog).max(MIN_SILENCE),
            max_following_error,
            phase: Phase::Start,
            t0: Duration::ZERO,
            anchor: None,
            now: Duration::ZERO,
            streaming: false,
            last_heard: Duration::ZERO,
            last_sent: Duration::ZERO,
            result: Streamed {
                failure: None,
                applied: Vec::new(),
                sent: 0,
                max_following_error: 0.0,
                min_queue: None,
                send_lateness: Vec::new(),
                last_feedback: None,
                duration: Duration::ZERO,
                found_at: None,
            },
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
    /// when the device began to play (its first feedback), on the device's pace: the prefill's
    /// time on the line does not eat into the lead.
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

    /// The setpoint the device should be playing at `now`.
    fn playing(&self, now: Duration) -> u32 {
        let Some(anchor) = self.anchor else {
            return 0;
        };
        let elapsed = now.saturating_sub(anchor).as_nanos();
        let k = elapsed / self.plan.period.as_nanos().max(1);
        (k.min(u128::from(u32::MAX)) as u32).min(self.count().saturating_sub(1))
    }

    /// Ends the stream: what happened.
    fn finish(&mut self, now: Duration, failure: Option<(Failure, Option<u32>)>) -> Streamed {
        self.phase = Phase::Done;
        let mut result = self.result.clone();
        result.failure = failure;
        result.duration = now.saturating_sub(self.t0);
        result
    }

    /// Stops the arm for `failure` at setpoint `index`, and waits for the device to say so.
    fn fail(&mut self, now: Duration, out: &mut Vec<u8>, failure: Failure, index: Option<u32>) {
        self.link.send(&Message::Stop, out);
        self.result.failure = Some((failure, index));
        self.result.found_at = Some(now.saturating_sub(self.t0));
        let until = now + (self.plan.period * 3).max(STOP_CONFIRMATION);
        self.phase = Phase::Stopping { until };
    }

    /// Stopping: what the device says, recorded; whether it says it has halted.
    fn confirms(&mut self, received: &Received) -> bool {
        match received {
            Received::Message(Message::Feedback(f)) => {
                let _ = self.feedback(f);
                f.state != State::Streaming
            }
            _ => false,
        }
    }

    /// Ends with the failure recorded, if any.
    fn end(&mut self, now: Duration, out: Vec<u8>) -> Step<Streamed> {
        let failure = self.result.failure.take();
        Step::done(out, self.finish(now, failure))
    }

    /// How long the device may be silent: a few periods once it plays, [`STARTUP`] before.
    fn silence_allowed(&self) -> Duration {
        if self.applied().is_some() {
            self.silence
        } else {
            STARTUP
        }
    }

    /// The setpoint after the last one applied: where a failure found the stream.
    fn next_to_apply(&self) -> u32 {
        self.applied().map_or(0, |a| a + 1)
    }

    /// A feedback: the setpoints it says were applied, recorded.
    fn feedback(&mut self, f: &Feedback) -> Option<(Failure, Option<u32>)> {
        let measured = Joints::from(f.joints);
        // Until the device says it streams, a count it gives is from an earlier stream.
        self.streaming |= f.state == State::Streaming;
        let applied = f.applied.filter(|_| self.streaming);
        if let Some(index) = applied {
            let from = self.applied().map_or(0, |a| a + 1);
            for k in from..=index.min(self.count().saturating_sub(1)) {
                let commanded = Joints::from(self.plan.setpoints[k as usize].joints);
                let this = k == index;
                self.result.applied.push(Applied {
                    index: k,
                    commanded,
                    measured: this.then_some(measured),
                    suction: this.then_some(f.suction),
                });
                if this {
                    // A joint that is not a number is as far from where it was sent as can be.
                    let error = (measured - commanded)
                        .map(|e| if e.is_finite() { e } else { f64::INFINITY });
                    let joint = error.iamax();
                    let worst = error[joint].abs();
                    self.result.max_following_error = self.result.max_following_error.max(worst);
                    if worst > self.max_following_error {
                        return Some((
                            Failure::Following {
                                joint,
                                error: worst,
                            },
                            Some(k),
                        ));
                    }
                }
            }
        }
        // The queue's depth while the host still has setpoints to send (at the end it drains).
        let feeding = self.result.sent < self.count();
        if f.state == State::Streaming && self.applied().is_some() && feeding {
            let q = self.result.min_queue.get_or_insert(f.queue);
            *q = (*q).min(f.queue);
        }
        self.result.last_feedback = Some(*f);
        None
    }
}

impl Machine for Streamer<'_> {
    type Output = Streamed;

    fn tick(&mut self, now: Duration, arrived: &[u8]) -> Step<Streamed> {
        let mut out = Vec::new();
        self.now = now;
        if self.phase == Phase::Start {
            self.phase = Phase::Streaming;
            self.t0 = now;
            self.last_heard = now;
            let period_us = self.plan.period.as_micros().min(u128::from(u32::MAX)) as u32;
            self.link.send(&Message::Enable { on: true }, &mut out);
            self.link.send(
                &Message::Stream {
                    period_us,
                    prefill: self.lead.min(self.count()).max(1) as u16,
                },
                &mut out,
            );
        }
        for received in self.link.receive(arrived) {
            if matches!(self.phase, Phase::Stopping { .. }) {
                if self.confirms(&received) {
                    return self.end(now, out);
                }
                continue;
            }
            let at = self.next_to_apply();
            match received {
                Received::Damaged => {}
                Received::Lost(n) => {
                    let s = if n == 1 { "" } else { "s" };
                    let reason = format!("{n} frame{s} from the device lost or damaged");
                    self.fail(now, &mut out, Failure::Link { reason }, Some(at));
                }
                Received::Message(Message::Fault(fault)) => {
                    let index = fault.index.or(Some(at));
                    // The device has halted already; stop all the same.
                    self.fail(now, &mut out, Failure::Device { fault }, index);
                }
                Received::Message(Message::Feedback(f)) => {
                    self.last_heard = now;
                    let result = self.feedback(&f);
                    if self.anchor.is_none() && self.applied().is_some() {
                        self.anchor = Some(now);
                    }
                    if let Some((failure, index)) = result {
                        self.fail(now, &mut out, failure, index);
                    } else if f.state == State::Faulted {
                        let reason = "the device reports a fault it did not send".to_string();
                        self.fail(now, &mut out, Failure::Link { reason }, Some(at));
                    } else if f.state == State::Ready
                        && self.applied() == Some(self.count().saturating_sub(1))
                    {
                        return Step::done(out, self.finish(now, None));
                    }
                }
                Received::Message(_) => self.last_heard = now,
            }
        }
        if let Phase::Stopping { until } = self.phase {
            if now >= until {
                return self.end(now, out);
            }
            return Step::send(out);
        }
        if now > self.last_heard + self.silence_allowed() {
            let silent = now.saturating_sub(self.last_heard);
            let reason = format!("no word from the device for {} ms", silent.as_millis());
            let at = self.next_to_apply();
            self.fail(now, &mut out, Failure::Link { reason }, Some(at));
            return Step::send(out);
        }
        let before = self.result.sent;
        while self.result.sent < self.count() && self.due(self.result.sent) <= now {
            let in_flight = self.result.sent.saturating_sub(self.next_to_apply());
            if in_flight >= self.capacity {
                break;
            }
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
        } else if now >= self.last_sent + self.plan.period {
            // Nothing due: the watchdog is fed all the same.
            self.link.send(&Message::Heartbeat, &mut out);
            self.last_sent = now;
        }
        Step::send(out)
    }

    fn next_wake(&self) -> Duration {
        if let Phase::Stopping { until } = self.phase {
            return until;
        }
        let send = if self.result.sent < self.count() {
            self.due(self.result.sent)
        } else {
            self.last_sent + self.plan.period
        };
        send.min(self.last_heard + self.silence_allowed() + Duration::from_micros(1))
            .min(self.last_sent + self.plan.period)
    }

    fn awaiting(&self) -> bool {
        // The feedback of the setpoint due by now, or the end of the stream.
        let last = self.count().saturating_sub(1);
        match self.phase {
            Phase::Streaming => {
                (self.applied()).is_none_or(|a| a < self.playing(self.now) || a == last)
            }
            Phase::Stopping { .. } => true,
            Phase::Start | Phase::Done => false,
        }
    }

    fn interrupt(&mut self, now: Duration) -> Step<Streamed> {
        let mut out = Vec::new();
        if self.phase == Phase::Streaming {
            let at = self.next_to_apply();
            self.fail(now, &mut out, Failure::Interrupted, Some(at));
        }
        Step::send(out)
    }

    fn link_failed(&mut self, now: Duration, error: &io::Error) -> Streamed {
        // A failure found before the port failed is the one to report.
        let failure = self.result.failure.take().or_else(|| {
            let reason = super::port_words(error);
            Some((Failure::Link { reason }, Some(self.next_to_apply())))
        });
        if self.result.found_at.is_none() {
            self.result.found_at = Some(now.saturating_sub(self.t0));
        }
        self.finish(now, failure)
    }
}
