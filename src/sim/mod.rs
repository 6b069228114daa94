//! The simulated ZJU-I: a device that speaks the armscript protocol on a pseudo-terminal, with
//! the same robot model and world rules as the checker. It is what `arm run` talks to when no
//! `--port` is given, what `arm sim --pty` serves, and what every link test runs against.
//!
//! - [`device`]: the arm itself, a pure state machine (time and bytes in, bytes out).
//! - [`serve`]: the loop that drives it on a port, on the wall clock or on simulated time.

pub mod device;
pub mod serve;

pub use device::{Config, Device, Event};
pub use serve::{Running, serve};

#[cfg(test)]
mod tests;
