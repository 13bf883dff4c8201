#!/usr/bin/env bash
# The whole pipeline, wasm against native, on the same inputs in one run: for each of the first N
# scenes of a `finepose scenes` folder, `finepose detect` (native, one thread) and `node www/cli.mjs`
# (the wasm session in Node, one thread) in turn, with f known (from the ground truth) and unknown.
# Prints per-scene wall times, the medians and the wasm / native ratio, and checks that both gave
# the same detections. Needs target/release/finepose and pkg/ (scripts/build-wasm.sh --release).
#
#   scripts/bench/pipeline.sh SCENES_DIR [N]
set -euo pipefail
cd "$(dirname "$0")/../.."
scenes=$1; n=${2:-6}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
now() { date +%s.%N; }
printf '%-6s %-18s %-8s %9s %9s %7s %s\n' scene model f native_s wasm_s ratio same
for mode in known unknown; do
  : > "$tmp/$mode.times"
  for img in $(ls "$scenes/images" | head -n "$n"); do
    stem=${img%.*}
    gt="$scenes/gt/$stem.json"
    model=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['objects'][0]['model'])" "$gt")
    focal=()
    [ "$mode" = known ] && focal=(--focal "$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['objects'][0]['f'])" "$gt")")
    t0=$(now)
    target/release/finepose detect --model "$scenes/models/$model" --image "$scenes/images/$img" "${focal[@]}" --out "$tmp/n.json" 2>/dev/null
    t1=$(now)
    node www/cli.mjs --model "$scenes/models/$model" --image "$scenes/images/$img" "${focal[@]}" --out "$tmp/w.json" 2>/dev/null
    t2=$(now)
    same=$(python3 -c "import json,sys; a,b=(json.load(open(p))['detections'] for p in sys.argv[1:]); print('yes' if a==b else 'NO')" "$tmp/n.json" "$tmp/w.json")
    tn=$(echo "$t1 - $t0" | bc); tw=$(echo "$t2 - $t1" | bc)
    echo "$tn $tw" >> "$tmp/$mode.times"
    printf '%-6s %-18s %-8s %9.2f %9.2f %7.2f %s\n' "$stem" "$model" "$mode" "$tn" "$tw" "$(echo "$tw / $tn" | bc -l)" "$same"
  done
  python3 - "$tmp/$mode.times" "$mode" <<'EOF'
import statistics, sys
rows = [tuple(map(float, l.split())) for l in open(sys.argv[1]) if l.strip()]
n, w = statistics.median(r[0] for r in rows), statistics.median(r[1] for r in rows)
ratios = sorted(r[1] / r[0] for r in rows)
print(f"f {sys.argv[2]}: median native {n:.2f} s, wasm (Node) {w:.2f} s; wasm/native per scene median {statistics.median(ratios):.2f} (range {ratios[0]:.2f}-{ratios[-1]:.2f}), {len(rows)} scenes")
EOF
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg) ($(nproc) cores)"
