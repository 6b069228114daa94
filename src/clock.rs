//! Time for the live parts. The executor and the simulated arm are state machines that take
//! the time as an input; the loops that drive them read it here: the wall clock for a real
//! run, or simulated time that the executor's loop moves on as fast as the link allows
//! (`arm run --fast`), shared with the simulator's loop so both see the same instant.

use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// A source of time since the run started.
#[derive(Clone, Debug)]
pub enum Clock {
    /// Real time, from a start instant.
    Wall(Instant),
    /// Simulated time, moved on by [`Clock::advance_to`].
    Simulated(Arc<SimulatedTime>),
}

/// Simulated time and the wake-up of whoever waits for it to move.
#[derive(Debug, Default)]
pub struct SimulatedTime {
    now: Mutex<Duration>,
    moved: Condvar,
}

impl Clock {
    /// The wall clock, from now.
    pub fn wall() -> Clock {
        Clock::Wall(Instant::now())
    }

    /// Simulated time, at zero.
    pub fn simulated() -> Clock {
        Clock::Simulated(Arc::new(SimulatedTime::default()))
    }

    /// Whether time is simulated.
    pub fn is_simulated(&self) -> bool {
        matches!(self, Clock::Simulated(_))
    }

    /// The time since the start.
    pub fn now(&self) -> Duration {
        match self {
            Clock::Wall(start) => start.elapsed(),
            Clock::Simulated(time) => time.now.lock().map_or(Duration::ZERO, |t| *t),
        }
    }

    /// Simulated time: moves on to `t` (never back) and wakes those waiting. The wall clock
    /// moves by itself: nothing to do.
    pub fn advance_to(&self, t: Duration) {
        if let Clock::Simulated(time) = self {
            if let Ok(mut now) = time.now.lock() {
                if t > *now {
                    *now = t;
                    time.moved.notify_all();
                }
            }
        }
    }

    /// Waits until the time is past `seen`, or for at most `real` of real time. On the wall
    /// clock this is a sleep of at most `real`.
    pub fn wait_past(&self, seen: Duration, real: Duration) {
        match self {
            Clock::Wall(_) => std::thread::sleep(real),
            Clock::Simulated(time) => {
                if let Ok(now) = time.now.lock() {
                    let _ = time.moved.wait_timeout_while(now, real, |t| *t <= seen);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simulated_time_moves_only_forward_and_wakes_a_waiter() {
        let clock = Clock::simulated();
        assert_eq!(clock.now(), Duration::ZERO);
        let waiter = {
            let clock = clock.clone();
            std::thread::spawn(move || {
                let started = Instant::now();
                clock.wait_past(Duration::ZERO, Duration::from_secs(10));
                (clock.now(), started.elapsed())
            })
        };
        std::thread::sleep(Duration::from_millis(20));
        clock.advance_to(Duration::from_millis(20));
        let (seen, waited) = waiter.join().expect("the waiter ends");
        assert_eq!(seen, Duration::from_millis(20));
        assert!(waited < Duration::from_secs(5), "woken, not timed out");
        clock.advance_to(Duration::from_millis(5));
        assert_eq!(clock.now(), Duration::from_millis(20), "never back");
        assert!(!Clock::wall().is_simulated() && clock.is_simulated());
    }
}
