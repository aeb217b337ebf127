//! Closed-loop evaluation of learned policies (`mvcollect evaluate --policy`, docs/evaluation.md):
//! the policy protocol, the policy process, the driver that asks it and turns its waypoints into
//! controls through TransFuser++'s fixed controller, the evaluation workers and their pool, and
//! the report.

pub mod driver;
pub mod pool;
pub mod process;
pub mod protocol;
pub mod report;
pub mod worker;
