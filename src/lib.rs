//! armscript: a small, exact task language and toolchain for the ZJU-I 6-DoF desktop arm.
//!
//! The pipeline (see `ARCHITECTURE.md`): source, syntax, AST, elaboration, mission, static
//! check, trajectory plan, execution on the arm or the simulator. Under it all lie
//! [`geometry`] and [`robot`] (the arm's model and kinematics); [`cli`] and [`repl`] sit on top.

pub mod check;
pub mod cli;
pub mod clock;
pub mod collision;
pub mod diagnostic;
pub mod exec;
pub mod geometry;
pub mod lang;
pub mod link;
pub mod pipeline;
pub mod plan;
pub mod repl;
pub mod robot;
pub mod sim;
pub mod source;
pub mod state;
pub mod verify;
pub mod view;
pub mod world;

/// The serial protocol (the `armscript-protocol` crate): messages, framing, integrity.
pub use armscript_protocol as protocol;
