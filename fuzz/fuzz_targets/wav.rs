#![no_main]
//! WAV reader (the audio lane and playback): never panics; what it decodes is consistent.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = fbaview_fuzz::check_wav(data);
});
