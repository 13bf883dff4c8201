#!/usr/bin/env bash
# Refits the detections' confidence (data/confidence.json) from the training data of every domain:
#   own:   finepose scenes --seed 101 --count 48 over the training photographs
#   pt:    scripts/pathtraced.sh train (seed 7101, 24 scenes, the "train" meshes)
#   empty: the training photographs without any object, two catalog models each
# Each is detected with the true (or, for empty photos, a typical) focal length, evaluated per
# detection (finepose eval --symmetric --rows) and handed to scripts/fit_confidence.py. Validation
# scenes are never read here. Then `REGENERATE=1 cargo test --release --test session` (the golden
# detections carry the confidence). About 15 minutes on 2 cores once the scenes exist.
#   scripts/confidence.sh [WORK_DIR]      (default /tmp/finepose-confidence)
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-/tmp/finepose-confidence}
bin=${FINEPOSE_BIN:-target/release/finepose}
photos=tests/data/fetched/photos/train
[ -d "$photos" ] || scripts/fetch_photos.sh
[ -x "$bin" ] || cargo build --release -q
mkdir -p "$work"

[ -s "$work/own/scenes.json" ] || "$bin" scenes --out "$work/own" --seed 101 --count 48 --backgrounds "$photos" >/dev/null
FINEPOSE_BIN=$bin scripts/eval-scenes.sh "$work/own" "$work/det-own" known >/dev/null
PT_ROOT=${PT_ROOT:-/tmp/finepose-pt} scripts/pathtraced.sh train "$work/pt" 24
FINEPOSE_BIN=$bin scripts/eval-scenes.sh "$work/pt" "$work/det-pt" known >/dev/null
[ -s "$work/catalog/lack.glb" ] || "$bin" models --out "$work/catalog" >/dev/null
FINEPOSE_BIN=$bin scripts/empty-photos.sh "$photos" "$work/catalog" "$work/empty"

rows=()
for set in own:"$work/own":"$work/det-own/det" pt:"$work/pt":"$work/det-pt/det" empty:"$work/empty":"$work/empty/det"; do
  IFS=: read -r name gt det <<<"$set"
  "$bin" eval --gt "$gt" --det "$det" --symmetric --rows "$work/rows-$name.jsonl" >/dev/null
  rows+=(--rows "$name=$work/rows-$name.jsonl")
done
"${PT_VENV:-.venv-pt}/bin/python" scripts/fit_confidence.py "${rows[@]}" --out data/confidence.json
