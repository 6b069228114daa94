//! Integration tests, built as one binary: kinematics properties and the `arm` command line.

// A failing check in a test is a panic; helpers here fail the same way. Values the code sets
// exactly are compared exactly; test text is built with `format!`.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::float_cmp,
    clippy::format_push_string
)]

mod cli_check;
mod cli_kinematics;
mod cli_plan;
mod cli_reach;
mod collision;
mod collision_reference;
mod common;
mod corpus;
mod euler;
mod fly;
mod kinematics;
mod language;
mod link_input;
mod messages;
mod plan;
mod repl;
mod robustness;
mod run;
mod state;
mod view;
