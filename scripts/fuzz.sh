#!/usr/bin/env bash
# Runs every cargo-fuzz target of fuzz/ for SECONDS each (default 300), one after another, with its
# corpus in fuzz/corpus/<target>/ (new inputs are added there; `cargo fuzz cmin` shrinks it again).
# Not part of the test command or CI (scripts/fuzz-smoke.sh, a tier of it, replays the targets on
# stable for seconds). Needs nightly (rustup toolchain install nightly --profile minimal) and
# cargo-fuzz (cargo install cargo-fuzz); installs them when missing.
# Crashes land in fuzz/artifacts/<target>/; each must become a regression test (see tests/fuzz_regressions.rs).
# Prints, per target: executions, coverage (libFuzzer's cov: edges and ft: features), corpus size.
set -uo pipefail
cd "$(dirname "$0")/../fuzz"
secs=${1:-300}
targets=${FUZZ_TARGETS:-"fuzz_gltf fuzz_image fuzz_contract fuzz_session"}
rustup run nightly rustc --version >/dev/null 2>&1 || rustup toolchain install nightly --profile minimal
cargo fuzz --version >/dev/null 2>&1 || cargo install cargo-fuzz
# FUZZ_FLAGS: extra cargo-fuzz flags, e.g. "-a" (debug assertions and overflow checks, so an
# arithmetic overflow is a crash; a full rebuild of every dependency, ~17 min on 2 busy cores).
# The bins of fuzz_targets/ need the feature `libfuzzer` (the stable replay builds without it).
flags="-O --features libfuzzer ${FUZZ_FLAGS:-}"
# FUZZ_ARGS: extra libFuzzer flags, e.g. "-runs=1000000" (stop at that many executions, or at
# SECONDS, whichever comes first).
cargo +nightly fuzz build $flags || exit 1
summary=()
status=0
for t in $targets; do
  mkdir -p "corpus/$t" "artifacts/$t"
  log="artifacts/$t/last-run.log"
  echo "== $t for ${secs}s (log: fuzz/$log)"
  # rss_limit: a hostile file must not make the loader allocate gigabytes; timeout: nor hang.
  cargo +nightly fuzz run $flags "$t" "corpus/$t" -- \
    -max_total_time="$secs" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 ${FUZZ_ARGS:-} >"$log" 2>&1
  rc=$?
  [ $rc -eq 0 ] || status=1
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  execs=$(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}')
  files=$(find "corpus/$t" -type f | wc -l)
  summary+=("$t: rc=$rc executions=${execs:-?} corpus_files=$files last: ${last:-none}")
  [ $rc -eq 0 ] || { echo "$t FAILED:"; grep -E 'panicked|ERROR|SUMMARY|artifact' "$log" | head -20; }
done
printf '%s\n' "${summary[@]}"
exit $status
