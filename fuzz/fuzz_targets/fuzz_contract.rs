//! libFuzzer entry of `fuzz_contract`; the body is `finepose_fuzz::fuzz_contract` (src/fuzz_contract.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| finepose_fuzz::fuzz_contract(data));
