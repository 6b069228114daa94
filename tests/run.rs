//! `arm run` and the simulated arm over real pseudo-terminals: the lab task end to end, the
//! handshake and the stream from a client made of the library's own link code, a script that
//! fails its check sending nothing, and faults put on the link by a proxy between the
//! executor and the simulator (damaged, dropped and held-back frames, a cut link, noise), a
//! stalled host, a collision the script does not know of, Ctrl-C, and the exit codes.
//!
//! The executor is the real `arm` binary; the simulator runs in this process so that the tests
//! can look at it afterwards (its events, with the instant each happened, and its state).

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use armscript::clock::Clock;
use armscript::exec::connect::Connect;
use armscript::exec::drive::drive;
use armscript::exec::stream::{Setpoints, Streamer};
use armscript::lang::{Loader, load};
use armscript::link::port::{Port, Pty, Serial};
use armscript::link::proxy::{Direction, Fault, Proxy, ProxyConfig};
use armscript::link::{Link, Received};
use armscript::pipeline;
use armscript::protocol::{FaultKind, Message, Setpoint, State, VERSION};
use armscript::robot::{Joints, Robot};
use armscript::sim::{Config, Device, Event, Running};
use armscript::state::ArmState;

use crate::common::{code, json};

const SHORT: &str = "tests/fixtures/run_short.arm";
const PERIOD: Duration = Duration::from_millis(20);

/// Streams in real time run one at a time, so that their timing is not another's load.
static REAL_TIME: Mutex<()> = Mutex::new(());

pub(crate) fn real_time() -> MutexGuard<'static, ()> {
    REAL_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

struct Fs;

impl Loader for Fs {
    fn load(&self, path: &Path) -> std::io::Result<String> {
        std::fs::read_to_string(path)
    }
}

/// A simulated arm served on a pseudo-terminal by this process, on the wall clock.
pub(crate) struct Sim {
    running: Running,
    events: Arc<Mutex<Vec<(Instant, Event)>>>,
}

impl Sim {
    /// With the scene of the script at `scene`, at the zero position.
    pub(crate) fn new(scene: &str) -> Sim {
        Sim::at(scene, Joints::zeros())
    }

    /// With the scene of the script at `scene`, at `joints`.
    fn at(scene: &str, joints: Joints) -> Sim {
        let robot = Robot::zju1();
        let loaded = load(Path::new(scene), &Fs, &robot).expect("the scene");
        let device = Device::new(&robot, &loaded.mission.scene, joints, Config::default());
        let events = Arc::new(Mutex::new(Vec::new()));
        let log = Arc::clone(&events);
        let on_event = Box::new(move |e: &Event| {
            if let Ok(mut v) = log.lock() {
                v.push((Instant::now(), e.clone()));
            }
        });
        let running = Running::start(device, Clock::wall(), on_event).expect("a pty");
        Sim { running, events }
    }

    pub(crate) fn path(&self) -> String {
        self.running.path.clone()
    }

    /// Stops it: the device as it is, and what happened to it.
    pub(crate) fn stop(self) -> (Device, Vec<(Instant, Event)>) {
        // The thread first: it tells its last events after it has sent its last bytes.
        let device = self.running.stop().expect("the simulator thread ends");
        let events = self.events.lock().map(|v| v.clone()).unwrap_or_default();
        (device, events)
    }
}

/// The first halt among `events`: why, and when.
fn halted(events: &[(Instant, Event)]) -> Option<(FaultKind, Instant, String)> {
    events.iter().find_map(|(at, e)| match e {
        Event::Halted { kind, detail, .. } => Some((*kind, *at, detail.clone())),
        _ => None,
    })
}

fn arm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_arm"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("the arm binary runs")
}

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_arm"))
        .args(args)
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the arm binary starts")
}

