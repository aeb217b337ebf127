//! mvprep: from recorded episodes (MCAP) to training shards with future-waypoint labels and
//! normalised, zero-padded physics vectors; never links libsumo.

pub mod batch;
pub mod cli;
pub mod decode;
pub mod episode;
pub mod fixture;
pub mod index;
#[cfg(feature = "rerun")]
pub mod inspect;
pub mod labels;
pub mod mcap_io;
pub mod ordered;
pub mod physics;
pub mod prep;
pub mod sample;
pub mod select;
pub mod shard;
pub mod transfuser;
