//! The executor: a checked plan run on the arm, or on the simulated arm, over the serial link.
//!
//! Each part of a run is a pure state machine ([`machine::Machine`]: the time and the bytes
//! that arrived in, the bytes to send out), so every fault can be played deterministically in
//! a test; [`drive::drive`] runs one on a port and a clock, real or simulated:
//!
//! 1. [`connect::Connect`]: hello, welcome, the arm's state, and on a simulator where the
//!    blocks are;
//! 2. [`run::run`] plans again from that state if it is not the one the script starts from;
//! 3. [`stream::Streamer`]: the plan's setpoints, one per period on absolute deadlines and a
//!    fixed lead ahead, the feedback watched for faults, silence, lost frames and following
//!    error, and a stop sent at once when anything goes wrong or Ctrl-C is pressed;
//! 4. on a simulator, the blocks where the run left them, and every `expect` evaluated on them.

pub mod connect;
pub mod connection;
pub mod drive;
pub mod machine;
pub mod run;
pub mod stream;

use crate::protocol::{Fault, FaultKind};

/// Why a run stopped before its end.
#[derive(Clone, Debug, PartialEq)]
pub enum Failure {
    /// No session could be opened.
    Handshake {
        /// Why, in words.
        reason: String,
    },
    /// The link failed: the port, the device's silence, lost or damaged frames.
    Link {
        /// Why, in words.
        reason: String,
    },
    /// The device halted and said why.
    Device {
        /// Its report.
        fault: Fault,
    },
    /// The arm is too far from where it was sent.
    Following {
        /// The joint, from 0.
        joint: usize,
        /// By how much, rad.
        error: f64,
    },
    /// Stopped by the user (Ctrl-C).
    Interrupted,
}

impl Failure {
    /// Whether the link failed (exit code 3) rather than the run (exit code 1): the handshake,
    /// the port, silence, lost frames, and the faults a device reports for them.
    pub fn is_link(&self) -> bool {
        match self {
            Failure::Handshake { .. } | Failure::Link { .. } => true,
            Failure::Device { fault } => !matches!(
                fault.kind,
                FaultKind::PositionLimit
                    | FaultKind::VelocityLimit
                    | FaultKind::AccelerationLimit
                    | FaultKind::Collision
            ),
            Failure::Following { .. } | Failure::Interrupted => false,
        }
    }

    /// What happened, in words.
    pub fn describe(&self) -> String {
        match self {
            Failure::Handshake { reason } => format!("no session with the device: {reason}"),
            Failure::Link { reason } => format!("the link to the device failed: {reason}"),
            Failure::Device { fault } => {
                format!(
                    "the arm halted: {}: {}",
                    fault_words(fault.kind),
                    fault.detail
                )
            }
            Failure::Following { joint, error } => format!(
                "joint {} is {:.2} deg from where it was sent",
                joint + 1,
                error.to_degrees()
            ),
            Failure::Interrupted => "stopped by Ctrl-C".to_string(),
        }
    }
}

/// What a failed port means, in words: `the device hung up`.
pub fn port_words(error: &std::io::Error) -> String {
    match error.kind() {
        std::io::ErrorKind::BrokenPipe => "the device hung up".to_string(),
        std::io::ErrorKind::UnexpectedEof => "the device closed the link".to_string(),
        std::io::ErrorKind::TimedOut => "a write timed out: the device does not read".to_string(),
        _ => format!("the port failed: {error}"),
    }
}

/// A fault kind in words.
pub fn fault_words(kind: FaultKind) -> &'static str {
    match kind {
        FaultKind::PositionLimit => "joint position limit",
        FaultKind::VelocityLimit => "joint speed limit",
        FaultKind::AccelerationLimit => "joint acceleration limit",
        FaultKind::Collision => "collision",
        FaultKind::Underrun => "setpoint queue ran empty",
        FaultKind::Overflow => "setpoint queue overflowed",
        FaultKind::Watchdog => "watchdog",
        FaultKind::FrameLost => "frames from the host lost",
        FaultKind::OutOfOrder => "setpoint out of turn",
        FaultKind::NotEnabled => "not enabled",
        FaultKind::BadRequest => "bad request",
        FaultKind::Version => "protocol version",
        FaultKind::Unsupported => "unsupported request",
    }
}

#[cfg(test)]
mod tests;
