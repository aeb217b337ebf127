//! Integration tests of the `mvcollect` binary.

mod dynamics;
mod expert_physics;
mod infractions;
mod render;
mod sensors;
mod signature;
mod town_cache;
mod vehicles_check;
