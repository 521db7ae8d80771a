#![no_main]
//! The live bitstream take (an `.fba` fed in pieces as it arrives, issue #15): never panics,
//! and decodes as the whole stream does.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    fbaview_fuzz::check_live_fba(data);
});