fn temp(name: &str) -> String {
    let dir = std::env::temp_dir().join(format!("armscript-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    dir.join(name).display().to_string()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// One row of a run's log: t, commanded and measured joints in degrees, and the script line.
type LogRow = (f64, [f64; 6], Option<[f64; 6]>, usize);

/// The rows of a run's log.
fn log_rows(path: &str) -> Vec<LogRow> {
    let text = std::fs::read_to_string(path).expect("the log");
    let mut lines = text.lines();
    let header = lines.next().expect("a header");
    assert!(header.starts_with("t,q1_cmd,"), "{header}");
    lines
        .map(|line| {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), 15, "{line}");
            let number = |s: &str| s.parse::<f64>().expect("a number");
            let cmd: [f64; 6] = std::array::from_fn(|j| number(cells[1 + j]));
            let meas =
                (!cells[7].is_empty()).then(|| std::array::from_fn(|j| number(cells[7 + j])));
            (
                number(cells[0]),
                cmd,
                meas,
                cells[14].parse().expect("a line"),
            )
        })
        .collect()
}

/// The plan of `script` from the zero position, in setpoints every `PERIOD`.
fn setpoints(script: &str) -> Setpoints {
    let robot = Robot::zju1();
    let loaded = load(Path::new(script), &Fs, &robot).expect("the script");
    let start = ArmState::new(&loaded.mission.scene, Joints::zeros());
    let outcome = pipeline::run(&loaded.mission, &robot, &start);
    assert!(outcome.ok(), "{:?}", outcome.diagnostics);
    Setpoints::new(&outcome.trajectory.expect("a plan"), PERIOD)
}

#[test]
fn the_lab_task_runs_on_the_built_in_simulator_and_stacks_the_blocks() {
    let log = temp("lab5.csv");
    let out = arm(&[
        "run",
        "scripts/lab5_stack.arm",
        "--fast",
        "--json",
        "--log",
        &log,
    ]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["ok"], true, "{v}");
    assert_eq!(v["faults"], serde_json::json!([]));
    let expects = v["expects"].as_array().expect("expects");
    assert_eq!(expects.len(), 1);
    assert_eq!(
        (expects[0]["line"].as_u64(), &expects[0]["ok"]),
        (Some(29), &serde_json::json!(true))
    );
    // Both blocks where the lab task puts them: b1 on the table under `target`, b2 on it.
    for (name, z) in [("b1", 0.0), ("b2", 30.0)] {
        let p = &v["blocks"][name]["position_mm"];
        let at: Vec<f64> = (0..3).map(|i| p[i].as_f64().expect("a number")).collect();
        let error = ((at[0] + 20.0).powi(2) + (at[1] - 300.0).powi(2) + (at[2] - z).powi(2)).sqrt();
        assert!(error < 1e-6, "{name} at {at:?}");
        let yaw = v["blocks"][name]["yaw_deg"].as_f64().expect("yaw");
        assert!((yaw + 90.0).abs() < 1e-6, "{name}: {yaw}");
    }
    // Every setpoint sent was applied exactly, and logged once, with its script line.
    let n = v["setpoints"].as_u64().expect("setpoints");
    assert_eq!(v["frames_sent"].as_u64(), Some(n));
    assert_eq!(v["frames_acked"].as_u64(), Some(n));
    assert_eq!(v["max_following_error_deg"].as_f64(), Some(0.0));
    let rows = log_rows(&log);
    assert_eq!(rows.len() as u64, n);
    let plan = setpoints("scripts/lab5_stack.arm");
    for (k, (t, cmd, meas, line)) in rows.iter().enumerate() {
        assert!((t - 0.02 * k as f64).abs() < 1e-6);
        let planned = plan.setpoints[k].joints.map(f64::to_degrees);
        for j in 0..6 {
            assert!((cmd[j] - planned[j]).abs() < 1e-5, "row {k}");
        }
        assert_eq!(meas.as_ref(), Some(cmd), "row {k}");
        assert!((7..=28).contains(line), "row {k}: line {line}");
    }
    let duration = v["duration_s"].as_f64().expect("duration");
    assert!((duration - 29.38).abs() < 0.021, "{duration}");
    // The same run for people: what it did, the blocks, the expect.
    let out = arm(&["run", "scripts/lab5_stack.arm", "--fast"]);
    assert_eq!(code(&out), 0);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("done: 1470 of 1470 setpoints applied"),
        "{text}"
    );
    assert!(
        text.contains("  b2  (-20.0, 300.0, 30.0) mm, yaw -90.0 deg"),
        "{text}"
    );
    assert!(
        text.contains("expect `b2` on `b1` (line 29): met"),
        "{text}"
    );
    // Nothing of a progress bar when stderr is not a terminal.
    assert!(!stderr(&out).contains(" s  line "), "{}", stderr(&out));
}

