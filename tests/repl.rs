//! `arm repl` end to end: the real binary on the built-in simulator over its pseudo-terminal,
//! fed by a pipe (line by line, no prompt, exit 1 if a command failed) and driven under a
//! real terminal (tmux: the line editor, completion, Ctrl-C during a motion and at the prompt,
//! Ctrl-D, the history file).

use std::io::{ErrorKind, Write as _};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use armscript::lang::value::Value;
use armscript::lang::{Loader, Session};
use armscript::robot::{Joints, Robot};

use crate::common::code;

/// A directory of this test's own.
fn dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("armscript-repl-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temp dir");
    dir
}

/// `arm repl ARGS` in `cwd` with `input` piped to it, on simulated time.
fn repl(cwd: &Path, args: &[&str], input: &str) -> Output {
    let mut all = vec!["--fast"];
    all.extend_from_slice(args);
    repl_on_port(cwd, &all, input)
}

/// How many sessions a host opened on a simulator, by its events.
fn handshakes(events: &[(Instant, armscript::sim::Event)]) -> usize {
    (events.iter())
        .filter(|(_, e)| matches!(e, armscript::sim::Event::Connected))
        .count()
}

fn text(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// The joints every `where` printed, in order (deg).
fn wheres(out: &str) -> Vec<[f64; 6]> {
    out.lines()
        .filter_map(|l| l.strip_prefix("joints   j("))
        .map(|rest| {
            let inner = rest.trim_end_matches(')');
            let values: Vec<f64> = inner
                .split(',')
                .map(|v| v.trim().parse().expect("a number"))
                .collect();
            values.try_into().expect("six joints")
        })
        .collect()
}

struct Fs;

impl Loader for Fs {
    fn load(&self, path: &Path) -> std::io::Result<String> {
        std::fs::read_to_string(path)
    }
}

const PICK: &str = "\
table z 0mm
block c at p(250, 0, 0, 0, 0, 0) size (30, 30, 30)
let above_c = above(top(c), 50mm)
expect c at p(250, 100, 0, 0, 0, 0)
";

#[test]
fn jog_where_teach_and_save_give_a_script_that_checks_with_the_taught_poses() {
    let dir = dir("teach");
    let input = "\
jog j2 +30
jog j3 +60
step 2deg
jog j1 +
jog j1 +
where
teach A
jog z -20
jog tool ry 10
where
teach B
points
save taught.arm
home
where
";
    let out = repl(&dir, &[], input);
    let printed = text(&out);
    assert_eq!(
        code(&out),
        0,
        "{printed}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // No prompt when piped.
    assert!(!printed.contains("arm>"), "{printed}");
    let at = wheres(&printed);
    assert_eq!(at.len(), 3, "{printed}");
    assert_eq!(at[0], [4.0, 30.0, 60.0, 0.0, 0.0, 0.0], "{printed}");
    // `home`, a statement of the language, took the arm back to the zero position.
    assert_eq!(at[2], [0.0; 6], "{printed}");
    // `arm check` accepts the saved file ...
    let saved = dir.join("taught.arm");
    let checked = crate::common::arm(&["check", saved.to_str().expect("utf-8")]);
    assert_eq!(
        code(&checked),
        0,
        "{}",
        String::from_utf8_lossy(&checked.stdout)
    );
    // ... and it binds the poses the arm was at when taught, to the 3 decimals it writes.
    let robot = Robot::zju1();
    let mut session = Session::new(&robot, &Fs);
    let path = saved.to_str().expect("utf-8");
    let span = session.command(&format!("load {path}"));
    assert!(!session.load(path, span).has_errors());
    for (name, deg) in [("A", at[0]), ("B", at[1])] {
        let q = Joints::from(deg.map(f64::to_radians));
        let Some(Value::Pose(p)) = session.value(name) else {
            panic!(
                "{name} is not a pose in {}",
                std::fs::read_to_string(&saved).unwrap()
            );
        };
        let fk = robot.fk(&q);
        // The joints were printed to 3 decimals of a degree: ~0.01 mm at the tool.
        let off = (p.translation.vector - fk.translation.vector).norm();
        assert!(off < 0.05, "{name}: {off} mm from fk of {deg:?}");
        assert!(p.rotation.angle_to(&fk.rotation) < 1e-3, "{name}");
    }
    // B is 20 mm below A, turned 10 deg about the tool's y.
    let (Some(Value::Pose(a)), Some(Value::Pose(b))) = (session.value("A"), session.value("B"))
    else {
        panic!("poses");
    };
    let dz = b.translation.vector.z - a.translation.vector.z;
    assert!((dz + 20.0).abs() < 1e-3, "{dz}");
    assert!((a.rotation.angle_to(&b.rotation) - 10f64.to_radians()).abs() < 1e-5);
    assert!(
        printed.contains("saved 2 points to taught.arm"),
        "{printed}"
    );
}

#[test]
fn a_refused_jog_or_statement_moves_nothing_and_says_why() {
    let dir = dir("refused");
    std::fs::write(dir.join("pick.arm"), PICK).expect("write");
    let input = "\
moveJ above_c
where
jog j2 -200
jog z 900
jog z -60
moveJ nowhere
moveL p(250, 0, 100, 180, 0, 0) speed 50mm
where
";
    let out = repl(&dir, &["pick.arm"], input);
    let printed = text(&out);
    // Piped, a failed command makes the exit code 1: five failed here.
    assert_eq!(code(&out), 1, "{printed}");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("5 commands failed"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let at = wheres(&printed);
    assert_eq!(at.len(), 2, "{printed}");
    assert_eq!(at[0], at[1], "a refused command moved the arm: {printed}");
    for (code, what) in [
        ("arm::limit", "joint 2"),
        ("arm::reach", "out of reach"),
        ("arm::collision", "hits the block `c`"),
        ("arm::name", "`nowhere` is not bound"),
        ("arm::unit", ""),
    ] {
        assert!(printed.contains(code), "no {code} in {printed}");
        assert!(printed.contains(what), "no {what} in {printed}");
    }
    // The diagnostics point into what was typed: the jog's whole command, the statement's name.
    assert!(printed.contains("[<repl 3>:1:1]"), "{printed}");
    assert!(printed.contains("[<repl 6>:1:7]"), "{printed}");
    assert_eq!(printed.matches("nothing moved").count(), 5, "{printed}");
}

/// A misspelt command gets the command as its "did you mean", not only a statement's keyword;
/// a command word is not offered inside a body, where no command can stand.
#[test]
fn a_misspelt_command_is_taken_for_the_command() {
    let dir = dir("misspelt");
    let input = "jgo j1 5\nwher\npoitns\nmovej j(0, 0, 0, 0, 0, 0)\nrepeat 1 {\n    wher\n}\n";
    let out = repl(&dir, &[], input);
    let printed = text(&out);
    let helps: Vec<&str> = (printed.lines())
        .filter_map(|l| l.trim().strip_prefix("help: "))
        .collect();
    assert_eq!(
        helps[..4],
        [
            "did you mean `jog`?",
            "did you mean `where`?",
            "did you mean `points`?",
            "did you mean `moveJ`?",
        ],
        "{printed}"
    );
    assert_eq!(helps.len(), 5, "{printed}");
    assert!(!helps[4].contains("`where`"), "{printed}");
}

#[test]
fn blocks_picked_by_typed_statements_stay_where_they_were_put() {
    let dir = dir("pick");
    std::fs::write(dir.join("pick.arm"), PICK).expect("write");
    // Where the script expects `c`: what `run` checks on the simulator's world at the end.
    std::fs::write(dir.join("check_c.arm"), "import \"pick.arm\"\nwait 10ms\n").expect("write");
    let input = "\
proc take(P) {
  moveJ above(P, 50mm)
  moveL P
  suction on
  moveL above(P, 50mm)
}
take(top(c))
where
jog y 100
moveL p(250, 100, 30, 180, 0, 0)
suction off
where
repeat 2 {
  moveJ above_c
  moveJ p(250, 100, 100, 180, 0, 0)
}
where
run check_c.arm
";
    let out = repl(&dir, &["pick.arm"], input);
    let printed = text(&out);
    assert_eq!(
        code(&out),
        0,
        "{printed}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let holding: Vec<&str> = printed
        .lines()
        .filter_map(|l| l.strip_prefix("holding  "))
        .collect();
    assert_eq!(holding, vec!["`c`", "nothing", "nothing"], "{printed}");
    // The block stays where it was put (the simulator keeps its world through the session),
    // and the script run from there finds it where it expects it.
    assert!(
        printed.contains("expect at pick.arm:4:1: holds"),
        "{printed}"
    );
}

/// A tmux server of this test's own, with one window running a command.
struct Tmux {
    socket: String,
}

impl Tmux {
    /// Whether tmux runs here (`.ci/run` installs it; `cargo test` alone may not have it).
    fn available() -> bool {
        Command::new("tmux")
            .arg("-V")
            .output()
            .is_ok_and(|o| o.status.success())
    }

    fn start(name: &str, command: &str) -> Tmux {
        let socket = format!("armscript-{name}-{}", std::process::id());
        let t = Tmux { socket };
        let ok = t
            .tmux(&[
                "-f",
                "/dev/null",
                "new-session",
                "-d",
                "-s",
                "main",
                "-x",
                "160",
                "-y",
                "50",
            ])
            .arg(command)
            .status()
            .expect("tmux runs");
        assert!(ok.success(), "tmux new-session failed");
        t
    }

    fn tmux(&self, args: &[&str]) -> Command {
        let mut c = Command::new("tmux");
        c.args(["-L", &self.socket]).args(args);
        c
    }

    /// Types `keys` (tmux key names: `Enter`, `C-c`, `Tab`, or literal text with `-l`).
    fn keys(&self, keys: &[&str]) {
        let mut args = vec!["send-keys", "-t", "main"];
        args.extend_from_slice(keys);
        let ok = self.tmux(&args).status().expect("tmux send-keys");
        assert!(ok.success());
    }

    /// Types `text` literally, then Enter.
    fn line(&self, text: &str) {
        self.keys(&["-l", text]);
        self.keys(&["Enter"]);
    }

    /// The screen and its scrollback, wrapped lines joined.
    fn screen(&self) -> String {
        let out = self
            .tmux(&["capture-pane", "-p", "-J", "-S", "-500", "-t", "main"])
            .output()
            .expect("tmux capture-pane");
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    /// Waits until the screen shows `text` `count` times, and gives the screen.
    fn wait_for(&self, text: &str, count: usize) -> String {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let screen = self.screen();
            if screen.matches(text).count() >= count {
                return screen;
            }
            assert!(
                Instant::now() < deadline,
                "`{text}` x{count} never showed:\n{screen}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.tmux(&["kill-server"]).status();
    }
}

#[test]
fn under_a_terminal_completion_ctrl_c_and_ctrl_d_work_and_history_is_kept() {
    if !Tmux::available() {
        // CI installs tmux and asks for this test: there, a missing tmux is a failure.
        assert!(
            std::env::var_os("ARMSCRIPT_REQUIRE_TMUX").is_none(),
            "tmux is required here (ARMSCRIPT_REQUIRE_TMUX is set) but does not run"
        );
        eprintln!("skipped: tmux is not installed (.ci/run installs it)");
        return;
    }
    let _one_at_a_time = crate::run::real_time();
    let dir = dir("terminal");
    let exit = dir.join("exit");
    let _ = std::fs::remove_file(&exit);
    let command = format!(
        "cd '{}' && NO_COLOR=1 XDG_DATA_HOME='{}' '{}' repl; echo \"exit=$?\" > '{}'",
        dir.display(),
        dir.join("data").display(),
        env!("CARGO_BIN_EXE_arm"),
        exit.display()
    );
    let t = Tmux::start("terminal", &command);
    t.wait_for("connected to the built-in simulator", 1);
    t.wait_for("arm> ", 1);
    t.line("jog j2 +20");
    t.wait_for("done in", 1);
    // Tab completes `whe` to `where`.
    t.keys(&["-l", "whe"]);
    t.keys(&["Tab"]);
    t.keys(&["Enter"]);
    let screen = t.wait_for("joints   j(", 1);
    assert!(screen.contains("joints   j(0, 20, 0, 0, 0, 0)"), "{screen}");
    // Ctrl-C during a long motion stops the arm and gives the prompt back.
    t.line("moveJ j(90, 20, 0, 0, 0, 0) in 30s");
    std::thread::sleep(Duration::from_millis(1500));
    t.keys(&["C-c"]);
    t.wait_for("stopped (Ctrl-C)", 1);
    t.line("where");
    let screen = t.wait_for("joints   j(", 2);
    let at = wheres(&screen);
    let j1 = at[1][0];
    assert!(
        j1 > 0.0 && j1 < 30.0,
        "joint 1 at {j1} deg after the stop:\n{screen}"
    );
    // The next motion starts from where the arm stopped.
    t.line("jog j1 -1");
    t.wait_for("done in", 2);
    t.line("where");
    let screen = t.wait_for("joints   j(", 3);
    let after = wheres(&screen)[2][0];
    assert!(
        (after - (j1 - 1.0)).abs() < 2e-3,
        "{j1} then {after}:\n{screen}"
    );
    // Ctrl-C at the prompt drops the line typed: `where` then runs alone.
    t.keys(&["-l", "this is not run"]);
    t.keys(&["C-c"]);
    t.line("where");
    let screen = t.wait_for("joints   j(", 4);
    assert!(!screen.contains("this is not runwhere"), "{screen}");
    assert_eq!(wheres(&screen)[3], wheres(&screen)[2], "{screen}");
    // An open `{` goes on over the next lines.
    t.line("repeat 2 {");
    t.line("  log \"Ctrl-C drops this unfinished body\"");
    t.keys(&["C-c"]);
    t.line("repeat 2 {");
    t.line("  wait 10ms");
    t.line("}");
    t.wait_for("done in", 3);
    // Ctrl-D ends the session cleanly, and the history is kept.
    t.keys(&["C-d"]);
    let deadline = Instant::now() + Duration::from_secs(30);
    while !exit.exists() {
        assert!(
            Instant::now() < deadline,
            "the session did not end:\n{}",
            t.screen()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let code = std::fs::read_to_string(&exit).expect("the exit file");
    assert_eq!(code.trim(), "exit=0", "{}", t.screen());
    let history =
        std::fs::read_to_string(dir.join("data/armscript/history")).expect("the history file");
    assert!(history.contains("jog j2 +20"), "{history}");
    assert!(history.contains("where"), "{history}");
}

/// `arm repl ARGS` in `cwd` with `input` piped to it (on the wall clock unless ARGS say
/// `--fast`), its history under `cwd`.
fn repl_on_port(cwd: &Path, args: &[&str], input: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_arm"))
        .arg("repl")
        .args(args)
        .current_dir(cwd)
        .env("NO_COLOR", "1")
        .env("XDG_DATA_HOME", cwd.join("data"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the arm binary runs");
    let written = child
        .stdin
        .take()
        .expect("stdin")
        .write_all(input.as_bytes());
    // A session refused before it reads (a FILE whose scene cannot be) may exit before the
    // input is written: a closed pipe is then its answer, not a failure of the test.
    if let Err(e) = written {
        assert_eq!(e.kind(), ErrorKind::BrokenPipe, "the input is written: {e}");
    }
    child.wait_with_output().expect("arm repl ends")
}

#[test]
fn on_a_port_one_session_carries_every_motion_and_ends_with_the_drives_off() {
    let _one_at_a_time = crate::run::real_time();
    let dir = dir("port");
    let sim = crate::run::Sim::new("tests/fixtures/run_short.arm");
    let path = sim.path();
    let out = repl_on_port(
        &dir,
        &["--port", &path],
        "jog j2 +10\njog j1 -5\nstop\nwhere\nquit\nwhere\n",
    );
    let printed = text(&out);
    assert_eq!(
        code(&out),
        0,
        "{printed}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // `quit` ends the session: the `where` after it is not run.
    assert_eq!(
        wheres(&printed),
        vec![[-5.0, 10.0, 0.0, 0.0, 0.0, 0.0]],
        "{printed}"
    );
    assert!(printed.contains("stopped: drives off"), "{printed}");
    let (device, events) = sim.stop();
    let q = device.joints();
    let want = Joints::from([-5f64.to_radians(), 10f64.to_radians(), 0.0, 0.0, 0.0, 0.0]);
    assert!((q - want).amax() < 1e-12, "the simulator is at {q:?}");
    assert_eq!(device.state(), armscript::protocol::State::Disabled);
    // One session: one handshake for both jogs.
    let connected = handshakes(&events);
    assert_eq!(connected, 1, "{events:?}");
}

#[test]
fn a_scene_loaded_later_reaches_the_built_in_simulator() {
    let dir = dir("load");
    std::fs::write(dir.join("pick.arm"), PICK).expect("write");
    let input = "\
jog j2 +20
load pick.arm
expect c at p(250, 0, 0, 0, 0, 0)
moveJ above_c
moveL top(c)
suction on
moveL above_c
where
expect c at p(250, 0, 0, 0, 0, 0)
help jog
help nonsense
load missing.arm
";
    let out = repl(&dir, &[], input);
    let printed = text(&out);
    // Three failed: the `expect` that does not hold, the unknown topic and the missing file.
    assert_eq!(code(&out), 1, "{printed}");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("3 commands failed"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // An `expect` typed is asked of the world as it is: `c` where declared, then in the cup.
    assert!(
        printed.contains("expect at <repl 3>:1:1: holds now"),
        "{printed}"
    );
    assert!(
        printed.contains("expect at <repl 9>:1:1: does not hold now: `c` is still in the cup"),
        "{printed}"
    );
    assert!(printed.contains("loaded pick.arm: above_c, c"), "{printed}");
    assert!(
        printed.contains("started again with the new blocks"),
        "{printed}"
    );
    assert!(printed.contains("holding  `c`"), "{printed}");
    assert!(printed.contains("jog tool z 5"), "{printed}");
    assert!(printed.contains("no help on `nonsense`"), "{printed}");
    assert!(printed.contains("cannot read `missing.arm`"), "{printed}");
    assert!(printed.contains("nothing loaded"), "{printed}");
}

#[test]
fn the_exit_code_says_what_went_wrong_before_the_session() {
    let dir = dir("codes");
    std::fs::write(dir.join("broken.arm"), "let A = nowhere\nmoveJ A\n").expect("write");
    let out = repl(&dir, &["missing.arm"], "");
    assert_eq!(code(&out), 2, "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read missing.arm"));
    let out = repl(&dir, &["broken.arm"], "");
    assert_eq!(code(&out), 1);
    assert!(
        text(&out).contains("`nowhere` is not bound"),
        "{}",
        text(&out)
    );
    let out = repl_on_port(&dir, &["--port", "/dev/no-such-port"], "where\n");
    assert_eq!(code(&out), 3, "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot open /dev/no-such-port"));
    // An input that ends inside a body is a failure, and so is a wrong command.
    let out = repl(&dir, &[], "repeat 2 {\n  wait 1ms\n");
    assert_eq!(code(&out), 1);
    assert!(String::from_utf8_lossy(&out.stderr).contains("ends inside"));
    let out = repl(&dir, &[], "jog q 5\n");
    assert_eq!(code(&out), 1);
    assert!(
        text(&out).contains("error: write `jog AXIS [AMOUNT]`"),
        "{}",
        text(&out)
    );
    let out = repl(&dir, &[], "help\nwhere\n");
    assert_eq!(code(&out), 0);
}

#[test]
fn after_a_lost_link_the_next_motion_opens_a_session_again() {
    use armscript::link::proxy::{Direction, Fault, Proxy, ProxyConfig};
    let _one_at_a_time = crate::run::real_time();
    let dir = dir("relink");
    let sim = crate::run::Sim::new("tests/fixtures/run_short.arm");
    // A setpoint frame of the first jog never reaches the device: it finds the gap and halts.
    let faults = vec![Fault::Drop {
        direction: Direction::ToDevice,
        frame: 30,
    }];
    let proxy = Proxy::start(&sim.path(), ProxyConfig { baud: None, faults }).expect("a proxy");
    let out = repl_on_port(
        &dir,
        &["--port", &proxy.path],
        "jog j2 +20\njog j2 +10\nwhere\n",
    );
    drop(proxy);
    let printed = text(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(code(&out), 1, "{printed}\n{stderr}");
    assert!(stderr.contains("1 command failed"), "{stderr}");
    assert!(
        printed.contains("error: the arm halted: frames from the host lost"),
        "{printed}"
    );
    assert_eq!(printed.matches("done in").count(), 1, "{printed}");
    let at = wheres(&printed);
    assert!(at[0][1] > 10.0 && at[0][1] < 30.0, "{printed}");
    let (device, events) = sim.stop();
    let connected = handshakes(&events);
    assert_eq!(connected, 2, "{events:?}");
    assert!((device.joints()[1].to_degrees() - at[0][1]).abs() < 1e-3);
}

#[test]
fn the_session_follows_the_blocks_and_keeps_saved_points_safe() {
    let dir = dir("follow");
    std::fs::write(dir.join("pick.arm"), PICK).expect("write");
    std::fs::write(dir.join("notes.arm"), "# my own script\nlet X = 1mm\n").expect("write");
    let input = "\
jog j2 +20 # a comment after a command
moveJ above_c
moveL top(c)
suction on
moveL above_c
block d at p(200, -100, 0, 0, 0, 0) size (30, 30, 30)
moveL p(250, 100, 80, 180, 0, 0)
moveL p(250, 100, 30, 180, 0, 0)
suction off
top(c)
moveL above(top(c), 30mm)
block d at p(200, -100, 0, 0, 0, 0) size (30, 30, 30)
teach P
save notes.arm
save points.arm
moveL p(250, 100, 100, 180, 0, 0) fly
moveJ nowhere
";
    let out = repl(&dir, &["pick.arm"], input);
    let printed = text(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Failed: the block declared while one is held, the save over a script, the lone `fly`, the
    // unknown name.
    assert!(stderr.contains("4 commands failed"), "{printed}\n{stderr}");
    // A block declared while the cup holds one is refused and taken back: declared again once
    // the suction is off, it is accepted.
    assert!(printed.contains("the input is taken back"), "{printed}");
    assert!(
        printed.contains("started again with the new blocks"),
        "{printed}"
    );
    assert!(!printed.contains("already bound"), "{printed}");
    // `top(c)` alone prints its value: where `c` is now, not where it was declared.
    assert!(
        printed.contains("\np(250, 100, 30, 180, 0, 0)\n"),
        "{printed}"
    );
    // `save` writes over no script of the user's.
    assert!(printed.contains("error: notes.arm exists and is not a file of taught points"));
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.arm")).unwrap(),
        "# my own script\nlet X = 1mm\n"
    );
    assert!(
        printed.contains("note: at the prompt each input runs on its own"),
        "{printed}"
    );
    // Inputs are numbered as typed: the 17th is the unknown name.
    assert!(printed.contains("[<repl 17>:1:7]"), "{printed}");
    // Given to `arm repl`, a file of points comes back as taught points.
    let out = repl(&dir, &["points.arm"], "points\n");
    assert!(text(&out).contains("P = p(250, 100, 60,"), "{}", text(&out));
    // The taught point, loaded in a new session, is taught again and saved with a new one.
    let input = "\
load points.arm
points
jog j2 +20
teach Q
teach P
save points.arm
";
    let out = repl(&dir, &[], input);
    let printed = text(&out);
    assert_eq!(
        code(&out),
        0,
        "{printed}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(printed.contains("P = p(250, 100, 60,"), "{printed}");
    let saved = std::fs::read_to_string(dir.join("points.arm")).unwrap();
    assert!(
        saved.contains("let P = ") && saved.contains("let Q = "),
        "{saved}"
    );
    let checked = crate::common::arm(&["check", dir.join("points.arm").to_str().unwrap()]);
    assert_eq!(code(&checked), 0);
}

#[test]
fn a_declaration_the_scene_cannot_have_is_refused_when_typed() {
    let dir = dir("badscene");
    std::fs::write(dir.join("pick.arm"), PICK).expect("write");
    std::fs::write(
        dir.join("sunk.arm"),
        "table z 0mm\nblock s at p(300, 0, -20, 0, 0, 0) size (30, 30, 30)\n",
    )
    .expect("write");
    let input = "\
block q at p(0, 0, 0, 0, 0, 0) size (30, 30, 30)
block q at p(300, -120, 0, 0, 0, 0) size (30, 30, 30)
block f at p(200, -150, 40, 0, 0, 0) size (20, 20, 20)
moveJ above_c
moveL top(c)
suction on
moveL above_c
jog rz 200
jog j1 +5
where
";
    let out = repl(&dir, &["pick.arm"], input);
    let printed = text(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Failed: the block in the base, the turn of more than half a turn.
    assert!(stderr.contains("2 commands failed"), "{printed}\n{stderr}");
    // The block inside the base is refused and taken back: `q` can be declared again.
    assert!(printed.contains("inside the arm's base"), "{printed}");
    assert!(printed.contains("the input is taken back"), "{printed}");
    // A warning of the scene (a block declared in the air) is said once, when declared; the
    // block in the cup is not said to float.
    assert_eq!(printed.matches("floats").count(), 1, "{printed}");
    assert!(printed.contains("a turn is at most 180deg"), "{printed}");
    assert!(printed.contains("holding  `c`"), "{printed}");
    // A FILE whose scene cannot be is an error before the session.
    let out = repl(&dir, &["sunk.arm"], "where\n");
    assert_eq!(code(&out), 1, "{}", text(&out));
}

#[test]
fn a_simulator_s_own_blocks_are_not_taken_into_a_session_that_declares_none() {
    let _one_at_a_time = crate::run::real_time();
    let dir = dir("undeclared");
    // The simulator has the block `b1`; the session knows of no block.
    let sim = crate::run::Sim::new("tests/fixtures/run_short.arm");
    let robot = Robot::zju1();
    let loaded = armscript::lang::load(Path::new("tests/fixtures/run_short.arm"), &Fs, &robot)
        .expect("the fixture");
    let b1 = &loaded.mission.scene.blocks[0];
    let top = armscript::geometry::top_of(&b1.pose, b1.size.z);
    let over = nalgebra::Translation3::new(0.0, 0.0, 30.0) * top;
    let p = |pose: &nalgebra::Isometry3<f64>| armscript::repl::save::pose_text(pose);
    let input = format!(
        "table z 0mm\nmoveJ {}\nmoveL {}\nsuction on\nmoveL {}\nwhere\n",
        p(&over),
        p(&top),
        p(&over)
    );
    let out = repl_on_port(&dir, &["--port", &sim.path()], &input);
    let printed = text(&out);
    assert_eq!(
        code(&out),
        0,
        "{printed}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(printed.contains("holding  nothing"), "{printed}");
    // The simulator carries it all the same.
    let (device, _) = sim.stop();
    assert!(device.world().held.is_some());
}

#[test]
fn piped_ctrl_c_stops_the_motion_and_the_rest_of_the_input() {
    let _one_at_a_time = crate::run::real_time();
    let dir = dir("sigint");
    let mut child = Command::new(env!("CARGO_BIN_EXE_arm"))
        .args(["repl"])
        .current_dir(&dir)
        .env("NO_COLOR", "1")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the arm binary runs");
    let mut stdin = child.stdin.take().expect("stdin");
    stdin
        .write_all(b"moveJ j(60, 20, 0, 0, 0, 0) in 20s\nmoveJ j(-60, 20, 0, 0, 0, 0)\nwhere\n")
        .expect("the input is written");
    drop(stdin);
    std::thread::sleep(Duration::from_millis(1500));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(killed.success());
    let out = child.wait_with_output().expect("arm repl ends");
    let printed = text(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(code(&out), 1, "{printed}\n{stderr}");
    assert!(printed.contains("stopped (Ctrl-C)"), "{printed}");
    assert!(
        stderr.contains("the rest of the input is not run"),
        "{stderr}"
    );
    assert!(!printed.contains("done in"), "{printed}");
    assert!(wheres(&printed).is_empty(), "{printed}");
}

#[test]
fn a_name_taught_and_then_loaded_is_told_as_the_prompt_s() {
    let dir = dir("taughtclash");
    std::fs::write(
        dir.join("pick.arm"),
        "table z 0mm\nblock red at p(300, 0, 0, 0, 0, 0) size (30, 30, 30)\n",
    )
    .expect("write");
    let out = repl(&dir, &[], "teach red\nload pick.arm\nwhere\n");
    let printed = text(&out);
    // The name typed at the prompt is no imported file to import from another.
    assert!(
        printed.contains("`red` is bound at the prompt and by `pick.arm`"),
        "{printed}"
    );
    assert!(printed.contains("rename `red` in the"), "{printed}");
    assert!(!printed.contains("imported files"), "{printed}");
    assert!(printed.contains("nothing loaded"), "{printed}");
}
