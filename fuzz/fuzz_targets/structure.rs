//! Structure files (acoss-structure-modes/1): a structure or an error; a structure that
//! validates has bounds and display scales that are finite.
#![no_main]
use acoss_analyses::cases::shapes::StructureModes;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(s) = StructureModes::from_toml(text) {
        assert!(s.extent().is_finite());
        for k in 0..s.modes.len() {
            assert!(s.display_scale(k, 0.12).is_finite());
        }
        let _ = acoss_analyses::formats::import::structure_to_uff(&s);
    }
});
