#![no_main]
//! The live text take (datagrams and lines, issue #15): never panics; a take with frames
//! records a text that reads back to the same tracks.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = fbaview_fuzz::check_live(data);
});
