//! MATLAB level-5 files (through the matfile crate): arrays or a FormatError; a
//! state-space system from what reads, or an error.
#![no_main]
use acoss_analyses::formats::{import, mat};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(a) = mat::read(data, "fuzz.mat") {
        let _ = import::state_space_from_mat(&a, "fuzz.mat");
        let _ = acoss_analyses::formats::summary::mat_summary(&a);
    }
});