#[test]
fn a_script_that_fails_its_check_sends_no_frame() {
    let sim = Sim::new("scripts/lab5_scene.arm");
    let out = arm(&["run", "tests/bad/collision_pond.arm", "--port", &sim.path()]);
    assert_eq!(code(&out), 1);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("arm::collision") && text.contains("nothing was sent"),
        "{text}"
    );
    let out = arm(&[
        "run",
        "tests/bad/limit_pose_target.arm",
        "--port",
        &sim.path(),
        "--json",
    ]);
    assert_eq!(code(&out), 1);
    let v = json(&out);
    assert_eq!(
        (v["ok"].as_bool(), v["frames_sent"].as_u64()),
        (Some(false), Some(0))
    );
    assert_eq!(v["diagnostics"][0]["code"], "arm::limit");
    let (device, events) = sim.stop();
    assert_eq!(
        device.link().received + device.link().damaged,
        0,
        "not a byte"
    );
    assert!(events.is_empty(), "{events:?}");
}

#[test]
fn a_client_handshakes_and_streams_over_a_pty_and_the_simulator_follows() {
    let sim = Sim::new(SHORT);
    let mut port = Serial::open(&sim.path(), 1_000_000).expect("the pty opens");
    let clock = Clock::wall();
    let stop = AtomicBool::new(false);
    let mut link = Link::new();
    let info = drive(
        &mut Connect::new(&mut link),
        &mut port,
        &clock,
        &stop,
        &mut |_| {},
    )
    .expect("a session");
    assert_eq!(info.welcome.version, VERSION);
    assert_eq!(info.feedback.joints, [0.0; 6]);
    let blocks = info.blocks.expect("a simulator says where its blocks are");
    assert_eq!((blocks.len(), blocks[0].name.as_str()), (1, "b1"));
    let plan = setpoints(SHORT);
    // Ctrl-C before the stream starts: nothing at all is sent.
    let interrupted = AtomicBool::new(true);
    let streamed = {
        let mut streamer = Streamer::new(&mut link, &plan, &info.welcome, 0.01);
        drive(&mut streamer, &mut port, &clock, &interrupted, &mut |_| {})
    };
    assert_eq!(streamed.sent, 0);
    assert!(matches!(
        streamed.failure,
        Some((armscript::exec::Failure::Interrupted, _))
    ));
    let streamed = {
        let _guard = real_time();
        let mut streamer = Streamer::new(&mut link, &plan, &info.welcome, 0.01);
        drive(&mut streamer, &mut port, &clock, &stop, &mut |_| {})
    };
    assert_eq!(streamed.failure, None);
    assert_eq!(streamed.applied.len(), plan.setpoints.len());
    assert!(
        streamed
            .applied
            .iter()
            .all(|a| a.measured == Some(a.commanded))
    );
    // The device took the block on the way (the suction came on over it).
    assert!(streamed.applied.last().and_then(|a| a.suction) == Some(true));
    let (device, events) = sim.stop();
    assert_eq!(device.state(), State::Ready);
    assert!(device.world().held.is_some());
    let last = Joints::from(plan.setpoints[plan.setpoints.len() - 1].joints);
    assert_eq!(device.joints(), last);
    assert!(
        events
            .iter()
            .any(|(_, e)| matches!(e, Event::Finished { .. }))
    );
}

/// A client's session on the simulator: its link, and a way to send and read.
struct Client {
    port: Serial,
    link: Link,
}

impl Client {
    fn new(path: &str) -> Client {
        Client {
            port: Serial::open(path, 115_200).expect("the pty opens"),
            link: Link::new(),
        }
    }

    fn send(&mut self, messages: &[Message]) {
        let mut bytes = Vec::new();
        for m in messages {
            self.link.send(m, &mut bytes);
        }
        self.port.write_all(&bytes).expect("written");
    }

    /// What arrives within `wait`.
    fn read(&mut self, wait: Duration) -> Vec<Message> {
        let until = Instant::now() + wait;
        let mut found = Vec::new();
        let mut buf = [0u8; 1024];
        while let Some(left) = until.checked_duration_since(Instant::now()) {
            let n = self.port.read(&mut buf, left).expect("read");
            found.extend(
                self.link
                    .receive(&buf[..n])
                    .into_iter()
                    .filter_map(|r| match r {
                        Received::Message(m) => Some(m),
                        _ => None,
                    }),
            );
        }
        found
    }
}

