#![no_main]
//! Any bytes as a grid manifest whose arrays are the shipped example's (run from fuzz/).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = mmp::io::grid::parse_grid(data, "../examples/nav/train/fuzz.json".as_ref());
});
