//! The task language: source text to a checked, flat mission.
//!
//! [`crate::source`] (files, spans) -> `syntax` (pest, the only module that sees it) -> `ast` ->
//! `elaborate` (imports, scopes, procedures, loops, units) -> `mission`.

pub mod ast;
pub mod elaborate;
pub mod mission;
pub(crate) mod suggest;
pub mod syntax;
pub mod units;
pub mod value;

pub use elaborate::{Entered, Loaded, Loader, MemoryLoader, Session, evaluate, load, load_source};
