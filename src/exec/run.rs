//! A whole run: connect, take the arm's state, plan again from it when it is not the one the
//! script starts from, stream, and on a simulator read back the world and evaluate every
//! `expect` on it.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use super::Failure;
use super::connect::DeviceInfo;
use super::connection::{Connection, place_blocks};
use super::stream::{Setpoints, Streamed};
use crate::clock::Clock;
use crate::lang::mission::Mission;
use crate::lang::value::Value;
use crate::link::port::Port;
use crate::pipeline::{self, Outcome};
use crate::protocol::Block;
use crate::robot::{Joints, Robot};
use crate::state::ArmState;
use crate::world::World;
use crate::world::expect::{Verdict, evaluate};

/// How to run.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// The control period.
    pub period: Duration,
    /// The largest following error taken, rad.
    pub max_following_error: f64,
}

/// How a run went.
pub enum Run {
    /// No session could be opened.
    NoSession(Failure),
    /// Nothing moved: the arm's state made the plan fail, or does not fit the script.
    Refused {
        /// Why, in words.
        reason: String,
        /// The check from the arm's state, when there was one.
        outcome: Option<Box<Outcome>>,
    },
    /// The plan was streamed (to its end, or to a failure).
    Ran(Box<Ran>),
}

/// A run that moved the arm.
pub struct Ran {
    /// The device.
    pub device: DeviceInfo,
    /// Why the plan was made again from the arm's state, when it was.
    pub replanned: Option<String>,
    /// The arm's state as the run found it, which the plan starts from: its joints, the
    /// suction and, on a simulator, where the blocks were.
    pub start: ArmState,
    /// The check and plan that ran.
    pub outcome: Outcome,
    /// What was streamed.
    pub setpoints: Setpoints,
    /// How the stream went.
    pub streamed: Streamed,
    /// Where the blocks ended, from a simulator.
    pub blocks: Option<Vec<Block>>,
    /// Every `expect` of the scene on that world (empty without one, or when the stream
    /// stopped before its end).
    pub expects: Vec<Verdict>,
    /// Why a simulator's world could not be taken after a complete stream, if it could not.
    pub world_problem: Option<WorldProblem>,
}

/// Why the world after a run is not known.
#[derive(Clone, Debug, PartialEq)]
pub enum WorldProblem {
    /// The simulator did not say where the blocks are (the link failed at the end).
    Unread,
    /// What it said does not fit the script's scene.
    Mismatch(String),
}

impl Ran {
    /// Whether everything went as planned: the stream to its end, the world known (from a
    /// simulator), and every `expect` met.
    pub fn ok(&self) -> bool {
        self.streamed.failure.is_none()
            && self.world_problem.is_none()
            && self.expects.iter().all(|v| v.ok)
    }
}

/// What a run tells as it goes.
pub enum Progress<'a> {
    /// A session is open.
    Connected(&'a DeviceInfo),
    /// The arm is not where the script starts: checked and planned again from there.
    Replanned {
        /// How the arm's state differs, in words.
        why: &'a str,
        /// The check from there (it passed; it may have warnings).
        outcome: &'a Outcome,
    },
    /// The stream so far.
    Streaming {
        /// What was streamed.
        setpoints: &'a Setpoints,
        /// How far it is.
        streamed: &'a Streamed,
    },
}

