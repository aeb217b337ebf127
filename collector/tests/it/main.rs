//! Integration tests of the `mvcollect` binary.

mod vehicles_check;
