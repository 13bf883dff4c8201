#!/usr/bin/env bash
# A tier of scripts/test.sh: every fuzz target of fuzz/ on stable Rust, without libFuzzer (the
# replay of fuzz/examples/replay.rs): each target's body over every file of its corpus
# (fuzz/corpus/<target>/), then over seeded mutations of them for the rest of SECONDS (default 5)
# per target. It fails when a target no longer compiles against the library or a body panics
# (the input is saved in fuzz/artifacts/<target>/). Prints, per target, the inputs run.
#   scripts/fuzz-smoke.sh [SECONDS]             FUZZ_TARGETS="fuzz_gltf fuzz_image" to run some
# The long campaign with coverage guidance is scripts/fuzz.sh (nightly, cargo-fuzz).
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
secs=${1:-5}
start=$SECONDS
cargo build --release --example replay
echo "built in $((SECONDS - start)) s"
# shellcheck disable=SC2086 # FUZZ_TARGETS is a list of names
cargo run --release -q --example replay -- "$secs" ${FUZZ_TARGETS:-}
