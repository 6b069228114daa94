//! The loop that drives a machine on a port: it owns the clock and the port, hands the
//! machine the time and what arrived, sends what it says, and waits for the next thing to
//! happen. On the wall clock it wakes when bytes arrive or the machine is next due; on
//! simulated time it gives the device real time to answer what is due, then moves time on.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use super::machine::{Machine, MachineStep};
use crate::clock::Clock;
use crate::link::port::Port;

/// The longest the loop waits before it looks at the interrupt flag again.
const IDLE: Duration = Duration::from_millis(5);

/// On simulated time, how long (real time) the device has to answer before time moves on
/// without its answer (which the machine then finds missing).
const GRACE: Duration = Duration::from_secs(1);

/// Runs `machine` until it is done. `interrupt` set (by Ctrl-C) makes it stop; `on_tick`
/// sees the machine after every step (for progress).
pub fn drive<M: Machine>(
    machine: &mut M,
    port: &mut dyn Port,
    clock: &Clock,
    interrupt: &AtomicBool,
    on_tick: &mut dyn FnMut(&M),
) -> M::Output {
    let mut buf = vec![0u8; 4096];
    let mut arrived = 0;
    let mut interrupted = false;
    loop {
        let now = clock.now();
        let step = if interrupt.load(Ordering::SeqCst) && !interrupted {
            interrupted = true;
            // What arrived is taken first, so that the record misses nothing; with nothing
            // arrived, a machine that has not started ends without sending a byte.
            let mut step = if arrived > 0 {
                machine.tick(now, &buf[..arrived])
            } else {
                MachineStep::send(Vec::new())
            };
            if step.done.is_none() {
                let stop = machine.interrupt(now);
                step.send.extend(stop.send);
                step.done = stop.done;
            }
            step
        } else {
            machine.tick(now, &buf[..arrived])
        };
        let written = port.write_all(&step.send);
        on_tick(machine);
        if let Some(done) = step.done {
            return done;
        }
        if let Err(e) = written {
            return machine.link_failed(now, &e);
        }
        let wake = machine.next_wake();
        let read = if clock.is_simulated() {
            // What has arrived; while the machine waits for an answer, real time for it.
            let give_up = Instant::now() + GRACE;
            let mut wait = Duration::ZERO;
            loop {
                match port.read(&mut buf, wait) {
                    Ok(0) if machine.awaiting() && Instant::now() < give_up => {
                        wait = Duration::from_millis(1);
                    }
                    Ok(0) => {
                        clock.advance_to(wake);
                        break Ok(0);
                    }
                    other => break other,
                }
                if interrupt.load(Ordering::SeqCst) {
                    break Ok(0);
                }
            }
        } else {
            port.read(&mut buf, wake.saturating_sub(now).min(IDLE))
        };
        match read {
            Ok(n) => arrived = n,
            Err(e) => return machine.link_failed(clock.now(), &e),
        }
    }
}
