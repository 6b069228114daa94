//! What the executor's loop drives: a pure state machine that takes the time and the bytes
//! that arrived, and says what to send and, once done, how it ended.

use std::io;
use std::time::Duration;

/// One step of a machine.
#[derive(Debug)]
pub struct MachineStep<O> {
    /// Bytes to send now.
    pub send: Vec<u8>,
    /// How it ended, once it has.
    pub done: Option<O>,
}

impl<O> MachineStep<O> {
    /// Bytes to send, and not done.
    pub fn send(send: Vec<u8>) -> MachineStep<O> {
        MachineStep { send, done: None }
    }

    /// Bytes to send, and done.
    pub fn done(send: Vec<u8>, done: O) -> MachineStep<O> {
        MachineStep {
            send,
            done: Some(done),
        }
    }
}

/// A part of a run on the link: the handshake, the stream, the final query.
pub trait Machine {
    /// How it ends.
    type Output;

    /// One step at `now` with the bytes that arrived since the last.
    fn tick(&mut self, now: Duration, arrived: &[u8]) -> MachineStep<Self::Output>;

    /// The latest time it must be ticked again if nothing arrives.
    fn next_wake(&self) -> Duration;

    /// Whether it waits for the device to answer something due by now. On simulated time the
    /// loop gives the device real time to answer before it moves time on.
    fn awaiting(&self) -> bool;

    /// The user asked to stop (Ctrl-C): what to send, and how it ends.
    fn interrupt(&mut self, now: Duration) -> MachineStep<Self::Output>;

    /// The port failed (the device is gone): how it ends.
    fn link_failed(&mut self, now: Duration, error: &io::Error) -> Self::Output;
}
