//! Fuzz target: vehicle-file parsing and validation never panic, whatever the text.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        match mvdata_schemas::catalogue::check_profiles(text, "fuzz.toml") {
            Ok(profiles) => {
                // Valid profiles must lay out or fail cleanly, and round-trip through TOML.
                for p in &profiles {
                    let _ = mvdata_schemas::PhysicsLayout::default().vector(p);
                    let _ = p.peak_power_w();
                }
                let text = mvdata_schemas::catalogue::to_toml(&profiles);
                mvdata_schemas::parse_profiles(&text, "roundtrip")
                    .expect("valid profiles round-trip");
            }
            Err(errors) => assert!(!errors.is_empty()),
        }
    }
});
