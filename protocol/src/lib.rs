//! The serial protocol between a host running armscript and a ZJU-I arm, or the simulated arm
//! that speaks it over a pseudo-terminal: the messages, how they are framed, and how damage
//! and loss are told apart from good frames. `docs/protocol.md` in the armscript repository
//! is the specification; this crate is its reference implementation.
//!
//! It is `no_std` and allocates nothing, so that the arm's firmware can use it as it is.
//!
//! - A [`Frame`] is a sequence number and a [`Message`], serialized with postcard, followed by
//!   its CRC-32C ([`CRC`]), the whole COBS-encoded and ended by a zero byte. A zero never
//!   occurs inside a frame, so a receiver that starts in the middle of one, or reads garbage,
//!   finds the next frame at the next zero.
//! - [`Encoder`] numbers and encodes frames; [`Decoder`] takes bytes one at a time and gives
//!   each frame, or why the bytes before a zero were not one; [`Sequence`] tells a lost frame
//!   from the next one.

#![no_std]

#[cfg(test)]
extern crate std;

use postcard::ser_flavors::{Cobs, Slice, crc::CrcModifier};
use serde::{Deserialize, Serialize};

/// The protocol version this crate speaks. A device answers a [`Message::Hello`] of another
/// version with a [`FaultKind::Version`] fault.
pub const VERSION: u16 = 1;

/// Joints of the arm.
pub const DOF: usize = 6;

/// The longest frame on the wire, bytes: COBS overhead, CRC and the zero delimiter included.
/// A receiver discards anything longer.
pub const MAX_FRAME: usize = 192;

/// The longest text in a message (a block's name, a fault's detail), bytes of UTF-8.
pub const MAX_TEXT: usize = 64;

/// A short text of at most [`MAX_TEXT`] bytes.
pub type Text = heapless::String<MAX_TEXT>;

/// The CRC of every frame: CRC-32C (Castagnoli, as iSCSI uses), over the serialized frame,
/// appended little-endian before COBS encoding.
pub const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISCSI);

/// `text`, cut at a character boundary to fit in a [`Text`].
pub fn text(text: &str) -> Text {
    let mut cut = text.len().min(MAX_TEXT);
    while !text.is_char_boundary(cut) {
        cut -= 1;
    }
    let mut out = Text::new();
    // Cannot fail: `cut` bytes fit.
    let _ = out.push_str(&text[..cut]);
    out
}

/// One frame: the sender's sequence number (one more than the frame before, wrapping) and a
/// message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Counts the frames one side sends, from 0 at its first frame after a handshake.
    pub seq: u16,
    /// What it says.
    pub message: Message,
}

/// Every message, in both directions. The order is the wire format (postcard writes the
/// variant's index): new messages are added at the end, never in between.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Message {
    /// Host: opens a session in this protocol version. The device answers [`Message::Welcome`]
    /// and starts counting the host's frames from this one.
    Hello {
        /// The host's [`VERSION`].
        version: u16,
    },
    /// Host: switch the drives on (clearing a latched fault) or off. The watchdog runs while
    /// they are on.
    Enable {
        /// On or off.
        on: bool,
    },
    /// Host: a stream of setpoints follows, one every `period_us`, numbered from 0. The device
    /// starts playing them once it holds `prefill` of them (or the last one).
    Stream {
        /// The control period, µs.
        period_us: u32,
        /// How many setpoints the device queues before it plays the first.
        prefill: u16,
    },
    /// Host: the next setpoint of the stream.
    Setpoint(Setpoint),
    /// Host: halt now. The device drops its queue and holds the joints where they are.
    Stop,
    /// Host: still here (feeds the watchdog when no setpoint is due). Answered with
    /// [`Message::Feedback`].
    Heartbeat,
    /// Host: where are the blocks? A simulator answers [`Message::World`] and one
    /// [`Message::Block`] per block; an arm, [`FaultKind::Unsupported`].
    QueryWorld,
    /// Device: the answer to [`Message::Hello`].
    Welcome(Welcome),
    /// Device: the arm's state, after every setpoint it applies and in answer to a heartbeat.
    Feedback(Feedback),
    /// Device: something went wrong; the device has halted (see [`FaultKind`]).
    Fault(Fault),
    /// Device: the answer to [`Message::QueryWorld`]: this many [`Message::Block`]s follow.
    World {
        /// Number of blocks.
        count: u16,
    },
    /// Device: one block of the world.
    Block(Block),
}

