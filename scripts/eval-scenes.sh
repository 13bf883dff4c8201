#!/usr/bin/env bash
# Detects the ground-truth model in every scene of a folder and evaluates (Eq. 9, AP).
#   scripts/eval-scenes.sh SCENES_DIR OUT_DIR [known|unknown] [extra finepose detect args...]
# Each image is searched for the model its ground truth names (one detector per image; detections of
# other models in other images are not run, so AP here has no cross-model false positives).
set -euo pipefail
cd "$(dirname "$0")/.."
scenes=$1; out=$2; mode=${3:-known}; shift 3 || true
bin=${FINEPOSE_BIN:-target/release/finepose}
mkdir -p "$out/det"
focal=()
[ "$mode" = known ] && focal=(--focal-from-gt "$scenes/gt")
start=$(date +%s.%N)
ls "$scenes/images" | grep -E '\.(png|jpg)$' | xargs -P 2 -I{} sh -c '
  stem=$(basename "{}" | sed "s/\.[^.]*$//")
  [ -s "'"$out"'/det/$stem.json" ] && exit 0
  model=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[\"objects\"][0][\"model\"])" "'"$scenes"'/gt/$stem.json")
  '"$bin"' detect --model "'"$scenes"'/models/$model" --image "'"$scenes"'/images/{}" '"${focal[*]:-}"' --out "'"$out"'/det/$stem.json" '"$*"' 2>/dev/null || echo "failed: {}" >&2
'
end=$(date +%s.%N)
n=$(ls "$scenes/images" | wc -l)
echo "detect: $n images in $(echo "$end - $start" | bc) s (2 in parallel)"
$bin eval --gt "$scenes/gt" --det "$out/det" --models "$scenes/models" --symmetric --json "$out/eval.json"
