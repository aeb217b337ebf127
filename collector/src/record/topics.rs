//! The episode file's topic names, frame ids and rates: defined in `mvdata_schemas::topics`,
//! next to the message types, so that readers share them.

pub use mvdata_schemas::topics::*;
