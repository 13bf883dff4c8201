#!/usr/bin/env bash
# Refits the detections' confidence (data/confidence.json) from the training data of every domain:
#   own:   finepose scenes --seed 101 --count 48 over the training photographs (f estimated: also
#          seeds 102 and 103, the latter clean)
#   pt:    scripts/pathtraced.sh train (seed 7101, 24 scenes, the "train" meshes; f estimated: 35)
#   empty: the training photographs without any object, two catalog models each
# Each is detected with the true (or, for empty photos, a typical) focal length, evaluated per
# detection (finepose eval --symmetric --rows) and handed to scripts/fit_confidence.py. Validation
# scenes are never read here. Then `REGENERATE=1 cargo test --release --test session` (the golden
# detections carry the confidence). About 15 minutes on 2 cores once the scenes exist.
#   scripts/confidence.sh [WORK_DIR]      (default /tmp/finepose-confidence)
# MODE=unknown fits the calibration of the focal-estimated mode instead: the same scenes and photos
# detected without a focal length (the photos' Exif ignored), into
# data/confidence-unknown-focal.json (its detections under WORK_DIR/unknown).
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-/tmp/finepose-confidence}
bin=${FINEPOSE_BIN:-target/release/finepose}
photos=tests/data/fetched/photos/train
[ -d "$photos" ] || scripts/fetch_photos.sh
[ -x "$bin" ] || cargo build --release -q
mkdir -p "$work"

mode=${MODE:-known}
# Scene sets per mode: the estimated focal length is right in fewer scenes, so its fit gets more
# of them (two more own sets, one of them clean, and 35 path-traced scenes instead of 24).
case $mode in
  known) dets=$work; focal=given; calibration=data/confidence.json
    own_sets=("own:--seed 101 --count 48"); pt_dir=$work/pt; pt_count=24 ;;
  unknown) dets=$work/unknown; focal=estimated; calibration=data/confidence-unknown-focal.json
    own_sets=("own:--seed 101 --count 48" "own102:--seed 102 --count 48" "own103c:--seed 103 --count 48 --occluded 0 --clean")
    pt_dir=$work/pt35; pt_count=35 ;;
  *) echo "confidence: MODE is known or unknown, not '$mode'" >&2; exit 1 ;;
esac
mkdir -p "$dets"
own_rows=()
for set in "${own_sets[@]}"; do
  name=${set%%:*}; args=${set#*:}
  # shellcheck disable=SC2086
  [ -s "$work/$name/scenes.json" ] || "$bin" scenes --out "$work/$name" $args --backgrounds "$photos" >/dev/null
  FINEPOSE_BIN=$bin scripts/eval-scenes.sh "$work/$name" "$dets/det-$name" "$mode" >/dev/null
  "$bin" eval --gt "$work/$name/gt" --det "$dets/det-$name/det" --symmetric --rows "$dets/rows-$name.jsonl" >/dev/null
  own_rows+=("$dets/rows-$name.jsonl")
done
cat "${own_rows[@]}" > "$dets/rows-own-all.jsonl"
PT_ROOT=${PT_ROOT:-/tmp/finepose-pt} scripts/pathtraced.sh train "$pt_dir" "$pt_count"
FINEPOSE_BIN=$bin scripts/eval-scenes.sh "$pt_dir" "$dets/det-pt" "$mode" >/dev/null
"$bin" eval --gt "$pt_dir/gt" --det "$dets/det-pt/det" --symmetric --rows "$dets/rows-pt.jsonl" >/dev/null
[ -s "$work/catalog/lack.glb" ] || "$bin" models --out "$work/catalog" >/dev/null
FOCAL=$focal FINEPOSE_BIN=$bin scripts/empty-photos.sh "$photos" "$work/catalog" "$dets/empty"
"$bin" eval --gt "$dets/empty/gt" --det "$dets/empty/det" --symmetric --rows "$dets/rows-empty.jsonl" >/dev/null
"${PT_VENV:-.venv-pt}/bin/python" scripts/fit_confidence.py --rows "own=$dets/rows-own-all.jsonl" \
  --rows "pt=$dets/rows-pt.jsonl" --rows "empty=$dets/rows-empty.jsonl" --out "$calibration"