/// A joint target at one tick of the stream.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Setpoint {
    /// Its number in the stream: setpoint `k` is played `k` periods after setpoint 0.
    pub index: u32,
    /// Joint targets, rad, joint 1 first.
    pub joints: [f64; DOF],
    /// Whether the suction is on once the arm is there.
    pub suction: bool,
    /// Whether this is the stream's last setpoint (the arm then holds still).
    pub last: bool,
}

/// What a device is.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Welcome {
    /// The device's [`VERSION`].
    pub version: u16,
    /// Its joints.
    pub dof: u8,
    /// How many setpoints its queue holds.
    pub queue: u16,
    /// Its watchdog: it halts when no frame arrives for this long while enabled, ms.
    pub watchdog_ms: u16,
    /// The shortest control period it can play, µs.
    pub min_period_us: u32,
    /// The longest control period it accepts, µs.
    pub max_period_us: u32,
    /// Whether it is a simulator (which answers [`Message::QueryWorld`]).
    pub simulated: bool,
}

/// The device's mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum State {
    /// Drives off: setpoints are refused.
    Disabled,
    /// Drives on, holding still, ready for a stream.
    Ready,
    /// Playing (or queueing) a stream.
    Streaming,
    /// Halted by a fault, until enabled again.
    Faulted,
}

/// The arm's state as the device measures it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Feedback {
    /// The device's clock, µs since it started.
    pub time_us: u64,
    /// The index of the last setpoint of the current stream applied, if any.
    pub applied: Option<u32>,
    /// Measured joints, rad.
    pub joints: [f64; DOF],
    /// Whether the suction is on.
    pub suction: bool,
    /// The mode.
    pub state: State,
    /// The latched fault, while faulted.
    pub fault: Option<FaultKind>,
    /// Setpoints queued and not yet played.
    pub queue: u16,
}

/// Why a device halted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FaultKind {
    /// A setpoint beyond a joint's position limit.
    PositionLimit,
    /// A setpoint that needs more than a joint's speed limit from the one before.
    VelocityLimit,
    /// A setpoint that needs more than a joint's acceleration limit.
    AccelerationLimit,
    /// The arm touched something (simulator).
    Collision,
    /// The queue ran empty before the stream's last setpoint.
    Underrun,
    /// More setpoints arrived than the queue holds.
    Overflow,
    /// No frame from the host within the watchdog's time while enabled.
    Watchdog,
    /// A frame from the host was lost or damaged (a gap in its sequence numbers).
    FrameLost,
    /// A setpoint out of turn: not the next index of the stream.
    OutOfOrder,
    /// A setpoint or stream while the drives are off, or a setpoint with no stream.
    NotEnabled,
    /// A value the device cannot take: a period out of its range, a prefill past its queue, a
    /// joint that is not a number.
    BadRequest,
    /// The host speaks another protocol version.
    Version,
    /// A request this device does not serve (the world query, on an arm).
    Unsupported,
}

/// A fault report. The device has halted (except for [`FaultKind::Version`] and
/// [`FaultKind::Unsupported`], which change nothing).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fault {
    /// What went wrong.
    pub kind: FaultKind,
    /// The setpoint it concerns, if one.
    pub index: Option<u32>,
    /// The joint it concerns (0-based), if one.
    pub joint: Option<u8>,
    /// The value found (rad, rad/s or rad/s² for a limit; the host's version for
    /// [`FaultKind::Version`]).
    pub value: f64,
    /// The limit it broke, in the same unit.
    pub limit: f64,
    /// More, in words: what hit what, for a collision.
    pub detail: Text,
}

/// A block of the simulator's world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Block {
    /// Its place in the scene's list of blocks, from 0.
    pub index: u16,
    /// Its name in the scene.
    pub name: Text,
    /// Its bottom-face centre, mm, base frame.
    pub position: [f64; 3],
    /// Its turn about the vertical, rad.
    pub yaw: f64,
    /// Its full extents along its own x, y, z, mm.
    pub size: [f64; 3],
    /// Whether the cup holds it.
    pub held: bool,
}