#[test]
fn a_setpoint_past_a_limit_from_a_test_client_halts_the_simulator() {
    let sim = Sim::new(SHORT);
    let mut client = Client::new(&sim.path());
    client.send(&[Message::Hello {
        version: VERSION + 7,
    }]);
    let answers = client.read(Duration::from_millis(200));
    assert!(
        matches!(answers.as_slice(), [Message::Fault(f)] if f.kind == FaultKind::Version),
        "{answers:?}"
    );
    client.send(&[
        Message::Hello { version: VERSION },
        Message::Enable { on: true },
        Message::Stream {
            period_us: 20_000,
            prefill: 2,
        },
    ]);
    // Joint 1 still, then 2.5 deg in one period: 125 deg/s, past its 100 deg/s.
    let step = |index: u32, deg: f64| {
        let mut joints = [0.0; 6];
        joints[0] = deg.to_radians();
        Message::Setpoint(Setpoint {
            index,
            joints,
            suction: false,
            last: index == 3,
        })
    };
    client.send(&[step(0, 0.0), step(1, 0.0), step(2, 2.5), step(3, 2.5)]);
    let answers = client.read(Duration::from_millis(200));
    let fault = answers.iter().find_map(|m| match m {
        Message::Fault(f) => Some(f.clone()),
        _ => None,
    });
    let fault = fault.expect("a fault report");
    assert_eq!(
        (fault.kind, fault.index, fault.joint),
        (FaultKind::VelocityLimit, Some(2), Some(0))
    );
    assert!((fault.value.to_degrees() - 125.0).abs() < 1e-6, "{fault:?}");
    assert!(
        fault.detail.contains("joint 1 at 125.000 deg/s"),
        "{}",
        fault.detail
    );
    let (device, _) = sim.stop();
    assert_eq!(device.state(), State::Faulted);
    assert_eq!(
        device.joints(),
        Joints::zeros(),
        "the bad setpoint was not applied"
    );
}

/// `arm run SHORT` through a proxy with `faults` in front of a simulator of `scene`: the
/// output, the simulator's state and events, and the proxy's record.
struct Faulty {
    out: Output,
    log: String,
    device: Device,
    events: Vec<(Instant, Event)>,
    injected: Vec<armscript::link::proxy::Injection>,
}

fn run_through(faults: Vec<Fault>, scene: &str, name: &str) -> Faulty {
    let _guard = real_time();
    let sim = Sim::new(scene);
    let proxy =
        Proxy::start(&sim.path(), ProxyConfig { baud: None, faults }).expect("the proxy starts");
    let log = temp(name);
    let out = arm(&["run", SHORT, "--port", &proxy.path, "--json", "--log", &log]);
    let injected = proxy.injected();
    drop(proxy);
    // Give the simulator time to find a lost link on its own.
    std::thread::sleep(Duration::from_millis(250));
    let (device, events) = sim.stop();
    Faulty {
        out,
        log,
        device,
        events,
        injected,
    }
}

/// The setpoint a frame carried (a frame from the host).
fn setpoint_in(frame: &[u8]) -> Option<u32> {
    let mut bytes = frame.to_vec();
    bytes.pop();
    match armscript::protocol::decode(&mut bytes).ok()?.message {
        Message::Setpoint(s) => Some(s.index),
        _ => None,
    }
}

/// The setpoint index a device's feedback frame reported as applied.
fn applied_in(frame: &[u8]) -> Option<u32> {
    let mut bytes = frame.to_vec();
    bytes.pop();
    match armscript::protocol::decode(&mut bytes).ok()?.message {
        Message::Feedback(f) => f.applied,
        _ => None,
    }
}

/// What every faulty run must show: the documented exit code, a fault naming a line of the
/// script with its statement, a log complete up to the fault with nothing in it but what was
/// planned, and the arm halted where the log ends.
fn assert_stopped(f: &Faulty, exit: i32) -> serde_json::Value {
    assert_stopped_within(f, exit, 0)
}

