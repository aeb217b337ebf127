//! Integration tests of the `mvcollect` binary.

mod errors;
mod infractions;
mod render;
mod signature;
mod snapshots;
mod town_cache;
mod vehicles_check;
