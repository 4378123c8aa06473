//! NASTRAN OUTPUT4: matrices or a FormatError, never an allocation beyond the bytes;
//! the summary and the mode set of what reads return without panic.
#![no_main]
use acoss_analyses::formats::{import, op4, summary};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = op4::read(data, "fuzz.op4") {
        let _ = summary::op4_summary(&m);
        let _ = import::op4_mode_set(&m, "fuzz.op4");
    }
});