/// As [`assert_stopped`], for a link the host can no longer hear on: the arm may play on up
/// to `ahead` queued setpoints past what the log could record before it halts by itself.
fn assert_stopped_within(f: &Faulty, exit: i32, ahead: usize) -> serde_json::Value {
    assert_eq!(code(&f.out), exit, "{}", stderr(&f.out));
    let v = json(&f.out);
    assert_eq!(v["ok"], false);
    let fault = &v["fault"];
    let line = fault["line"].as_u64().expect("a line");
    assert!((5..=9).contains(&line), "{fault}");
    assert!(
        !fault["statement"].as_str().unwrap_or("").is_empty(),
        "{fault}"
    );
    let message = stderr(&f.out);
    assert!(
        message.contains(&format!("tests/fixtures/run_short.arm:{line}")),
        "{message}"
    );
    let rows = log_rows(&f.log);
    let plan = setpoints(SHORT);
    assert!(!rows.is_empty());
    for (k, (_, cmd, meas, _)) in rows.iter().enumerate() {
        let planned = plan.setpoints[k].joints.map(f64::to_degrees);
        assert!(
            (0..6).all(|j| (cmd[j] - planned[j]).abs() < 1e-5),
            "row {k}"
        );
        if let Some(m) = meas {
            assert_eq!(m, cmd, "row {k}: the arm went where it was sent");
        }
    }
    assert_eq!(
        rows.len() as u64,
        v["frames_acked"].as_u64().expect("acked")
    );
    // Halted: the arm stands at the last setpoint it applied.
    let at: Vec<f64> = f.device.joints().iter().map(|q| q.to_degrees()).collect();
    let stands_at = |k: usize| {
        let planned = plan.setpoints[k].joints.map(f64::to_degrees);
        (0..6).all(|j| (at[j] - planned[j]).abs() < 1e-5)
    };
    let last = rows.len() - 1;
    let end = (last + ahead).min(plan.setpoints.len() - 1);
    assert!(
        (last..=end).any(stands_at),
        "{at:?} is not setpoint {last} (or up to {ahead} on)"
    );
    assert_ne!(f.device.state(), State::Streaming);
    v
}

#[test]
fn a_damaged_setpoint_is_never_applied_and_halts_the_arm_within_two_periods() {
    let f = run_through(
        vec![Fault::Corrupt {
            direction: Direction::ToDevice,
            frame: 60,
        }],
        SHORT,
        "corrupt.csv",
    );
    let v = assert_stopped(&f, 3);
    assert_eq!(v["fault"]["link"], true);
    let injected = f.injected.first().expect("the fault was put on the link");
    let damaged = setpoint_in(&injected.frame).expect("a setpoint frame");
    let (kind, at, _) = halted(&f.events).expect("the device halted");
    assert_eq!(kind, FaultKind::FrameLost);
    let found = at.duration_since(injected.at);
    assert!(found <= 2 * PERIOD, "found {found:?} after the damage");
    // Setpoints are sent a lead ahead: the damaged one was never played.
    let applied = v["frames_acked"].as_u64().expect("acked");
    assert!(
        applied <= u64::from(damaged),
        "{applied} applied, {damaged} damaged"
    );
    assert_eq!(f.device.state(), State::Faulted);
}

#[test]
fn damaged_or_dropped_feedback_is_found_by_the_host_which_stops_the_arm() {
    for (name, fault) in [
        (
            "damaged",
            Fault::Corrupt {
                direction: Direction::ToHost,
                frame: 60,
            },
        ),
        (
            "dropped",
            Fault::Drop {
                direction: Direction::ToHost,
                frame: 60,
            },
        ),
    ] {
        let f = run_through(vec![fault], SHORT, &format!("{name}-feedback.csv"));
        let v = assert_stopped(&f, 3);
        assert!(
            v["faults"][0]
                .as_str()
                .unwrap_or("")
                .contains("lost or damaged"),
            "{v}"
        );
        let lost = f
            .injected
            .first()
            .and_then(|i| applied_in(&i.frame))
            .expect("a feedback");
        let at = v["fault"]["setpoint"].as_u64().expect("a setpoint");
        // Found at the next feedback, one period later.
        assert!(
            at <= u64::from(lost) + 2,
            "{name}: lost {lost}, found at {at}"
        );
        // The host stopped the arm (and then switched it off): the device holds, not faulted.
        assert_eq!(f.device.state(), State::Disabled, "{name}");
        assert!(f.events.iter().any(|(_, e)| *e == Event::Stopped), "{name}");
    }
}

