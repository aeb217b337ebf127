//! The collector: ego dynamics, the expert autopilot, sensors, episode recording and the
//! `mvcollect` command line. This crate is built up issue by issue; see docs/ARCHITECTURE.md.

pub mod cli;
pub mod dynamics;
pub mod vehicles_cmd;
