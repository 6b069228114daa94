//! Integration tests, built as one binary: kinematics properties and the `arm` command line.

// A failing check in a test is a panic; helpers here fail the same way.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod cli_kinematics;
mod common;
mod euler;
mod kinematics;