#[test]
fn a_dropped_setpoint_and_a_stall_past_the_watchdog_halt_the_arm() {
    let f = run_through(
        vec![Fault::Drop {
            direction: Direction::ToDevice,
            frame: 70,
        }],
        SHORT,
        "dropped-setpoint.csv",
    );
    let v = assert_stopped(&f, 3);
    let injected = f.injected.first().expect("dropped");
    let (kind, at, _) =
        halted(&f.events).unwrap_or_else(|| panic!("the device did not halt: {v}\n{:?}", f.events));
    assert_eq!(kind, FaultKind::FrameLost);
    assert!(at.duration_since(injected.at) <= 2 * PERIOD);
    // Nothing reaches the device for 300 ms: its watchdog (100 ms) and its queue (100 ms of
    // setpoints) run out together.
    let f = run_through(
        vec![Fault::Stall {
            direction: Direction::ToDevice,
            frame: 70,
            length: Duration::from_millis(300),
        }],
        SHORT,
        "stall.csv",
    );
    let v = assert_stopped(&f, 3);
    let injected = f.injected.first().expect("stalled");
    let (kind, at, detail) = halted(&f.events).expect("halted");
    assert!(
        matches!(kind, FaultKind::Watchdog | FaultKind::Underrun),
        "{kind:?}: {detail}"
    );
    // Counted from the last frame the device heard, not from the stalled one: a host running
    // late (a loaded machine) sends that one later, and the watchdog does not wait for it.
    let heard = injected.previous.expect("frames before the stall");
    let after = at.duration_since(heard);
    let watchdog = Duration::from_millis(100);
    match kind {
        // Its queue (at most 100 ms of setpoints) may run out first, never later.
        FaultKind::Underrun => assert!(after <= watchdog + 2 * PERIOD, "{after:?}"),
        _ => assert!(
            after + PERIOD >= watchdog && after <= watchdog + 2 * PERIOD,
            "{after:?}"
        ),
    }
    assert!(
        v["faults"][0]
            .as_str()
            .unwrap_or("")
            .contains("the arm halted"),
        "{v}"
    );
}

#[test]
fn a_link_cut_mid_run_is_a_link_failure_and_the_device_halts_on_its_watchdog() {
    let f = run_through(
        vec![Fault::Cut {
            direction: Direction::ToDevice,
            frame: 70,
        }],
        SHORT,
        "cut.csv",
    );
    // The device plays on from its queue (100 ms of setpoints) until its watchdog halts it.
    let v = assert_stopped_within(&f, 3, 5);
    assert!(
        v["faults"][0].as_str().unwrap_or("").contains("link"),
        "{v}"
    );
    // The host finds it at once (its end hangs up), before the next feedback would be due.
    let rows = log_rows(&f.log);
    let heard_last = rows.last().map(|r| r.0).expect("rows");
    let found = v["fault"]["found_s"].as_f64().expect("found_s");
    assert!(
        found <= heard_last + 2.0 * PERIOD.as_secs_f64(),
        "{found} after {heard_last}"
    );
    let cut = f.injected.first().expect("cut");
    let (kind, at, _) = halted(&f.events).expect("the device halted by itself");
    // From the last frame it heard.
    let after = at.duration_since(cut.previous.expect("frames before the cut"));
    let watchdog = Duration::from_millis(100);
    match kind {
        // A host running late (a loaded machine) had queued less than 100 ms: the queue runs
        // out first, never later.
        FaultKind::Underrun => assert!(after <= watchdog + 2 * PERIOD, "{after:?}"),
        FaultKind::Watchdog => assert!(
            after + PERIOD >= watchdog && after <= watchdog + 2 * PERIOD,
            "{after:?}"
        ),
        other => panic!("the device halted for {other:?}, not its watchdog or queue"),
    }
}

#[test]
fn noise_between_frames_changes_nothing() {
    let noise = |direction| Fault::Garbage {
        direction,
        frame: 50,
        bytes: vec![0x41, 0xff, 0x13, 0x00, 0x07, 0x00],
    };
    let f = run_through(
        vec![noise(Direction::ToDevice), noise(Direction::ToHost)],
        SHORT,
        "noise.csv",
    );
    assert_eq!(code(&f.out), 0, "{}", stderr(&f.out));
    assert_eq!(f.injected.len(), 2);
    assert_eq!(
        f.device.link().damaged,
        2,
        "two damaged frames seen, and passed over"
    );
    assert_eq!(
        f.device.state(),
        State::Disabled,
        "the run ended and switched the drives off"
    );
    assert_eq!(log_rows(&f.log).len(), setpoints(SHORT).setpoints.len());
}

#[test]
fn a_collision_the_script_does_not_know_of_halts_the_arm_at_its_line() {
    let f = run_through(
        Vec::new(),
        "tests/fixtures/run_short_hidden_wall.arm",
        "wall.csv",
    );
    let v = assert_stopped(&f, 1);
    assert_eq!(v["fault"]["link"], false);
    assert_eq!(v["fault"]["line"].as_u64(), Some(5));
    let (kind, _, detail) = halted(&f.events).expect("halted");
    assert_eq!(kind, FaultKind::Collision);
    assert!(detail.contains("obstacle `hidden`"), "{detail}");
    assert!(
        stderr(&f.out).contains("collision: the"),
        "{}",
        stderr(&f.out)
    );
}

