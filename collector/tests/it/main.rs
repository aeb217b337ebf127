//! Integration tests of the `mvcollect` binary.

mod infractions;
mod render;
mod signature;
mod snapshots;
mod town_cache;
mod vehicles_check;