/// Runs `mission` (whose check from the zero position is `checked`) on the device at `port`;
/// `on_progress` hears how it goes, as it goes. `expect` is evaluated only after a stream that
/// ran to its end, on the world a simulator reports.
#[allow(clippy::too_many_arguments)]
pub fn run(
    mission: &Mission,
    robot: &Robot,
    checked: Outcome,
    port: &mut dyn Port,
    clock: &Clock,
    interrupt: &AtomicBool,
    options: &Options,
    on_progress: &mut dyn FnMut(Progress<'_>),
) -> Run {
    let mut connection = match Connection::open(port, clock, interrupt) {
        Ok(connection) => connection,
        Err(failure) => return Run::NoSession(failure),
    };
    let device = connection.device().clone();
    on_progress(Progress::Connected(&device));
    let state = match connection.state(&mission.scene, robot) {
        Ok(state) => state,
        Err(reason) => {
            return Run::Refused {
                reason,
                outcome: None,
            };
        }
    };
    let assumed = ArmState::new(&mission.scene, Joints::zeros());
    let (replanned, outcome) = match differences(&assumed, &state) {
        None => (None, checked),
        Some(why) => {
            let outcome = pipeline::run(mission, robot, &state);
            if !outcome.ok() {
                return Run::Refused {
                    reason: format!("{why}; from there the script does not check"),
                    outcome: Some(Box::new(outcome)),
                };
            }
            on_progress(Progress::Replanned {
                why: &why,
                outcome: &outcome,
            });
            (Some(why), outcome)
        }
    };
    let Some(trajectory) = outcome.trajectory.as_ref() else {
        return Run::Refused {
            reason: "there is no plan".to_string(),
            outcome: Some(Box::new(outcome)),
        };
    };
    if let Some(reason) = connection.unplayable(trajectory, options.period) {
        return Run::Refused {
            reason,
            outcome: Some(Box::new(outcome)),
        };
    }
    let setpoints = Setpoints::new(trajectory, options.period);
    let streamed = connection.stream(
        &setpoints,
        options.max_following_error,
        port,
        clock,
        interrupt,
        &mut |streamed| {
            on_progress(Progress::Streaming {
                setpoints: &setpoints,
                streamed,
            });
        },
    );
    let (blocks, expects, world_problem) =
        world_after(mission, robot, &mut connection, port, clock, &streamed);
    // Drives off: the session ends cleanly, and the watchdog has nothing left to guard.
    let _ = connection.rest(port);
    Run::Ran(Box::new(Ran {
        device,
        replanned,
        start: state,
        outcome,
        setpoints,
        streamed,
        blocks,
        expects,
        world_problem,
    }))
}

/// After a stream, on a simulator whose link still works: where the blocks are, and (after a
/// stream that ran to its end) every `expect` on that world, or why the world is not known.
fn world_after(
    mission: &Mission,
    robot: &Robot,
    connection: &mut Connection,
    port: &mut dyn Port,
    clock: &Clock,
    streamed: &Streamed,
) -> (Option<Vec<Block>>, Vec<Verdict>, Option<WorldProblem>) {
    let link_ok = streamed.failure.as_ref().is_none_or(|(f, _)| !f.is_link());
    if !connection.device().welcome.simulated || !link_ok {
        return (None, Vec::new(), None);
    }
    let blocks = connection.read_world(port, clock).map(<[Block]>::to_vec);
    if streamed.failure.is_some() {
        return (blocks, Vec::new(), None);
    }
    let Some(found) = blocks.as_ref() else {
        return (None, Vec::new(), Some(WorldProblem::Unread));
    };
    let mut world = World::new(&mission.scene);
    let end = Joints::from(connection.device().feedback.joints);
    match place_blocks(&mut world, found, &robot.flange(&end)) {
        Ok(()) => {
            let expects = (mission.scene.expects.iter())
                .map(|e| evaluate(e, &world))
                .collect();
            (blocks, expects, None)
        }
        Err(why) => (blocks, Vec::new(), Some(WorldProblem::Mismatch(why))),
    }
}

/// How the arm's state differs from the one a script assumes, in words (none if it does not).
pub fn differences(assumed: &ArmState, actual: &ArmState) -> Option<String> {
    let mut found = Vec::new();
    if (assumed.joints - actual.joints).amax() > 1e-9 {
        found.push(format!(
            "the arm is at {}, not at {}",
            Value::Joints(actual.joints),
            Value::Joints(assumed.joints)
        ));
    }
    if assumed.suction != actual.suction {
        let on = if actual.suction { "on" } else { "off" };
        found.push(format!("the suction is {on}"));
    }
    for (a, b) in assumed.world.blocks.iter().zip(&actual.world.blocks) {
        let moved = (a.pose.translation.vector - b.pose.translation.vector).norm() > 1e-6
            || a.pose.rotation.angle_to(&b.pose.rotation) > 1e-9;
        if moved {
            let p = b.pose.translation.vector;
            found.push(format!(
                "block `{}` is at ({:.1}, {:.1}, {:.1}) mm",
                b.name, p.x, p.y, p.z
            ));
        }
    }
    if actual.world.blocks.len() > assumed.world.blocks.len() {
        let names: Vec<String> = (actual.world.blocks.iter())
            .map(|b| format!("`{}`", b.name))
            .collect();
        found.push(format!(
            "the simulator's world has blocks {}",
            names.join(", ")
        ));
    }
    let held = |s: &ArmState| s.world.held.map(|h| h.block);
    if held(assumed) != held(actual) {
        if let Some(b) = held(actual).and_then(|i| actual.world.blocks.get(i)) {
            found.push(format!("the cup holds `{}`", b.name));
        }
    }
    (!found.is_empty()).then(|| found.join(", "))
}
