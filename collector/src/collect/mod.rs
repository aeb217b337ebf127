//! Collection of many episodes: the deterministic plan of episode jobs, the worker that records
//! one episode (one process each: libsumo is one simulation per process), the scheduler that
//! keeps N workers busy with retries, resume and Ctrl-C, and the manifest of results.

pub mod manifest;
pub mod plan;
pub mod scheduler;
pub mod worker;
