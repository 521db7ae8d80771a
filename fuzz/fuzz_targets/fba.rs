#![no_main]
//! `.fba` decoder: never panics; what it decodes exports to `.fap` / `.bap` and reads back
//! equal, and re-encodes.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = fbaview_fuzz::check_fba(data);
});
