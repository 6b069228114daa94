//! Opening a session: hello and welcome, the arm's state, and (on a simulator) where the
//! blocks are. Also the world query alone, for the end of a run.

use std::io;
use std::time::Duration;

use super::Failure;
use super::machine::{Machine, MachineStep};
use crate::link::{Link, Received};
use crate::protocol::{Block, DOF, FaultKind, Feedback, Message, VERSION, Welcome};

/// How long to wait for each answer before asking again.
const RETRY: Duration = Duration::from_millis(500);
/// How many times to ask.
const TRIES: u32 = 4;

/// What a device told about itself.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceInfo {
    /// Its welcome.
    pub welcome: Welcome,
    /// Its state when the session opened.
    pub feedback: Feedback,
    /// Where its blocks are (a simulator; `None` from an arm).
    pub blocks: Option<Vec<Block>>,
}

#[derive(Clone, Debug, PartialEq)]
enum Phase {
    Start,
    Welcome,
    Feedback(Welcome),
    World {
        welcome: Welcome,
        feedback: Feedback,
        count: Option<u16>,
        blocks: Vec<Block>,
    },
}

/// The handshake machine.
pub struct Connect<'l> {
    link: &'l mut Link,
    phase: Phase,
    /// When the current question was asked (none yet), and how many times.
    asked: Option<Duration>,
    tries: u32,
}

impl<'l> Connect<'l> {
    /// A new session on `link`.
    pub fn new(link: &'l mut Link) -> Connect<'l> {
        Connect {
            link,
            phase: Phase::Start,
            asked: None,
            tries: 0,
        }
    }

    /// Asks an open session's simulator where its blocks are (after a run).
    pub fn world(link: &'l mut Link, welcome: Welcome, feedback: Feedback) -> Connect<'l> {
        Connect {
            link,
            phase: Phase::World {
                welcome,
                feedback,
                count: None,
                blocks: Vec::new(),
            },
            asked: None,
            tries: 0,
        }
    }

    fn ask(&mut self, now: Duration, out: &mut Vec<u8>) {
        // Asked again, the answer starts again: what came of the last one is dropped.
        if let Phase::World { count, blocks, .. } = &mut self.phase {
            *count = None;
            blocks.clear();
        }
        let question = match &self.phase {
            Phase::Start | Phase::Welcome => {
                // A lone zero first ends whatever half frame the device holds.
                out.push(0);
                Message::Hello { version: VERSION }
            }
            Phase::Feedback(_) => Message::Heartbeat,
            Phase::World { .. } => Message::QueryWorld,
        };
        self.link.send(&question, out);
        self.asked = Some(now);
        self.tries += 1;
    }

    fn next_phase(&mut self, phase: Phase, now: Duration, out: &mut Vec<u8>) {
        self.phase = phase;
        self.tries = 0;
        self.ask(now, out);
    }

    fn what(&self) -> &'static str {
        match self.phase {
            Phase::Start | Phase::Welcome => "a welcome",
            Phase::Feedback(_) => "the arm's state",
            Phase::World { .. } => "where the blocks are",
        }
    }
}

fn failed(reason: impl Into<String>) -> Failure {
    Failure::Handshake {
        reason: reason.into(),
    }
}

impl Connect<'_> {
    /// Takes one message: the session, once it is complete, or a failure.
    fn answer(
        &mut self,
        now: Duration,
        message: Message,
        out: &mut Vec<u8>,
    ) -> Option<Result<DeviceInfo, Failure>> {
        let phase = std::mem::replace(&mut self.phase, Phase::Start);
        self.phase = match (phase, message) {
            (Phase::Welcome, Message::Welcome(w)) => {
                if w.version != VERSION {
                    let why = format!(
                        "the device speaks protocol version {}, this program {VERSION}",
                        w.version
                    );
                    return Some(Err(failed(why)));
                }
                if usize::from(w.dof) != DOF {
                    return Some(Err(failed(format!(
                        "the device has {} joints, not {DOF}",
                        w.dof
                    ))));
                }
                self.next_phase(Phase::Feedback(w), now, out);
                return None;
            }
            (Phase::Welcome, Message::Fault(f)) if f.kind == FaultKind::Version => {
                return Some(Err(failed(f.detail.as_str())));
            }
            (Phase::Feedback(welcome), Message::Feedback(feedback)) if welcome.simulated => {
                let world = Phase::World {
                    welcome,
                    feedback,
                    count: None,
                    blocks: Vec::new(),
                };
                self.next_phase(world, now, out);
                return None;
            }
            (Phase::Feedback(welcome), Message::Feedback(feedback)) => {
                return Some(Ok(DeviceInfo {
                    welcome,
                    feedback,
                    blocks: None,
                }));
            }
            (
                Phase::World {
                    welcome,
                    feedback,
                    mut blocks,
                    mut count,
                },
                message,
            ) => {
                match message {
                    Message::World { count: c } => count = Some(c),
                    Message::Block(b) => blocks.push(b),
                    // An arm has no world to tell.
                    Message::Fault(f) if f.kind == FaultKind::Unsupported => {
                        return Some(Ok(DeviceInfo {
                            welcome,
                            feedback,
                            blocks: None,
                        }));
                    }
                    _ => {}
                }
                if count.is_some_and(|c| blocks.len() >= usize::from(c)) {
                    return Some(Ok(DeviceInfo {
                        welcome,
                        feedback,
                        blocks: Some(blocks),
                    }));
                }
                Phase::World {
                    welcome,
                    feedback,
                    count,
                    blocks,
                }
            }
            // Anything else (feedback from before, say) is not the answer.
            (phase, _) => phase,
        };
        None
    }
}

