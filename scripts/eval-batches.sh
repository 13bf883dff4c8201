#!/usr/bin/env bash
# The validation set of record (docs/history/RESULTS-log.md, session 7): generates the scene
# batches if they are missing, detects and evaluates each, and prints the number of correct top
# detections (symmetric Eq. 9 below 0.1) per batch and in all. One run over 90 scenes moves by ±7
# between settings that should act smoothly, so judge a pipeline change on all 216 scenes, with two
# RANSAC seeds.
#   scripts/eval-batches.sh OUT [known|unknown] [extra finepose detect args...]
# Environment: SCENES_ROOT (default /tmp/finepose-batches), FINEPOSE_BIN (default
# target/release/finepose), BATCHES (default: all; names as below).
#   batch N (N = 1..10 by default; 11 on: held out): finepose scenes --seed 1000+N --count 18 over the validation photographs
#   clean: --seed 2001 --count 36 --occluded 0 --clean
#   close: --seed 3001 --count 36 --occluded 0 --focal 350,450 --object-height 300,420
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/eval-batches.sh OUT [known|unknown] [detect args...]}
mode=${2:-known}
shift 2 || shift $#
root=${SCENES_ROOT:-/tmp/finepose-batches}
bin=${FINEPOSE_BIN:-target/release/finepose}
photos=tests/data/fetched/photos/val
batches=${BATCHES:-clean 1 2 3 4 5 6 7 8 9 10}
[ -d "$photos" ] || scripts/fetch_photos.sh

make_batch() {
  local name=$1 dir=$root/$1
  [ -s "$dir/scenes.json" ] && return 0
  case $name in
    clean) "$bin" scenes --out "$dir" --seed 2001 --count 36 --occluded 0 --clean --backgrounds "$photos" ;;
    close) "$bin" scenes --out "$dir" --seed 3001 --count 36 --occluded 0 --focal 350,450 --object-height 300,420 --backgrounds "$photos" ;;
    [0-9]|[0-9][0-9]) "$bin" scenes --out "$dir" --seed $((1000 + name)) --count 18 --backgrounds "$photos" ;;
    *) echo "eval-batches: unknown batch '$name'" >&2; return 1 ;;
  esac >/dev/null 2>&1
}

mkdir -p "$out"
total=0; scenes=0
for b in $batches; do
  make_batch "$b"
  FINEPOSE_BIN=$bin scripts/eval-scenes.sh "$root/$b" "$out/$b" "$mode" "$@" > "$out/$b.log" 2>&1 || { echo "batch $b: evaluation failed (see $out/$b.log)" >&2; exit 1; }
  # Columns: model objs dets symmetry P@.05 P@.1 P@.2 S@.05 S@.1 B@.5 B@.8 med_err top1.
  read -r correct objs < <(awk '/\.glb/ && NF >= 13 { c += $2 * $13; o += $2 } END { printf "%.0f %d\n", c, o }' "$out/$b.log")
  echo "batch $b: $correct of $objs correct"
  total=$((total + correct)); scenes=$((scenes + objs))
done
echo "all: $total of $scenes correct ($mode f)"
