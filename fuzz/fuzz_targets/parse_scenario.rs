//! Arbitrary bytes → `Scenario::from_toml_str`: an error is fine, a panic is not.

#![no_main]

use libfuzzer_sys::fuzz_target;
use uavmilp::Scenario;

fuzz_target!(|data: &[u8]| {
    // Any text at all; invalid UTF-8 is mapped lossily so that the parser still sees it.
    let text = String::from_utf8_lossy(data);
    if let Err(e) = Scenario::from_toml_str(&text, "fuzz.toml") {
        // Rendering the error must not panic either, and it names the source.
        let message = e.to_string();
        assert!(message.starts_with("fuzz.toml"), "{message}");
        let _ = e.field();
    }
});
