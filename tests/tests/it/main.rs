//! End-to-end tests across crates: binaries run as a user runs them.

mod vehicles;
