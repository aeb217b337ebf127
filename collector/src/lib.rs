//! The collector: ego dynamics, the expert autopilot, sensors, episode recording and the
//! `mvcollect` command line. This crate is built up issue by issue; see docs/ARCHITECTURE.md.

pub mod boxes;
pub mod capability;
pub mod cli;
pub mod collect;
pub mod controller;
pub mod dynamics;
pub mod episode;
pub mod evaluate_cmd;
pub mod expert;
pub mod infractions;
pub mod policy;
pub mod record;
pub mod render_cmd;
pub mod route_tracker;
pub mod sensors;
pub mod signature;
pub mod vehicles_cmd;
pub mod waypoint_controller;
