//! Adds the rpath of libsumocpp.so (found by the traffic crate's build) to this crate's
//! binaries and tests, so they run without LD_LIBRARY_PATH.

fn main() {
    if let Ok(dir) = std::env::var("DEP_SUMOCPP_LIB_DIR") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
