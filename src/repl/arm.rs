//! The arm the REPL drives: a port to an arm (or to `arm sim --pty`), or the built-in
//! simulator on a pseudo-terminal of its own, with the session open on it. The edge where the
//! REPL meets the link: it owns the port, the simulator's thread and the connection.

use std::sync::atomic::AtomicBool;

use crate::clock::Clock;
use crate::exec::Failure;
use crate::exec::connection::Connection;
use crate::lang::mission::Scene;
use crate::link::port::Serial;
use crate::robot::{Joints, Robot};
use crate::sim::{Config, Device, Running};

/// Where the arm is reached.
pub enum Endpoint {
    /// A serial device (or a simulator's pty), at this speed.
    Port {
        /// Its path.
        path: String,
        /// Bits per second.
        baud: u32,
    },
    /// The built-in simulator.
    Builtin,
}

/// The arm and the session with it.
pub struct Arm {
    /// What it is, in words: `the built-in simulator (/dev/pts/3)`, `/dev/ttyUSB0`.
    pub name: String,
    /// The port.
    pub port: Serial,
    /// The session, while it is open (a failed link closes it; the next motion opens again).
    pub connection: Option<Connection>,
    simulator: Option<Running>,
    place: Endpoint,
}

/// Why the arm could not be reached.
pub struct Unreachable {
    /// What could not be opened.
    pub what: String,
    /// Why.
    pub why: String,
}

impl Arm {
    /// Opens the port (starting the built-in simulator in `scene` at the zero position first,
    /// for [`Place::Builtin`]) and the session.
    pub fn open(
        place: Endpoint,
        robot: &Robot,
        scene: &Scene,
        clock: &Clock,
        interrupt: &AtomicBool,
    ) -> Result<Arm, Unreachable> {
        let (simulator, path, baud) = match &place {
            Endpoint::Port { path, baud } => (None, path.clone(), *baud),
            Endpoint::Builtin => {
                let running = start_simulator(robot, scene, Joints::zeros(), clock)?;
                let path = running.path.clone();
                (Some(running), path, 115_200)
            }
        };
        let port = Serial::open(&path, baud).map_err(|e| Unreachable {
            what: path.clone(),
            why: e.to_string(),
        })?;
        let name = match &place {
            Endpoint::Builtin => format!("the built-in simulator ({path})"),
            Endpoint::Port { .. } => path.clone(),
        };
        let mut arm = Arm {
            name,
            port,
            connection: None,
            simulator,
            place,
        };
        arm.connect(clock, interrupt).map_err(|f| Unreachable {
            what: arm.name.clone(),
            why: f.describe(),
        })?;
        Ok(arm)
    }

    /// Whether this is the built-in simulator.
    pub fn builtin(&self) -> bool {
        matches!(self.place, Endpoint::Builtin)
    }

    /// Opens the session, if it is not open.
    pub fn connect(&mut self, clock: &Clock, interrupt: &AtomicBool) -> Result<(), Failure> {
        self.open_parts(clock, interrupt).map(|_| ())
    }

    /// The open session and the port, opening the session again if the link failed.
    pub fn open_parts(
        &mut self,
        clock: &Clock,
        interrupt: &AtomicBool,
    ) -> Result<(&mut Connection, &mut Serial), Failure> {
        if self.connection.is_none() {
            self.connection = Some(Connection::open(&mut self.port, clock, interrupt)?);
        }
        match self.connection.as_mut() {
            Some(c) => Ok((c, &mut self.port)),
            None => Err(Failure::Link {
                reason: "no session".to_string(),
            }),
        }
    }

    /// The session and the port, if a session is open.
    pub fn session_parts(&mut self) -> Option<(&mut Connection, &mut Serial)> {
        let c = self.connection.as_mut()?;
        Some((c, &mut self.port))
    }

    /// Whether the device said it is a simulator (it reports its blocks).
    pub fn simulated(&self) -> bool {
        (self.connection.as_ref()).is_some_and(|c| c.device().welcome.simulated)
    }

    /// Starts the built-in simulator again in `scene` (blocks where the scene puts them) with
    /// the arm at `joints`, and opens a session on it.
    pub fn restart_builtin(
        &mut self,
        robot: &Robot,
        scene: &Scene,
        joints: Joints,
        clock: &Clock,
        interrupt: &AtomicBool,
    ) -> Result<(), Unreachable> {
        self.connection = None;
        if let Some(old) = self.simulator.take() {
            old.stop();
        }
        let running = start_simulator(robot, scene, joints, clock)?;
        let path = running.path.clone();
        self.port = Serial::open(&path, 115_200).map_err(|e| Unreachable {
            what: path.clone(),
            why: e.to_string(),
        })?;
        self.name = format!("the built-in simulator ({path})");
        self.simulator = Some(running);
        self.connect(clock, interrupt).map_err(|f| Unreachable {
            what: self.name.clone(),
            why: f.describe(),
        })?;
        Ok(())
    }

    /// Ends the session cleanly: any motion stopped, drives off.
    pub fn close(&mut self) {
        if let Some(c) = self.connection.as_mut() {
            let _ = c.halt(&mut self.port);
        }
        self.connection = None;
    }
}

fn start_simulator(
    robot: &Robot,
    scene: &Scene,
    joints: Joints,
    clock: &Clock,
) -> Result<Running, Unreachable> {
    let device = Device::new(robot, scene, joints, Config::default());
    Running::start(device, clock.clone(), Box::new(|_| {})).map_err(|e| Unreachable {
        what: "the built-in simulator".to_string(),
        why: e.to_string(),
    })
}
