#![no_main]
//! Any bytes as an .npy feature array or mask.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p: &std::path::Path = "fuzz.npy".as_ref();
    let _ = mmp::io::npy::parse_f32(data, p, 3);
    let _ = mmp::io::npy::parse_mask(data, p);
});
