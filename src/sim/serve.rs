//! The loop that drives a simulated arm: it owns the port and reads the clock, and hands
//! both to the pure [`Device`].

use std::io;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use super::device::{Device, Event};
use crate::clock::Clock;
use crate::link::port::{Port, Pty};

/// The longest the loop waits before it looks at the stop flag again.
const IDLE: Duration = Duration::from_millis(5);

/// Runs `device` on `port` until `stop` is set or the port fails. On the wall clock it wakes
/// when bytes arrive or when the device is next due; on simulated time, whenever bytes arrive
/// or the time moves. `on_event` hears what the device reports.
pub fn serve(
    device: &mut Device,
    port: &mut dyn Port,
    clock: &Clock,
    stop: &AtomicBool,
    on_event: &mut dyn FnMut(&Event),
) -> io::Result<()> {
    let mut buf = [0u8; 4096];
    let mut last_tick = None;
    while !stop.load(Ordering::SeqCst) {
        let now = clock.now();
        let n = if clock.is_simulated() {
            let n = port.read(&mut buf, Duration::ZERO)?;
            if n == 0 && last_tick == Some(now) {
                clock.wait_past(now, Duration::from_millis(1));
                continue;
            }
            n
        } else {
            let wait = device
                .next_wake()
                .map_or(IDLE, |t| t.saturating_sub(now))
                .min(IDLE);
            port.read(&mut buf, wait)?
        };
        let now = clock.now();
        let out = device.tick(now, &buf[..n]);
        last_tick = Some(now);
        port.write_all(&out)?;
        for event in device.take_events() {
            on_event(&event);
        }
    }
    Ok(())
}

/// A simulated arm served on a pseudo-terminal by a thread of its own.
pub struct Running {
    /// The path a host opens to reach it.
    pub path: String,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<(Device, io::Result<()>)>>,
}

impl Running {
    /// Serves `device` on a new pseudo-terminal on `clock`; `on_event` hears what it reports.
    pub fn start(
        mut device: Device,
        clock: Clock,
        mut on_event: Box<dyn FnMut(&Event) + Send>,
    ) -> io::Result<Running> {
        let pty = Pty::open()?;
        let path = pty.path.clone();
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let thread = std::thread::spawn(move || {
            let Pty {
                mut device_end,
                held,
                ..
            } = pty;
            let result = serve(&mut device, &mut device_end, &clock, &flag, &mut *on_event);
            drop(held);
            (device, result)
        });
        Ok(Running {
            path,
            stop,
            thread: Some(thread),
        })
    }

    /// Stops serving and gives the device back, as it is now.
    pub fn stop(mut self) -> Option<Device> {
        self.stop.store(true, Ordering::SeqCst);
        self.thread.take()?.join().ok().map(|(device, _)| device)
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
