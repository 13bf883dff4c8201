//! libFuzzer entry of `fuzz_gltf`; the body is `finepose_fuzz::fuzz_gltf` (src/fuzz_gltf.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| finepose_fuzz::fuzz_gltf(data));
