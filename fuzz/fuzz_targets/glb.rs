#![no_main]
//! glTF model reader and binding: never panics; a finite model poses to finite vertices.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = fbaview_fuzz::check_glb(data);
});
