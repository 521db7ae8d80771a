#![no_main]
//! `.fap` reader: never panics; on success the write / re-read round trip is exact.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = fbaview_fuzz::check_fap(data);
});
