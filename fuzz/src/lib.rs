//! The bodies of the fuzz targets, as ordinary functions of an ordinary library: the libFuzzer bins
//! of `fuzz_targets/` (feature `libfuzzer`, nightly, `scripts/fuzz.sh`) call them, and so does the
//! stable replay of `examples/replay.rs` (`scripts/fuzz-smoke.sh`, a tier of `scripts/test.sh`),
//! so a change of the library's API breaks the test command rather than the next campaign.
//!
//! A body panics on an invariant it finds broken; any other outcome is a pass.

mod fuzz_contract;
mod fuzz_gltf;
mod fuzz_image;
mod fuzz_session;

pub use fuzz_contract::fuzz_contract;
pub use fuzz_gltf::fuzz_gltf;
pub use fuzz_image::fuzz_image;
pub use fuzz_session::fuzz_session;

/// A target's body: panics on a broken invariant.
pub type Body = fn(&[u8]);

/// Every target: its name (the libFuzzer bin's and its corpus folder's, `corpus/<name>/`) and its
/// body.
pub const TARGETS: [(&str, Body); 4] = [
    ("fuzz_gltf", fuzz_gltf),
    ("fuzz_image", fuzz_image),
    ("fuzz_contract", fuzz_contract),
    ("fuzz_session", fuzz_session),
];
