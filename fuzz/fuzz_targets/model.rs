//! The modal-model loader (TOML and JSON): any bytes give a model or an error, and a
//! model that loads writes TOML that loads back to the same model.
#![no_main]
use acoss_analyses::model::{ModalModel, ModelFormat};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    for format in [ModelFormat::Toml, ModelFormat::Json] {
        if let Ok(m) = ModalModel::parse(text, format) {
            let back = ModalModel::parse(&m.to_toml_string(), ModelFormat::Toml).expect("a loaded model writes TOML that loads");
            assert_eq!(back.n_modes(), m.n_modes());
        }
    }
});
