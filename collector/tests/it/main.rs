//! Integration tests of the `mvcollect` binary.

mod dynamics;
mod infractions;
mod vehicles_check;
