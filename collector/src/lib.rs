//! The collector: the episode loop (the simulation core's ego, driver and sensors in SUMO's
//! traffic), episode recording, collection plans and their workers, learned-policy evaluation
//! and the `mvcollect` command line. See docs/ARCHITECTURE.md.

pub mod cli;
pub mod collect;
pub mod episode;
pub mod evaluation;
pub mod policy;
pub mod preview;
pub mod record;
pub mod render;
pub mod signature;
pub mod signature_plot;
pub mod table;
pub mod vehicles;
pub mod worker_env;
