//! Integration tests of the `mvcollect` binary.

mod dynamics;
mod infractions;
mod render;
mod sensors;
mod signature;
mod town_cache;
mod vehicles_check;
