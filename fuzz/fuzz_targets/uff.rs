//! Universal files: a file or a FormatError; everything built from a file that reads
//! (summary, CSV of every dataset, mode set, structure, records) returns without panic.
#![no_main]
use acoss_analyses::formats::{import, summary, uff};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(f) = uff::read(data, "fuzz.uff") {
        let _ = summary::uff_summary(&f);
        for d in &f.datasets {
            let _ = summary::dataset_csv(d);
        }
        let _ = import::uff_mode_set(&f, "fuzz.uff");
        let _ = import::uff_structure(&f, "fuzz.uff", "fuzz");
        let _ = import::uff_records(&f, "fuzz.uff");
    }
});
