//! Integration tests of mvprep on episode files built in memory with the mcap writer.

mod bad_input;
mod help;