#[test]
fn a_run_starts_from_where_the_arm_is_and_says_so() {
    let _guard = real_time();
    let start = Joints::from([10.0, 20.0, 30.0, 0.0, 20.0, 0.0].map(f64::to_radians));
    let sim = Sim::at(SHORT, start);
    let log = temp("from-elsewhere.csv");
    let out = arm(&["run", SHORT, "--port", &sim.path(), "--json", "--log", &log]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = json(&out);
    let why = v["replanned"].as_str().unwrap_or("");
    assert!(why.contains("the arm is at j(10, 20, 30, 0, 20, 0)"), "{v}");
    let rows = log_rows(&log);
    assert!((0..6).all(|j| (rows[0].1[j] - [10.0, 20.0, 30.0, 0.0, 20.0, 0.0][j]).abs() < 1e-9));
    let (device, events) = sim.stop();
    assert!(halted(&events).is_none());
    // It took the block as the script says, from where it really started.
    assert!(device.world().held.is_some());
}

#[test]
fn the_longest_period_runs_within_the_watchdog() {
    // One setpoint every 100 ms, the device's watchdog time: heartbeats go between them.
    let _guard = real_time();
    let sim = Sim::new(SHORT);
    let out = arm(&[
        "run",
        SHORT,
        "--port",
        &sim.path(),
        "--period",
        "100ms",
        "--json",
    ]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["frames_acked"], v["setpoints"]);
    let (_, events) = sim.stop();
    assert!(halted(&events).is_none(), "{events:?}");
}

#[test]
fn a_state_the_script_cannot_start_from_moves_nothing() {
    // b1 stands 40 mm higher on the simulator: checked from there, the first motion collides.
    let sim = Sim::new("tests/fixtures/run_short_moved_block.arm");
    let out = arm(&["run", SHORT, "--port", &sim.path()]);
    assert_eq!(code(&out), 1, "{}", stderr(&out));
    let message = stderr(&out);
    assert!(
        message.contains("block `b1` is at (300.0, 60.0, 40.0) mm"),
        "{message}"
    );
    assert!(message.contains("nothing was moved"), "{message}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("arm::collision"));
    let (device, events) = sim.stop();
    assert!(
        !events
            .iter()
            .any(|(_, e)| matches!(e, Event::Streaming { .. })),
        "{events:?}"
    );
    assert_eq!(device.joints(), Joints::zeros());
}

#[test]
fn an_expect_the_world_does_not_meet_after_the_run_fails_it() {
    let _guard = real_time();
    // A shelf the script does not know of: the block it lets go lands 20 mm higher.
    let sim = Sim::new("tests/fixtures/run_drop_onto_a_shelf.arm");
    let script = "tests/fixtures/run_drop_in_the_air.arm";
    let out = arm(&["run", script, "--port", &sim.path(), "--json"]);
    assert_eq!(code(&out), 1, "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(
        v["faults"],
        serde_json::json!([]),
        "the motion itself went well"
    );
    assert_eq!(v["frames_acked"], v["setpoints"]);
    let expect = &v["expects"][0];
    assert_eq!(
        (expect["line"].as_u64(), &expect["ok"]),
        (Some(13), &serde_json::json!(false))
    );
    let detail = expect["detail"].as_str().unwrap_or("");
    assert!(
        detail.contains("20.0 mm from p(200, 200, 0, 0, 0, -90)"),
        "{detail}"
    );
    let z = v["blocks"]["b1"]["position_mm"][2].as_f64().expect("z");
    assert!((z - 20.0).abs() < 1e-6, "{z}");
    drop(sim);
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([format!("-{name}"), child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(ok.success());
}

#[test]
fn a_host_stall_shorter_than_the_queue_changes_nothing_in_the_motion() {
    let _guard = real_time();
    let sim = Sim::new(SHORT);
    let log = temp("host-stall.csv");
    let child = spawn(&["run", SHORT, "--port", &sim.path(), "--json", "--log", &log]);
    std::thread::sleep(Duration::from_millis(1500));
    // The host process stops for 60 ms mid-motion; the device plays on from its queue.
    signal(&child, "STOP");
    std::thread::sleep(Duration::from_millis(60));
    signal(&child, "CONT");
    let out = child.wait_with_output().expect("it ends");
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v = json(&out);
    let late = v["send_lateness_ms"]["max"].as_f64().expect("lateness");
    assert!(
        late >= 40.0,
        "the host was stalled: {late} ms late at worst"
    );
    let rows = log_rows(&log);
    let plan = setpoints(SHORT);
    assert_eq!(rows.len(), plan.setpoints.len());
    for (k, (_, cmd, meas, _)) in rows.iter().enumerate() {
        let planned = plan.setpoints[k].joints.map(f64::to_degrees);
        assert!(
            (0..6).all(|j| (cmd[j] - planned[j]).abs() < 1e-5),
            "row {k}"
        );
        assert_eq!(meas.as_ref(), Some(cmd), "row {k}");
    }
    let (device, events) = sim.stop();
    assert!(halted(&events).is_none(), "{events:?}");
    assert_eq!(
        device.joints(),
        Joints::from(plan.setpoints[rows.len() - 1].joints)
    );
}

#[test]
fn ctrl_c_mid_motion_stops_the_arm_and_says_where() {
    let _guard = real_time();
    let sim = Sim::new(SHORT);
    let log = temp("ctrl-c.csv");
    let child = spawn(&["run", SHORT, "--port", &sim.path(), "--json", "--log", &log]);
    std::thread::sleep(Duration::from_secs(1));
    signal(&child, "INT");
    let out = child.wait_with_output().expect("it ends");
    assert_eq!(code(&out), 1, "{}", stderr(&out));
    let v = json(&out);
    assert!(
        v["fault"]["what"].as_str().unwrap_or("").contains("Ctrl-C"),
        "{v}"
    );
    assert_eq!(v["fault"]["line"].as_u64(), Some(5), "{v}");
    let rows = log_rows(&log);
    let (device, events) = sim.stop();
    assert!(events.iter().any(|(_, e)| *e == Event::Stopped));
    assert!(halted(&events).is_none());
    let last = rows.last().map(|r| r.1).expect("rows");
    let at: Vec<f64> = device.joints().iter().map(|q| q.to_degrees()).collect();
    assert!((0..6).all(|j| (at[j] - last[j]).abs() < 1e-5));
    assert!(rows.len() < setpoints(SHORT).setpoints.len());
}

#[test]
fn exit_codes_say_what_failed() {
    // A port that does not exist.
    let out = arm(&["run", SHORT, "--port", "/dev/no-such-arm"]);
    assert_eq!(code(&out), 3);
    assert!(
        stderr(&out).contains("cannot open /dev/no-such-arm"),
        "{}",
        stderr(&out)
    );
    // A port where nothing answers: the handshake fails.
    let silent = Pty::open().expect("a pty");
    let out = arm(&["run", SHORT, "--port", &silent.path, "--json"]);
    assert_eq!(code(&out), 3);
    assert!(
        json(&out)["faults"][0]
            .as_str()
            .unwrap_or("")
            .contains("no answer")
    );
    // Usage.
    for args in [
        vec!["run", SHORT, "--fast", "--port", "/dev/ttyUSB0"],
        vec!["run", SHORT, "--period", "0.2ms"],
        vec!["run", SHORT, "--period", "20"],
        vec!["run", "no-such-script.arm"],
    ] {
        assert_eq!(code(&arm(&args)), 2, "{args:?}");
    }
    let help = arm(&["run", "--help"]);
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(
        text.contains("Exit codes:") && text.contains("3  the link failed"),
        "{text}"
    );
}

#[test]
fn progress_shows_on_a_terminal() {
    let _guard = real_time();
    // stderr on a real terminal: a pseudo-terminal's host end.
    let mut pty = Pty::open().expect("a pty");
    let terminal = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(&pty.path)
        .expect("the terminal end");
    let child = Command::new(env!("CARGO_BIN_EXE_arm"))
        .args(["run", SHORT])
        .env("NO_COLOR", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::from(terminal))
        .spawn()
        .expect("it starts");
    let mut seen = Vec::new();
    let mut buf = [0u8; 4096];
    let until = Instant::now() + Duration::from_secs(8);
    let text = loop {
        if let Ok(n) = pty.device_end.read(&mut buf, Duration::from_millis(50)) {
            seen.extend_from_slice(&buf[..n]);
        }
        let text = String::from_utf8_lossy(&seen).into_owned();
        if text.contains("/ 4.0 s  line 5: moveJ above(top(b1), 30mm)") || Instant::now() > until {
            break text;
        }
    };
    let out = child.wait_with_output().expect("it ends");
    assert_eq!(code(&out), 0);
    assert!(
        text.contains("/ 4.0 s  line 5: moveJ above(top(b1), 30mm)"),
        "{text:?}"
    );
}