/// Why bytes could not be made into a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Longer than [`MAX_FRAME`] before its zero.
    TooLong,
    /// Not a valid COBS encoding, a wrong CRC, or not a message.
    Damaged,
}

/// A frame that cannot be encoded: it does not fit in the buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Overflow;

/// Numbers frames and encodes them for the wire.
#[derive(Clone, Debug, Default)]
pub struct Encoder {
    next: u16,
}

impl Encoder {
    /// An encoder whose first frame is number 0.
    pub const fn new() -> Encoder {
        Encoder { next: 0 }
    }

    /// The sequence number the next frame gets.
    pub fn next_seq(&self) -> u16 {
        self.next
    }

    /// Encodes `message` as the next frame into `buf` ([`MAX_FRAME`] bytes always suffice):
    /// the bytes to send, the zero delimiter last.
    pub fn encode<'b>(
        &mut self,
        message: &Message,
        buf: &'b mut [u8],
    ) -> Result<&'b mut [u8], Overflow> {
        let frame = Frame {
            seq: self.next,
            message: message.clone(),
        };
        let bytes = encode(&frame, buf)?;
        self.next = self.next.wrapping_add(1);
        Ok(bytes)
    }
}

/// Encodes one frame into `buf`: postcard, CRC-32C, COBS, a zero.
pub fn encode<'b>(frame: &Frame, buf: &'b mut [u8]) -> Result<&'b mut [u8], Overflow> {
    let cobs = Cobs::try_new(Slice::new(buf)).map_err(|_| Overflow)?;
    postcard::serialize_with_flavor(frame, CrcModifier::new(cobs, CRC.digest()))
        .map_err(|_| Overflow)
}

/// Decodes the bytes of one frame, its zero delimiter left out (they are decoded in place).
/// The body must be exactly a frame and its CRC: a byte more is damage.
pub fn decode(bytes: &mut [u8]) -> Result<Frame, FrameError> {
    let n = cobs::decode_in_place(bytes).map_err(|_| FrameError::Damaged)?;
    let raw = bytes.get(..n).ok_or(FrameError::Damaged)?;
    match postcard::de_flavors::crc::take_from_bytes_u32(raw, CRC.digest()) {
        Ok((frame, [])) => Ok(frame),
        _ => Err(FrameError::Damaged),
    }
}

/// Gathers received bytes into frames.
#[derive(Clone, Debug)]
pub struct Decoder {
    buf: [u8; MAX_FRAME],
    len: usize,
    too_long: bool,
}

impl Default for Decoder {
    fn default() -> Decoder {
        Decoder::new()
    }
}

impl Decoder {
    /// A decoder waiting for the start of a frame.
    pub const fn new() -> Decoder {
        Decoder {
            buf: [0; MAX_FRAME],
            len: 0,
            too_long: false,
        }
    }

    /// Takes one received byte: at a zero, the frame the bytes since the last zero make, or
    /// why they make none. A zero with nothing before it (as a sender may send to flush a
    /// receiver's partial frame) gives nothing.
    pub fn push(&mut self, byte: u8) -> Option<Result<Frame, FrameError>> {
        if byte != 0 {
            // A frame and its zero take at most MAX_FRAME bytes.
            if self.len < MAX_FRAME - 1 {
                self.buf[self.len] = byte;
                self.len += 1;
            } else {
                self.too_long = true;
            }
            return None;
        }
        let result = if self.too_long {
            Some(Err(FrameError::TooLong))
        } else if self.len == 0 {
            None
        } else {
            Some(decode(&mut self.buf[..self.len]))
        };
        self.len = 0;
        self.too_long = false;
        result
    }
}

/// Follows the other side's sequence numbers to find lost frames.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sequence {
    next: Option<u16>,
}

impl Sequence {
    /// Expecting any number first.
    pub const fn new() -> Sequence {
        Sequence { next: None }
    }

    /// Forgets the numbers seen (a new session starts).
    pub fn reset(&mut self) {
        self.next = None;
    }

    /// Takes the number of a frame just received: `Err(n)` when `n` frames were lost before it.
    pub fn check(&mut self, seq: u16) -> Result<(), u16> {
        let expected = self.next;
        self.next = Some(seq.wrapping_add(1));
        match expected {
            Some(e) if e != seq => Err(seq.wrapping_sub(e)),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests;
