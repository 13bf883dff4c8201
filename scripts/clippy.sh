#!/usr/bin/env bash
# Clippy with warnings as errors, for both targets the library is built for (scripts/test.sh tier;
# the allowed lints and why are in Cargo.toml's [lints] table).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo clippy --all-targets -- -D warnings
cargo clippy --lib --target wasm32-unknown-unknown -- -D warnings
