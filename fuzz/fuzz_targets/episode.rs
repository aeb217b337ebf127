//! Fuzz target: decoding an episode (every message of every topic, and into samples) never
//! panics. The input edits a small valid
//! episode (pairs of offset and xor byte, then an optional cut), so the fuzzer reaches the MCAP
//! records, chunks and protobuf messages instead of stopping at the magic; the raw input is
//! decoded too.
#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use mvdata_preprocess::decode;
use mvdata_preprocess::episode::{Wanted, read_episode_bytes};
use mvdata_preprocess::fixture::{Options, apply_edits, episode_bytes};

fn valid() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        episode_bytes(
            "vehicle.lincoln.mkz_2017",
            &Options {
                steps: 80,
                ..Options::default()
            },
        )
    })
}

fuzz_target!(|data: &[u8]| {
    let wanted = Wanted {
        depth: true,
        semantic: true,
    };
    let every_message = |bytes: &[u8]| {
        let _ = decode::for_each(bytes, &mut |_, _| Ok::<(), ()>(()));
    };
    every_message(data);
    let _ = read_episode_bytes(data, Path::new("raw.mcap"), wanted);
    let mut bytes = valid().to_vec();
    apply_edits(&mut bytes, data);
    every_message(&bytes);
    let _ = read_episode_bytes(&bytes, Path::new("edited.mcap"), wanted);
});
