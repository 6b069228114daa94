//! An open session with a device, kept across streams: what `arm run` opens for one plan and
//! the REPL for a whole session. It holds the link (its sequence numbers) and the latest the
//! device said about itself: its state, and on a simulator where the blocks are.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::Failure;
use super::connect::{Connect, DeviceInfo};
use super::drive::drive;
use super::stream::{MAX_SETPOINTS, Setpoints, Streamed, Streamer};
use crate::clock::Clock;
use crate::lang::mission::Scene;
use crate::link::Link;
use crate::link::port::Port;
use crate::plan::trajectory::Trajectory;
use crate::protocol::{Block, Message, text};
use crate::robot::{Joints, Robot};
use crate::state::ArmState;
use crate::world::{BlockState, Held, World};

/// An open session.
pub struct Connection {
    link: Link,
    device: DeviceInfo,
}

impl Connection {
    /// Opens a session with the device at `port`: hello, welcome, its state, and on a
    /// simulator its blocks.
    pub fn open(
        port: &mut dyn Port,
        clock: &Clock,
        interrupt: &AtomicBool,
    ) -> Result<Connection, Failure> {
        let mut link = Link::new();
        let device = drive(
            &mut Connect::new(&mut link),
            port,
            clock,
            interrupt,
            &mut |_| {},
        )?;
        Ok(Connection { link, device })
    }

    /// What the device said: its welcome, its latest state, and (a simulator) its blocks as
    /// last read.
    pub fn device(&self) -> &DeviceInfo {
        &self.device
    }

    /// The arm's state as the device last reported it, in the world of `scene`: the joints,
    /// the suction, and on a simulator the blocks where it says they are (see
    /// [`place_blocks`]). An arm beyond its limits is refused, in words.
    pub fn state(&self, scene: &Scene, robot: &Robot) -> Result<ArmState, String> {
        let joints = Joints::from(self.device.feedback.joints);
        if let Some((j, value, limit)) = robot.first_limit_violation(&joints) {
            return Err(format!(
                "the arm reports joint {} at {:.2} deg, beyond its limit of {:.2} deg",
                j + 1,
                value.to_degrees(),
                limit.to_degrees()
            ));
        }
        let mut state = ArmState::new(scene, joints);
        state.suction = self.device.feedback.suction;
        if let Some(blocks) = &self.device.blocks {
            place_blocks(&mut state.world, blocks, &robot.flange(&joints))?;
        }
        Ok(state)
    }

    /// Why `trajectory` cannot be streamed every `period` to this device, if it cannot: a
    /// period the device does not play, or more setpoints than a stream holds.
    pub fn unplayable(&self, trajectory: &Trajectory, period: Duration) -> Option<String> {
        let welcome = &self.device.welcome;
        let us = period.as_micros();
        let (low, high) = (welcome.min_period_us, welcome.max_period_us);
        if us < u128::from(low) || us > u128::from(high) {
            return Some(format!(
                "the device plays periods of {} to {} ms, not {} ms: choose --period within them",
                f64::from(low) / 1e3,
                f64::from(high) / 1e3,
                period.as_secs_f64() * 1e3
            ));
        }
        let count = trajectory.duration() / period.as_secs_f64() + 2.0;
        (count > MAX_SETPOINTS as f64).then(|| {
            format!(
                "the plan takes {:.0} setpoints at this period, more than the {MAX_SETPOINTS} a \
                 run streams: choose a longer --period, or split the script",
                count.floor()
            )
        })
    }

    /// Streams `setpoints` (drives on, the stream, a stop on any failure or on `interrupt`);
    /// `on_tick` sees how far it is. The device's last feedback becomes its state.
    pub fn stream(
        &mut self,
        setpoints: &Setpoints,
        max_following_error: f64,
        port: &mut dyn Port,
        clock: &Clock,
        interrupt: &AtomicBool,
        on_tick: &mut dyn FnMut(&Streamed),
    ) -> Streamed {
        let mut streamer = Streamer::new(
            &mut self.link,
            setpoints,
            &self.device.welcome,
            max_following_error,
        );
        let streamed = drive(
            &mut streamer,
            port,
            clock,
            interrupt,
            &mut |s: &Streamer<'_>| {
                on_tick(s.progress());
            },
        );
        if let Some(feedback) = streamed.last_feedback {
            self.device.feedback = feedback;
        }
        streamed
    }

    /// On a simulator, asks where its blocks are now and keeps the answer; `None` from an arm
    /// (which does not know) or when the simulator does not answer.
    pub fn read_world(&mut self, port: &mut dyn Port, clock: &Clock) -> Option<&[Block]> {
        if !self.device.welcome.simulated {
            return None;
        }
        let quiet = AtomicBool::new(false);
        let mut query = Connect::world(&mut self.link, self.device.welcome, self.device.feedback);
        let info = drive(&mut query, port, clock, &quiet, &mut |_| {}).ok()?;
        self.device.feedback = info.feedback;
        self.device.blocks = Some(info.blocks?);
        self.device.blocks.as_deref()
    }

    /// Switches the drives off (after a stream: the arm rests, and the device's watchdog has
    /// nothing to guard while the host is idle). The session stays open.
    pub fn rest(&mut self, port: &mut dyn Port) -> std::io::Result<()> {
        let mut bytes = Vec::new();
        self.link.send(&Message::Enable { on: false }, &mut bytes);
        port.write_all(&bytes)
    }

    /// Stops any motion at once and switches the drives off.
    pub fn halt(&mut self, port: &mut dyn Port) -> std::io::Result<()> {
        let mut bytes = Vec::new();
        self.link.send(&Message::Stop, &mut bytes);
        self.link.send(&Message::Enable { on: false }, &mut bytes);
        port.write_all(&bytes)
    }
}

/// Puts the blocks where a simulator reports them; the one it says is held is held by the
/// cup at `flange`. A world with no blocks takes the simulator's as they are; one with blocks
/// must have the same ones.
pub fn place_blocks(
    world: &mut World,
    blocks: &[Block],
    flange: &Isometry3<f64>,
) -> Result<(), String> {
    if world.blocks.is_empty() {
        world.blocks = (blocks.iter())
            .map(|b| BlockState {
                name: b.name.to_string(),
                pose: Isometry3::identity(),
                size: Vector3::from(b.size),
            })
            .collect();
    }
    if blocks.len() != world.blocks.len() {
        return Err(format!(
            "the simulator has {} blocks and the script's scene {}: start it with the \
             script's scene (`arm sim --pty --scene FILE.arm`)",
            blocks.len(),
            world.blocks.len()
        ));
    }
    world.held = None;
    let mut seen = vec![false; world.blocks.len()];
    for b in blocks {
        let i = usize::from(b.index);
        let (Some(mine), Some(seen)) = (world.blocks.get_mut(i), seen.get_mut(i)) else {
            return Err(format!("the simulator reports a block numbered {i}"));
        };
        if std::mem::replace(seen, true) {
            return Err(format!("the simulator reports block {i} twice"));
        }
        if text(&mine.name) != b.name {
            return Err(format!(
                "block {} is `{}` on the simulator and `{}` in the script's scene: start it \
                 with the script's scene",
                i + 1,
                b.name,
                mine.name
            ));
        }
        let [x, y, z] = b.position;
        mine.pose = Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), b.yaw),
        );
        if b.held {
            world.held = Some(Held {
                block: i,
                grip: flange.inverse() * mine.pose,
            });
        }
    }
    Ok(())
}
