//! State-space files (acoss-state-space/1, TOML and JSON): a system or an error; a
//! system that loads writes TOML that loads back.
#![no_main]
use acoss_analyses::lti::file::StateSpaceFile;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    for json in [false, true] {
        if let Ok(f) = StateSpaceFile::parse(text, json) {
            StateSpaceFile::parse(&f.to_toml_string(), false).expect("a loaded system writes TOML that loads");
        }
    }
});
