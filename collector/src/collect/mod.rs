//! Collection of many episodes: the deterministic plan of episode jobs, the worker that records
//! one episode (one process each: libsumo is one simulation per process), the scheduler that
//! keeps N workers busy with retries, resume and Ctrl-C, the manifest of results, the run record
//! (which plan and shard a directory holds) and the merge of a plan's parts.

pub mod manifest;
pub mod merge;
pub mod plan;
pub mod run_record;
pub mod scheduler;
pub mod worker;
