//! CSV records: a record or an error; a record has finite samples and a positive step.
#![no_main]
use acoss_analyses::records::parse_csv;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    for dt in [None, Some(0.01)] {
        if let Ok(r) = parse_csv(text, "fuzz.csv", dt) {
            assert!(r.dt_s.is_finite() && r.dt_s > 0.0);
            assert!(r.data.iter().all(|v| v.is_finite()));
        }
    }
});
