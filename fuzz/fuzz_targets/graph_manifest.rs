#![no_main]
//! Any bytes as a graph manifest whose arrays are the shipped example's (run from fuzz/).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = mmp::io::graph::parse_graph_dataset(data, "../examples/graph/fuzz.json".as_ref());
});
