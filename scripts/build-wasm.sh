#!/usr/bin/env bash
# Builds the wasm package into pkg/ (wasm-pack, target web), then shrinks it with npm binaryen's wasm-opt
# when it is installed (Debian's binaryen 108 breaks current wasm-bindgen output: never use it), then
# makes pkg/ the npm package `finepose` (scripts/package/write-package.mjs: package.json from Cargo.toml,
# the package README). The page, the workers and www/cli.mjs import pkg/finepose.js directly.
set -euo pipefail
cd "$(dirname "$0")/.."
profile=${1:---release}
# The release package is built with link-time optimisation in one codegen unit (in a target folder
# of its own, so that it does not evict the wasm tests' build): about 7 % faster in Node and 5 %
# smaller than the plain release profile (docs/history/PERFORMANCE-log.md, session 16).
if [ "$profile" = --release ]; then
  export CARGO_TARGET_DIR=${FINEPOSE_WASM_TARGET_DIR:-target/wasm-dist} CARGO_PROFILE_RELEASE_LTO=true CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1
fi
wasm-pack build --target web "$profile" --out-dir pkg --no-pack 1>&2
opt=node_modules/.bin/wasm-opt
if [ "$profile" = --release ] && [ -x "$opt" ]; then
  "$opt" -O3 --enable-simd --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
    --enable-mutable-globals --enable-reference-types --enable-multivalue \
    pkg/finepose_bg.wasm -o pkg/finepose_bg.wasm.opt && mv pkg/finepose_bg.wasm.opt pkg/finepose_bg.wasm
fi
node scripts/package/write-package.mjs
printf 'pkg/finepose_bg.wasm: %s bytes (%s gzipped)\n' "$(wc -c < pkg/finepose_bg.wasm)" "$(gzip -9c pkg/finepose_bg.wasm | wc -c)" >&2
