//! The `runup` binary's subcommands, one file each, and what they share ([`shared`]).

pub mod check;
pub mod resume;
pub mod run;
pub mod shared;
pub mod study;
