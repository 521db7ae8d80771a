#![no_main]
//! Greta's Thrift call reader (issue #15): never panics; a call read takes no more than its
//! bytes.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    fbaview_fuzz::check_thrift(data);
});
