//! A man in the middle of the link, for tests and benchmarks: it opens a device's
//! pseudo-terminal as a host would, offers a pseudo-terminal of its own to the real host, and
//! passes frames between them, damaging, dropping, delaying or cutting them as told, and
//! pacing them to a baud rate as a real serial line would.
//!
//! Frames are counted per direction from 0 at the first (a frame ends at its zero byte; a lone
//! zero is no frame), so a fault can be put on the 200th frame, say, whatever the timing.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::port::{HeldOpen, Port, Pty, Serial};

/// Which way bytes travel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// From the host to the device.
    ToDevice,
    /// From the device to the host.
    ToHost,
}

/// Something done to the link, at the `frame`-th frame (from 0) going `direction`.
#[derive(Clone, Debug, PartialEq)]
pub enum Fault {
    /// One byte in the middle of the frame changed.
    Corrupt {
        /// Which way.
        direction: Direction,
        /// Which frame.
        frame: u64,
    },
    /// The frame never arrives.
    Drop {
        /// Which way.
        direction: Direction,
        /// Which frame.
        frame: u64,
    },
    /// These bytes arrive just before the frame (line noise).
    Garbage {
        /// Which way.
        direction: Direction,
        /// Which frame.
        frame: u64,
        /// The noise.
        bytes: Vec<u8>,
    },
    /// Nothing more goes this way for `length`, then everything held back arrives at once.
    Stall {
        /// Which way.
        direction: Direction,
        /// The frame the stall starts with.
        frame: u64,
        /// How long.
        length: Duration,
    },
    /// The link is cut for good (as a cable pulled): the host's end hangs up, and the device
    /// hears nothing more.
    Cut {
        /// Which way the frame goes.
        direction: Direction,
        /// The frame that never makes it.
        frame: u64,
    },
}

impl Fault {
    fn applies(&self, way: Direction, n: u64) -> bool {
        let (direction, frame) = match self {
            Fault::Corrupt { direction, frame }
            | Fault::Drop { direction, frame }
            | Fault::Garbage {
                direction, frame, ..
            }
            | Fault::Stall {
                direction, frame, ..
            }
            | Fault::Cut { direction, frame } => (*direction, *frame),
        };
        direction == way && frame == n
    }
}

/// How the proxy behaves.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProxyConfig {
    /// Pace each direction to this many bits per second (10 bits a byte, as 8N1 sends them); a
    /// frame arrives when its last byte would have. `None`: as fast as the pseudo-terminals go.
    pub baud: Option<u32>,
    /// What to do to which frames.
    pub faults: Vec<Fault>,
}

/// When a fault was carried out.
#[derive(Clone, Debug, PartialEq)]
pub struct Injection {
    /// The fault, as configured.
    pub fault: Fault,
    /// When its frame reached the proxy.
    pub at: Instant,
    /// When the last frame before it in the same direction was passed on, if one was: what the
    /// far end last heard, which is what a watchdog there counts from.
    pub previous: Option<Instant>,
    /// The frame as it arrived, before the fault (its zero delimiter last).
    pub frame: Vec<u8>,
}

/// A running proxy. Dropping it cuts the link.
pub struct Proxy {
    /// The path the host opens instead of the device's.
    pub path: String,
    injected: Arc<Mutex<Vec<Injection>>>,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
    _held: HeldOpen,
}

impl Proxy {
    /// Opens the device at `device_path` and starts passing frames.
    pub fn start(device_path: &str, config: ProxyConfig) -> std::io::Result<Proxy> {
        let device = Serial::open(device_path, config.baud.unwrap_or(115_200))?;
        let Pty {
            device_end: host,
            path,
            held,
        } = Pty::open()?;
        let injected = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let config = Arc::new(config);
        let mut threads = Vec::new();
        for (way, from, to) in [
            (Direction::ToDevice, host.try_clone()?, device.try_clone()?),
            (Direction::ToHost, device, host),
        ] {
            let pass = Pass {
                way,
                from,
                to,
                config: Arc::clone(&config),
                injected: Arc::clone(&injected),
                stop: Arc::clone(&stop),
            };
            threads.push(std::thread::spawn(move || pass.run()));
        }
        Ok(Proxy {
            path,
            injected,
            stop,
            threads,
            _held: held,
        })
    }

    /// The faults carried out so far, in order.
    pub fn injected(&self) -> Vec<Injection> {
        self.injected.lock().map(|v| v.clone()).unwrap_or_default()
    }
}

impl Drop for Proxy {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// One direction of the proxy.
struct Pass {
    way: Direction,
    from: Serial,
    to: Serial,
    config: Arc<ProxyConfig>,
    injected: Arc<Mutex<Vec<Injection>>>,
    stop: Arc<AtomicBool>,
}

impl Pass {
    fn run(mut self) {
        let mut frame = Vec::new();
        let mut count = 0u64;
        let mut line_free = Instant::now();
        let mut passed: Option<Instant> = None;
        let mut buf = [0u8; 512];
        while !self.stop.load(Ordering::SeqCst) {
            let Ok(n) = self.from.read(&mut buf, Duration::from_millis(1)) else {
                break;
            };
            // When these bytes were there to be sent: none of them starts before.
            let arrived = Instant::now();
            for &byte in &buf[..n] {
                frame.push(byte);
                if byte != 0 {
                    continue;
                }
                let mut out = std::mem::take(&mut frame);
                let now = Instant::now();
                // A lone zero (a sender flushing the receiver) is passed on, and not counted.
                let real = out.len() > 1;
                let faults = self.config.faults.iter();
                let due = faults.filter(|f| real && f.applies(self.way, count));
                for fault in due {
                    if let Ok(mut log) = self.injected.lock() {
                        log.push(Injection {
                            fault: fault.clone(),
                            at: now,
                            previous: passed,
                            frame: out.clone(),
                        });
                    }
                    match fault {
                        Fault::Corrupt { .. } => {
                            let middle = out.len() / 2;
                            out[middle] ^= 0x24;
                        }
                        Fault::Drop { .. } => out.clear(),
                        Fault::Garbage { bytes, .. } => {
                            out.splice(0..0, bytes.iter().copied());
                        }
                        Fault::Stall { length, .. } => std::thread::sleep(*length),
                        Fault::Cut { .. } => {
                            // Both directions stop and drop their ends of the link.
                            self.stop.store(true, Ordering::SeqCst);
                            return;
                        }
                    }
                }
                if real {
                    count += 1;
                }
                if let Some(baud) = self.config.baud {
                    // The frame is on the line from when it arrived (or the line came free)
                    // until its last bit is sent; a late wake-up here is caught up on the next
                    // frames, not added to them.
                    let on_line =
                        Duration::from_secs_f64(out.len() as f64 * 10.0 / f64::from(baud));
                    line_free = line_free.max(arrived) + on_line;
                    if let Some(wait) = line_free.checked_duration_since(Instant::now()) {
                        std::thread::sleep(wait);
                    }
                }
                if self.to.write_all(&out).is_err() {
                    self.stop.store(true, Ordering::SeqCst);
                    return;
                }
                if real && !out.is_empty() {
                    passed = Some(Instant::now());
                }
            }
        }
    }
}
