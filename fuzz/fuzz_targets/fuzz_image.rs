//! libFuzzer entry of `fuzz_image`; the body is `finepose_fuzz::fuzz_image` (src/fuzz_image.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| finepose_fuzz::fuzz_image(data));
