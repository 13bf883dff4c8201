//! libFuzzer entry of `fuzz_session`; the body is `finepose_fuzz::fuzz_session` (src/fuzz_session.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| finepose_fuzz::fuzz_session(data));
