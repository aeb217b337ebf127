//! Integration tests of the `mvcollect` binary.

mod dynamics;
mod vehicles_check;
