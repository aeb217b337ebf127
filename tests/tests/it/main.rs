//! End-to-end tests across crates: binaries run as a user runs them.

mod baselines;
mod bench_smoke;
mod collect;
mod expert_quality;
mod faults;
#[cfg(feature = "rerun")]
mod inspect;
mod policy;
mod python_package;
mod scenarios;
mod shards;
mod slurm;
mod tidy;
mod transfuser;
mod vehicles;
