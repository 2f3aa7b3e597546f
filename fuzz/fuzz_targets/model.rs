#![no_main]
//! Any bytes as a model file.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = mmp::model::Model::parse(data, "fuzz.json".as_ref()) {
        let _ = m.theta();
    }
});
