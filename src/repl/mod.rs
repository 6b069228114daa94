//! The REPL: an interactive session on a connected arm, used as a teach pendant is used. Jog
//! the arm, read where it is, name the pose, save the names as a script, try statements, run
//! scripts, all from the arm's current state.
//!
//! It shares every stage with `arm run`: inputs are elaborated in a persistent
//! [`lang::Session`](crate::lang::Session); jogs are one-instruction missions
//! ([`jog::mission`]); both go through [`pipeline::run`] (static checks, the plan, the dense
//! checks) from the arm's [`ArmState`], and only a plan that passes is streamed, through the
//! same [`Connection`](crate::exec::connection::Connection) and streamer as a run. The state
//! then comes back from the device (joints, suction, and on a simulator the blocks).
//!
//! [`Repl::execute`] takes one input and says how it went; the terminal (rustyline) or the
//! piped reader that feeds it lives in `cli::repl`.

pub mod arm;
pub mod command;
pub mod editor;
pub mod help;
pub mod jog;
pub mod save;

use std::io::Write as _;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use arm::Arm;
use command::Command;
use jog::JogSettings;
use save::Taught;

use crate::clock::Clock;
use crate::diagnostic::render::{Style, render};
use crate::diagnostic::{Diagnostics, short};
use crate::exec::Failure;
use crate::exec::connection::place_blocks;
use crate::exec::stream::{Setpoints, Streamed};
use crate::lang::mission::{Mission, Scene};
use crate::lang::value::Value;
use crate::lang::{Loader, Session};
use crate::pipeline::{self, Outcome};
use crate::robot::{Joints, Robot};
use crate::source::SourceMap;
use crate::state::ArmState;
use crate::world::World;
use crate::world::expect::evaluate;

/// How the REPL runs.
#[derive(Clone, Debug)]
pub struct Options {
    /// The control period.
    pub period: Duration,
    /// The largest following error taken, rad.
    pub max_following_error: f64,
    /// Diagnostics in colour or plain.
    pub style: Style,
    /// Whether a person watches a terminal (a progress bar while the arm moves).
    pub terminal: bool,
}

/// How one input went.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Done {
    /// As asked.
    Ok,
    /// Refused or failed; what happened is printed.
    Failed,
    /// `quit`.
    Quit,
}

/// A session on an arm.
pub struct Repl<'a> {
    robot: &'a Robot,
    loader: &'a dyn Loader,
    session: Session<'a>,
    arm: Arm,
    state: ArmState,
    /// The scene the state's world was made for: when the session's changes, so does it.
    scene: Scene,
    jog: JogSettings,
    taught: Vec<Taught>,
    /// Inputs so far: `<repl N>` is the N-th.
    inputs: usize,
    /// The files of taught points this session wrote or loaded (`save` may write them again).
    point_files: Vec<std::path::PathBuf>,
    clock: Clock,
    interrupt: Arc<AtomicBool>,
    options: Options,
}

/// Plain words to stdout; a closed stdout is not an error worth stopping for.
fn say(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{}", text.trim_end());
    let _ = out.flush();
}