impl Machine for Connect<'_> {
    type Output = Result<DeviceInfo, Failure>;

    fn tick(&mut self, now: Duration, arrived: &[u8]) -> MachineStep<Self::Output> {
        let mut out = Vec::new();
        if self.phase == Phase::Start {
            self.phase = Phase::Welcome;
        }
        if self.asked.is_none() {
            self.ask(now, &mut out);
            return MachineStep::send(out);
        }
        let received = self.link.receive(arrived);
        let welcome_next = |k: usize| {
            matches!(
                received.get(k + 1),
                Some(Received::Message(Message::Welcome(_)))
            )
        };
        for (k, r) in received.iter().enumerate() {
            match r.clone() {
                Received::Message(m) => {
                    if let Some(done) = self.answer(now, m, &mut out) {
                        return MachineStep::done(out, done);
                    }
                }
                // Before the welcome, noise and numbers from an earlier session mean nothing;
                // a welcome to a hello asked again starts the device's numbering again.
                Received::Damaged => {}
                Received::Lost(_) if self.phase == Phase::Welcome || welcome_next(k) => {}
                Received::Lost(n) => {
                    let why = format!("{n} frames lost in the handshake");
                    return MachineStep::done(out, Err(failed(why)));
                }
            }
        }
        if self.asked.is_some_and(|asked| now >= asked + RETRY) {
            if self.tries >= TRIES {
                let waited = RETRY * TRIES;
                let why = format!(
                    "no answer with {} in {:.1} s",
                    self.what(),
                    waited.as_secs_f64()
                );
                return MachineStep::done(out, Err(failed(why)));
            }
            self.ask(now, &mut out);
        }
        MachineStep::send(out)
    }

    fn next_wake(&self) -> Duration {
        self.asked.unwrap_or_default() + RETRY
    }

    fn awaiting(&self) -> bool {
        self.phase != Phase::Start
    }

    fn interrupt(&mut self, _now: Duration) -> MachineStep<Self::Output> {
        MachineStep::done(Vec::new(), Err(Failure::Interrupted))
    }

    fn link_failed(&mut self, _now: Duration, error: &io::Error) -> Self::Output {
        Err(failed(super::port_words(error)))
    }
}
