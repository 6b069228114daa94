//! What `arm run` shows while the arm moves: a progress bar on a terminal (indicatif) and the
//! script's `log` texts as they are reached. Drawn by a thread of its own, so that a slow or
//! paused terminal (Ctrl-S, a pipe nobody reads) never holds up the control loop: the loop
//! only leaves the latest state here, and never waits on output.

use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

/// How often the bar is drawn.
const FRAME: Duration = Duration::from_millis(50);

#[derive(Debug, Default)]
struct Shared {
    /// Where the run is and how long it is, ms, and the words beside the bar.
    position: Option<(u64, u64, String)>,
    /// Lines to print, in order.
    lines: Vec<String>,
    done: bool,
}

/// The drawing thread and what it draws.
pub(crate) struct Progress {
    shared: Arc<Mutex<Shared>>,
    thread: Option<JoinHandle<()>>,
}

impl Progress {
    /// Shows a bar of `total` seconds when `bar` (a terminal), and prints lines either way.
    pub(crate) fn start(total: f64, bar: bool) -> Progress {
        let shared = Arc::new(Mutex::new(Shared::default()));
        let theirs = Arc::clone(&shared);
        let thread = std::thread::spawn(move || draw(&theirs, total, bar));
        Progress {
            shared,
            thread: Some(thread),
        }
    }

    /// The run is at `position_ms` of `total_ms`, with `message` beside the bar.
    pub(crate) fn update(&self, position_ms: u64, total_ms: u64, message: String) {
        if let Ok(mut s) = self.shared.lock() {
            s.position = Some((position_ms, total_ms, message));
        }
    }

    /// A line to print (above the bar).
    pub(crate) fn line(&self, text: String) {
        if let Ok(mut s) = self.shared.lock() {
            s.lines.push(text);
        }
    }

    /// Prints what is left, clears the bar, and waits for the thread.
    pub(crate) fn finish(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        if let Ok(mut s) = self.shared.lock() {
            s.done = true;
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.stop();
    }
}

fn draw(shared: &Mutex<Shared>, total: f64, visible: bool) {
    let bar = if visible {
        let bar = ProgressBar::new((total * 1000.0).round().max(1.0) as u64);
        if let Ok(style) = ProgressStyle::with_template("{bar:20.cyan/blue} {wide_msg}") {
            bar.set_style(style.progress_chars("=> "));
        }
        bar
    } else {
        ProgressBar::hidden()
    };
    loop {
        let (position, lines, done) = match shared.lock() {
            Ok(mut s) => (s.position.take(), std::mem::take(&mut s.lines), s.done),
            Err(_) => (None, Vec::new(), true),
        };
        for line in lines {
            if bar.is_hidden() {
                println!("{line}");
            } else {
                bar.println(line);
            }
        }
        if let Some((ms, total, message)) = position {
            bar.set_length(total.max(1));
            bar.set_position(ms);
            bar.set_message(message);
        }
        if done {
            bar.finish_and_clear();
            return;
        }
        std::thread::sleep(FRAME);
    }
}
