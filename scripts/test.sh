#!/usr/bin/env bash
# README command 2: installs what is missing, then runs every test tier:
#   1. native `cargo test` with `--include-ignored` (unit, integration, and the tests plain `cargo test`
#      leaves out because they need the fetched photos, Python or Node: accuracy, references, validator),
#   2. `wasm-pack test --node` (the facade in Node),
#   3. the npm package packed, installed in an empty project and run by name (scripts/npm-package-test.sh),
#   4. the page's modules type-checked (TypeScript's checker over the JSDoc of www/*.js, www/jsconfig.json),
#   5. the page in headless Chromium (playwright-core), as the deployable site (scripts/build-site.sh)
#      served from a sub-path; FINEPOSE_PAGE=www runs it from the repository's www/ instead. Each file
#      is a tier, on node:test's runner (each check a named subtest; the spec reporter's summary).
# The last line is the verdict: "N passed, M failed" over the tiers.
set -uo pipefail
cd "$(dirname "$0")/.."
scripts/install-tools.sh test || { echo "0 passed, 1 failed (tool installation)"; exit 1; }
export FINEPOSE_PYTHON="$PWD/.venv/bin/python"

passed=0; failed=0; failures=()
tier() {
  local name=$1; shift
  printf '\n\033[1m== %s ==\033[0m\n' "$name"
  if "$@"; then passed=$((passed + 1)); else failed=$((failed + 1)); failures+=("$name"); fi
}

tier "cargo fmt --check" cargo fmt --all -- --check
tier "clippy (native, wasm)" scripts/clippy.sh
tier "layers" scripts/layers.sh
[ -x scripts/prepare-test-data.sh ] && tier "test data" scripts/prepare-test-data.sh
tier "native tests" cargo test --release --all-targets -q -- --include-ignored
tier "fuzz targets (stable replay)" scripts/fuzz-smoke.sh
tier "wasm tests (node)" wasm-pack test --node --release -- --test wasm --test wasm_orders
tier "wasm package" scripts/build-wasm.sh --release
tier "typecheck (www)" node_modules/.bin/tsc -p www/jsconfig.json
tier "site" scripts/build-site.sh
tier "npm package" scripts/npm-package-test.sh
for t in tests/browser/*.test.mjs; do
  tier "browser: $(basename "$t")" node --test-reporter=spec "$t"
done

echo
[ ${#failures[@]} -eq 0 ] || printf 'failed tiers: %s\n' "${failures[*]}"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