impl<'a> Repl<'a> {
    /// A REPL on `arm`, its session elaborated by `session` (with a script already loaded, if
    /// one was). `interrupt` is set by Ctrl-C.
    pub fn new(
        robot: &'a Robot,
        loader: &'a dyn Loader,
        session: Session<'a>,
        arm: Arm,
        clock: Clock,
        interrupt: Arc<AtomicBool>,
        options: Options,
    ) -> Result<Repl<'a>, String> {
        let scene = session.scene().clone();
        let state = match &arm.connection {
            Some(c) => session_state(c, &scene, robot)?,
            None => ArmState::new(&scene, Joints::zeros()),
        };
        Ok(Repl {
            robot,
            loader,
            session: session.with_commands(command::COMMANDS),
            arm,
            state,
            scene,
            jog: JogSettings::default(),
            taught: Vec::new(),
            inputs: 0,
            point_files: Vec::new(),
            clock,
            interrupt,
            options,
        })
    }

    /// After the session was started with `path` loaded: if `save` wrote it, its points
    /// count as taught (as after `load`).
    pub fn adopt_loaded(&mut self, path: &str) {
        let names = self.session.names();
        self.adopt_points(path, &names);
    }

    /// What the arm is, in words.
    pub fn arm_name(&self) -> &str {
        &self.arm.name
    }

    /// Every name bound in the session (for completion).
    pub fn names(&self) -> Vec<String> {
        self.session.names()
    }

    /// Whether Ctrl-C (or SIGTERM) came during the last input: piped input stops there.
    pub fn interrupted(&self) -> bool {
        self.interrupt.load(Ordering::SeqCst)
    }

    /// Ends the session: any motion stopped, drives off.
    pub fn close(&mut self) {
        self.arm.close();
    }

    /// Runs one input: a command of the REPL, or statements of the language.
    pub fn execute(&mut self, input: &str) -> Done {
        if input.trim().is_empty() {
            return Done::Ok;
        }
        self.inputs += 1;
        self.session.number_next(self.inputs);
        // A Ctrl-C from before this input is not for it.
        self.interrupt.store(false, Ordering::SeqCst);
        let parsed = command::parse(input, self.robot);
        if !matches!(parsed, Some(Ok(Command::Help(_) | Command::Quit))) {
            self.reconnect();
        }
        match parsed {
            Some(Err(why)) => {
                say(&format!("error: {why}"));
                Done::Failed
            }
            Some(Ok(command)) => self.command(command, input),
            None => self.statements(input),
        }
    }

    /// After a lost link: opens a session again and takes the arm's state from it (it may
    /// have moved meanwhile, by hand or on its own), before anything is planned.
    fn reconnect(&mut self) {
        if self.arm.connection.is_some() {
            return;
        }
        let name = self.arm.name.clone();
        let state = match self.arm.open_parts(&self.clock, &self.interrupt) {
            Ok((connection, _)) => session_state(connection, &self.scene, self.robot),
            Err(failure) => {
                say(&format!(
                    "warning: no session with {name}: {}; `where` shows where the arm was last \
                     seen, and motions are refused until it answers",
                    failure.describe()
                ));
                return;
            }
        };
        match state {
            Ok(mut state) => {
                state.tool = self.state.tool;
                if !self.arm.simulated() {
                    // An arm does not say where the blocks are: they are where they were.
                    state.world = self.state.world.clone();
                }
                self.state = state;
                say(&format!(
                    "a session with {name} is open again; the arm is at {}",
                    save::joints_text(&self.state.joints)
                ));
            }
            Err(why) => say(&format!("warning: {why}")),
        }
    }

    fn command(&mut self, command: Command, input: &str) -> Done {
        match command {
            Command::Jog(jog) => {
                let span = self.session.command(input);
                let mut mission = jog::mission(
                    jog,
                    &self.jog,
                    &self.state,
                    &self.session.tool(),
                    self.robot,
                    &self.scene,
                    span,
                );
                mission.scene.expects.clear();
                let start = self.state.clone();
                let (_, singular) = self.robot.branch_of(&self.state.joints);
                let done = self.perform_in_session(&mission, &start);
                let cartesian = !matches!(jog.axis, command::JogAxis::Joint(_));
                let unmoved = self.state.joints == start.joints;
                if done == Done::Failed && cartesian && unmoved && singular.any() {
                    say(
                        "note: the arm is at a singular pose (`where` says which), where straight \
                         moves in some directions are not possible: bend it with a joint jog \
                         first (`jog j3 +30` bends the elbow), or `moveJ` to a pose",
                    );
                }
                done
            }
            Command::JogSpeed(r) => {
                self.jog.speed = r;
                say(&format!("jogs move at {}% of the limits", short(r * 100.0)));
                Done::Ok
            }
            Command::Step { value, angular } => {
                if angular {
                    self.jog.angle_step = value;
                    say(&format!("step {}deg", short(value.to_degrees())));
                } else {
                    self.jog.length_step = value;
                    say(&format!("step {}mm", short(value)));
                }
                Done::Ok
            }
            Command::JogSettings => {
                say(&format!(
                    "jogs move at {}% of the limits, in steps of {}mm and {}deg",
                    short(self.jog.speed * 100.0),
                    short(self.jog.length_step),
                    short(self.jog.angle_step.to_degrees())
                ));
                Done::Ok
            }
            Command::Where => {
                say(&self.where_text());
                Done::Ok
            }
            Command::Teach(name) => self.teach(&name, input),
            Command::Points => {
                say(&self.points_text());
                Done::Ok
            }
            Command::Save(path) => self.save(&path),
            Command::Load(path) => self.load(&path, input),
            Command::Run(path) => self.run_file(&path),
            Command::Stop => {
                if let Some((c, port)) = self.arm.session_parts() {
                    if let Err(e) = c.halt(port) {
                        say(&format!(
                            "error: cannot send stop to {}: {e}",
                            self.arm.name
                        ));
                        return Done::Failed;
                    }
                }
                say("stopped: drives off");
                Done::Ok
            }
            Command::Help(topic) => match help::help(topic.as_deref()) {
                Ok(text) => {
                    say(&text);
                    Done::Ok
                }
                Err(why) => {
                    say(&format!("error: {why}"));
                    Done::Failed
                }
            },
            Command::Quit => Done::Quit,
        }
    }

    /// Statements of the language, elaborated in the session and run from where the arm is.
    fn statements(&mut self, text: &str) -> Done {
        let entered = self.session.enter(text);
        if entered.diagnostics.has_errors() {
            // Not statements, but an expression (`top(b)`, `A`): its value.
            if let Some(value) = self.session.value_of(text.trim()) {
                say(&value_text(&value));
                return Done::Ok;
            }
            self.show(&entered.diagnostics, self.session.sources());
            let commands_inside = text.lines().skip(1).any(|line| {
                (line.split_whitespace().next()).is_some_and(|w| command::COMMANDS.contains(&w))
            });
            if commands_inside {
                say(
                    "note: the REPL's commands (`jog`, `where`, `teach`, ...) are not statements \
                     of the language: type them on a line of their own, outside `{ ... }`",
                );
            }
            say("nothing moved");
            return Done::Failed;
        }
        self.show(&entered.diagnostics, self.session.sources());
        let expects_before = self.scene.expects.len();
        if !self.accept_scene() {
            return Done::Failed;
        }
        // An `expect` typed at the prompt is asked of the world as it is now.
        let mut done = Done::Ok;
        for e in self.scene.expects.iter().skip(expects_before) {
            let verdict = evaluate(e, &self.state.world);
            let at = self.session.sources().location(e.span);
            if verdict.ok {
                say(&format!("expect at {at}: holds now"));
            } else {
                say(&format!(
                    "expect at {at}: does not hold now: {}",
                    verdict.detail
                ));
                done = Done::Failed;
            }
        }
        if entered.mission.instructions.is_empty() {
            return done;
        }
        let mut mission = entered.mission;
        // The scene's `expect`s are about a whole task, not one statement of it.
        mission.scene.expects.clear();
        let start = self.state.clone();
        self.perform_in_session(&mission, &start)
    }

    fn perform_in_session(&mut self, mission: &Mission, start: &ArmState) -> Done {
        match self.perform(mission, start, None) {
            Some((_, None)) => Done::Ok,
            _ => Done::Failed,
        }
    }

    /// Checks and plans `mission` from `start` (whose blocks are the session's, by index),
    /// streams it, and takes the arm's state back. The diagnostics are rendered with
    /// `sources` (the session's when `None`). Gives the world after the motion as `start`'s
    /// scene sees it, and the failure if the stream stopped early; `None` when nothing moved.
    fn perform(
        &mut self,
        mission: &Mission,
        start: &ArmState,
        sources: Option<&SourceMap>,
    ) -> Option<(World, Option<Failure>)> {
        let outcome = pipeline::run(mission, self.robot, start);
        let shown = sources.unwrap_or_else(|| self.session.sources());
        // The session's scene warnings were said when it was declared; not again per input.
        let repeated = |d: &&crate::diagnostic::Diagnostic| {
            sources.is_none() && d.code == crate::diagnostic::Code::Scene && !d.is_error()
        };
        let findings: Vec<&crate::diagnostic::Diagnostic> = outcome
            .diagnostics
            .sorted()
            .into_iter()
            .filter(|d| !repeated(d))
            .collect();
        if !findings.is_empty() {
            say(&render(&findings, shown, self.options.style, 100));
        }
        let fly_at_end = (outcome.diagnostics.iter())
            .any(|d| d.code == crate::diagnostic::Code::Fly && d.message.contains("last motion"));
        if fly_at_end && sources.is_none() {
            say(
                "note: at the prompt each input runs on its own: type the motions that fly into \
                 each other in one input, e.g. `repeat 1 {` on a line, the motions, then `}`",
            );
        }
        if !outcome.ok() {
            say("nothing moved");
            return None;
        }
        let trajectory = outcome.trajectory.as_ref()?;
        if self.interrupt.load(Ordering::SeqCst) {
            say("interrupted (Ctrl-C) before the motion: nothing moved");
            return None;
        }
        let setpoints = {
            let (connection, _) = match self.arm.open_parts(&self.clock, &self.interrupt) {
                Ok(parts) => parts,
                Err(failure) => {
                    say(&format!("error: {}; nothing moved", failure.describe()));
                    return None;
                }
            };
            if let Some(why) = connection.unplayable(trajectory, self.options.period) {
                say(&format!("error: {why}; nothing moved"));
                return None;
            }
            Setpoints::new(trajectory, self.options.period)
        };
        let streamed = self.stream(&setpoints, trajectory.duration());
        Some(self.take_state(&outcome, start, &streamed))
    }

    /// Streams `setpoints` with Ctrl-C armed and a progress bar on a terminal; the `log`
    /// texts are printed as they are reached.
    fn stream(&mut self, setpoints: &Setpoints, duration: f64) -> Streamed {
        let bar = crate::cli::progress::Progress::start(
            duration,
            self.options.terminal && std::io::IsTerminal::is_terminal(&std::io::stderr()),
        );
        let mut logged = 0;
        let streamed = match self.arm.open_parts(&self.clock, &self.interrupt) {
            Ok((connection, port)) => connection.stream(
                setpoints,
                self.options.max_following_error,
                port,
                &self.clock,
                &self.interrupt,
                &mut |s: &Streamed| {
                    let Some(last) = s.applied.last() else {
                        return;
                    };
                    let reached = setpoints.logs.iter().skip(logged);
                    for (index, text) in reached.take_while(|(i, _)| *i <= last.index) {
                        let t = setpoints.time(*index).as_secs_f64();
                        let text = crate::diagnostic::printable(text);
                        bar.line(format!("log at t = {t:.2} s: {text}"));
                        logged += 1;
                    }
                    let t = setpoints.time(last.index).as_secs_f64();
                    bar.update(
                        (t * 1e3) as u64,
                        (duration * 1e3) as u64,
                        format!("{t:.1} / {duration:.1} s"),
                    );
                },
            ),
            Err(failure) => Streamed::failed(failure),
        };
        bar.finish();
        streamed
    }

    /// After a stream: the joints and suction from the device, the blocks from a simulator
    /// (or, from an arm, as the plan leaves them when it ran to its end), and what happened
    /// said.
    fn take_state(
        &mut self,
        outcome: &Outcome,
        start: &ArmState,
        streamed: &Streamed,
    ) -> (World, Option<Failure>) {
        let failure = streamed.failure.as_ref().map(|(f, _)| f.clone());
        let link_lost = failure.as_ref().is_some_and(Failure::is_link);
        let mut world = start.world.clone();
        let mut joints = self.state.joints;
        let mut suction = self.state.suction;
        if let Some((connection, port)) = self.arm.session_parts() {
            let feedback = connection.device().feedback;
            joints = Joints::from(feedback.joints);
            suction = feedback.suction;
            if !link_lost {
                let _ = connection.rest(port);
                let read = connection.read_world(port, &self.clock);
                // The session's world is its scene's blocks: a simulator's own, undeclared
                // ones are not taken in (`place_blocks` would take them into an empty world).
                if let Some(blocks) = read.filter(|_| !world.blocks.is_empty()) {
                    let blocks = blocks.to_vec();
                    let flange = self
                        .robot
                        .flange(&Joints::from(connection.device().feedback.joints));
                    if let Err(why) = place_blocks(&mut world, &blocks, &flange) {
                        say(&format!("warning: {why}"));
                    }
                } else if failure.is_none() {
                    if let Some(end) = &outcome.end {
                        world = end.world.clone();
                    }
                }
            }
        }
        if link_lost {
            // The next motion opens the session again.
            self.arm.connection = None;
        }
        if failure.is_none() {
            if let Some(end) = &outcome.end {
                self.state.tool = end.tool;
            }
        }
        self.state.joints = joints;
        self.state.suction = suction;
        for (i, (mine, now)) in (self.state.world.blocks.iter_mut())
            .zip(&world.blocks)
            .enumerate()
        {
            mine.pose = now.pose;
            // What later inputs compute from a block (`top(b)`) is where it is now, once it
            // stands somewhere (a block in the cup keeps where it last stood).
            if world.held.is_some_and(|h| h.block == i) {
                continue;
            }
            self.session.place_block(i, now.pose);
            if let Some(declared) = self.scene.blocks.get_mut(i) {
                declared.pose = now.pose;
            }
        }
        self.state.world.held = (world.held)
            .filter(|h| h.block < self.state.world.blocks.len())
            .filter(|_| world.blocks.len() == self.state.world.blocks.len());
        match &failure {
            None => {
                let t = streamed.duration.as_secs_f64();
                say(&format!("done in {t:.2} s"));
            }
            Some(Failure::Interrupted) => say(&format!(
                "stopped (Ctrl-C): the arm is at {}",
                save::joints_text(&self.state.joints)
            )),
            Some(f) => say(&format!(
                "error: {}; the arm is at {}",
                f.describe(),
                save::joints_text(&self.state.joints)
            )),
        }
        (world, failure)
    }

    /// When the session's scene changed (a `block`, `obstacle` or `table` typed or loaded),
    /// the world follows: blocks keep where they are, new ones stand where declared; the
    /// built-in simulator starts again with them (at the arm's joints) when blocks came. New
    /// blocks the built-in simulator cannot take now (the suction is on) are refused, in
    /// words, before anything changes: the caller takes the input back.
    fn sync_scene(&mut self) -> Result<(), String> {
        let scene = self.session.scene().clone();
        if scene == self.scene {
            return Ok(());
        }
        let blocks_came = scene.blocks.len() != self.scene.blocks.len();
        let busy = self.state.world.held.is_some() || self.state.suction;
        if blocks_came && self.arm.builtin() && busy {
            return Err(
                "the built-in simulator starts again to take new blocks, which it does with the \
                 suction off: switch it off (`suction off`, with the held block put down), then \
                 declare them"
                    .to_string(),
            );
        }
        let mut world = World::new(&scene);
        for (new, old) in world.blocks.iter_mut().zip(&self.state.world.blocks) {
            new.pose = old.pose;
        }
        world.held = self.state.world.held;
        self.state.world = world;
        self.scene = scene;
        if !blocks_came {
            return Ok(());
        }
        if !self.arm.builtin() {
            say(
                "note: an arm does not report its blocks, and a simulator on --port keeps its \
                 own: the blocks are where the scene declares them",
            );
            return Ok(());
        }
        let sim_scene = self.scene.clone();
        let joints = self.state.joints;
        self.arm
            .restart_builtin(self.robot, &sim_scene, joints, &self.clock, &self.interrupt)
            .map_err(|e| format!("cannot start {} again: {}", e.what, e.why))?;
        say(&format!(
            "{} started again with the new blocks",
            self.arm.name
        ));
        Ok(())
    }

    /// [`Repl::sync_scene`] after an accepted input: one it refuses is taken back.
    fn accept_scene(&mut self) -> bool {
        if *self.session.scene() != self.scene {
            // A declaration is checked when it is typed: one the scene cannot have (a block
            // inside the base or another block, sunk into the table) is taken back, and its
            // warnings are said once, here.
            let found = crate::check::check_scene(self.session.scene(), self.robot);
            self.show(&found, self.session.sources());
            if found.has_errors() {
                self.session.take_back();
                say("the input is taken back");
                return false;
            }
        }
        match self.sync_scene() {
            Ok(()) => true,
            Err(why) => {
                self.session.take_back();
                say(&format!("error: {why}; the input is taken back"));
                false
            }
        }
    }

    fn teach(&mut self, name: &str, input: &str) -> Done {
        let span = self.session.command(input);
        let tool = self.session.tool();
        let pose = self.robot.clone().with_tool(tool).fk(&self.state.joints);
        if let Err(why) = self.session.bind(name, Value::Pose(pose), span) {
            say(&format!("error: {why}"));
            return Done::Failed;
        }
        let (branch, _) = self.robot.branch_of(&self.state.joints);
        let taught = Taught {
            name: name.to_string(),
            pose,
            joints: self.state.joints,
            branch,
            tool,
        };
        match self.taught.iter_mut().find(|t| t.name == name) {
            Some(old) => *old = taught,
            None => self.taught.push(taught),
        }
        let also = (self.robot.clone().with_tool(tool).ik(&pose))
            .is_ok_and(|all| all.iter().any(|s| s.branch != branch));
        let note = if also {
            format!(
                " (another branch reaches it too: `moveJ {name} {}` comes back to it as taught)",
                save::conf(branch)
            )
        } else {
            String::new()
        };
        say(&format!("{name} = {}{note}", save::pose_text(&pose)));
        Done::Ok
    }

    fn save(&mut self, path: &str) -> Done {
        if self.taught.is_empty() {
            say("error: no points taught yet: `teach NAME` names the pose the arm is at");
            return Done::Failed;
        }
        let target = std::path::Path::new(path);
        let known = std::fs::canonicalize(target).is_ok_and(|c| self.point_files.contains(&c));
        if !known {
            if let Ok(old) = std::fs::read_to_string(target) {
                let why = if save::notes(&old).is_some() {
                    "holds points this session did not load: `load` it first to keep them, or \
                     save to another name"
                } else {
                    "exists and is not a file of taught points: save to another name"
                };
                say(&format!("error: {path} {why}"));
                return Done::Failed;
            }
        }
        let text = save::script(&self.taught, self.robot);
        match std::fs::write(target, text) {
            Ok(()) => {
                if let Ok(c) = std::fs::canonicalize(target) {
                    self.point_files.push(c);
                }
                let n = self.taught.len();
                say(&format!(
                    "saved {n} point{} to {path}",
                    if n == 1 { "" } else { "s" }
                ));
                Done::Ok
            }
            Err(e) => {
                say(&format!(
                    "error: cannot write {path}: {}",
                    crate::cli::io_reason(&e)
                ));
                Done::Failed
            }
        }
    }

    fn load(&mut self, path: &str, input: &str) -> Done {
        let span = self.session.command(input);
        let at = input.find(path).unwrap_or(0);
        let path_span = crate::source::Span::new(span.file, at, at + path.len());
        let before = self.session.names();
        let found = self.session.load(path, path_span);
        self.show(&found, self.session.sources());
        if found.has_errors() {
            say("nothing loaded");
            return Done::Failed;
        }
        let new: Vec<String> = (self.session.names().into_iter())
            .filter(|n| !before.contains(n))
            .collect();
        if !self.accept_scene() {
            return Done::Failed;
        }
        say(&format!(
            "loaded {path}: {}",
            if new.is_empty() {
                "no new names (a file is loaded once per session)".to_string()
            } else {
                new.join(", ")
            }
        ));
        self.adopt_points(path, &new);
        Done::Ok
    }

    /// After `load` of a file `save` wrote: its points count as taught (listed, saved again,
    /// taught again), each on the branch its comment names or the one nearest the arm.
    fn adopt_points(&mut self, path: &str, new: &[String]) {
        let Some(notes) = std::fs::read_to_string(path)
            .ok()
            .and_then(|t| save::notes(&t))
        else {
            return;
        };
        if let Ok(c) = std::fs::canonicalize(path) {
            self.point_files.push(c);
        }
        let mut adopted = Vec::new();
        for note in notes.iter().filter(|n| new.contains(&n.name)) {
            let Some(Value::Pose(pose)) = self.session.value(&note.name) else {
                continue;
            };
            let tool = match note
                .tool
                .as_deref()
                .map(|t| crate::lang::evaluate(t, self.robot))
            {
                Some(Ok(Value::Pose(tool))) => tool,
                _ => nalgebra::Isometry3::identity(),
            };
            let tooled = self.robot.clone().with_tool(tool);
            let Ok(solutions) = tooled.ik(&pose) else {
                continue;
            };
            let on_branch =
                |s: &&crate::robot::IkSolution| note.branch.is_none_or(|b| s.branch == b);
            let Some(found) = solutions.iter().filter(on_branch).min_by(|a, b| {
                let d = |q: &Joints| (q - self.state.joints).norm();
                d(&a.joints).total_cmp(&d(&b.joints))
            }) else {
                continue;
            };
            self.taught.retain(|t| t.name != note.name);
            self.taught.push(Taught {
                name: note.name.clone(),
                pose,
                joints: found.joints,
                branch: found.branch,
                tool,
            });
            adopted.push(note.name.clone());
        }
        self.session.adopt_as_taught(&adopted);
    }

    /// `run FILE`: the script elaborated on its own, checked and run from where the arm is,
    /// and its `expect`s checked on where a simulator's blocks end.
    fn run_file(&mut self, path: &str) -> Done {
        let loaded = match crate::lang::load(path.as_ref(), self.loader, self.robot) {
            Ok(loaded) => loaded,
            Err(e) => {
                say(&format!(
                    "error: cannot read {path}: {}",
                    crate::cli::io_reason(&e)
                ));
                return Done::Failed;
            }
        };
        self.show(&loaded.diagnostics, &loaded.sources);
        if loaded.diagnostics.has_errors() {
            say("nothing moved");
            return Done::Failed;
        }
        let start = match self.start_for(&loaded.mission.scene) {
            Ok(start) => start,
            Err(why) => {
                say(&format!("error: {why}; nothing moved"));
                return Done::Failed;
            }
        };
        let Some((world, failure)) = self.perform(&loaded.mission, &start, Some(&loaded.sources))
        else {
            return Done::Failed;
        };
        if failure.is_some() {
            return Done::Failed;
        }
        if !self.arm.simulated() {
            return Done::Ok;
        }
        let mut ok = true;
        for e in &loaded.mission.scene.expects {
            let verdict = evaluate(e, &world);
            let at = loaded.sources.location(e.span);
            if verdict.ok {
                say(&format!("expect at {at}: holds"));
            } else {
                ok = false;
                say(&format!(
                    "expect at {at}: does not hold: {}",
                    verdict.detail
                ));
            }
        }
        if ok { Done::Ok } else { Done::Failed }
    }

    /// The arm's state in a script's scene: its table and obstacles, and the session's blocks
    /// where they are now. The script declares no blocks, or the session's, in order.
    fn start_for(&self, scene: &Scene) -> Result<ArmState, String> {
        let mut start = self.state.clone();
        let mine: Vec<&str> = (self.state.world.blocks.iter())
            .map(|b| b.name.as_str())
            .collect();
        let theirs: Vec<&str> = scene.blocks.iter().map(|b| b.name.as_str()).collect();
        if !theirs.is_empty() && theirs != mine {
            return Err(format!(
                "the script's scene has the blocks {} and this session {}: start the session \
                 with the script (`arm repl FILE.arm`), or `load` it first",
                list(&theirs),
                list(&mine)
            ));
        }
        let mut world = World::new(scene);
        world.blocks.clone_from(&self.state.world.blocks);
        world.held = self.state.world.held;
        start.world = world;
        start.tool = nalgebra::Isometry3::identity();
        Ok(start)
    }

    fn show(&self, diagnostics: &Diagnostics, sources: &SourceMap) {
        let sorted = diagnostics.sorted();
        if !sorted.is_empty() {
            say(&render(&sorted, sources, self.options.style, 100));
        }
    }

    /// `where`: joints, the tool point, the branch, the suction and the held block.
    fn where_text(&self) -> String {
        let q = self.state.joints;
        let tool = self.session.tool();
        let pose = self.robot.clone().with_tool(tool).fk(&q);
        let (branch, singular) = self.robot.branch_of(&q);
        let singular: Vec<&str> = singular.names().collect();
        let near = if singular.is_empty() {
            String::new()
        } else {
            format!("  (singular: {})", singular.join(", "))
        };
        let held = (self.state.world.held)
            .and_then(|h| self.state.world.blocks.get(h.block))
            .map_or_else(|| "nothing".to_string(), |b| format!("`{}`", b.name));
        let tool_words = if tool == nalgebra::Isometry3::identity() {
            String::new()
        } else {
            format!("  (with tool {})", save::pose_text(&tool))
        };
        format!(
            "joints   {}\ntool     {}{tool_words}\nbranch   {}{near}\nsuction  {}\nholding  {held}",
            save::joints_text(&q),
            save::pose_text(&pose),
            save::conf(branch),
            if self.state.suction { "on" } else { "off" },
        )
    }

    fn points_text(&self) -> String {
        if self.taught.is_empty() {
            return "no points taught yet: `teach NAME` names the pose the arm is at".to_string();
        }
        (self.taught.iter())
            .map(|t| {
                format!(
                    "{} = {}  {}",
                    t.name,
                    save::pose_text(&t.pose),
                    save::conf(t.branch)
                )
            })
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// The arm's state as the device reports it, in the session's scene: the joints and the
/// suction, and the blocks from a simulator only when the scene declares blocks (a session
/// knows the blocks it declares, and no others).
fn session_state(
    connection: &crate::exec::connection::Connection,
    scene: &Scene,
    robot: &Robot,
) -> Result<ArmState, String> {
    if scene.blocks.is_empty() {
        let mut state = connection.state(&Scene::default(), robot)?;
        state.world = World::new(scene);
        return Ok(state);
    }
    connection.state(scene, robot)
}

/// A value as the REPL prints it: poses and joints without rounding noise.
fn value_text(value: &Value) -> String {
    match value {
        Value::Pose(p) => save::pose_text(p),
        Value::Joints(q) => save::joints_text(q),
        other => other.to_string(),
    }
}

fn list(names: &[&str]) -> String {
    if names.is_empty() {
        "none".to_string()
    } else {
        names
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}
