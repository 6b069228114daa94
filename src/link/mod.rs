//! The serial link to the arm: the protocol's frames on a byte stream, and the ports they
//! travel on.
//!
//! - [`Link`] (pure) numbers and encodes what one side sends, and decodes what it receives,
//!   telling good messages from damaged frames and from frames that never arrived (a gap in
//!   the other side's sequence numbers). The executor and the simulated arm each keep one.
//! - [`port`] is the I/O: the [`port::Port`] trait over a serial port (the serialport crate)
//!   or one end of a pseudo-terminal, which is what the simulator and every test use, so that
//!   they take the same code path as the hardware.
//! - [`proxy`] sits on a pseudo-terminal between two ends and damages, drops or delays what
//!   passes, or paces it to a baud rate: how the tests and the link benchmark put faults and a
//!   real line's speed between the executor and the simulator.

pub mod port;
pub mod proxy;

use armscript_protocol::{Decoder, Encoder, FrameError, MAX_FRAME, Message, Sequence};

/// What arrived on the link.
#[derive(Clone, Debug, PartialEq)]
pub enum Received {
    /// A good frame's message.
    Message(Message),
    /// Bytes that were not a good frame (a CRC or encoding error, or too long).
    Damaged,
    /// This many frames never arrived: found by the sequence number of the frame after them,
    /// whose message follows.
    Lost(u16),
}

/// One side's end of the link: what it sends is numbered and framed, what it receives
/// decoded and checked for gaps.
#[derive(Clone, Debug, Default)]
pub struct Link {
    encoder: Encoder,
    decoder: Decoder,
    sequence: Sequence,
    /// Frames sent.
    pub sent: u64,
    /// Good frames received.
    pub received: u64,
    /// Damaged frames received.
    pub damaged: u64,
    /// Frames lost on the way here.
    pub lost: u64,
}

impl Link {
    /// A new session: the first frame sent is number 0, any number is taken first.
    pub fn new() -> Link {
        Link::default()
    }

    /// Starts a new session on the same link (after a handshake): numbering starts again on
    /// both sides; what was half received is kept.
    pub fn restart(&mut self) {
        self.encoder = Encoder::new();
        self.sequence.reset();
    }

    /// Appends `message`, framed, to `out`.
    pub fn send(&mut self, message: &Message, out: &mut Vec<u8>) {
        let mut buf = [0u8; MAX_FRAME];
        // Every message fits in a frame (the protocol's tests show the largest).
        if let Ok(bytes) = self.encoder.encode(message, &mut buf) {
            out.extend_from_slice(bytes);
            self.sent += 1;
        }
    }

    /// Decodes `bytes`, which may hold parts of frames: what they complete, in order.
    pub fn receive(&mut self, bytes: &[u8]) -> Vec<Received> {
        let mut found = Vec::new();
        for &byte in bytes {
            match self.decoder.push(byte) {
                None => {}
                Some(Ok(frame)) => {
                    if let Err(missed) = self.sequence.check(frame.seq) {
                        self.lost += u64::from(missed);
                        found.push(Received::Lost(missed));
                    }
                    self.received += 1;
                    found.push(Received::Message(frame.message));
                }
                Some(Err(FrameError::Damaged | FrameError::TooLong)) => {
                    self.damaged += 1;
                    found.push(Received::Damaged);
                }
            }
        }
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_one_end_sends_the_other_receives_and_gaps_are_told() {
        let (mut host, mut device) = (Link::new(), Link::new());
        let mut wire = Vec::new();
        host.send(&Message::Hello { version: 1 }, &mut wire);
        host.send(&Message::Heartbeat, &mut wire);
        let mut dropped = Vec::new();
        host.send(&Message::Stop, &mut dropped);
        host.send(&Message::QueryWorld, &mut wire);
        // Half a frame now, the rest later.
        let (first, rest) = wire.split_at(5);
        let mut got = device.receive(first);
        assert!(got.is_empty());
        got.extend(device.receive(rest));
        assert_eq!(
            got,
            vec![
                Received::Message(Message::Hello { version: 1 }),
                Received::Message(Message::Heartbeat),
                Received::Lost(1),
                Received::Message(Message::QueryWorld),
            ]
        );
        assert_eq!((device.received, device.lost, host.sent), (3, 1, 4));
        // Damage is reported, and the next good frame follows on without a gap.
        let mut wire = Vec::new();
        host.send(&Message::Heartbeat, &mut wire);
        wire[2] ^= 0x40;
        let mut next = Vec::new();
        host.send(&Message::Stop, &mut next);
        assert_eq!(device.receive(&wire), vec![Received::Damaged]);
        assert_eq!(
            device.receive(&next),
            vec![Received::Lost(1), Received::Message(Message::Stop)]
        );
    }
}
