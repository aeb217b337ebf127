//! Compiles `proto/mv/episode.proto` without a system protoc: protox parses it into a
//! FileDescriptorSet (kept as the MCAP schema data) and prost-build generates the Rust types.

use prost::Message;

fn main() {
    println!("cargo:rerun-if-changed=proto");
    let fds =
        protox::compile(["mv/episode.proto"], ["proto"]).expect("proto/mv/episode.proto compiles");
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").unwrap());
    std::fs::write(out.join("mv_descriptor.bin"), fds.encode_to_vec()).unwrap();
    // `prost::Name` on every message: writers take the MCAP schema name from the type.
    prost_build::Config::new()
        .enable_type_names()
        .compile_fds(fds)
        .expect("prost-build generates the mv types");
}
