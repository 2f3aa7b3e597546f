#![no_main]
//! Any bytes as a tabular dataset: a clean error or a dataset, never a panic; a dataset
//! that loads must also turn into learner examples without panicking.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(ds) = mmp::io::tabular::parse_tabular(data, "fuzz.json".as_ref()) {
        let _ = ds.examples(None, None);
    }
});
